"""The static-optimisation QP, built apart from where it is solved.

Variables ``x = [a; e_r; e_p]``: muscle activations, normalised coordinate reserves
(``tau_r = tau_opt * e_r``) and normalised point-actuator components (``f = f_max * e_p``).

    minimise    x' x   (= sum a^2 + sum (tau_r / tau_opt)^2 + sum (f / f_max)^2)
    subject to  [R' diag(F) | diag(tau_opt) | J_p' diag(f_max)] x = tau_ID
                a_min <= a <= a_max,  |e_r| <= reserve bound,  |e_p| <= 1

with R the moment arms (muscles x coordinates), F the muscle capacities (N), J_p the point
Jacobians of the point actuators (ground axes x coordinates) and tau_ID the generalised forces
inverse dynamics requires.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

#: Stand-in for an infinite bound in the QP (normalised units).
UNBOUNDED = 1e12


@dataclass(frozen=True)
class StaticOptimizationProblem:
    """min x'x  s.t.  A x = b,  lower <= x <= upper  (A sparse)."""

    A: sp.csc_matrix
    b: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    n_muscles: int
    n_reserves: int
    n_point_components: int

    @property
    def n_variables(self) -> int:
        return self.A.shape[1]

    def dense_transpose(self) -> np.ndarray:
        """(n_variables, n_coordinates) C-contiguous dense ``A'`` (one row per variable), read
        straight from A's CSC arrays (the CSR arrays of ``A'``)."""
        a = self.A
        return sp.csr_matrix((a.data, a.indices, a.indptr), shape=a.shape[::-1]).toarray()

    def residual(self, x: np.ndarray) -> np.ndarray:
        return self.A @ x - self.b

    def cost(self, x: np.ndarray) -> float:
        return float(x @ x)


def _columns(
    arms: sp.csr_matrix, capacity_N: np.ndarray, reserve_optimal: np.ndarray, points: np.ndarray
) -> sp.csc_matrix:
    """``[R' diag(F) | diag(tau_opt) | points]`` as CSC, assembled from its parts' arrays: the
    CSR arrays of R are the CSC arrays of R'; a reserve column has one entry; point actuator
    columns are dense."""
    n_c = arms.shape[1]
    n_m, n_r, n_p = arms.shape[0], len(reserve_optimal), points.shape[1]
    per_muscle = np.diff(arms.indptr)
    data = np.concatenate(
        [arms.data * np.repeat(capacity_N, per_muscle), reserve_optimal, points.ravel(order="F")]
    )
    indices = np.concatenate([arms.indices, np.arange(n_r), np.tile(np.arange(n_c), n_p)]).astype(
        np.int32
    )
    indptr = np.concatenate(
        [
            arms.indptr,
            arms.indptr[-1] + 1 + np.arange(n_r),
            arms.indptr[-1] + n_r + n_c * (1 + np.arange(n_p)),
        ]
    ).astype(np.int32)
    return sp.csc_matrix((data, indices, indptr), shape=(n_c, n_m + n_r + n_p))


def build_problem(
    moment_arms: sp.csr_matrix,
    capacity_N: np.ndarray,
    tau_required: np.ndarray,
    reserve_optimal: np.ndarray,
    reserve_bound: float,
    point_jacobians: np.ndarray,
    point_max_force_N: np.ndarray,
    activation_bounds: tuple[np.ndarray, np.ndarray] | None = None,
) -> StaticOptimizationProblem:
    """Assemble the QP (all arrays in ``model.independent_coordinates`` column order).

    Args:
        moment_arms: (n_muscles, n_coordinates) r = -dL/dq.
        capacity_N: (n_muscles,) force at full activation.
        tau_required: (n_coordinates,) inverse-dynamics generalised forces.
        reserve_optimal: (n_coordinates,) optimal torque of each coordinate reserve.
        reserve_bound: bound on |tau_r / tau_opt| (``inf`` for none).
        point_jacobians: (n_points, 3, n_coordinates) point Jacobians in ground axes.
        point_max_force_N: (n_points,) force bound of each point actuator.
        activation_bounds: (lower, upper) per muscle; default [0, 1]. OpenSim's static
            optimisation bounds each muscle by its min/max control (0.01 for Thelen2003).
    """
    n_m, n_c = moment_arms.shape
    n_p = point_jacobians.shape[0]
    jp = point_jacobians.transpose(2, 0, 1).reshape(n_c, 3 * n_p)
    points = jp * np.repeat(point_max_force_N, 3)[None, :]
    A = _columns(moment_arms.tocsr(), capacity_N, np.asarray(reserve_optimal, dtype=float), points)
    bound = UNBOUNDED if not np.isfinite(reserve_bound) else reserve_bound
    a_low, a_high = activation_bounds or (np.zeros(n_m), np.ones(n_m))
    lower = np.concatenate([a_low, np.full(n_c, -bound), -np.ones(3 * n_p)])
    upper = np.concatenate([a_high, np.full(n_c, bound), np.ones(3 * n_p)])
    return StaticOptimizationProblem(
        A, np.asarray(tau_required, dtype=float), lower, upper, n_m, n_c, 3 * n_p
    )
