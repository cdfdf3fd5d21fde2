"""Where each intervertebral load comes from: a load-path decomposition of the spinal loads.

A level transmits what the part of the model above it needs (:mod:`.spinal_loads`): in a
static frame, minus the sum of every external wrench on that part. Those wrenches are the
*parts* of the load:

* ``gravity``: the weight of each body the level carries, by body kind (``vertebra``,
  ``rib``, ``sternum``, ``shoulder_girdle``, ``arm``, ``head_neck``, ...;
  :func:`pedspine.anatomy.body_kind`);
* ``muscle``: the pull of every muscle that crosses the level (path points on both sides of it)
  on the bodies above, by group (``tables/muscle_taxonomy.csv``) and subgroup;
* ``support``: each point actuator's force on a body above (floor, table, plate);
* ``load``: each external load on a body above;
* ``inertia``: the RNEA wrench less the gravity and loads computed here: zero (to rounding) in
  a static frame, the bodies' inertia otherwise.

Every part also names the kind of body through which it enters the part above (``via``): a
muscle pulling a rib (``rib``), the scapula (``shoulder_girdle``) or a vertebra (``vertebra``).
In the base models the ribs are locked to their vertebrae and the sternum, clavicles and
scapulae to the right first rib (docs/base_models.md), so whatever enters via ``rib``,
``sternum``, ``shoulder_girdle`` or ``arm`` reaches the spine through the costovertebral
joints, the sternum's and shoulder girdles' through T1.

Each part is turned into the level's disc frame by the same linear map as the level's load
(:meth:`.spinal_loads.SpinalColumn.in_disc_frames`), so the parts add up to
``result.spinal_loads`` (to rounding; ``tests/test_load_paths.py`` checks 1e-9 N). Reserves
are torques between two bodies, not a part: a reserve inside the part above cancels there, and
the level's own reserves are its load's moment about its joint axes.

    result = StaticOptimization(model, point_actuators=floor).solve(model.pose())
    paths = load_paths(model, result)
    paths.to_dataframe().query("label == 'T6/T7'").groupby("kind")["compression_N"].sum()
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from ..anatomy import body_kind, muscle_taxon
from ..exceptions import PedspineError, UnknownNameError
from ..frame import Frame
from ..model import Model
from ..muscles.geometry import MuscleGeometry
from ..spatial import wrenches
from .inverse_dynamics import generalized_forces, joint_forces_of_loads
from .result import StaticOptimizationResult
from .spinal_loads import SpinalColumn, crossing_muscles

KINDS = ("gravity", "muscle", "support", "load", "inertia")
#: ``source`` of a muscle that is not in ``tables/muscle_taxonomy.csv`` (its name is the detail)
UNCLASSIFIED = "unclassified"


@dataclass(frozen=True)
class LoadPathPart:
    """One part of one level's load (disc frame of the inferior vertebra, as
    :class:`~pedspine.statics.spinal_loads.IntervertebralLoad`).

    Attributes:
        level, label: the level's joint name and label ("T6/T7").
        kind: ``gravity``, ``muscle``, ``support``, ``load`` or ``inertia``.
        source: body kind (gravity), muscle group (muscle), support or load name.
        detail: muscle subgroup ("serratus_anterior"); empty for the other kinds.
        via: kind of the carried body the part acts on (``vertebra``, ``rib``, ...).
    """

    level: str
    label: str
    kind: str
    source: str
    detail: str
    via: str
    compression_N: float
    shear_ap_N: float
    shear_ml_N: float
    moment_x_Nm: float
    moment_y_Nm: float
    moment_z_Nm: float


COLUMNS = tuple(f.name for f in fields(LoadPathPart))
VALUES = COLUMNS[6:]


@dataclass(frozen=True)
class LoadPaths:
    """Every part of every level's load (parts that are zero at a level are left out)."""

    parts: tuple[LoadPathPart, ...]
    model_name: str
    body_weight_N: float

    def to_dataframe(self):
        """Tidy table, one row per part (columns ``COLUMNS``)."""
        try:
            import pandas as pd
        except ImportError as exc:
            raise ImportError("to_dataframe needs pandas: pip install pandas") from exc
        return pd.DataFrame([{c: getattr(p, c) for c in COLUMNS} for p in self.parts])

    def total(self, level: str) -> dict[str, float]:
        """Sum of one level's parts (joint name or label): ``compression_N`` ... ``moment_z_Nm``."""
        rows = [p for p in self.parts if level in (p.level, p.label)]
        if not rows:
            raise UnknownNameError("level", level, dict.fromkeys(p.label for p in self.parts))
        return {v: float(sum(getattr(p, v) for p in rows)) for v in VALUES}


