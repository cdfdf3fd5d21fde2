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

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from .model import Model
from .spatial import cross


@dataclass(frozen=True)
class KinematicLayout:
    """Constants of a model that every frame uses (computed once per model).

    Attributes:
        body_index: position of each body (the ground link included, last) in the arrays.
        body_frame_ids: (n_bodies,) Pinocchio frame id of each body.
        body_joint: (n_bodies,) Pinocchio id of the joint each body hangs from.
        transform_body_to_joint: (n_bodies, 4, 4) placement of each body in its joint's frame.
        moves_body: (n_bodies, nv_extended) which of Pinocchio's extended velocity columns
            (one per joint, mimic joints included) move each body.
        column_to_coordinate: (nv_extended, n_coordinates) folds extended Jacobian columns into
            coordinate columns (``q_pin = multiplier * q + offset`` included).
    """

    body_index: dict[str, int]
    body_frame_ids: np.ndarray
    body_joint: np.ndarray
    transform_body_to_joint: np.ndarray
    moves_body: np.ndarray
    column_to_coordinate: np.ndarray

    def index(self, body: str, model: Model) -> int:
        """Position of ``body`` in the arrays (UnknownNameError with close names if unknown)."""
        i = self.body_index.get(body)
        if i is None:
            model.body_frame_id(body)  # raises with suggestions
        return i  # type: ignore[return-value]


def extended_columns(pm) -> np.ndarray:
    """Pinocchio v index of each extended velocity column: a mimic joint's column (already
    scaled by its mimic factor in ``data.J``) moves its primary joint's coordinate; other
    joints' columns are their own."""
    v_of = np.arange(getattr(pm, "nvExtended", pm.nv))
    for j in range(1, pm.njoints):
        joint = pm.joints[j]
        e = getattr(joint, "idx_vExtended", joint.idx_v)
        for k in range(getattr(joint, "nvExtended", joint.nv)):
            v_of[e + k] = joint.idx_v + k
    return v_of


def kinematic_layout(model: Model) -> KinematicLayout:
    """The per-model constants of :class:`Frame` (see :attr:`Model.kinematic_layout`)."""
    pm = model.pin_model
    names = (*model.bodies, model.sidecar.ground_link)
    frame_ids = np.array([model.body_frame_id(b) for b in names], dtype=int)
    joints = np.array([pm.frames[int(f)].parentJoint for f in frame_ids], dtype=int)
    offsets = np.array([pm.frames[int(f)].placement.homogeneous for f in frame_ids])
    v_of = extended_columns(pm)
    n_ext = len(v_of)
    moves = np.zeros((len(names), n_ext), dtype=bool)
    for b, j in enumerate(joints):
        for s in pm.supports[int(j)]:
            joint = pm.joints[s]
            n = getattr(joint, "nvExtended", joint.nv)
            if s > 0 and n > 0:
                e = getattr(joint, "idx_vExtended", joint.idx_v)
                moves[b, e : e + n] = True
    fold_pin = np.zeros((n_ext, pm.nv))
    fold_pin[np.arange(n_ext), v_of] = 1.0
    fold = model.columns_from_pin(fold_pin)
    return KinematicLayout(
        {b: i for i, b in enumerate(names)}, frame_ids, joints, offsets, moves, fold
    )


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
        self.data = data if data is not None else pm.createData()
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
