"""Build the adult base models (reference paper §2.1) from the two source OpenSim models.

Male: :func:`~pedspine.models.base.merge.merge_trunk_and_legs`, the rib cage locked, then the
Gait2354 legs scaled to the subject with de Leva's segment lengths and masses. The subject is
the one the trunk model's upper body fits under de Leva's proportions:

- mass: the trunk model's upper body (everything but the legs) keeps its masses and the legs
  take de Leva's fractions, so ``M = m_upper / (1 - sum of leg mass fractions)``;
- stature: the trunk model's upper body keeps its geometry and the leg segments take de Leva's
  length fractions, so stature solves ``H = (C7 - hip) + sum_k f_k H d_k / L_k + f_head H``
  (``d_k / L_k``: the share of segment k's length that is vertical in the neutral pose).

Female: derived from this male build (:func:`pedspine.models.base.female.build_female`); the
steps both builds share (convert and load, muscle lengths, vertex and floor, the self-checked
:func:`finish_build`) are here.

Every build checks itself on the URDF it writes (mass, stature, floor contact)
and raises :class:`~pedspine.exceptions.BuildError` if a figure is off.
"""

from __future__ import annotations

import copy
import itertools
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ...anatomy import bodies_of, segment_of
from ...exceptions import BuildError
from ...model import Model
from ...muscles.geometry import MuscleGeometry
from ...osim.convert import Conversion, convert, muscle_group
from ...osim.reader import OsimModel
from ...osim.scale import scale_bodies, scale_muscle_lengths
from ...osim.writer import osim_text_of
from ...sidecar import dumps
from ..anthropometry import REFERENCE_SUBJECT
from .measure import standing
from .merge import PSOAS_GROUP, Change, lock_rib_cage, merge_trunk_and_legs
from .report import build_report, report_text
from .subject import HEAD_ROW, LEG_SEGMENTS, Subject, length_fraction, mass_fraction

TRUNK_SOURCE = "cyclistFullBodyMuscle.osim"
LEGS_SOURCE = "gait2354_simbody.osim"
#: build self-check tolerances
STATURE_TOL_M = 1e-6
MASS_TOL_KG = 1e-9


@dataclass
class BaseModelBuild:
    """A built base model, before anything is written.

    Attributes:
        name: model name (file stem).
        model: the final OpenSim-like model.
        subject: who it was built for.
        changes: every change made to the sources, in order.
        conversion: URDF, sidecar and import report of ``model``.
        report: the build report.
    """

    name: str
    model: OsimModel
    subject: Subject
    changes: list[Change]
    conversion: Conversion
    report: dict[str, Any] = field(default_factory=dict)
    #: ``conversion`` loaded in Pinocchio (the model the checks measured), when kept
    loaded_model: Model | None = field(default=None, repr=False, compare=False)

    def files(self) -> dict[str, str]:
        """File name -> text of everything the build writes."""
        return {
            f"{self.name}.urdf": self.conversion.urdf,
            f"{self.name}.osim": osim_text_of(self.model, self.conversion),
            f"{self.name}.sidecar.json": dumps(self.conversion.sidecar),
            f"{self.name}.build_report.json": dumps(self.report),
            f"{self.name}.build_report.txt": report_text(self.report),
        }


def loaded(model: OsimModel) -> tuple[Model, Conversion]:
    """Convert ``model`` and load it in Pinocchio (in memory; the converter's own sidecar is
    not schema-checked again)."""
    conv = convert(model, f"{model.name}.urdf")
    return Model.from_documents(conv.urdf, conv.sidecar, check_schema=False), conv


def muscle_lengths_m(model: Model) -> dict[str, float]:
    """Muscle -> path length (m) in the neutral pose."""
    state = MuscleGeometry(model).at(model.pose(), with_moment_arms=False)
    return {m.name: float(v) for m, v in zip(model.sidecar.muscles, state.lengths_m, strict=True)}


