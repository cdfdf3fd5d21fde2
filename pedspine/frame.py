"""The state of a model at one frame, computed once and read by every consumer.

A :class:`Frame` is one configuration ``q`` (and coordinate speeds and accelerations, zero unless
given) with its kinematics, computed in one Pinocchio pass on the caller's ``Data``: the joint
placements, every body's placement in the ground frame and the spatial Jacobian of the joints.
Muscle geometry (:mod:`pedspine.muscles.geometry`), point Jacobians (supports), inverse dynamics
and spinal loads (:mod:`pedspine.statics`) all read the same frame, as the tasks of pink read
its ``Configuration``.

Frames and units: the ground frame is OpenSim's (Y up, X anterior, Z to the right); a body's
placement is the transform body -> ground (``p_ground = R p_body + o``); lengths in m, angles in
rad. Jacobian columns are the independent coordinates (``model.independent_coordinates`` order,
rad or m), with Pinocchio's mimic joints folded into the coordinate they follow.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from .model import Model
from .spatial import cross


def _placements(se3: list, joints) -> np.ndarray:
    """(n_joints, 4, 4) homogeneous placements of ``se3`` (Pinocchio SE3s), the rows of
    ``joints`` only (NaN elsewhere) when given."""
    if joints is None:
        return np.array([m.homogeneous for m in se3])
    out = np.full((len(se3), 4, 4), np.nan)
    if len(joints):
        out[joints] = np.array([se3[j].homogeneous for j in joints])
    return out


class Frame:
    """Kinematics of a model at one configuration, computed once.

    Args:
        model: the model.
        q: Pinocchio configuration (``model.pose(...)`` or ``model.configuration(...)``).
        velocity, acceleration: coordinate speeds (rad/s, m/s) and accelerations (rad/s^2,
            m/s^2) in ``model.independent_coordinates`` order; None for zero (static frames).
        data: the Pinocchio ``Data`` to compute in (one per solver, reused frame after frame);
            a new one when None. It holds this frame's kinematics until the next frame uses it.
        joints: Pinocchio joint ids whose placements a consumer will read (the others' rows
            of ``joint_placements`` are NaN); None for every joint.

    Attributes:
        q: the configuration (checked, float).
        velocity, acceleration: coordinate rates (zeros when not given).
        coordinate_values_si: every coordinate's value (sidecar order: independent, coupled,
            locked).
        joint_placements: (n_joints, 4, 4) transform joint -> ground of every Pinocchio joint
            (of the ``joints`` asked for; NaN for the others).
        body_rotations: (n_bodies, 3, 3) and ``body_origins`` (n_bodies, 3): placement of every
            body (``layout.body_index`` order, the ground link last) in the ground frame.
        jacobian_extended: (6, nv_extended) Pinocchio's joint Jacobian in the world frame
            (linear part: velocity of the point at the ground origin; angular part), one column
            per joint including mimic joints.
    """

    def __init__(
        self, model: Model, q, *, velocity=None, acceleration=None, data=None, joints=None
    ):
        pm = model.pin_model
        self.model = model
        self.layout = model.kinematic_layout
        self.q = model.check_configuration(q)
        self.velocity = model.coordinate_array("velocity", velocity)
        self.acceleration = model.coordinate_array("acceleration", acceleration)
        self.data = data if data is not None else model.new_data()
        pin.computeJointJacobians(pm, self.data, self.q)
        # the joints' placements from one tolist() (indexing a StdVec per element costs
        # more); the bodies' frames by Pinocchio itself (bit for bit its oMf), one per body
        self.joint_placements = _placements(self.data.oMi.tolist(), joints)
        update = pin.updateFramePlacement
        ids = self.layout.body_frame_ids.tolist()
        bodies = np.array([update(pm, self.data, f).homogeneous for f in ids])
        self.body_rotations = np.ascontiguousarray(bodies[:, :3, :3])  # contiguous: np.take
        self.body_origins = np.ascontiguousarray(bodies[:, :3, 3])
        self.jacobian_extended = np.array(self.data.J).reshape(6, -1)  # (6, 1) comes as (6,)
        self.coordinate_values_si = model.coordinate_vector(self.q)

    @property
    def is_static(self) -> bool:
        """Zero speed and acceleration."""
        return not (np.any(self.velocity) or np.any(self.acceleration))

    def transform_body_to_ground(self, body: str) -> np.ndarray:
        """4x4 placement of ``body`` in the ground frame (``p_ground = T @ [p_body; 1]``)."""
        i = self.layout.index(body, self.model)
        t = np.eye(4)
        t[:3, :3] = self.body_rotations[i]
        t[:3, 3] = self.body_origins[i]
        return t

    def points_in_ground(self, body_indices: np.ndarray, points_in_body_m: np.ndarray):
        """(k, 3) ground positions (m) of points given in their bodies' frames."""
        rot = np.take(self.body_rotations, body_indices, axis=0)
        origin = np.take(self.body_origins, body_indices, axis=0)
        return np.einsum("kij,kj->ki", rot, points_in_body_m) + origin

    def point_jacobians(self, body_indices: np.ndarray, points_in_ground_m: np.ndarray):
        """(k, 3, n_coordinates) Jacobians of points fixed to bodies (ground axes, m per rad
        or m per m): ``v_point = J @ coordinate speeds``."""
        jac = self.jacobian_extended
        # v_p = v_O + w x p: linear column + angular column x p, on the columns moving the body
        shift = cross(jac[3:].T[None, :, :], points_in_ground_m[:, None, :])  # (k, n_ext, 3)
        lin = jac[None, :3, :] + shift.transpose(0, 2, 1)
        lin = lin * self.layout.moves_body[body_indices][:, None, :]
        return lin @ self.layout.column_to_coordinate

    def point_jacobian(self, body: str, point_in_body_m) -> np.ndarray:
        """(3, n_coordinates) Jacobian of one point of ``body`` (its frame, m), ground axes."""
        i = np.array([self.layout.index(body, self.model)])
        p = self.points_in_ground(i, np.asarray(point_in_body_m, dtype=float).reshape(1, 3))
        return self.point_jacobians(i, p)[0]
