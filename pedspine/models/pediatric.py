"""The pediatric build pipeline: a :class:`~pedspine.models.recipe.Recipe` -> model files.

One function, :func:`build_pediatric`, makes every pediatric model (the 26 of the reference
paper are 26 recipes), in the paper's order (§2.2):

1. the adult base model of the recipe's sex (``urdf/base/adult_SEX/adult_SEX.osim``), made
   left-right symmetric if the recipe asks (:mod:`.base.symmetric`);
2. sagittal alignment (Table A4, :mod:`.alignment`) in the base model's size;
3. segment lengths and masses (Tables A1, A2, :mod:`.segments`), inertias with mass and
   length squared;
4. boys: segment CoM positions and transverse radii of gyration (Table A3, :mod:`.inertia`);
5. muscle strength (Table A5, :mod:`.strength`);
6. muscle fibre and tendon slack lengths times the ratio of path lengths at the neutral pose,
   pediatric over base (as OpenSim's ScaleTool does);
7. the pelvis lowered so that the feet stand on the floor (ground height 0).

Each build is checked on the URDF + sidecar it produces (stature, floor, total mass; see
:func:`pedspine.models.base.build.finish_build`) before anything is written.
"""

from __future__ import annotations

import copy
from functools import cache

import numpy as np

from ..data import urdf_dir
from ..model import Model
from ..osim import read_osim
from ..osim.reader import OsimModel
from ..osim.scale import scale_actuator_forces, scale_bodies, scale_muscle_lengths
from . import alignment, inertia, segments
from .base.build import BaseModelBuild, finish_build, loaded, muscle_lengths_m
from .base.measure import standing
from .base.merge import Change
from .base.subject import Subject
from .base.symmetric import symmetrised, symmetry_report
from .recipe import Recipe


def model_name(sex: str, age_years: float) -> str:
    """``male_06`` ... ``female_18`` for whole ages; ``male_10.50`` for a fractional one."""
    age = float(age_years)
    return f"{sex}_{int(age):02d}" if age.is_integer() else f"{sex}_{age:05.2f}"


@cache
def _base_osim(sex: str) -> OsimModel:
    name = f"adult_{sex}"
    return read_osim(urdf_dir() / "base" / name / f"{name}.osim")


def base_model(sex: str) -> OsimModel:
    """A fresh copy of the adult base model of ``sex`` as read from its shipped ``.osim``."""
    return copy.deepcopy(_base_osim(sex))


def _in_pinocchio(model: OsimModel) -> Model:
    return loaded(model)[0]


@cache
def _symmetric_base(sex: str) -> tuple[OsimModel, Model, str]:
    """The adult base model of ``sex`` made left-right symmetric, in Pinocchio, and the report
    of what moved: made once per process (every symmetric build starts from it)."""
    base = base_model(sex)
    loaded_base = _in_pinocchio(base)
    out, pairs = symmetrised(base, loaded_base)
    placements = loaded_base.body_placements(loaded_base.configuration({}))
    return out, _in_pinocchio(out), symmetry_report(base, out, pairs, placements)


def _base(recipe: Recipe, changes: list[Change]) -> tuple[OsimModel, Model]:
    """A fresh copy of the recipe's base model (symmetric if it asks) and that base in
    Pinocchio (read only)."""
    if not recipe.symmetric:
        base = base_model(recipe.sex)
        return base, _in_pinocchio(base)
    out, loaded_out, report = _symmetric_base(recipe.sex)
    changes.append(Change("model", "left-right symmetry", "modified", report))
    return copy.deepcopy(out), loaded_out


def _lower_to_floor(model: OsimModel, measured: Model) -> tuple[OsimModel, float]:
    """A copy of ``model`` with the pelvis lowered onto the floor (only the coordinate that
    changes is copied: the rest is shared with ``model``, which the build no longer uses)."""
    floor = standing(measured).floor_m
    pelvis = copy.copy(model.coordinates["pelvis_ty"])
    pelvis.default_si -= floor
    out = copy.copy(model)
    out.coordinates = {**model.coordinates, "pelvis_ty": pelvis}
    return out, floor


def _aligned(base: OsimModel, recipe: Recipe, changes: list[Change]) -> OsimModel:
    out = alignment.align(
        base,
        _in_pinocchio,
        recipe.segmental_deg,
        recipe.pelvic_tilt_deg,
        recipe.sacral_slope_deg,
        recipe.lateral_bending_deg,
        recipe.axial_rotation_deg,
    )
    changes.append(
        Change(
            "model",
            "sagittal alignment",
            "modified",
            f"Table A4: pelvic tilt {recipe.pelvic_tilt_deg:.2f} deg, sacral slope "
            f"{recipe.sacral_slope_deg:.2f} deg (sacral endplate markers added), intersegmental "
            "angles L5/S1..T1/T2 as tabled; legs, arms and head keep their ground orientation "
            "in the neutral pose (pedspine.models.alignment)" + _lateral_text(recipe),
        )
    )
    return out


def _lateral_text(recipe: Recipe) -> str:
    """The recipe's lateral bending and axial rotation angles in words ("" if none)."""
    parts = []
    for axis, angles in (("LB", recipe.lateral_bending_deg), ("AR", recipe.axial_rotation_deg)):
        given = {k: v for k, v in (angles or {}).items() if v != 0}
        if given:
            parts.append(f"{axis} " + ", ".join(f"{k} {v:+.3f}" for k, v in given.items()))
    return "; 3-D alignment (deg): " + "; ".join(parts) if parts else ""