class NotDecomposableError(PedspineError):
    """A result that cannot be decomposed (its model has no spinal levels)."""


def _muscle_labels(model: Model) -> list[tuple[str, str]]:
    out = []
    for m in model.sidecar.muscles:
        try:
            t = muscle_taxon(m.name)
            out.append((t.group, t.subgroup))
        except UnknownNameError:
            out.append((UNCLASSIFIED, m.name))
    return out


def _body_kinds(model: Model) -> list[str]:
    out = []
    for b in model.kinematic_layout.body_index:
        try:
            out.append(body_kind(b))
        except UnknownNameError:
            out.append("other")
    return out


def _gravity_wrenches(model: Model, frame: Frame) -> np.ndarray:
    """(n_bodies, 6) each body's weight as a wrench about the ground origin (ground axes)."""
    layout = model.kinematic_layout
    g = np.asarray(model.pin_model.gravity.linear, dtype=float)
    mass = np.zeros(len(layout.body_index))
    com = np.zeros((len(layout.body_index), 3))
    for body, (m, c) in model.body_mass_properties.items():
        i = layout.body_index[body]
        mass[i], com[i] = m, c
    points = frame.points_in_ground(np.arange(len(mass)), com)
    return wrenches(points, mass[:, None] * g)


def _load_wrenches(model: Model, frame: Frame, loads) -> np.ndarray:
    """(n_loads, n_joints, 6) each load as the Pinocchio joint forces RNEA takes, turned to
    ground axes about the ground origin."""
    out = []
    placements = frame.joint_placements
    for load in loads:
        fext = joint_forces_of_loads(frame, [load])
        w = np.zeros((len(fext), 6))
        for j, f in enumerate(fext):
            if not np.any(f.vector):
                continue
            rot, origin = placements[j][:3, :3], placements[j][:3, 3]
            force = rot @ f.linear
            w[j] = np.concatenate([force, rot @ f.angular + np.cross(origin, force)])
        out.append(w)
    return np.array(out).reshape(len(out), len(placements), 6)