def _fixed_path_length(model: Model, path) -> float:
    """Length (m) at the neutral pose of a path of fixed points."""
    x = model.body_placements(model.pose())
    pts = [x[p.body][:3, :3] @ p.location_m + x[p.body][:3, 3] for p in path]
    return float(sum(np.linalg.norm(b - a) for a, b in itertools.pairwise(pts)))


def _is_leg(body: str) -> bool:
    return segment_of(body) in LEG_SEGMENTS


def _leg_bodies(segment: str) -> list[str]:
    """Bodies of a leg segment, right side then left (``tables/segments.csv``)."""
    return [b for s in "rl" for b in bodies_of(segment, s)]


def set_vertex_and_floor(
    model: OsimModel, measured: Model, stature_m: float, sex: str, changes: list[Change]
) -> OsimModel:
    """Add the ``vertex`` marker and lower the pelvis so the floor is at ground height."""
    out = copy.deepcopy(model)
    q = measured.pose()
    st = standing(measured, q)
    x_head = measured.body_placements(q)["head_neck"]
    c7 = measured.marker_positions(q)["c7"]
    vertex_ground = c7 + np.array([0.0, length_fraction(HEAD_ROW, sex) * stature_m, 0.0])
    vertex_local = x_head[:3, :3].T @ (vertex_ground - x_head[:3, 3])
    out.markers = [mk for mk in out.markers if mk[0] != "vertex"]
    out.markers.append(("vertex", "head_neck", vertex_local))
    changes.append(
        Change(
            "marker",
            "vertex",
            "added",
            "estimated vertex (no head geometry): "
            "de Leva's vertex-C7 head length straight above the C7 marker",
        )
    )
    ty = out.coordinates["pelvis_ty"]
    new_default = ty.default_si - st.floor_m
    changes.append(
        Change(
            "coordinate",
            "pelvis_ty",
            "modified",
            f"default {ty.default_si:.6f} -> {new_default:.6f} m: the lowest foot "
            "origin touches the floor (ground height 0) in the neutral pose",
        )
    )
    ty.default_si = new_default
    return out


def _check(name: str, what: str, value: float, expected: float, tol: float) -> None:
    if not abs(value - expected) <= tol:
        raise BuildError(name, what, value, expected, tol)


