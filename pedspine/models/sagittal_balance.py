"""The sagittal compensation of a sagittal profile (issue 21): a standing patient whose
kyphosis, lordosis or pelvis differs from the norm brings the head back over the pelvis with
the gaze level.

A profile (:mod:`pedspine.models.sagittal`) fixes the T4-T12 kyphosis (levels T4/T5 ...
T11/T12), the L1-S1 lordosis (L1/L2 ... L5/S1) and the pelvis. The levels it leaves free
compensate: an **equal share** of flexion-extension at each upper thoracic level (T1/T2,
T2/T3, T3/T4) and at the thoracolumbar junction (T12/L1), the two shares solved so that

- the C7/T1 joint centre lies as far in front of the L5/S1 one as before the profile (the
  reference paper's Table A4 angles, with any ``alignment_offset_deg`` given: the age's
  sagittal balance; 25 mm behind it for the 12-year-old girl), and
- T1 has its orientation of before the profile, so the head it carries keeps its gaze.

The spine's geometry is the age's shipped straight model's (as the coronal compensation's).
With scoliotic curves too, the profile and its compensation come first and the curves (with
their own coronal compensation) are distributed on them; their bending and turning then move
C7/T1 and T1 sagittally again, which this rule does not undo.

This is pedspine's rule, the sagittal twin of the coronal compensation of a scoliosis
(:mod:`pedspine.models.scoliosis`), not a literature rule: patients also compensate through
the pelvis, hips, knees and the cervical spine, which here are given (the pelvis) or not
modelled (the neck is one joint, the legs stand straight). The model card's change list names
the shares; the card's C7 plumb line gives the balance.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from ..exceptions import SpineInputError
from .scoliosis import vertebra_rotations

#: the balance is met to this (mm and deg: the solver's residual, far below any measure)
BALANCE_TOL = 1e-9
UPPER_THORACIC_LEVELS = ("T1/T2", "T2/T3", "T3/T4")
JUNCTION_LEVELS = ("T12/L1",)


def c7_sagittal_offset_m(rotations, offsets_m) -> float:
    """Anterior (x) distance of the C7/T1 joint centre from the L5/S1 one (m, + in front), for
    these vertebra orientations and :func:`~pedspine.models.scoliosis.vertebra_offsets_m`."""
    return float(sum((rotations[v] @ d)[0] for v, d in offsets_m.items()))


def sagittal_angle_deg(rotation: np.ndarray) -> float:
    """A body frame's angle about the ground's z axis (deg, + turning x towards y)."""
    return math.degrees(math.atan2(float(rotation[1, 0]), float(rotation[0, 0])))


def _compensated(segmental_deg: Mapping[str, float], shares) -> dict[str, float]:
    out = dict(segmental_deg)
    for levels, share in zip((UPPER_THORACIC_LEVELS, JUNCTION_LEVELS), shares, strict=True):
        for level in levels:
            out[level] = out[level] + share
    return out


def _balance(segmental_deg, sacral_slope_deg, offsets_m) -> np.ndarray:
    """(C7/T1 offset in mm, T1's sagittal angle in deg) of a sagittal spine."""
    rot = vertebra_rotations(segmental_deg, sacral_slope_deg, {}, {})
    return np.array([1000.0 * c7_sagittal_offset_m(rot, offsets_m), sagittal_angle_deg(rot["T1"])])


def sagittal_compensation_deg(
    segmental_deg: Mapping[str, float],
    sacral_slope_deg: float,
    norm_segmental_deg: Mapping[str, float],
    norm_sacral_slope_deg: float,
    offsets_m: Mapping[str, np.ndarray],
) -> dict[str, float]:
    """FE offsets (level -> deg, added to ``segmental_deg``) of the compensation (module
    docstring) of a spine with ``segmental_deg`` on a sacrum at ``sacral_slope_deg``, back to
    the balance of the norm's angles. Zero where the spine already has it.

    Raises:
        SpineInputError: no shares give the balance (a profile the rule cannot compensate).
    """
    from scipy.optimize import fsolve

    target = _balance(norm_segmental_deg, norm_sacral_slope_deg, offsets_m)

    def residual(shares):
        return _balance(_compensated(segmental_deg, shares), sacral_slope_deg, offsets_m) - target

    if np.all(np.abs(residual([0.0, 0.0])) < BALANCE_TOL):
        return {}
    shares, _, _, msg = fsolve(residual, np.zeros(2), xtol=1e-13, full_output=True)
    worst = float(np.max(np.abs(residual(shares))))
    if worst > BALANCE_TOL:
        raise SpineInputError(
            "spine [sagittal]", "the profile", f"a profile the model can compensate ({msg})"
        )
    upper, junction = (float(s) for s in shares)
    out = dict.fromkeys(UPPER_THORACIC_LEVELS, upper)
    out.update(dict.fromkeys(JUNCTION_LEVELS, junction))
    return out


def compensation_text(offsets: Mapping[str, float]) -> str:
    """The recipe's note on the compensation (the card's change list)."""
    if not offsets:
        return "no sagittal compensation needed"
    upper = sum(offsets[lv] for lv in UPPER_THORACIC_LEVELS)
    junction = sum(offsets[lv] for lv in JUNCTION_LEVELS)
    return (
        f"sagittal compensation (FE, equal share per level): T1/T2-T3/T4 {upper:+.3f} deg in "
        f"all, T12/L1 {junction:+.3f} deg (C7/T1 and T1 as before the profile, before any "
        "scoliotic curve)"
    )
