"""Marker positions of an inverse-kinematics fit and the derivatives of its objective, batched
over frames: the Gauss-Newton normal equations and the residuals' curvature that completes
them to the objective's exact Hessian (Newton's method).

The objective of a frame (:mod:`pedspine.motion.inverse_kinematics`) is
``sum_k w_k |p_k(q) - x_k|^2`` plus its coordinate tasks. With ``e_k = p_k - x_k`` and each
marker's linear-velocity columns ``J_k`` (world frame), half its gradient is
``g = sum_k w_k J_k^T e_k`` and half its Hessian ``h + S``: the Gauss-Newton part
``h = sum_k w_k J_k^T J_k`` and the curvature ``S = sum_k w_k sum_a e_ka d2 p_ka / dq dq``.

Both are gathered per joint: the markers that hang from one joint move with the same world
Jacobian columns ``(v, w)`` (linear velocity of the point at the ground origin, angular
velocity), a marker's own columns being ``X(p) (v; w)`` with ``X(p) = [I, -[p]x]``. So
``h = sum_J P_J^T M_J P_J`` and ``g = sum_J P_J^T f_J`` with, over the joint's markers,
``M_J = sum_k w_k X(p_k)^T X(p_k)`` (a 6x6 matrix shaped like a spatial inertia) and
``f_J = sum_k w_k X(p_k)^T e_k = (sum w e; sum w p x e)``; ``P_J`` are the joint's columns
folded into the fit's variables.

The curvature uses that, in a chain of one-degree-of-freedom joints with world-frame columns,
``d2 p / dq_i dq_j = w_i x J_j(p)`` for column ``i`` an ancestor of (or equal to) column ``j``
(``J_j(p) = v_j + w_j x p``; moving joint ``i`` turns everything beyond it about ``w_i``). Then
``S_ij = w_i . d_j`` with ``d_j = sum_k w_k J_j(p_k) x e_k = v_j x E_j + (Q_j - tr(Q_j) I) w_j``,
``E_j = sum w e`` and ``Q_j = sum w p e^T`` over the markers column ``j`` moves. Exact (the
tests compare it with central differences of the gradient); it needs every joint to be a
one-axis joint (Pinocchio's revolute, prismatic and mimic joints: the only ones the importer
and the shipped models use); :attr:`MarkerKinematics.has_curvature` says whether it holds,
and without it the fit stays with Gauss-Newton steps.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..model import Model, extended_columns
from .coordinates import pin_maps


@dataclass(frozen=True)
class MarkerProblem:
    """The per-model constants of the marker fit. The fit's variables are the model's
    independent coordinates, or with a spine rhythm those it leaves free (``expand`` maps
    them to every independent coordinate: values = expand @ free)."""

    frame_ids: np.ndarray  # Pinocchio frame of each marker's body
    locations_m: np.ndarray  # (n, 3) marker in its body frame
    weights: np.ndarray  # (n,)
    task_index: np.ndarray  # coordinate-task coordinates (index among the fit's variables)
    task_weights: np.ndarray
    lower: np.ndarray  # (n_variables,)
    upper: np.ndarray
    expand: np.ndarray | None = None  # (n_coordinates, n_variables); None: the identity
    tasks_distinct: bool = True  # no two coordinate tasks on one coordinate

    def coordinate_values(self, variables: np.ndarray) -> np.ndarray:
        """The model's independent coordinates (..., n_coordinates) from the fit's variables."""
        return variables if self.expand is None else variables @ self.expand.T


@dataclass(frozen=True)
class MarkerBatch:
    """F frames' marker kinematics, computed once and read by the normal equations and the
    curvature.

    Attributes:
        positions_m: (F, n_markers, 3) markers in the ground frame.
        joint_columns: (F, n_joints, 6, n_variables) world-frame columns (linear velocity at
            the ground origin, angular velocity) of each read joint, folded into the fit's
            variables, counting only the columns that move the joint; None without Jacobians.
        world_columns: (F, 6, n_extended) Pinocchio's world-frame Jacobian (all columns);
            None without Jacobians.
    """

    positions_m: np.ndarray
    joint_columns: np.ndarray | None
    world_columns: np.ndarray | None


class MarkerKinematics:
    """Marker positions and their derivatives w.r.t. the fit's variables, on Pinocchio: one
    ``computeJointJacobians`` per frame and evaluation, the rest vectorised over frames,
    joints and markers."""

    def __init__(self, model: Model, problem: MarkerProblem):
        self.pm = model.pin_model
        self.data = model.new_data()
        self.problem = problem
        self.mult, self.offset, self.index = pin_maps(model)
        layout = model.kinematic_layout
        bodies = np.array(
            [layout.body_index[self.pm.frames[int(f)].name] for f in problem.frame_ids], dtype=int
        )
        joints = layout.body_joint[bodies]
        self.joints = sorted(set(joints.tolist()))  # the joints whose placements are read
        self.joint_of_marker = np.searchsorted(self.joints, joints)
        t = layout.transform_body_to_joint[bodies]
        # each marker in its joint's frame
        self.in_joint = np.einsum("kij,kj->ki", t[:, :3, :3], problem.locations_m) + t[:, :3, 3]
        first = [int(np.flatnonzero(joints == j)[0]) for j in self.joints]
        # (n_joints, n_extended): the columns that move each read joint (its markers' bodies)
        self.joint_moves = layout.moves_body[bodies[first]].astype(float)
        # every marker of a joint is moved by the same columns (its body hangs from the joint)
        assert np.array_equal(self.joint_moves[self.joint_of_marker], layout.moves_body[bodies])
        fold = layout.column_to_coordinate  # (n_extended, n_coordinates)
        if problem.expand is not None:  # the Jacobian's columns: the fit's variables
            fold = fold @ problem.expand
        self.fold = fold
        n_joints, self.n_coordinates = len(self.joints), fold.shape[1]
        # (n_ext, n_joints * n): each joint's columns that move it, folded, side by side
        joint_fold = self.joint_moves[:, :, None] * fold[None]  # (n_joints, n_ext, n)
        self.joint_fold = np.ascontiguousarray(joint_fold.transpose(1, 0, 2)).reshape(
            -1, n_joints * self.n_coordinates
        )
        # (n_joints, n_markers): which joint each marker hangs from
        self.markers_of_joint = (
            self.joint_of_marker[None, :] == np.arange(len(self.joints))[:, None]
        ).astype(float)
        self.has_curvature = all(one_axis(self.pm.joints[j]) for j in range(1, self.pm.njoints))
        self.ancestor = column_ancestry(self.pm)


def one_axis(joint) -> bool:
    """Whether a Pinocchio joint turns or slides along one axis (revolute, prismatic, their
    unaligned and unbounded forms, a mimic of one): one velocity column, a screw."""
    return getattr(joint, "nvExtended", joint.nv) == 1 and "Composite" not in joint.shortname()


def column_ancestry(pm) -> np.ndarray:
    """(n_extended, n_extended) 1 where column ``i`` moves everything column ``j`` moves (its
    joint supports ``j``'s; ``i == j`` included), else 0."""
    n_ext = len(extended_columns(pm))
    joint_of = np.zeros(n_ext, dtype=int)
    for j in range(1, pm.njoints):
        joint = pm.joints[j]
        e = getattr(joint, "idx_vExtended", joint.idx_v)
        joint_of[e : e + getattr(joint, "nvExtended", joint.nv)] = j
    supports = [set(pm.supports[int(j)]) for j in range(pm.njoints)]
    anc = np.array([[joint_of[i] in supports[jj] for jj in joint_of] for i in range(n_ext)])
    same = joint_of[:, None] == joint_of[None, :]
    return (anc & (~same | (np.arange(n_ext)[:, None] <= np.arange(n_ext)[None, :]))).astype(float)


def batch_kinematics(kin: MarkerKinematics, values: np.ndarray, with_jacobian: bool = True):
    """:class:`MarkerBatch` of F frames' values of the fit's variables (F, n): one Pinocchio
    pass per frame, the rest vectorised."""
    pm, data = kin.pm, kin.data
    n_f = len(values)
    placements = np.empty((n_f, len(kin.joints), 4, 4))
    q = np.zeros((n_f, pm.nq))
    q[:, kin.index] = kin.problem.coordinate_values(values) * kin.mult + kin.offset
    jac = np.empty((n_f, 6, kin.fold.shape[0])) if with_jacobian else None
    for f in range(n_f):
        if with_jacobian:
            pin.computeJointJacobians(pm, data, q[f])
            jac[f] = data.J
        else:
            pin.forwardKinematics(pm, data, q[f])
        oMi = data.oMi.tolist()
        placements[f] = [oMi[j].homogeneous for j in kin.joints]
    t = placements[:, kin.joint_of_marker]  # (F, n, 4, 4)
    pos = (t[..., :3, :3] @ kin.in_joint[None, :, :, None])[..., 0] + t[..., :3, 3]
    if not with_jacobian:
        return MarkerBatch(pos, None, None)
    # one matmul for every frame and joint: (F 6, n_ext) @ (n_ext, n_joints n)
    cols = (jac.reshape(-1, jac.shape[2]) @ kin.joint_fold).reshape(n_f, 6, len(kin.joints), -1)
    return MarkerBatch(pos, np.ascontiguousarray(cols.transpose(0, 2, 1, 3)), jac)


def marker_jacobians(kin: MarkerKinematics, batch: MarkerBatch) -> np.ndarray:
    """(F, 3 n_markers, n) each marker's linear-velocity columns w.r.t. the fit's variables
    (rows x, y, z of marker 0, then marker 1, ...): ``v_p = v_O + w x p = [I, -[p]x] (v; w)``."""
    pos = batch.positions_m
    to_point = (pos @ SHIFT_TO_POINT).reshape((*pos.shape, 6)) + SHIFT_AT_ORIGIN
    lin = to_point @ batch.joint_columns[:, kin.joint_of_marker]  # (F, n, 3, n)
    return lin.reshape(len(pos), -1, lin.shape[-1])


#: [I, -[p]x] = SHIFT_AT_ORIGIN + (p @ SHIFT_TO_POINT) as (3, 6): moves a spatial velocity's
#: (linear at the origin, angular) columns to the point p (v_p = v_O + w x p)
SHIFT_AT_ORIGIN = np.hstack([np.eye(3), np.zeros((3, 3))])
SHIFT_TO_POINT = np.zeros((3, 3, 6))
for _k in range(3):
    _e = np.zeros(3)
    _e[_k] = 1.0
    SHIFT_TO_POINT[_k, :, 3:] = -np.cross(_e, np.eye(3)).T  # -[e_k]x (cross gives its rows)
SHIFT_TO_POINT = SHIFT_TO_POINT.reshape(3, 18)


def skew(v: np.ndarray) -> np.ndarray:
    """[v]x, the (3, 3) matrix of ``v x``."""
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def joint_blocks(sums: np.ndarray) -> np.ndarray:
    """One joint's 60 numbers from its markers' 25 weighted sums ``(W, c = sum w p,
    Pi = sum w p p^T, E = sum w e, Q = sum w p e^T)``: ``M`` (6x6, row-major), ``f`` (6) and
    the curvature block ``[-[E]x, Q - tr(Q) I]`` (3x6). Linear in the sums, so it is applied
    as the matrix :data:`JOINT_BLOCKS`."""
    w, c, pi = sums[0], sums[1:4], sums[4:13].reshape(3, 3)
    e, q = sums[13:16], sums[16:25].reshape(3, 3)
    m = np.block([[w * np.eye(3), -skew(c)], [skew(c), np.trace(pi) * np.eye(3) - pi]])
    f = np.concatenate([e, [q[1, 2] - q[2, 1], q[2, 0] - q[0, 2], q[0, 1] - q[1, 0]]])
    curv = np.hstack([-skew(e), q - np.trace(q) * np.eye(3)])
    return np.concatenate([m.reshape(-1), f, curv.reshape(-1)])


JOINT_BLOCKS = np.array([joint_blocks(col) for col in np.eye(25)])  # (25, 60)


def marker_sums(kin: MarkerKinematics, pos, measured, weights):
    """(per-joint sums (F, n_joints, 25) as :func:`joint_blocks` reads them, errors e = p - x
    (F, n, 3), the marker cost sum w |e|^2 (F,))."""
    e = pos - measured
    w = weights[..., None]
    wp, we = w * pos, w * e
    per_marker = np.concatenate(
        [
            w,
            wp,
            (wp[..., :, None] * pos[..., None, :]).reshape(*pos.shape[:2], 9),
            we,
            (pos[..., :, None] * we[..., None, :]).reshape(*pos.shape[:2], 9),
        ],
        axis=2,
    )
    cost = np.einsum("fka,fka->f", we, e)
    return kin.markers_of_joint @ per_marker, e, cost


def normal_equations(
    kin: MarkerKinematics, batch: MarkerBatch, values, measured, weights, refs, curvature=None
):
    """(cost (F,), g (F, n), h (F, n, n), S (F, n, n) or None) of F frames: the weighted
    objective, half its gradient, the Gauss-Newton half Hessian and, for the frames where
    ``curvature`` (F,) is True, the residuals' curvature (zero elsewhere; None when
    ``curvature`` is None or the model's joints do not allow it)."""
    p = kin.problem
    n_f = len(values)
    sums, _, cost = marker_sums(kin, batch.positions_m, measured, weights)
    blocks = (sums.reshape(-1, 25) @ JOINT_BLOCKS).reshape(*sums.shape[:2], 60)
    m = blocks[..., :36].reshape(*blocks.shape[:2], 6, 6)
    cols = batch.joint_columns  # (F, n_joints, 6, n)
    stacked = cols.reshape(n_f, -1, cols.shape[-1])
    h = stacked.transpose(0, 2, 1) @ (m @ cols).reshape(stacked.shape)
    g = (stacked.transpose(0, 2, 1) @ blocks[..., 36:42].reshape(n_f, -1, 1))[..., 0]
    d = values[:, p.task_index] - refs  # coordinate tasks: weight (q - reference)^2
    cost = cost + (d * d) @ p.task_weights
    if p.tasks_distinct:
        g[:, p.task_index] += p.task_weights * d
        h[:, p.task_index, p.task_index] += p.task_weights
    else:  # two tasks on one coordinate: both terms count
        frames = np.arange(n_f)[:, None]
        np.add.at(g, (frames, p.task_index[None, :]), p.task_weights * d)
        np.add.at(h, (frames, p.task_index[None, :], p.task_index[None, :]), p.task_weights)
    s = None
    if curvature is not None and kin.has_curvature:
        s = np.zeros_like(h)
        if curvature.any():
            rows = np.flatnonzero(curvature)
            s[rows] = residual_curvature(kin, blocks[rows, :, 42:], batch.world_columns[rows])
    return cost, g, h, s


def residual_curvature(kin: MarkerKinematics, curv_blocks, world_columns) -> np.ndarray:
    """(F, n, n) the curvature ``S`` of the module's docstring from the joints' curvature blocks
    (F, n_joints, 18) and Pinocchio's world Jacobians (F, 6, n_extended)."""
    n_f = len(curv_blocks)
    per_column = (kin.joint_moves.T @ curv_blocks).reshape(n_f, -1, 3, 6)  # (F, n_ext, 3, 6)
    d = (per_column @ world_columns.transpose(0, 2, 1)[..., None])[..., 0]  # (F, n_ext, 3)
    u = (world_columns[:, 3:].transpose(0, 2, 1) @ d.transpose(0, 2, 1)) * kin.ancestor
    s = u + u.transpose(0, 2, 1)
    s -= u * np.eye(u.shape[1])
    # fold^T s fold = (s fold)^T fold (s is symmetric), as two 2-D matmuls
    n_ext, n = kin.fold.shape
    sf = (s.reshape(-1, n_ext) @ kin.fold).reshape(n_f, n_ext, n)
    return (np.ascontiguousarray(sf.transpose(0, 2, 1)).reshape(-1, n_ext) @ kin.fold).reshape(
        n_f, n, n
    )