def load_paths(
    model: Model,
    result: StaticOptimizationResult,
    *,
    geometry: MuscleGeometry | None = None,
) -> LoadPaths:
    """Decompose every level's load of a static-optimisation result into its parts.

    Args:
        model: the model the result was solved on.
        result: the solve (its pose, rates, loads, supports and muscle forces are used).
        geometry: the model's muscle geometry, to reuse across calls.

    Raises:
        NotDecomposableError: the model has no intervertebral joints.
    """
    geometry = geometry or MuscleGeometry(model)
    column = SpinalColumn(model, geometry)
    if not column.joints:
        raise NotDecomposableError(f"model {model.name!r} has no intervertebral joints")
    layout = model.kinematic_layout
    frame = Frame(model, result.q, velocity=result.velocity, acceleration=result.acceleration)
    carried = column.carried  # (levels, bodies)
    kinds = _body_kinds(model)
    entries: list[tuple[str, str, str, str, np.ndarray]] = []  # kind, source, detail, via, (L, 6)

    gravity = _gravity_wrenches(model, frame)
    gravity_total = np.zeros((len(column.joints), 6))
    for kind in dict.fromkeys(kinds):
        mask = np.array([k == kind for k in kinds], dtype=float)
        part = -(carried * mask) @ gravity
        gravity_total += part
        entries.append(("gravity", kind, "", kind, part))

    load_total = np.zeros_like(gravity_total)
    joint_carried = _joint_carried(model, column)
    load_wrenches = _load_wrenches(model, frame, result.loads)
    for k, (load, w) in enumerate(zip(result.loads, load_wrenches, strict=True)):
        part = -joint_carried @ w
        load_total += part
        via = kinds[layout.index(load.body, model)]
        entries.append(("load", f"{k}: {type(load).__name__} on {load.body}", "", via, part))

    id_ = generalized_forces(frame, result.loads, wrench_joints=column.wrench_joints)
    entries.append(("inertia", "inertia", "", "", id_.joint_wrenches - gravity_total - load_total))

    entries += _muscle_parts(model, geometry, frame, column, result.muscle_forces_N, kinds)

    for pa, force in zip(result.point_actuators, result.point_actuator_forces_N, strict=True):
        b = layout.index(pa.body, model)
        point = frame.points_in_ground(np.array([b]), np.array([pa.point_m]))[0]
        part = -carried[:, [b]] @ wrenches(point, np.asarray(force))[None, :]
        entries.append(("support", pa.name, "", kinds[b], part))

    return LoadPaths(_rows(column, frame, entries), model.name, result.body_weight_N)


def _joint_carried(model: Model, column: SpinalColumn) -> np.ndarray:
    """(n_levels, n_joints) 1 where a level carries a Pinocchio joint (its subtree)."""
    pm = model.pin_model
    out = np.zeros((len(column.wrench_joints), pm.njoints))
    for i, last in enumerate(column.wrench_joints):
        for j in range(pm.njoints):
            out[i, j] = last in pm.supports[j]
    return out


def _muscle_parts(model, geometry, frame, column, forces_N, kinds):
    """One entry per (muscle group, subgroup, via) of the muscles crossing some level."""
    state = geometry.at(frame, with_moment_arms=False)
    carried = column.carried
    pair_muscle = geometry.pair_muscle_index
    pair_body = geometry.pair_body_index
    # crossing[l, m]: muscle m has bodies (path points' or wrap surfaces') above and below l
    crossing = crossing_muscles(carried, geometry)
    pull = state.pair_wrench_per_tension * np.asarray(forces_N, dtype=float)[pair_muscle, None]
    labels = _muscle_labels(model)
    keys: dict[tuple[str, str, str], list[int]] = {}
    for p, (m, b) in enumerate(zip(pair_muscle.tolist(), pair_body.tolist(), strict=True)):
        keys.setdefault((*labels[m], kinds[b]), []).append(p)
    out = []
    for (group, subgroup, via), pairs in keys.items():
        pairs = np.array(pairs)
        weight = carried[:, pair_body[pairs]] * crossing[:, pair_muscle[pairs]]
        part = -weight @ pull[pairs]
        if np.any(part):
            out.append(("muscle", group, subgroup, via, part))
    return out


def _rows(column: SpinalColumn, frame: Frame, entries) -> tuple[LoadPathPart, ...]:
    stacked = np.stack([e[4] for e in entries], axis=1)  # (levels, parts, 6)
    f, m = column.in_disc_frames(frame, stacked)
    rows = []
    for i, (level, label) in enumerate(column.labels):
        for k, (kind, source, detail, via, part) in enumerate(entries):
            if kind != "inertia" and not np.any(part[i]):
                continue
            fi, mi = f[i, k].tolist(), m[i, k].tolist()
            rows.append(
                LoadPathPart(level, label, kind, source, detail, via, fi[1], fi[0], fi[2], *mi)
            )
    return tuple(rows)
