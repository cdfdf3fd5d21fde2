"""A model's spine measured back as a radiologist would (issue 21; ``docs/spine_alignment.md``).

All at the neutral pose, in ground (x anterior, y up, z right; the pelvis has no frontal or axial
tilt, so ground's planes are the radiographs' planes):

- **per-level angles** (FE, LB, AR): the intrinsic Cardan angles ``Rz Rx Ry`` of the superior
  vertebra's body frame relative to the inferior one's
  (:func:`pedspine.models.alignment.cardan_zxy_deg`); L5/S1 relative to the sacrum's frame
  (its FE then differs from Table A4's by the sacrum's constant angle, LB and AR do not);
- **endplate line**: the models have no bone geometry; a vertebra's endplates are taken parallel
  to its body frame's transverse (x-z) plane (no wedging), so on a postero-anterior radiograph
  (the frontal plane y-z) both endplates of a vertebra appear as the projection of its lateral
  axis z. Its **tilt** is the angle of that line from the horizontal, positive when its right
  end is lower (a vertebra laterally bent to the right, LB > 0);
- **Cobb angle** of a curve: the angle between the superior endplate line of the upper end
  vertebra and the inferior endplate line of the lower end vertebra (the signed difference of
  their tilts, upper minus lower, is negative for a curve convex to the right);
- **axial rotation** of a vertebra: the angle of its anterior axis x projected on the transverse
  plane (x-z) from ground x, positive turning to the left (as AR); a curve's **apical
  rotation** is the apex vertebra's, positive towards the convex side;
- **kyphosis and lordosis** on the lateral view (the sagittal plane x-y): a vertebra's endplate
  line is its anterior axis projected there; T4-T12 kyphosis is the angle of T12's line minus
  T4's (positive kyphotic), L1-S1 lordosis L1's line minus the sacral endplate line (the two
  sacral endplate markers; positive lordotic);
- **C7/T1 plumb line sagittal offset**: the C7/T1 joint centre's anterior (x) distance from the
  L5/S1 joint centre (the models have no posterosuperior corner of S1);
- **C7/T1 plumb line coronal offset**: the lateral (z) distance of the C7/T1 joint centre (the
  ``head_neck`` body origin) from the centre sacral vertical line through the L5/S1 joint centre
  (the ``lumbar5`` origin), positive to the right.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass

import numpy as np

from ..model import Model
from ..statics.spinal_loads import vertebra_label
from .alignment import cardan_zxy_deg

#: the body whose origin is the C7/T1 joint centre, and the one at the L5/S1 centre
C7_T1_BODY, L5_S1_BODY = "head_neck", "lumbar5"


def endplate_tilt_deg(rotation: np.ndarray) -> float:
    """Frontal-plane tilt (deg) of the endplate lines of a vertebra with ground orientation
    ``rotation`` (module docstring; positive: right end lower)."""
    z = np.asarray(rotation, dtype=float)[:, 2]
    return math.degrees(math.atan2(-float(z[1]), float(z[2])))


def axial_rotation_deg(rotation: np.ndarray) -> float:
    """Transverse-plane rotation (deg) of a vertebra's anterior axis, positive to the left."""
    x = np.asarray(rotation, dtype=float)[:, 0]
    return math.degrees(math.atan2(-float(x[2]), float(x[0])))


def signed_cobb_deg(upper: np.ndarray, lower: np.ndarray) -> float:
    """Tilt of the upper end vertebra minus the lower's (deg; negative: convex right)."""
    return endplate_tilt_deg(upper) - endplate_tilt_deg(lower)


def toward_convexity(value_deg: float, convex_side: str) -> float:
    """A signed lateral value (LB-like sign) as a magnitude towards ``convex_side``: a curve
    convex right bends its levels left (negative) and turns its apex right (negative)."""
    return -value_deg if convex_side == "right" else value_deg


@dataclass(frozen=True)
class CurveMeasure:
    """One curve as measured on the model.

    Attributes:
        upper_end, lower_end, apex: vertebrae ("T5").
        cobb_deg: Cobb angle (>= 0, deg).
        convex_side: "right" or "left" ("none" for a straight segment).
        apical_rotation_deg: the apex's axial rotation towards the convex side (deg).
    """

    upper_end: str
    lower_end: str
    apex: str
    cobb_deg: float
    convex_side: str
    apical_rotation_deg: float