def build_male(trunk: OsimModel, legs: OsimModel, name: str = "adult_male") -> BaseModelBuild:
    """The adult male base model: trunk model + Gait2354 legs scaled to the trunk's subject."""
    sex = "male"
    merged, changes = merge_trunk_and_legs(trunk, legs, name)
    merged, locked = lock_rib_cage(merged)
    changes += locked
    m0, _ = loaded(merged)
    st0 = standing(m0)
    lengths0 = muscle_lengths_m(m0)

    f_len = {k: length_fraction(row, sex) for k, (row, _) in LEG_SEGMENTS.items()}
    f_head = length_fraction(HEAD_ROW, sex)
    vertical_share = sum(f_len[k] * st0.drops_m[k] / st0.lengths_m[k] for k in f_len)
    stature = (st0.c7_m - st0.hip_m) / (1.0 - f_head - vertical_share)
    m_upper = sum(b.mass_kg for n, b in merged.bodies.items() if not _is_leg(n))
    f_leg_mass = 2.0 * sum(mass_fraction(row, sex) for row, _ in LEG_SEGMENTS.values())
    mass = m_upper / (1.0 - f_leg_mass)
    subject = Subject(
        sex,
        stature,
        mass,
        "the subject the trunk model's upper body fits under de Leva's (1996) male proportions:"
        f" upper body {m_upper:.4f} kg kept, legs {100 * f_leg_mass:.2f}% of body mass; upper "
        f"body geometry kept (C7 {st0.c7_m - st0.hip_m:.4f} m above the hip centres), leg "
        "segment lengths and the vertex-C7 head length as de Leva's fractions of stature",
    )

    factors: dict[str, float] = {}
    masses: dict[str, float] = {}
    for seg in LEG_SEGMENTS:
        s = subject.segment_length_m(LEG_SEGMENTS[seg][0]) / st0.lengths_m[seg]
        row = LEG_SEGMENTS[seg][0]
        target_mass = subject.segment_mass_kg(row)
        for side in "rl":
            bodies = bodies_of(seg, side)
            source_mass = sum(merged.bodies[b].mass_kg for b in bodies)
            for b in bodies:
                factors[b] = s
                masses[b] = merged.bodies[b].mass_kg * target_mass / source_mass
        changes.append(
            Change(
                "body",
                ",".join(_leg_bodies(seg)),
                "modified",
                f"{seg}: lengths x {s:.6f} to de Leva's {f_len[seg]:.5f} of stature "
                f"({subject.segment_length_m(LEG_SEGMENTS[seg][0]):.4f} m), mass "
                f"{target_mass:.4f} kg per side (de Leva {100 * mass_fraction(row, sex):.2f}%),"
                " inertia x the mass ratio (reference paper §2.1)",
            )
        )
    scaled = scale_bodies(merged, factors, masses, inertia_rule="mass")
    m1, _ = loaded(scaled)
    lengths1 = muscle_lengths_m(m1)
    trunk_paths = {m.name: m.path for m in trunk.muscles}
    ratios = {}
    final = scaled
    for m in final.muscles:
        if muscle_group(m.name) == PSOAS_GROUP:
            continue
        if any(_is_leg(p.body) for p in m.path):
            ratios[m.name] = lengths1[m.name] / lengths0[m.name]
    final = scale_muscle_lengths(scaled, ratios)
    changes.append(
        Change(
            "muscle",
            f"{len(ratios)} leg muscles",
            "modified",
            "optimal fibre and tendon slack lengths x the ratio of path lengths "
            "at the neutral pose, scaled over unscaled legs (as OpenSim's ScaleTool)",
        )
    )
    for m in final.muscles:
        if muscle_group(m.name) == PSOAS_GROUP:
            added = lengths1[m.name] - _fixed_path_length(m1, trunk_paths[m.name])
            m.tendon_slack_length_m += added
            if not m.tendon_slack_length_m > 0:
                raise BuildError(
                    name, f"tendon slack length of {m.name}", m.tendon_slack_length_m, 0.0, math.inf
                )
    final = set_vertex_and_floor(final, m1, stature, sex, changes)
    return finish_build(name, final, subject, changes)


def finish_build(
    name: str, model: OsimModel, subject: Subject, changes: list[Change]
) -> BaseModelBuild:
    """Convert, check (stature, floor, mass against ``subject``) and report a built model.

    Raises:
        BuildError: a figure is off.
    """
    loaded_model, conv = loaded(model)
    st = standing(loaded_model)
    _check(name, "stature (m)", st.stature_m or float("nan"), subject.stature_m, STATURE_TOL_M)
    _check(name, "floor height (m)", st.floor_m, 0.0, STATURE_TOL_M)
    _check(name, "total mass (kg)", loaded_model.total_mass_kg(), subject.mass_kg, MASS_TOL_KG)
    report = build_report(name, model, subject, changes, conv, loaded_model, st)
    return BaseModelBuild(name, model, subject, changes, conv, report, loaded_model)


def reference_ratio(quantity: str) -> float:
    """de Leva's female/male reference-subject ratio of ``"stature"`` or ``"mass"``."""
    k = {"stature": 0, "mass": 1}[quantity]
    return REFERENCE_SUBJECT["female"][k] / REFERENCE_SUBJECT["male"][k]


__all__ = [
    "LEGS_SOURCE",
    "TRUNK_SOURCE",
    "BaseModelBuild",
    "build_male",
    "finish_build",
    "loaded",
    "muscle_lengths_m",
    "reference_ratio",
    "set_vertex_and_floor",
]
