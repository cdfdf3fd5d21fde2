"""Inverse dynamics with Pinocchio's RNEA: generalised forces per coordinate.

``tau = M(q) qdd + C(q, qd) - g(q) - sum_k J_k^T f_k`` for the external loads ``f_k``: the
forces (N·m or N) the coordinates' actuators must supply, in ``model.independent_coordinates``
order. Static frames have zero speed and acceleration (the default); a frame's speeds and
accelerations are coordinate rates (rad/s, m/s; rad/s^2, m/s^2).

The same RNEA pass leaves the wrench each joint transmits (``Data.f``: the spatial force the
parent side applies to everything beyond the joint, gravity, inertia and the loads included),
which :func:`joint_wrenches_in_ground` reads for the spinal loads.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..frame import Frame
from ..model import Model
from ..spatial import cross
from .loads import Load, as_wrenches


@dataclass(frozen=True)
class InverseDynamics:
    """Generalised forces of one frame, and the wrenches some joints transmit.

    Attributes:
        forces: (n_coordinates,) generalised forces (N·m or N).
        joint_wrenches: (len(joints), 6) ``[force_N, moment_Nm]`` each listed joint transmits,
            ground axes, moment about the ground origin.
    """

    forces: np.ndarray
    joint_wrenches: np.ndarray


def joint_forces_of_loads(frame: Frame, loads: Iterable[Load]):
    """External loads as Pinocchio ``fext`` (a ``StdVec_Force``, which ``pin.rnea`` takes
    without converting a list): one spatial force per joint, in its local frame."""
    model = frame.model
    pm = model.pin_model
    layout = frame.layout
    fext = pin.StdVec_Force()
    fext.extend([pin.Force.Zero()] * pm.njoints)  # copied into the vector: n separate forces
    for body, point, force, moment, in_body in as_wrenches(loads, pm.gravity.linear):
        b = layout.index(body, model)
        joint = int(layout.body_joint[b])
        joint_to_ground = frame.joint_placements[joint]
        body_to_joint = layout.transform_body_to_joint[b]
        to_joint = body_to_joint[:3, :3] if in_body == "body" else joint_to_ground[:3, :3].T
        linear, angular = np.zeros(3), np.zeros(3)
        if force is not None:
            linear = to_joint @ force
            point_in_joint = body_to_joint[:3, :3] @ point + body_to_joint[:3, 3]
            angular = np.cross(point_in_joint, linear)
        if moment is not None:
            angular = angular + to_joint @ moment
        fext[joint] = fext[joint] + pin.Force(linear, angular)
    return fext


def joint_wrenches_in_ground(frame: Frame, joints: Sequence[int]) -> np.ndarray:
    """(len(joints), 6) wrenches ``Data.f`` of the last RNEA pass on the frame's data, turned
    from the joints' local frames to ground axes about the ground origin."""
    f = frame.data.f.tolist()  # one conversion (indexing a StdVec per element costs more)
    local = np.array([f[j].vector for j in joints]).reshape(-1, 6)
    t = frame.joint_placements[list(joints)].reshape(-1, 4, 4)
    force = np.einsum("kij,kj->ki", t[:, :3, :3], local[:, :3])
    moment = np.einsum("kij,kj->ki", t[:, :3, :3], local[:, 3:]) + cross(t[:, :3, 3], force)
    return np.hstack([force, moment])


def generalized_forces(
    frame: Frame, loads: Iterable[Load] = (), *, wrench_joints: Sequence[int] = ()
) -> InverseDynamics:
    """RNEA at a frame with external loads (gravity is the model's own)."""
    model = frame.model
    loads = tuple(loads)
    v = model.rates_to_pin(frame.velocity)
    a = model.rates_to_pin(frame.acceleration)
    if loads:
        fext = joint_forces_of_loads(frame, loads)
        tau_pin = pin.rnea(model.pin_model, frame.data, frame.q, v, a, fext)
    else:
        tau_pin = pin.rnea(model.pin_model, frame.data, frame.q, v, a)
    return InverseDynamics(
        model.forces_from_pin(tau_pin), joint_wrenches_in_ground(frame, wrench_joints)
    )


def inverse_dynamics(
    model: Model,
    q: np.ndarray,
    loads: Iterable[Load] = (),
    *,
    velocity=None,
    acceleration=None,
) -> np.ndarray:
    """Generalised forces (N·m or N) per independent coordinate, in
    ``model.independent_coordinates`` order, that hold the pose against gravity and the loads
    (and produce the given coordinate speeds and accelerations).

    A convenience over :func:`generalized_forces` on a new :class:`~pedspine.frame.Frame`.
    """
    frame = Frame(model, q, velocity=velocity, acceleration=acceleration)
    return generalized_forces(frame, loads).forces