@dataclass(frozen=True)
class SpineMeasures:
    """A model's spine at neutral (module docstring).

    Attributes:
        levels_deg: level label ("T8/T9") -> (FE, LB, AR) in deg.
        vertebra_rotation_deg: vertebra ("T8") -> axial rotation in ground (deg, + left).
        vertebra_tilt_deg: vertebra -> frontal endplate tilt (deg, + right end lower).
        curves: the requested curves measured.
        c7_coronal_offset_m: C7/T1 plumb line from the centre sacral vertical line (m, + right).
        thoracic_kyphosis_deg, lumbar_lordosis_deg: T4-T12 kyphosis and L1-S1 lordosis on the
            lateral view (module docstring; NaN without the sacral endplate markers).
        c7_sagittal_offset_m: the C7/T1 joint centre in front of the L5/S1 one (m, + anterior).
    """

    levels_deg: dict[str, tuple[float, float, float]]
    vertebra_rotation_deg: dict[str, float]
    vertebra_tilt_deg: dict[str, float]
    curves: tuple[CurveMeasure, ...]
    c7_coronal_offset_m: float
    thoracic_kyphosis_deg: float = float("nan")
    lumbar_lordosis_deg: float = float("nan")
    c7_sagittal_offset_m: float = float("nan")


def vertebra_orientations(model: Model) -> dict[str, np.ndarray]:
    """Vertebra label ("L5", "S1" for the sacrum) -> ground rotation of its body at neutral."""
    x = model.body_placements(model.pose())
    return {vertebra_label(b): x[b][:3, :3] for b in x if vertebra_label(b) != b}


def measure_curve(
    rotations: Mapping[str, np.ndarray], upper_end: str, lower_end: str, apex: str
) -> CurveMeasure:
    """A curve's Cobb angle, convex side and apical rotation from vertebra orientations."""
    signed = signed_cobb_deg(rotations[upper_end], rotations[lower_end])
    side = "right" if signed < 0 else "left" if signed > 0 else "none"
    rot = axial_rotation_deg(rotations[apex])
    return CurveMeasure(
        upper_end=upper_end,
        lower_end=lower_end,
        apex=apex,
        cobb_deg=abs(signed),
        convex_side=side,
        apical_rotation_deg=toward_convexity(rot, side) if side != "none" else abs(rot),
    )


def _levels_deg(model: Model) -> dict[str, tuple[float, float, float]]:
    x = model.body_placements(model.pose())
    out = {}
    for j in model.sidecar.joints:
        sup, inf = vertebra_label(j.child), vertebra_label(j.parent)
        if sup != j.child and inf != j.parent:
            out[f"{sup}/{inf}"] = cardan_zxy_deg(x[j.parent][:3, :3].T @ x[j.child][:3, :3])
    return out


def measure_spine(model: Model, curves: Iterable[object] = ()) -> SpineMeasures:
    """Measure ``model``'s spine (module docstring); ``curves`` are objects with
    ``upper_end``, ``lower_end`` and ``apex`` (e.g. :class:`pedspine.models.scoliosis.Curve`)."""
    rotations = vertebra_orientations(model)
    x = model.body_placements(model.pose())
    offset = float(x[C7_T1_BODY][2, 3] - x[L5_S1_BODY][2, 3])
    markers = model.marker_positions(model.pose())
    return SpineMeasures(
        levels_deg=_levels_deg(model),
        vertebra_rotation_deg={v: axial_rotation_deg(r) for v, r in rotations.items()},
        vertebra_tilt_deg={v: endplate_tilt_deg(r) for v, r in rotations.items()},
        curves=tuple(
            measure_curve(rotations, c.upper_end, c.lower_end, c.apex)  # type: ignore[attr-defined]
            for c in curves
        ),
        c7_coronal_offset_m=offset,
        thoracic_kyphosis_deg=lateral_view_deg(rotations["T12"])
        - lateral_view_deg(rotations["T4"]),
        lumbar_lordosis_deg=lateral_view_deg(rotations["L1"]) - sacral_endplate_deg(markers),
        c7_sagittal_offset_m=float(x[C7_T1_BODY][0, 3] - x[L5_S1_BODY][0, 3]),
    )


def lateral_view_deg(rotation: np.ndarray) -> float:
    """Angle (deg) of a vertebra's endplate line on the lateral view: its anterior axis x
    projected on the sagittal plane (x-y) from the horizontal, positive turned up."""
    x = np.asarray(rotation, dtype=float)[:, 0]
    return math.degrees(math.atan2(float(x[1]), float(x[0])))


def sacral_endplate_deg(markers: Mapping[str, np.ndarray]) -> float:
    """The sacral endplate line on the lateral view (deg, positive turned up: minus the sacral
    slope), from the endplate markers (:mod:`pedspine.models.alignment`); NaN without them."""
    from .alignment import ENDPLATE_MARKERS

    if not all(m in markers for m in ENDPLATE_MARKERS):
        return float("nan")
    a, p = (markers[m] for m in ENDPLATE_MARKERS)
    return math.degrees(math.atan2(float(a[1] - p[1]), float(a[0] - p[0])))
