"""Loads on every intervertebral joint: compression, shears and moments.

Each muscle's tension acts along its path segments on the bodies the path points are fixed to
(a point k pulls with ``T (u_out - u_in)``); with the external loads and gravity, one RNEA pass
(zero speed and acceleration unless given) yields Pinocchio's joint wrenches ``data.f``: the
wrench the parent side applies to everything above a joint. For each intervertebral joint it is
reported in the joint frame fixed in the inferior vertebra (the OpenSim joint's parent frame,
the disc frame; OpenSim axes: x anterior, y superior, z to the right), about the joint centre:

* ``compression_N`` = f_y, positive when the inferior vertebra pushes the superior one up
  (compressive); ``shear_ap_N`` = f_x (anterior positive); ``shear_ml_N`` = f_z (right positive);
* ``moment_x_Nm`` (lateral bending axis), ``moment_y_Nm`` (axial rotation), ``moment_z_Nm``
  (flexion-extension axis): moments the inferior side applies to the superior one.

An intervertebral joint is an OpenSim joint whose parent and child bodies are both spinal
segments (``sacrum``, ``lumbarN``, ``thoracicN``, or ``L``/``T``/``S`` + number) and whose
chain has moving URDF joints.
"""

from __future__ import annotations

import re
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from ..exceptions import InvalidValueError
from ..model import Model, _import_pinocchio
from ..muscles.geometry import MuscleGeometry, MuscleGeometryState
from .inverse_dynamics import _coordinate_array, _to_pin_rates, joint_forces_of_loads
from .loads import Load

SPINAL_SEGMENT = re.compile(r"^(sacrum|lumbar\d+|thoracic\d+|[LTS]\d+)$", re.IGNORECASE)
COLUMNS = (
    "level",
    "inferior",
    "superior",
    "compression_N",
    "shear_ap_N",
    "shear_ml_N",
    "moment_x_Nm",
    "moment_y_Nm",
    "moment_z_Nm",
)


@dataclass(frozen=True)
class IntervertebralLoad:
    level: str  # the OpenSim joint name
    inferior: str
    superior: str
    compression_N: float
    shear_ap_N: float
    shear_ml_N: float
    moment_x_Nm: float
    moment_y_Nm: float
    moment_z_Nm: float


@dataclass(frozen=True)
class SpinalLoads:
    """Loads on every intervertebral joint, inferior to superior order of the model.

    Attributes:
        levels: one row per joint.
        residual_forces: (n_coordinates,) generalised forces still needed after muscles and
            loads (the reserves, when the muscle forces come from static optimisation).
    """

    levels: tuple[IntervertebralLoad, ...]
    residual_forces: np.ndarray

    def level(self, name: str) -> IntervertebralLoad:
        for row in self.levels:
            if row.level == name:
                return row
        from ..exceptions import UnknownNameError

        raise UnknownNameError("intervertebral joint", name, [r.level for r in self.levels])

    def to_dataframe(self):
        """Tidy table, one row per level (columns ``COLUMNS``)."""
        try:
            import pandas as pd
        except ImportError as exc:
            raise ImportError("to_dataframe needs pandas: pip install pandas") from exc
        return pd.DataFrame([{c: getattr(r, c) for c in COLUMNS} for r in self.levels])


def intervertebral_joints(model: Model):
    """The sidecar joints that connect two spinal segments and can carry a wrench."""
    return [
        j
        for j in model.sidecar.joints
        if SPINAL_SEGMENT.match(j.parent) and SPINAL_SEGMENT.match(j.child) and j.urdf_joints
    ]


def muscle_point_forces(
    geometry: MuscleGeometry, state: MuscleGeometryState, muscle_forces_N: np.ndarray
) -> np.ndarray:
    """(n_points, 3) force each path point receives from its muscle's tension (ground axes)."""
    idx = np.flatnonzero(state.active)
    mus = geometry.point_muscle_index
    same = mus[idx[1:]] == mus[idx[:-1]]
    start, end = idx[:-1][same], idx[1:][same]
    d = state.points_in_ground_m[end] - state.points_in_ground_m[start]
    u = d / np.linalg.norm(d, axis=1)[:, None]
    tension = muscle_forces_N[mus[start]][:, None] * u
    out = np.zeros_like(state.points_in_ground_m)
    np.add.at(out, start, tension)  # the segment pulls its start towards its end
    np.add.at(out, end, -tension)
    return out


def intervertebral_loads(
    model: Model,
    q: np.ndarray,
    muscle_forces_N: np.ndarray | None = None,
    loads: Iterable[Load] = (),
    *,
    geometry: MuscleGeometry | None = None,
    velocity=None,
    acceleration=None,
) -> SpinalLoads:
    """Loads on every intervertebral joint at configuration q.

    Args:
        muscle_forces_N: (n_muscles,) tensions, e.g. ``result.muscle_forces_N`` of static
            optimisation; None for no muscle force.
        loads: external loads; gravity is the model's.
    """
    pin = _import_pinocchio()
    pm = model.pin_model
    q = np.asarray(q, dtype=float)
    geometry = geometry or MuscleGeometry(model)
    n_m = geometry.n_muscles
    forces = np.zeros(n_m) if muscle_forces_N is None else np.asarray(muscle_forces_N, float)
    if forces.shape != (n_m,) or not np.all(np.isfinite(forces)):
        raise InvalidValueError("muscle_forces_N", forces.shape, f"{n_m} finite tensions (N)")
    data = pm.createData()
    pin.forwardKinematics(pm, data, q)
    fext = joint_forces_of_loads(model, data, list(loads))
    if n_m:
        state = geometry.at(q, with_moment_arms=False)
        point_forces = muscle_point_forces(geometry, state, forces)
        frames = geometry.body_frame_ids
        for k in np.flatnonzero(np.any(point_forces != 0.0, axis=1)):
            joint = pm.frames[frames[geometry.point_body_index[k]]].parentJoint
            placement = data.oMi[joint]
            f_local = placement.rotation.T @ point_forces[k]
            p_local = placement.actInv(state.points_in_ground_m[k])
            fext[joint] = fext[joint] + pin.Force(f_local, np.cross(p_local, f_local))
    v = _to_pin_rates(model, _coordinate_array(model, "velocity", velocity))
    a = _to_pin_rates(model, _coordinate_array(model, "acceleration", acceleration))
    tau = pin.rnea(pm, data, q, v, a, fext)
    rows = []
    for j in intervertebral_joints(model):
        first = pm.getJointId(j.urdf_joints[0])
        last = pm.getJointId(j.urdf_joints[-1])
        frame_f = data.oMi[pm.parents[first]] * pm.jointPlacements[first]
        wrench = (frame_f.actInv(data.oMi[last])).act(data.f[last])
        f, m = wrench.linear, wrench.angular
        rows.append(
            IntervertebralLoad(
                j.name,
                j.parent,
                j.child,
                float(f[1]),
                float(f[0]),
                float(f[2]),
                float(m[0]),
                float(m[1]),
                float(m[2]),
            )
        )
    from .inverse_dynamics import pin_to_coordinate_forces

    return SpinalLoads(tuple(rows), pin_to_coordinate_forces(model, tau))
