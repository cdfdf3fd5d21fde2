"""From disc compression to what the in vivo studies measured: intradiscal pressure and disc
height change (reference paper §2.3.2-2.3.3).

* ``IDP = F_comp / (CSA_endplate x 0.66)`` with the endplate areas and the correction factor of
  ``tables/`` (sources in ``tables/SOURCES.md``).
* Disc height change from a force-displacement curve. The paper's curve (Markolf 1972) is not
  available to us, so none ships: the caller passes one, with its source.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..data import constant, load_table
from ..exceptions import InvalidValueError, UnknownNameError

CM2_TO_M2 = 1e-4
SEXES = ("male", "female")


def endplate_area_m2(level: str, sex: str) -> float:
    """Endplate area (m²) of ``level`` ("L4", "T10-T11", "T7-T8") for "male" or "female"."""
    if sex not in SEXES:
        raise InvalidValueError("sex", sex, f"one of {SEXES}")
    rows = load_table("endplate_areas")
    for row in rows:
        if row["level"] == level and row["sex"] in (sex, "any"):
            return float(row["area_cm2"]) * CM2_TO_M2  # type: ignore[arg-type]
    raise UnknownNameError("endplate level", level, sorted({str(r["level"]) for r in rows}))


def intradiscal_pressure_Pa(
    compression_N, endplate_area_m2: float, correction: float | None = None
):
    """Intradiscal pressure (Pa) from disc compression (N): F / (area x correction)."""
    c = constant("idp_correction_factor") if correction is None else correction
    f = np.asarray(compression_N, dtype=float)
    if not np.all(np.isfinite(f)):
        raise InvalidValueError("compression_N", compression_N, "finite forces (N)")
    if not (np.isfinite(endplate_area_m2) and endplate_area_m2 > 0):
        raise InvalidValueError("endplate_area_m2", endplate_area_m2, "an area > 0 m²")
    return f / (endplate_area_m2 * c)


@dataclass(frozen=True)
class ForceDisplacementCurve:
    """A disc's axial force-displacement curve: ``displacement_m`` at ``force_N`` (increasing).

    Attributes:
        source: where the numbers come from (required: pedspine uses no uncited data).
    """

    force_N: tuple[float, ...]
    displacement_m: tuple[float, ...]
    source: str

    def __post_init__(self) -> None:
        f = np.asarray(self.force_N, dtype=float)
        d = np.asarray(self.displacement_m, dtype=float)
        if f.ndim != 1 or f.shape != d.shape or len(f) < 2:
            raise InvalidValueError(
                "force-displacement curve",
                (f.shape, d.shape),
                "two equally long lists of at least 2 values",
            )
        if not (np.all(np.isfinite(f)) and np.all(np.isfinite(d))):
            raise InvalidValueError("force-displacement curve", "non-finite", "finite values")
        if np.any(np.diff(f) <= 0):
            raise InvalidValueError("force_N of the curve", self.force_N, "strictly increasing")
        if not self.source.strip():
            raise InvalidValueError("source of the curve", self.source, "a citation")


def disc_height_change_m(compression_N, curve: ForceDisplacementCurve):
    """Axial disc displacement (m, positive = shortening) at a compression, interpolated
    linearly on ``curve``; compressions outside the curve's force range are an error."""
    f = np.asarray(compression_N, dtype=float)
    lo, hi = curve.force_N[0], curve.force_N[-1]
    if np.any(f < lo) or np.any(f > hi) or not np.all(np.isfinite(f)):
        raise InvalidValueError(
            "compression_N", compression_N, f"forces within the curve's range [{lo}, {hi}] N"
        )
    return np.interp(f, curve.force_N, curve.displacement_m)
