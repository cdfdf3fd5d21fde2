"""``load_model``: a ready pediatric model for a sex and age, optionally a subject's size."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import replace
from pathlib import Path

import numpy as np

from ..data import shipped_models
from ..exceptions import InvalidValueError, SpineInputError
from ..model import Model
from .pediatric import build_pediatric, model_name
from .plausible import check_subject_size
from .recipe import Recipe, recipe_for, with_offsets
from .recipe import check_offsets as recipe_offsets
from .reconstruction import Reconstruction, centres_in_l5_frame_m, reconstruction_offsets_deg
from .sagittal import Sagittal, pelvis_deg, sagittal_offsets_deg
from .sagittal_balance import compensation_text, sagittal_compensation_deg
from .scoliosis import (
    Curve,
    compensation_regions,
    curve_offsets_deg,
    vertebra_offsets_m,
)
from .spine_input import SpineSpec, as_spine


def subject_model_name(sex: str, age_years: float, height_m: float, mass_kg: float) -> str:
    """Name of a subject model, e.g. ``male_10_1.452m_38.1kg``."""
    return f"{model_name(sex, age_years)}_{height_m:.3f}m_{mass_kg:.1f}kg"


def with_sagittal(
    recipe: Recipe, sagittal: Sagittal, offsets_m: Mapping[str, np.ndarray] | None = None
) -> Recipe:
    """``recipe`` with a sagittal profile (:mod:`pedspine.models.sagittal`): the kyphosis and
    lordosis differences shared per level, the pelvis's PT, SS and PI replaced; with
    ``offsets_m`` (:func:`~pedspine.models.scoliosis.vertebra_offsets_m` of a model of the
    age) the spine also compensates back to ``recipe``'s sagittal balance
    (:mod:`pedspine.models.sagittal_balance`)."""
    pt, ss, pi = pelvis_deg(sagittal, recipe.pelvic_tilt_deg, recipe.sacral_slope_deg)
    offsets = sagittal_offsets_deg(sagittal, recipe.segmental_deg)
    why = "sagittal profile " + ", ".join(f"{k} {v:g}" for k, v in sagittal.given().items())
    if offsets_m is not None:
        profiled = {lv: a + offsets.get(lv, 0.0) for lv, a in recipe.segmental_deg.items()}
        compensation = sagittal_compensation_deg(
            profiled, ss, recipe.segmental_deg, recipe.sacral_slope_deg, offsets_m
        )
        for level, value in compensation.items():
            offsets[level] = offsets.get(level, 0.0) + value
        why += "; " + compensation_text(compensation)
    out = with_offsets(recipe, offsets, why) if offsets else recipe
    if not offsets:
        out = replace(out, basis=f"{recipe.basis}; {why}")
    return replace(out, pelvic_tilt_deg=pt, sacral_slope_deg=ss, pelvic_incidence_deg=pi)


def with_reconstruction(recipe: Recipe, rec: Reconstruction) -> Recipe:
    """``recipe`` with a reconstruction's per-level angles, sacral slope (pelvic tilt kept) and
    vertebral body centres (:mod:`pedspine.models.reconstruction`)."""
    offsets = reconstruction_offsets_deg(rec, recipe.segmental_deg)
    filled = f" (interpolated: {', '.join(rec.interpolated)})" if rec.interpolated else ""
    out = with_offsets(recipe, offsets, f"3-D reconstruction {rec.source}{filled}")
    ss = rec.sacral_slope_deg
    return replace(
        out, sacral_slope_deg=ss, pelvic_incidence_deg=recipe.pelvic_tilt_deg + ss,
        vertebra_centres_m=centres_in_l5_frame_m(rec),
    )  # fmt: skip


def _straight(sex: str, age_years: float) -> Model:
    """The model whose spine geometry the compensation uses: the shipped straight model of
    the age (the nearest whole age), without a subject's size (``docs/spine_alignment.md``)."""
    return Model.shipped(model_name(sex, min(max(round(age_years), 6), 18)))


