"""Measurements of a full-body model standing in its neutral pose (ground frame, y up).

- floor: the lowest calcaneus or toes origin (Gait2354's calcaneus origin lies at the heel's
  sole; the trunk model's own standing pose puts it 3.5 mm above its floor);
- segment lengths as de Leva defines them (:data:`pedspine.base_models.subject.LEG_SEGMENTS`);
- stature: floor to the ``vertex`` marker. The models have no head geometry, so the build
  places that marker de Leva's vertex-C7 head length (as a fraction of stature) straight above
  the trunk model's C7 marker, the head-neck's long axis being vertical in the neutral pose.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model import Model

UP = 1  # ground axis pointing up (OpenSim convention: y)


@dataclass(frozen=True)
class Standing:
    """Heights (m above the ground origin) and segment lengths (m) of a standing model.

    ``drops_m[segment]`` is the height a leg segment spans (upper minus lower endpoint),
    ``lengths_m[segment]`` its endpoint distance; both are right-left means.
    """

    floor_m: float
    hip_m: float
    c7_m: float
    vertex_m: float | None
    lengths_m: dict[str, float]
    drops_m: dict[str, float]

    @property
    def stature_m(self) -> float | None:
        return None if self.vertex_m is None else self.vertex_m - self.floor_m


def standing(model: Model, q: np.ndarray | None = None) -> Standing:
    """Measure ``model`` at ``q`` (default: its neutral pose)."""
    q = model.pose() if q is None else q
    x = model.body_placements(q)
    mk = model.marker_positions(q)

    def pos(body: str) -> np.ndarray:
        return x[body][:3, 3]

    lengths: dict[str, list[float]] = {"thigh": [], "shank": [], "foot": []}
    drops: dict[str, list[float]] = {"thigh": [], "shank": [], "foot": []}
    floor = min(pos(f"{b}_{s}")[UP] for b in ("calcn", "toes") for s in "rl")
    for s in "rl":
        hip, knee, ankle = pos(f"femur_{s}"), pos(f"tibia_{s}"), pos(f"talus_{s}")
        lengths["thigh"].append(float(np.linalg.norm(hip - knee)))
        lengths["shank"].append(float(np.linalg.norm(knee - ankle)))
        lengths["foot"].append(float(np.linalg.norm(mk[f"{s}cal"] - mk[f"{s}toe"])))
        drops["thigh"].append(float(hip[UP] - knee[UP]))
        drops["shank"].append(float(knee[UP] - ankle[UP]))
        drops["foot"].append(float(ankle[UP] - floor))
    return Standing(
        floor_m=float(floor),
        hip_m=float(np.mean([pos(f"femur_{s}")[UP] for s in "rl"])),
        c7_m=float(mk["c7"][UP]),
        vertex_m=float(mk["vertex"][UP]) if "vertex" in mk else None,
        lengths_m={k: float(np.mean(v)) for k, v in lengths.items()},
        drops_m={k: float(np.mean(v)) for k, v in drops.items()},
    )
