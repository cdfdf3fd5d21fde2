"""Clinical sagittal parameters -> the spine's sagittal angles and the pelvis (issue 21).

A **sagittal profile** is given as a radiologist reports it on a lateral radiograph (all deg):

- ``thoracic_kyphosis_deg``: T4-T12, the angle between the superior endplate of T4 and the
  inferior endplate of T12, positive kyphotic;
- ``lumbar_lordosis_deg``: L1-S1, the angle between the superior endplate of L1 and the sacral
  endplate, positive lordotic;
- ``pelvic_incidence_deg``, ``pelvic_tilt_deg``, ``sacral_slope_deg`` (definitions:
  :mod:`pedspine.models.alignment`; PI = PT + SS).

Any of them may be left out (the model keeps the reference paper's Table A4 value). The models
have no bone geometry: a vertebra's endplates are its body frame's transverse plane (no
wedging, as for the Cobb angle, :mod:`.spine_measures`), so T4-T12 kyphosis is minus the sum of
the segmental angles T4/T5 ... T11/T12 and L1-S1 lordosis the sum L1/L2 ... L5/S1 (L5/S1
against the sacral endplate, as Table 1 sums them).

**Distribution rule: a geometric assumption, not a literature rule** (none citable was found in
this session; ``docs/spine_alignment.md``): the difference between the given angle and the
model's (Table A4's) is shared **equally** among the region's levels (8 thoracic, 5 lumbar),
so Table A4's shape is kept and only its size changes. The pelvis: two of PI, PT, SS give the
third; one alone keeps the pelvic incidence of Table A4 (a morphological constant of a person)
when PT or SS is given, or the pelvic tilt (the posture) when PI is given; all three must obey
PI = PT + SS within :data:`PELVIC_SUM_TOL_DEG`. Input: a ``[sagittal]`` table in the spine's
TOML file (beside ``[[curve]]`` tables) or a :class:`Sagittal`; each value is checked before any
work (:class:`~pedspine.exceptions.SpineInputError` naming the file, key and the range).
"""

from __future__ import annotations

import numbers
from collections.abc import Mapping
from dataclasses import dataclass, fields

from ..exceptions import SpineInputError, close_names

KYPHOSIS_LEVELS = tuple(f"T{i}/T{i + 1}" for i in range(4, 12))
LORDOSIS_LEVELS = ("L1/L2", "L2/L3", "L3/L4", "L4/L5", "L5/S1")
#: input bounds (deg): plausibility of the input, pedspine's choice, not a clinical range
RANGES_DEG = {
    "thoracic_kyphosis_deg": (-30.0, 100.0),
    "lumbar_lordosis_deg": (-30.0, 100.0),
    "pelvic_incidence_deg": (0.0, 100.0),
    "pelvic_tilt_deg": (-30.0, 60.0),
    "sacral_slope_deg": (-10.0, 80.0),
}
#: PI = PT + SS of the three given together, to this (deg; radiographic angles are rounded)
PELVIC_SUM_TOL_DEG = 0.5


@dataclass(frozen=True)
class Sagittal:
    """A sagittal profile (module docstring); None: the model's (Table A4's) value."""

    thoracic_kyphosis_deg: float | None = None
    lumbar_lordosis_deg: float | None = None
    pelvic_incidence_deg: float | None = None
    pelvic_tilt_deg: float | None = None
    sacral_slope_deg: float | None = None

    def given(self) -> dict[str, float]:
        """The values given (key -> deg)."""
        return {f.name: getattr(self, f.name) for f in fields(self)
                if getattr(self, f.name) is not None}  # fmt: skip

    def label(self) -> str:
        """Short name, e.g. ``TK40_LL55_PT10``."""
        short = {"thoracic_kyphosis_deg": "TK", "lumbar_lordosis_deg": "LL",
                 "pelvic_incidence_deg": "PI", "pelvic_tilt_deg": "PT",
                 "sacral_slope_deg": "SS"}  # fmt: skip
        return "_".join(f"{short[k]}{v:g}" for k, v in self.given().items())


