"""The least reserve any activation pattern needs: can the muscles hold a pose at all?

Static optimisation weighs reserves against activations, so a flagged reserve
(:meth:`~pedspine.statics.result.StaticOptimizationResult.check`) may mean that the muscles
cannot hold the pose, or only that holding it with muscles costs more than the reserve. This
module tells the two apart with a linear programme over the static-optimisation problem's own
constraints (the same equilibrium, activation, actuator and support bounds):

    minimise t  subject to  A x = b,  lower <= x <= upper,  |tau_r,k| <= t * limit_k

for every coordinate k with a finite :meth:`reserve_limits` (its ``check()`` threshold). ``t``
is the least share of its threshold the worst reserve must carry whatever the activations:
above 1, no activation pattern passes ``check()`` (no cost function, however it weighs the
reserves, can make it pass); at or below 1 one does, and the flag is the cost's choice.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from .loads import Load
from .result import RESERVE_SHARE_MAX
from .static_optimization import StaticOptimization


@dataclass(frozen=True)
class LeastReserve:
    """The linear programme's answer for one pose.

    Attributes:
        share_of_limit: the least max over the checked coordinates of |reserve| / threshold
            (``nan`` if the programme did not solve).
        limiting_coordinates: the coordinates whose thresholds bind the programme (nonzero dual
            values), most binding first: where the muscles fall short (many reserves reach the
            share in the programme's solution; these are the ones that set it).
        reserves: the programme's reserve per checked coordinate (N·m or N); one solution of
            many, not a prediction.
        status: ``"solved"`` or the LP solver's message.
        max_share: the ``check()`` share the thresholds were computed with.
        residual_norm: ``||A x - b||`` of the programme's solution (N·m, N): its equilibrium.
        qp_share_of_limit: the same share for static optimisation's own solution at the pose
            (never below ``share_of_limit``).
    """

    share_of_limit: float
    limiting_coordinates: tuple[str, ...]
    reserves: dict[str, float]
    status: str
    max_share: float
    residual_norm: float = float("nan")
    qp_share_of_limit: float = float("nan")

    @property
    def muscles_can_hold(self) -> bool:
        """Whether some activation pattern keeps every reserve within its threshold."""
        return self.status == "solved" and self.share_of_limit <= 1.0


def reserve_columns(a: sp.csc_matrix, first: int, n: int) -> tuple[np.ndarray, np.ndarray]:
    """(row, optimal torque) of the reserve columns ``first .. first + n - 1`` (each has one
    entry: its coordinate's row, ``tau_opt``)."""
    rows, scale = np.empty(n, dtype=int), np.empty(n)
    for k in range(n):
        lo, hi = a.indptr[first + k], a.indptr[first + k + 1]
        if hi - lo != 1:
            raise ValueError(f"reserve column {k} has {hi - lo} entries, not 1")
        rows[k], scale[k] = a.indices[lo], a.data[lo]
    return rows, scale


#: a dual value counts as binding above this share of the largest
BINDING_SHARE = 1e-6


def limiting(marginals: np.ndarray, names: list[str]) -> tuple[str, ...]:
    """Coordinates with a binding threshold, most binding first, from the duals of the
    ``+coef e <= t`` and ``-coef e <= t`` rows (in that order, one pair per name)."""
    k = len(names)
    weight = np.abs(marginals[:k]) + np.abs(marginals[k:])
    if not weight.size or weight.max() == 0:
        return ()
    order = np.argsort(-weight, kind="stable")
    return tuple(names[i] for i in order if weight[i] > BINDING_SHARE * weight.max())


def reserve_programme(problem, checked: np.ndarray, coef: np.ndarray) -> dict:
    """The linear programme's arrays (``scipy.optimize.linprog``'s keywords) over the QP
    ``problem``'s constraints and one more variable ``t``: ``|coef_i e_i| <= t`` for each
    checked reserve column ``n_muscles + checked[i]``, minimise ``t``."""
    a = problem.A.tocsc()
    n, k = a.shape[1], len(checked)
    cols = problem.n_muscles + checked
    ub = sp.csc_matrix(
        (
            np.concatenate([coef, -coef, -np.ones(2 * k)]),
            (
                np.r_[np.arange(k), k + np.arange(k), np.arange(2 * k)],
                np.r_[cols, cols, [n] * (2 * k)],
            ),
        ),
        shape=(2 * k, n + 1),
    )
    cost = np.zeros(n + 1)
    cost[-1] = 1.0
    return {
        "c": cost,
        "A_ub": ub,
        "b_ub": np.zeros(2 * k),
        "A_eq": sp.hstack([a, sp.csc_matrix((a.shape[0], 1))]).tocsc(),
        "b_eq": problem.b,
        "bounds": list(zip(np.r_[problem.lower, 0.0], np.r_[problem.upper, np.inf], strict=True)),
    }


def least_reserve(
    so: StaticOptimization,
    q: np.ndarray,
    loads: Sequence[Load] = (),
    *,
    max_share: float = RESERVE_SHARE_MAX,
) -> LeastReserve:
    """The least share of its ``check()`` threshold (``max_share``: as
    :meth:`~pedspine.statics.result.StaticOptimizationResult.reserve_limits`) that the worst
    reserve must carry at pose ``q`` under ``loads`` (module docstring). Static optimisation
    solves the pose too (from a cold start), for its thresholds and its own share."""
    from scipy.optimize import linprog

    result = so.solve(q, loads, warm_start=False)
    problem, *_ = so.build(so.frame(q, joints=so.frame_joints(loads)), loads)
    rows, scale = reserve_columns(problem.A.tocsc(), problem.n_muscles, problem.n_reserves)
    limits = result.reserve_limits(max_share)[rows]
    checked = np.flatnonzero(np.isfinite(limits))
    lp = linprog(
        **reserve_programme(problem, checked, scale[checked] / limits[checked]), method="highs"
    )
    names = [result.coordinate_names[r] for r in rows[checked]]
    qp_share = float(np.max(np.abs(result.reserve_torques[rows[checked]]) / limits[checked]))
    if lp.status != 0:
        return LeastReserve(
            float("nan"), (), {}, str(lp.message), max_share, qp_share_of_limit=qp_share
        )
    x = lp.x[:-1]
    torques = scale[checked] * x[problem.n_muscles + checked]
    return LeastReserve(
        share_of_limit=float(lp.x[-1]),
        limiting_coordinates=limiting(lp.ineqlin.marginals, names),
        reserves={c: float(t) for c, t in zip(names, torques, strict=True)},
        status="solved",
        max_share=max_share,
        residual_norm=float(np.linalg.norm(problem.A @ x - problem.b)),
        qp_share_of_limit=qp_share,
    )
