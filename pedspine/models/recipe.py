"""A pediatric model's recipe: the numbers the reference paper scales a base model with (§2.2).

One :class:`Recipe` per model, read from the paper's tables through
:mod:`pedspine.models.paper_tables` (sources in ``tables/SOURCES.md``):

- stature (Table A1) and segment lengths as fractions of stature (Table A1);
- body mass (Table A2) and segment masses as fractions of body mass (Table A2);
- boys only: segment CoM positions and transverse radii of gyration as fractions of segment
  length (Table A3); girls keep the base model's (the paper: "CoM positions and moments of
  inertia were not additionally adjusted for age in the female models", §2.2.1);
- sagittal alignment (Table A4): intersegmental angles, pelvic tilt, incidence and sacral slope.

A fractional age interpolates every number linearly between the neighbouring whole years; a
subject's own height or mass replaces the table's (segment fractions unchanged).
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping
from dataclasses import dataclass, replace

from ..exceptions import InvalidValueError, UnknownNameError
from . import paper_tables as pt

AGE_MIN_YEARS, AGE_MAX_YEARS = pt.AGES_YEARS[0], pt.AGES_YEARS[-1]


@dataclass(frozen=True)
class Recipe:
    """What one pediatric model is built from.

    Attributes:
        sex: "male" or "female".
        age_years: age (6-18, fractional allowed).
        stature_m: standing height, floor to vertex (m).
        mass_kg: body mass (kg).
        length_fractions: segment length / stature (Table A1): trunk_head_neck, thigh, shank,
            upper_arm, forearm, hand.
        mass_fractions: segment mass / body mass (Table A2; limb segments one side).
        com_fractions: segment CoM distance from the proximal end / segment length (Table A3,
            boys), ``None`` for girls.
        gyration_fractions: transverse radius of gyration / segment length (Table A3, boys),
            ``None`` for girls.
        segmental_deg: intersegmental sagittal angles (Table A4, degrees, positive in lordosis,
            keyed "L5/S1" ... "T1/T2").
        pelvic_tilt_deg, pelvic_incidence_deg, sacral_slope_deg: Table A4.
        basis: where the numbers come from, in words (for the model card).
        lateral_bending_deg, axial_rotation_deg: per-level LB and AR angles (deg, keyed like
            ``segmental_deg``; signs in :mod:`pedspine.models.alignment`), ``None`` for the
            paper's sagittal-only models (then absent from :meth:`to_dict`).
        vertebra_centres_m: vertebra (``"T1"`` .. ``"L5"``) -> its body centre relative to
            the sacral endplate centre in L5's frame (m), from a 3-D reconstruction: the build
            places the vertebrae there (:func:`pedspine.models.reconstruction.place_centres`);
            ``None`` (absent from :meth:`to_dict`): the vertebrae keep the model's spacing.
        symmetric: build on the base model made left-right symmetric (its left half the
            mirror image of its right half, :mod:`pedspine.models.base.symmetric`); ``False``
            (absent from :meth:`to_dict`): on the base model as derived from its sources.
    """

    sex: str
    age_years: float
    stature_m: float
    mass_kg: float
    length_fractions: dict[str, float]
    mass_fractions: dict[str, float]
    com_fractions: dict[str, float] | None
    gyration_fractions: dict[str, float] | None
    segmental_deg: dict[str, float]
    pelvic_tilt_deg: float
    pelvic_incidence_deg: float
    sacral_slope_deg: float
    basis: str
    lateral_bending_deg: dict[str, float] | None = None
    axial_rotation_deg: dict[str, float] | None = None
    vertebra_centres_m: dict[str, tuple[float, float, float]] | None = None
    symmetric: bool = False

    @property
    def is_whole_age(self) -> bool:
        return float(self.age_years).is_integer()

    def to_dict(self) -> dict[str, object]:
        out = {k: getattr(self, k) for k in self.__dataclass_fields__}
        for k in ("lateral_bending_deg", "axial_rotation_deg", "vertebra_centres_m"):
            if out[k] is None:
                del out[k]
        if not out["symmetric"]:
            del out["symmetric"]
        return out


def check_age(age_years: object) -> float:
    """``age_years`` as a float in [6, 18], or :class:`InvalidValueError`."""
    ok = isinstance(age_years, numbers.Real) and not isinstance(age_years, bool)
    if not ok or not (AGE_MIN_YEARS <= float(age_years) <= AGE_MAX_YEARS):  # NaN fails too
        raise InvalidValueError(
            "age_years", age_years, f"a number of years from {AGE_MIN_YEARS} to {AGE_MAX_YEARS}"
        )
    return float(age_years)


def check_sex(sex: object) -> str:
    if sex not in pt.SEXES:
        raise InvalidValueError("sex", sex, f"one of {pt.SEXES}")
    return str(sex)


def check_size(what: str, value: object) -> float | None:
    """``None`` or a finite positive number (a subject's height in m or mass in kg)."""
    if value is None:
        return None
    ok = isinstance(value, numbers.Real) and not isinstance(value, bool)
    if not ok or not (math.isfinite(float(value)) and float(value) > 0):
        raise InvalidValueError(what, value, "None or a finite number > 0")
    return float(value)


def _whole_age_recipe(sex: str, age: int) -> Recipe:
    male = sex == "male"
    a3 = pt.com_and_gyration(age) if male else None
    a4 = pt.alignment_deg(age)
    return Recipe(
        sex=sex,
        age_years=float(age),
        stature_m=pt.height_m(sex, age),
        mass_kg=pt.mass_kg(sex, age),
        length_fractions=pt.segment_length_fractions(sex, age),
        mass_fractions=pt.segment_mass_fractions(sex, age),
        com_fractions=dict(a3.com_fraction_of_length) if a3 else None,
        gyration_fractions=dict(a3.rg_transverse_fraction_of_length) if a3 else None,
        segmental_deg=dict(a4.segmental_deg),
        pelvic_tilt_deg=a4.pelvic_tilt_deg,
        pelvic_incidence_deg=a4.pelvic_incidence_deg,
        sacral_slope_deg=a4.sacral_slope_deg,
        basis=f"reference paper Tables A1-A4, {sex}, {age} years",
    )


def _mix(a: object, b: object, w: float) -> object:
    """``(1 - w) a + w b`` for numbers and dicts of numbers (``None`` stays ``None``)."""
    if a is None:
        return None
    if isinstance(a, dict):
        return {k: _mix(a[k], b[k], w) for k in a}  # type: ignore[index]
    return (1.0 - w) * float(a) + w * float(b)  # type: ignore[arg-type]


def interpolated(low: Recipe, high: Recipe, age_years: float) -> Recipe:
    """The recipe at ``age_years`` between two whole-year recipes, linear in every number."""
    w = (age_years - low.age_years) / (high.age_years - low.age_years)
    numbers_ = {
        k: _mix(getattr(low, k), getattr(high, k), w)
        for k in low.__dataclass_fields__
        if k not in ("sex", "age_years", "basis")
    }
    return Recipe(
        sex=low.sex,
        age_years=age_years,
        basis=f"reference paper Tables A1-A4, {low.sex}, linear between {low.age_years:g} and "
        f"{high.age_years:g} years (weight {w:.4f} on {high.age_years:g})",
        **numbers_,  # type: ignore[arg-type]
    )


#: axis suffixes of an offset key: ``"T8_T9.LB"``; a plain level name means FE
OFFSET_AXES = ("FE", "LB", "AR")


def with_offsets(recipe: Recipe, offsets_deg: Mapping[str, float], why: str = "") -> Recipe:
    """``recipe`` with checked offsets (:func:`check_offsets` keys) added to its angles; ``why``
    replaces the list of offsets in the recipe's basis."""
    out = _offset(recipe, offsets_deg)
    return replace(out, basis=f"{recipe.basis}; {why}") if why else out


def _offset(recipe: Recipe, offsets_deg: Mapping[str, float]) -> Recipe:
    angles = dict(recipe.segmental_deg)
    lateral: dict[str, dict[str, float]] = {"LB": {}, "AR": {}}
    for key, delta in offsets_deg.items():
        label, _, axis = key.partition(".")
        if axis:
            lateral[axis][label] = lateral[axis].get(label, 0.0) + float(delta)
        else:
            angles[label] += float(delta)
    text = ", ".join(f"{k} {float(v):+g} deg" for k, v in offsets_deg.items())
    return replace(
        recipe,
        segmental_deg=angles,
        lateral_bending_deg=_add(recipe.lateral_bending_deg, lateral["LB"]),
        axial_rotation_deg=_add(recipe.axial_rotation_deg, lateral["AR"]),
        basis=f"{recipe.basis}; alignment offsets {text}",
    )


def _add(angles: dict[str, float] | None, extra: dict[str, float]) -> dict[str, float] | None:
    if not extra:
        return angles
    out = dict(angles or {})
    for k, v in extra.items():
        out[k] = out.get(k, 0.0) + v
    return out


def offset_key(key: object) -> str:
    """The canonical form of an alignment offset key, or :class:`UnknownNameError`.

    ``"L4_L5"``, ``"L4/L5"``, ``"L4_L5.FE"`` -> ``"L4/L5"`` (flexion-extension, the sagittal
    angle of Table A4); ``"L4_L5.LB"`` -> ``"L4/L5.LB"`` (lateral bending); ``.AR`` (axial
    rotation) alike.
    """
    known = pt.alignment_deg(AGE_MAX_YEARS).segmental_deg
    text = str(key)
    level, dot, axis = text.partition(".")
    label = level.replace("_", "/")
    if label not in known:
        raise UnknownNameError("alignment level", text, [*known, *(f"{k}.LB" for k in known)])
    if dot and axis not in OFFSET_AXES:
        raise UnknownNameError("alignment axis", axis, list(OFFSET_AXES))
    return label if axis in ("", "FE") else f"{label}.{axis}"


def check_offsets(offsets_deg: Mapping[str, float] | None) -> dict[str, float]:
    """Alignment offsets by level label ("L4/L5") or knob style ("L4_L5"), with an optional
    axis suffix (``.FE`` the default, ``.LB``, ``.AR``; :func:`offset_key`), checked."""
    out = {}
    for key, value in (offsets_deg or {}).items():
        label = offset_key(key)
        ok = isinstance(value, numbers.Real) and math.isfinite(float(value))
        if not ok:
            raise InvalidValueError(f"alignment offset of {label} (deg)", value, "a finite number")
        if label in out:
            raise InvalidValueError(
                f"alignment offset {key!r}", value, f"each level and axis once ({label} twice)"
            )
        out[label] = float(value)
    return out


def recipe_for(
    sex: str,
    age_years: float,
    *,
    height_m: float | None = None,
    mass_kg: float | None = None,
    alignment_offset_deg: Mapping[str, float] | None = None,
) -> Recipe:
    """The recipe of a ``sex`` model of ``age_years`` (6-18, fractional allowed), optionally for
    a subject of ``height_m`` and ``mass_kg`` (the paper's subject-specific validation models),
    and with intersegmental angles changed by ``alignment_offset_deg`` (level label -> deg added
    to Table A4's angle, e.g. ``{"L4/L5": 5}``; a sensitivity knob; ``"T8_T9.LB"`` and
    ``"T8_T9.AR"`` add lateral bending and axial rotation, :func:`offset_key`).

    Raises:
        InvalidValueError: unknown sex, an age outside 6-18 or NaN, a non-positive size, a
            non-finite offset.
        UnknownNameError: an offset for a level the tables do not have.
    """
    sex = check_sex(sex)
    age = check_age(age_years)
    height_m, mass_kg = check_size("height_m", height_m), check_size("mass_kg", mass_kg)
    offsets = check_offsets(alignment_offset_deg)
    low, high = math.floor(age), math.ceil(age)
    recipe = _whole_age_recipe(sex, low)
    if high != low:
        recipe = interpolated(recipe, _whole_age_recipe(sex, high), age)
    if height_m is not None or mass_kg is not None:
        recipe = replace(
            recipe,
            stature_m=height_m or recipe.stature_m,
            mass_kg=mass_kg or recipe.mass_kg,
            basis=recipe.basis + f"; subject stature {height_m or recipe.stature_m:.4f} m, "
            f"mass {mass_kg or recipe.mass_kg:.3f} kg, segment fractions kept",
        )
    return _offset(recipe, offsets) if offsets else recipe
