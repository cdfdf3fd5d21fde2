"""The scoliosis knobs of a sweep (``tables/sweep_knobs.csv``: ``scoliosis.*``) as one curve.

``scoliosis.cobb_deg`` is the curve's Cobb angle with its side as the sign (+ convex to the
right, - to the left, 0: no curve); ``scoliosis.apex`` numbers the apex vertebra (T1 = 1 ...
T12 = 12, L1 = 13 ... L5 = 17); ``scoliosis.levels_above_apex`` / ``levels_below_apex`` place
the end vertebrae (defaults: the scoliosis study's T5-T12 around T8). The apical rotation is
the study's 3/8 of the Cobb angle (:data:`pedspine.studies.scoliosis.ROTATION_PER_COBB`).
"""

from __future__ import annotations

from collections.abc import Callable

from ..exceptions import SpineInputError, SweepSpecError
from ..models.scoliosis import VERTEBRAE, Curve, check_curve

PREFIX = "scoliosis."
COBB, APEX, ABOVE, BELOW = (
    f"{PREFIX}{k}" for k in ("cobb_deg", "apex", "levels_above_apex", "levels_below_apex")
)
KNOBS = (COBB, APEX, ABOVE, BELOW)


def _whole(name: str, value: float) -> int:
    if value != int(value):
        raise SweepSpecError(f"parameters.{name}", f"{value:g} is not a whole number", "1, 2, ...")
    return int(value)


def _vertebra(number: int, knobs: str, values: str) -> str:
    if not 1 <= number <= len(VERTEBRAE):
        raise SweepSpecError(
            f"parameters.{knobs}",
            f"{values}: the curve reaches vertebra number {number}",
            f"end vertebrae within T1-L5 (1-{len(VERTEBRAE)})",
        )
    return VERTEBRAE[number - 1]


def curve_of(parameter: Callable[[str], float]) -> Curve | None:
    """The curve of a case's scoliosis knobs (``parameter``: knob name -> its value in the case,
    its default when not swept), or None for a Cobb angle of 0.

    Raises:
        SweepSpecError: an apex or span that is not a whole number or puts an end vertebra
            outside T1-L5, naming the knob."""
    from ..studies.scoliosis import ROTATION_PER_COBB

    cobb = float(parameter(COBB))
    apex = _whole(APEX, float(parameter(APEX)))
    above, below = (_whole(k, float(parameter(k))) for k in (ABOVE, BELOW))
    ends = f"{APEX}/{ABOVE}/{BELOW}"
    values = f"apex {apex}, {above} above, {below} below"
    upper, top, lower = (_vertebra(n, ends, values) for n in (apex - above, apex, apex + below))
    if cobb == 0:
        return None
    row = {
        "upper_end": upper,
        "lower_end": lower,
        "apex": top,
        "cobb_deg": abs(cobb),
        "convex_side": "right" if cobb > 0 else "left",
        "apical_rotation_deg": ROTATION_PER_COBB * abs(cobb),
    }
    try:
        return check_curve(row, "sweep knobs scoliosis.*")
    except SpineInputError as err:  # pragma: no cover - the knob ranges keep rows valid
        raise SweepSpecError(f"parameters.{COBB}", str(err), "a curve load_model accepts") from err
