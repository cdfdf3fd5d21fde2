"""Inverse dynamics with Pinocchio's RNEA: generalised forces per coordinate.

``tau = M(q) qdd + C(q, qd) - g(q) - sum_k J_k^T f_k`` for the external loads ``f_k``: the
forces (N·m or N) the coordinates' actuators must supply. Static tasks have zero speed and
acceleration (the default); speeds and accelerations of motion frames are accepted as
coordinate rates (rad/s, m/s; rad/s^2, m/s^2) in ``model.independent_coordinates`` order.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from ..exceptions import InvalidValueError
from ..model import Model, _import_pinocchio
from .loads import Load, as_wrenches


def _coordinate_array(model: Model, what: str, value) -> np.ndarray:
    n = len(model.independent_coordinates)
    if value is None:
        return np.zeros(n)
    arr = np.asarray(value, dtype=float)
    if arr.shape != (n,):
        raise InvalidValueError(what, arr.shape, f"shape ({n},), one per independent coordinate")
    if not np.all(np.isfinite(arr)):
        raise InvalidValueError(what, "non-finite entries", "finite numbers")
    return arr


def _to_pin_rates(model: Model, rates: np.ndarray) -> np.ndarray:
    """Coordinate rates -> Pinocchio velocity vector (q_pin = multiplier * q + offset)."""
    out = np.zeros(model.pin_model.nv)
    for k, name in enumerate(model.independent_coordinates):
        out[model._q_index[name]] = model.coordinates[name].pinocchio.multiplier * rates[k]
    return out


def joint_forces_of_loads(model: Model, data, loads: Iterable[Load]):
    """External loads as Pinocchio ``fext``: one spatial force per joint, in its local frame.

    ``data`` must hold the joint placements of the current configuration (``oMi``).
    """
    pin = _import_pinocchio()
    pm = model.pin_model
    fext = [pin.Force.Zero() for _ in range(pm.njoints)]
    for body, point, force, moment, frame in as_wrenches(loads, pm.gravity.linear):
        fid = model.body_frame_id(body)
        f = pm.frames[fid]
        joint = f.parentJoint
        r_world_joint = data.oMi[joint].rotation
        to_joint = f.placement.rotation if frame == "body" else r_world_joint.T
        linear = np.zeros(3)
        angular = np.zeros(3)
        if force is not None:
            linear = to_joint @ force
            angular = np.cross(f.placement.act(point), linear)
        if moment is not None:
            angular = angular + to_joint @ moment
        fext[joint] = fext[joint] + pin.Force(linear, angular)
    return fext


def inverse_dynamics(
    model: Model,
    q: np.ndarray,
    loads: Iterable[Load] = (),
    *,
    velocity=None,
    acceleration=None,
    data=None,
) -> np.ndarray:
    """Generalised forces (N·m or N) per independent coordinate, in
    ``model.independent_coordinates`` order, that hold the pose against gravity and the loads
    (and produce the given coordinate speeds and accelerations)."""
    pin = _import_pinocchio()
    pm = model.pin_model
    q = np.asarray(q, dtype=float)
    if q.shape != (pm.nq,) or not np.all(np.isfinite(q)):
        raise InvalidValueError(
            "q",
            q.shape if q.shape != (pm.nq,) else "non-finite",
            f"a finite configuration of shape ({pm.nq},)",
        )
    v = _to_pin_rates(model, _coordinate_array(model, "velocity", velocity))
    a = _to_pin_rates(model, _coordinate_array(model, "acceleration", acceleration))
    data = data if data is not None else pm.createData()
    pin.forwardKinematics(pm, data, q)
    fext = joint_forces_of_loads(model, data, list(loads))
    tau_pin = pin.rnea(pm, data, q, v, a, fext)
    return pin_to_coordinate_forces(model, tau_pin)


def pin_to_coordinate_forces(model: Model, tau_pin: np.ndarray) -> np.ndarray:
    """Pinocchio's tau -> generalised forces per independent coordinate (array form)."""
    return np.array(
        [
            model.coordinates[n].pinocchio.multiplier * tau_pin[model._q_index[n]]
            for n in model.independent_coordinates
        ]
    )