def check_sagittal(table: Mapping[str, object], where: str = "spine [sagittal]") -> Sagittal:
    """A checked :class:`Sagittal` from a mapping (key -> deg), or :class:`SpineInputError`
    naming ``where`` and the key."""
    if not isinstance(table, Mapping):
        raise SpineInputError(where, table, "a table of angles, e.g. thoracic_kyphosis_deg = 40")
    values: dict[str, float] = {}
    for key, value in table.items():
        if key not in RANGES_DEG:
            raise SpineInputError(f"{where}, key {key}", key, "one of " + ", ".join(RANGES_DEG),
                                  close_names(str(key), list(RANGES_DEG)))  # fmt: skip
        lo, hi = RANGES_DEG[key]
        ok = isinstance(value, numbers.Real) and not isinstance(value, bool)
        if not ok or not lo <= float(value) <= hi:  # NaN fails too
            raise SpineInputError(
                f"{where}, key {key}", value, f"an angle from {lo:g} to {hi:g} deg"
            )
        values[key] = float(value)
    out = Sagittal(**values)
    pi, pt, ss = out.pelvic_incidence_deg, out.pelvic_tilt_deg, out.sacral_slope_deg
    if pi is not None and pt is not None and ss is not None:
        if abs(pi - (pt + ss)) > PELVIC_SUM_TOL_DEG:
            raise SpineInputError(
                f"{where}, keys pelvic_incidence_deg/pelvic_tilt_deg/sacral_slope_deg",
                f"PI {pi:g}, PT {pt:g}, SS {ss:g}",
                f"PI = PT + SS (within {PELVIC_SUM_TOL_DEG:g} deg), or only two of them",
            )
    return out


def pelvis_deg(s: Sagittal, pt_deg: float, ss_deg: float) -> tuple[float, float, float]:
    """(PT, SS, PI) in deg of a profile on a model with pelvic tilt ``pt_deg`` and sacral slope
    ``ss_deg`` (module docstring's rule)."""
    pi, pt, ss = s.pelvic_incidence_deg, s.pelvic_tilt_deg, s.sacral_slope_deg
    if pt is not None and ss is not None:
        return pt, ss, pt + ss
    if pi is not None and pt is not None:
        return pt, pi - pt, pi
    if pi is not None and ss is not None:
        return pi - ss, ss, pi
    model_pi = pt_deg + ss_deg
    if pt is not None:
        return pt, model_pi - pt, model_pi
    if ss is not None:
        return model_pi - ss, ss, model_pi
    if pi is not None:
        return pt_deg, pi - pt_deg, pi
    return pt_deg, ss_deg, model_pi


def kyphosis_deg(segmental_deg: Mapping[str, float]) -> float:
    """T4-T12 kyphosis (deg, + kyphotic) of segmental angles (no wedging)."""
    return -sum(float(segmental_deg[lv]) for lv in KYPHOSIS_LEVELS)


def lordosis_deg(segmental_deg: Mapping[str, float]) -> float:
    """L1-S1 lordosis (deg, + lordotic) of segmental angles (L5/S1 against the sacrum)."""
    return sum(float(segmental_deg[lv]) for lv in LORDOSIS_LEVELS)


def sagittal_offsets_deg(s: Sagittal, segmental_deg: Mapping[str, float]) -> dict[str, float]:
    """FE offsets (level label -> deg, added to ``segmental_deg``) that give the profile's
    kyphosis and lordosis: the difference shared equally per level (module docstring)."""
    out: dict[str, float] = {}
    if s.thoracic_kyphosis_deg is not None:
        share = -(s.thoracic_kyphosis_deg - kyphosis_deg(segmental_deg)) / len(KYPHOSIS_LEVELS)
        out.update({lv: share for lv in KYPHOSIS_LEVELS})
    if s.lumbar_lordosis_deg is not None:
        share = (s.lumbar_lordosis_deg - lordosis_deg(segmental_deg)) / len(LORDOSIS_LEVELS)
        out.update({lv: share for lv in LORDOSIS_LEVELS})
    return out