def _why(curves, offsets: Mapping[str, float]) -> str:
    """The recipe's note on a scoliosis: the curves and the compensation's bending."""
    text = "scoliosis " + ", ".join(
        f"{c.label()} (apex {c.apex}, apical rotation {c.apical_rotation_deg:g} deg)"
        for c in curves
    )
    above, below = compensation_regions(curves)
    parts = [
        f"{levels[0].split('/')[0]}-{levels[-1].split('/')[1]} "
        f"{sum(offsets[f'{lv}.LB'] for lv in levels):+.3f} deg"
        for levels in (above, below)
        if levels and f"{levels[0]}.LB" in offsets
    ]
    return text + "; compensation (LB, equal share per level): " + ", ".join(parts)


def _with_spine(recipe: Recipe, spec: SpineSpec, sagittal: Sagittal | None) -> Recipe:
    """``recipe`` with the spine's reconstruction, sagittal profile and curves, in that order
    (each compensated against the straight model of the age)."""
    if spec.reconstruction is not None:
        recipe = with_reconstruction(recipe, spec.reconstruction)
    straight = None  # the straight model's spine geometry, read once if needed
    if sagittal is not None or spec.curves:
        straight = vertebra_offsets_m(_straight(recipe.sex, recipe.age_years))
    if sagittal is not None:
        recipe = with_sagittal(recipe, sagittal, straight)
    if spec.curves:
        offsets = curve_offsets_deg(
            spec.curves,
            recipe.segmental_deg,
            recipe.sacral_slope_deg,
            recipe.lateral_bending_deg,
            recipe.axial_rotation_deg,
            offsets_m=straight,
        )
        recipe = with_offsets(recipe, offsets, _why(spec.curves, offsets))
    return recipe


def _name(recipe: Recipe, sized: bool, offsets, spec: SpineSpec, sagittal, symmetric: bool) -> str:
    """The model's name: the tables' (``female_12``) or the subject's size, then a suffix per
    change (aligned, reconstruction, sagittal, scoliosis, symmetric)."""
    name = model_name(recipe.sex, recipe.age_years)
    if sized:
        name = subject_model_name(recipe.sex, recipe.age_years, recipe.stature_m, recipe.mass_kg)
    if offsets:
        keys = sorted(recipe_offsets(offsets).items())
        name += "_aligned_" + "_".join(
            f"{k.replace('/', '').replace('.', '')}{v:+g}" for k, v in keys
        )
    if spec.reconstruction is not None:
        name += "_reconstruction_" + Path(spec.reconstruction.source).stem
    if sagittal is not None:
        name += "_sagittal_" + sagittal.label()
    if spec.curves:
        name += "_scoliosis_" + "_".join(c.label() for c in spec.curves)
    if symmetric:
        name += "_symmetric"
    return name


def subject_recipe(
    sex: str,
    age_years: float,
    *,
    height_m: float | None = None,
    mass_kg: float | None = None,
    alignment_offset_deg: Mapping[str, float] | None = None,
    allow_unusual_size: bool = False,
    spine=None,
    symmetric: bool = False,
) -> tuple[Recipe, str, bool]:
    """(recipe, model name, whether it differs from the tables' model) of :func:`load_model`'s
    arguments, every input checked (the same errors, before any work)."""
    if not isinstance(symmetric, bool):
        raise InvalidValueError("symmetric", symmetric, "True or False")
    spec = as_spine(spine)
    if spec.reconstruction is not None and (spec.curves or spec.sagittal or alignment_offset_deg):
        raise SpineInputError(
            "spine",
            spec.reconstruction.source,
            "a reconstruction alone (no curves, sagittal profile or alignment offsets with it)",
        )
    if not allow_unusual_size and (height_m is not None or mass_kg is not None):
        check_subject_size(sex, age_years, height_m, mass_kg)
    recipe = recipe_for(
        sex,
        age_years,
        height_m=height_m,
        mass_kg=mass_kg,
        alignment_offset_deg=alignment_offset_deg,
    )
    if symmetric:
        recipe = replace(recipe, symmetric=True, basis=f"{recipe.basis}; left-right symmetric")
    sagittal = spec.sagittal if spec.sagittal and spec.sagittal.given() else None
    recipe = _with_spine(recipe, spec, sagittal)
    custom = (
        height_m is not None
        or mass_kg is not None
        or bool(alignment_offset_deg)
        or bool(spec)
        or symmetric
    )
    sized = height_m is not None or mass_kg is not None
    name = _name(recipe, sized, alignment_offset_deg, spec, sagittal, symmetric)
    return recipe, name, custom


