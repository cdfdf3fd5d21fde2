"""External loads as data: point forces, pure moments and held masses on named bodies.

Points are in the body's frame (m); directions in the ground frame unless ``frame="body"``.
Gravity is the model's own (the sidecar's ``gravity_m_per_s2``), applied by inverse dynamics;
a :class:`HeldMass` adds the weight of a carried mass at a point (``mass_kg * gravity``).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from ..exceptions import InvalidValueError

FRAMES = ("ground", "body")


def vector3(what: str, value: Sequence[float]) -> tuple[float, float, float]:
    """Three finite numbers, or InvalidValueError naming ``what``."""
    try:
        v = tuple(float(x) for x in value)
    except TypeError:
        raise InvalidValueError(what, value, "3 numbers") from None
    if len(v) != 3:
        raise InvalidValueError(what, value, f"3 numbers, got {len(v)}")
    if not all(math.isfinite(x) for x in v):
        raise InvalidValueError(what, value, "finite numbers")
    return v  # type: ignore[return-value]


def _frame(what: str, frame: str) -> str:
    if frame not in FRAMES:
        raise InvalidValueError(f"{what} frame", frame, f"one of {FRAMES}")
    return frame


@dataclass(frozen=True)
class PointForce:
    """A force (N) applied at a point of a body.

    Attributes:
        body: body name.
        point_m: application point in the body frame.
        force_N: force vector, in the ground frame (``frame="ground"``) or the body frame.
    """

    body: str
    point_m: tuple[float, float, float]
    force_N: tuple[float, float, float]
    frame: str = "ground"

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "point_m", vector3(f"point of force on {self.body!r}", self.point_m)
        )
        object.__setattr__(self, "force_N", vector3(f"force on {self.body!r}", self.force_N))
        _frame(f"force on {self.body!r}", self.frame)


@dataclass(frozen=True)
class PureMoment:
    """A pure moment (N·m) on a body, in the ground frame or the body frame."""

    body: str
    moment_Nm: tuple[float, float, float]
    frame: str = "ground"

    def __post_init__(self) -> None:
        object.__setattr__(self, "moment_Nm", vector3(f"moment on {self.body!r}", self.moment_Nm))
        _frame(f"moment on {self.body!r}", self.frame)


@dataclass(frozen=True)
class HeldMass:
    """A mass (kg) carried at a point of a body: its weight under the model's gravity."""

    body: str
    point_m: tuple[float, float, float]
    mass_kg: float

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "point_m", vector3(f"point of mass on {self.body!r}", self.point_m)
        )
        if not (math.isfinite(self.mass_kg) and self.mass_kg >= 0):
            raise InvalidValueError(
                f"mass held by {self.body!r}", self.mass_kg, "a finite mass >= 0 kg"
            )


Load = PointForce | PureMoment | HeldMass


def check_loads(model, loads: Iterable[Load]) -> tuple[Load, ...]:
    """The loads as a tuple, each a load type on a body of ``model`` (errors name the load and
    suggest close body names), checked before any work is done."""
    out = tuple(loads)
    for load in out:
        if not isinstance(load, PointForce | PureMoment | HeldMass):
            raise InvalidValueError("load", load, "a PointForce, PureMoment or HeldMass")
        model.body_frame_id(load.body)
    return out


def as_wrenches(loads: Iterable[Load], gravity_m_per_s2: np.ndarray):
    """(body, point_m or None, force in ground or None, moment in ground or None, frame) tuples
    with held masses turned into their weight. Body-frame directions stay flagged ``body``."""
    out = []
    for load in loads:
        if isinstance(load, PointForce):
            out.append(
                (load.body, np.array(load.point_m), np.array(load.force_N), None, load.frame)
            )
        elif isinstance(load, PureMoment):
            out.append((load.body, None, None, np.array(load.moment_Nm), load.frame))
        elif isinstance(load, HeldMass):
            out.append(
                (
                    load.body,
                    np.array(load.point_m),
                    load.mass_kg * np.asarray(gravity_m_per_s2, dtype=float),
                    None,
                    "ground",
                )
            )
        else:
            raise InvalidValueError("load", load, "a PointForce, PureMoment or HeldMass")
    return out