def _scaled(
    aligned: OsimModel, recipe: Recipe, base_stature_m: float, changes: list[Change]
) -> tuple[OsimModel, dict, dict]:
    factors, targets = segments.length_factors(_in_pinocchio(aligned), recipe, base_stature_m)
    masses = segments.body_masses_kg({n: b.mass_kg for n, b in aligned.bodies.items()}, recipe)
    out = scale_bodies(
        aligned, segments.body_length_factors(factors), masses, inertia_rule="mass_length2"
    )
    out = segments.drop_subtalar(out, _in_pinocchio(out), targets["subtalar_drop"])
    changes.append(
        Change(
            "model",
            "segment lengths and masses",
            "modified",
            "Tables A1, A2: length factors "
            + ", ".join(f"{k} {v:.5f}" for k, v in factors.items())
            + f"; subtalar joints {targets['subtalar_drop'] * 1000:.2f} mm lower on the talus"
            "; segment masses as Table A2's fractions (normalised to sum to 1), shared "
            "among each segment's bodies as in the base model; inertias x mass ratio x length "
            "factor squared (pedspine.models.segments)",
        )
    )
    return out, factors, targets


def _muscles(
    model: OsimModel, base_lengths: dict[str, float], recipe: Recipe, changes: list[Change]
) -> tuple[OsimModel, list[dict[str, object]]]:
    from . import strength

    lengths = muscle_lengths_m(_in_pinocchio(model))
    out = scale_muscle_lengths(model, {n: lengths[n] / base_lengths[n] for n in base_lengths})
    forces = strength.max_forces_N(model.muscles, recipe.sex, recipe.age_years)
    for m in out.muscles:
        m.max_isometric_force_N = float(forces[m.name])
    changes.append(
        Change(
            "muscle",
            f"all {len(out.muscles)} muscles",
            "modified",
            "optimal fibre and tendon slack lengths x the ratio of path lengths at the neutral "
            "pose (pediatric over base); maximum isometric forces by Table A5 "
            "(pedspine.models.strength)",
        )
    )
    if out.coordinate_actuators:
        overall = strength.table_a5(recipe.sex, recipe.age_years).factors["Overall"]
        out = scale_actuator_forces(out, overall)
        changes.append(
            Change(
                "actuator",
                f"all {len(out.coordinate_actuators)} coordinate actuators",
                "modified",
                f"optimal forces x Table A5's Overall factor {overall:.4f}, the factor of the "
                "upper-limb muscles (reference paper §2.2.2)",
            )
        )
    table = strength.strength_report(model.muscles, recipe.sex, recipe.age_years)
    rows = [
        {k: (None if isinstance(v, float) and v != v else v) for k, v in r.items()}
        for r in table.to_dict("records")
    ]
    return out, rows


def _placed(model: OsimModel, recipe: Recipe, changes: list[Change]) -> tuple[OsimModel, float]:
    """The vertebrae at a reconstruction's centres (the trunk's length, hence the stature, is
    then the reconstruction's): the model and its stature (m)."""
    from .reconstruction import place_centres

    out = place_centres(model, _in_pinocchio, recipe.vertebra_centres_m)
    stature = float(standing(_in_pinocchio(out)).stature_m)
    changes.append(
        Change(
            "model",
            "vertebral body centres",
            "modified",
            "T1-L5 placed at the 3-D reconstruction's centres (each intervertebral joint moved "
            "in its parent vertebra, orientations kept; pedspine.models.reconstruction): "
            f"stature {stature:.4f} m (Table A1's segments gave {recipe.stature_m:.4f} m)",
        )
    )
    return out, stature


def build_pediatric(recipe: Recipe, name: str | None = None) -> BaseModelBuild:
    """Build the model of ``recipe`` (module docstring); nothing is written.

    Raises:
        BuildError: the built model misses its stature, floor or mass, or a Table A3 inertia
            cannot be met.
    """
    name = name or model_name(recipe.sex, recipe.age_years)
    changes: list[Change] = []
    base, base_loaded = _base(recipe, changes)
    base.name = name
    base_stature = standing(base_loaded).stature_m
    base_lengths = muscle_lengths_m(base_loaded)
    model = _aligned(base, recipe, changes)
    model, factors, targets = _scaled(model, recipe, base_stature, changes)
    a3_rows: list[dict[str, object]] = []
    if recipe.com_fractions is not None and recipe.gyration_fractions is not None:
        model, a3_rows = inertia.apply_table_a3(
            model,
            _in_pinocchio(model),
            recipe.com_fractions,
            recipe.gyration_fractions,
            targets["hand"],
        )
    stature = recipe.stature_m
    if recipe.vertebra_centres_m is not None:
        model, stature = _placed(model, recipe, changes)
    model, strength_rows = _muscles(model, base_lengths, recipe, changes)
    model, floor = _lower_to_floor(model, _in_pinocchio(model))
    subject = Subject(recipe.sex, stature, recipe.mass_kg, recipe.basis)
    build = finish_build(name, model, subject, changes)
    build.report["recipe"] = recipe.to_dict()
    build.report["length_factors"] = factors
    build.report["target_lengths_m"] = targets
    build.report["table_a3"] = a3_rows
    build.report["strength"] = strength_rows
    build.report["floor_offset_m"] = float(np.round(floor, 12))
    return build