def load_model(
    sex: str,
    age_years: float,
    *,
    height_m: float | None = None,
    mass_kg: float | None = None,
    alignment_offset_deg: Mapping[str, float] | None = None,
    allow_unusual_size: bool = False,
    spine: str | Path | Curve | Sagittal | Sequence[Curve | Sagittal] | SpineSpec | None = None,
    symmetric: bool = False,
) -> Model:
    """The pediatric model of ``sex`` ("male" or "female") and ``age_years`` (6-18).

    A whole age loads the shipped files (``urdf/pediatric/``); a fractional age (10.5) builds
    the model in memory from the reference paper's tables interpolated linearly between the
    neighbouring years; ``height_m`` / ``mass_kg`` (a subject's stature in m and mass in kg)
    build it for that subject, segment proportions kept (as the paper did for its validation
    studies). A subject's size must be plausible for the age and sex (WHO 2007 growth
    reference: height-for-age z-score from -6 to +6, BMI-for-age z-score from -5 to +5; a size
    not given is the tables'; :mod:`pedspine.models.plausible`) unless ``allow_unusual_size``
    is True. ``alignment_offset_deg`` (level label -> deg, e.g. ``{"L4/L5": 5}``) adds to
    Table A4's intersegmental angles and builds the model in memory; a key with ``.LB`` or
    ``.AR`` (``"T8_T9.LB"``) adds lateral bending or axial rotation instead (``.FE``, the
    default, flexion-extension; signs in :mod:`pedspine.models.alignment`). ``spine`` (a
    ``.toml``/``.csv`` file of curves or :class:`~pedspine.models.scoliosis.Curve` objects)
    gives a scoliosis: its Cobb angles and apical rotations are distributed over the curves'
    levels (:mod:`pedspine.models.scoliosis`, ``docs/spine_alignment.md``) and the trunk is
    compensated over the pelvis; a :class:`~pedspine.models.sagittal.Sagittal` profile (or the
    file's ``[sagittal]`` table) sets the T4-T12 kyphosis, L1-S1 lordosis and the pelvis's
    incidence, tilt and sacral slope (:mod:`pedspine.models.sagittal`); a ``.csv`` file whose
    first column is ``level`` (or a :class:`~pedspine.models.reconstruction.Reconstruction`)
    is a 3-D reconstruction, per-vertebra centres and orientations
    (:mod:`pedspine.models.reconstruction`: its per-level angles are built, its centres
    compared, not placed). ``symmetric=True`` builds on the adult base model made
    left-right symmetric (its left half replaced by the mirror image of its right half, the
    midline made symmetric: :mod:`pedspine.models.base.symmetric`; name suffix
    ``_symmetric``), for studies of asymmetry such as a scoliosis, where the sources' own
    small asymmetries would blur a left against a right curve; the shipped models keep the
    sources' geometry, as the reference paper's. Every model keeps
    the base models' markers (``vertex`` included); the model's ``age_years`` is set.

    Raises:
        InvalidValueError: an unknown sex, an age outside 6-18 or NaN, a non-positive or
            non-finite size or offset; raised before any work.
        ImplausibleSizeError: a height or mass outside the plausible range for the age and sex
            (with the range and a hint such as "did you give centimetres?"), before any work.
        UnknownNameError: an offset for an unknown level or axis.
        SpineInputError: a curve with an unknown vertebra, a Cobb angle outside 0-90 deg, end
            vertebrae out of order, a sagittal angle out of range or PI != PT + SS..., before
            any work.
    """
    recipe, name, custom = subject_recipe(
        sex,
        age_years,
        height_m=height_m,
        mass_kg=mass_kg,
        alignment_offset_deg=alignment_offset_deg,
        allow_unusual_size=allow_unusual_size,
        spine=spine,
        symmetric=symmetric,
    )
    if not custom and name in shipped_models():
        model = Model.shipped(name)
        model.age_years = recipe.age_years
        return model
    build = build_pediatric(recipe, name)
    model = build.loaded_model
    if model is None:
        conversion = build.conversion
        model = Model.from_documents(conversion.urdf, conversion.sidecar, check_schema=False)
    model.age_years = recipe.age_years
    return model
