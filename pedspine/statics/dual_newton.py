"""A semismooth Newton method on the dual of the static-optimisation QP.

The QP ``min x'x  s.t.  A x = b,  l <= x <= u`` has an identity Hessian and only box
inequalities, so its Lagrangian is minimised over the box in closed form,
``x(lam) = clip(A' lam / 2, l, u)``, and the dual

    theta(lam) = x(lam)' x(lam) - lam' (A x(lam) - b)

is a concave, piecewise-quadratic function of the ``m`` multipliers alone (m = number of
coordinates, about 115 on the cyclist model, against 640 primal variables). Its gradient is
``b - A x(lam)`` and its generalised Hessian ``-A_F A_F' / 2`` over the free variables F (those
strictly inside their bounds). Every coordinate has a reserve with no bound, so the Hessian is
negative definite and Newton's step is always defined; the step length maximises the dual
along it exactly (it is piecewise quadratic: :func:`exact_step`).

``x(lam)`` satisfies the bounds and stationarity exactly for any ``lam``, so the primal residual
``|A x - b|`` is the whole KKT error: the method stops when it is below the tolerance, then
refines x on the free variables (the multipliers' rounding would otherwise floor the residual
near 1e-9 of ``|b|``). A warm start begins from a previous solution's active set.
It is pedspine's fast path for this one structure; ProxQP (:mod:`.solver`) solves the general
case and is the fallback when this method does not converge (status ``max_iterations`` or
``stalled``, or a Hessian that is not definite when bounded reserves reach their bounds).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from .problem import StaticOptimizationProblem

#: stop when |A x - b|_inf <= EPS_REL * (1 + |b|_inf)
EPS_REL = 1e-8
MAX_ITER = 50
REFINE_STEPS = 3
MIN_STEP = 1e-10
#: rebuild A_F A_F' from scratch when more columns than this share change between iterations
REBUILD_SHARE = 0.5


def exact_step(
    y0: np.ndarray, v: np.ndarray, lo: np.ndarray, hi: np.ndarray, target: float
) -> float:
    """The step t > 0 that maximises the dual along a direction: the root of
    ``g(t) = sum_j 2 v_j clip(y0_j + t v_j, lo_j, hi_j) = target``.

    ``g`` is continuous, piecewise linear and nondecreasing (slope ``2 sum v_j^2`` over the
    variables free at t), so the root is found by walking the sorted breakpoints.
    """
    # the full step first: if no variable changes status on the way, g is linear up to t = 1
    # and the Newton step is exact
    free0 = (y0 > lo) & (y0 < hi)
    y1 = y0 + v
    free1 = (y1 > lo) & (y1 < hi)
    if np.array_equal(free0, free1) and np.array_equal(y0 <= lo, y1 <= lo):
        g0 = 2.0 * v @ np.clip(y0, lo, hi)
        slope = 2.0 * (v[free0] @ v[free0])
        t = (target - g0) / slope if slope > 0 else np.inf
        if t <= 1.0:
            return float(t)
    moving = v != 0
    y0, v, lo, hi = y0[moving], v[moving], lo[moving], hi[moving]
    t_lo, t_hi = (lo - y0) / v, (hi - y0) / v
    t_in, t_out = np.minimum(t_lo, t_hi), np.maximum(t_lo, t_hi)  # free for t_in < t < t_out
    w = 2.0 * v * v
    g = 2.0 * v @ np.clip(y0, lo, hi)
    slope = w[(t_in <= 0) & (t_out > 0)].sum()
    times = np.concatenate([t_in[t_in > 0], t_out[t_out > 0]])
    deltas = np.concatenate([w[t_in > 0], -w[t_out > 0]])
    order = np.argsort(times, kind="stable")
    times, deltas = times[order], deltas[order]
    # g and slope just after each breakpoint
    slopes = slope + np.cumsum(deltas)
    seg_slopes = np.concatenate([[slope], slopes[:-1]])
    g_at = g + np.cumsum(seg_slopes * np.diff(times, prepend=0.0))
    k = int(np.searchsorted(g_at, target))  # first breakpoint where g reaches the target
    if k == len(times):
        t0, g0, s0 = (times[-1], g_at[-1], slopes[-1]) if len(times) else (0.0, g, slope)
    else:
        t0 = times[k - 1] if k > 0 else 0.0
        g0 = g_at[k - 1] if k > 0 else g
        s0 = seg_slopes[k]
    return float(t0 + (target - g0) / s0) if s0 > 0 else float(t0)


def _refine(a, at, b, x, r, free, m_free, lo, hi):
    """Iterative refinement on the free variables with the active set fixed: x_F += A_F' d / 2
    with (A_F A_F' / 2) d = r. Newton's iterates are x(lam) recomputed from multipliers whose
    rounding floors the residual near 1e-9 of |b|; refining x itself removes that floor."""
    factor = sla.cho_factor(m_free, check_finite=False)
    for _ in range(REFINE_STEPS):
        x_new = x.copy()
        x_new[free] = np.clip(
            x[free] + 0.5 * (at[free] @ sla.cho_solve(factor, r, check_finite=False)),
            lo[free],
            hi[free],
        )
        r_new = b - a @ x_new
        if np.abs(r_new).max() >= np.abs(r).max():
            break
        x, r = x_new, r_new
    return x, r


@dataclass(frozen=True)
class DualNewtonSolution:
    x: np.ndarray
    multipliers: np.ndarray
    status: str  # "solved" | "max_iterations" | "stalled"
    iterations: int
    solve_time_s: float
    residual_norm: float


def _start(a, at, b, lo, hi, warm_start: np.ndarray | None) -> np.ndarray:
    """Starting multipliers: Newton's step from the active set of ``warm_start`` (a previous
    frame's solution: its free variables free, the others at their bounds), or, without one,
    the multipliers of the problem without bounds."""
    if warm_start is not None and warm_start.shape == lo.shape:
        free = (warm_start > lo) & (warm_start < hi)
        fixed = np.where(free, 0.0, np.clip(warm_start, lo, hi))
        try:
            m = sla.cho_factor(0.5 * (a[:, free] @ at[free]), check_finite=False)
            return sla.cho_solve(m, b - a @ fixed, check_finite=False)
        except np.linalg.LinAlgError:
            pass
    return sla.cho_solve(sla.cho_factor(0.5 * (a @ at), check_finite=False), b)


def solve_dual_newton(
    problem: StaticOptimizationProblem,
    warm_start: np.ndarray | None = None,
    *,
    eps_rel: float = EPS_REL,
    max_iter: int = MAX_ITER,
) -> DualNewtonSolution:
    """Solve ``problem``, warm-started from the active set of a previous solution if given
    (along a sequence of frames this takes a few iterations where the previous frame's
    multipliers would take tens)."""
    t0 = time.perf_counter()
    a = problem.A.toarray()
    at = a.T
    b, lo, hi = problem.b, problem.lower, problem.upper
    tol = eps_rel * (1.0 + np.abs(b).max(initial=0.0))

    lam = _start(a, at, b, lo, hi, warm_start)
    y = 0.5 * (at @ lam)  # the unclipped minimiser of the Lagrangian
    x = np.clip(y, lo, hi)
    r = b - a @ x
    free = (x > lo) & (x < hi)
    m_free = 0.5 * (a[:, free] @ at[free])
    status, it = "max_iterations", 0
    for it in range(max_iter + 1):
        if np.abs(r).max() <= tol:
            status = "solved"
            x, r = _refine(a, at, b, x, r, free, m_free, lo, hi)
            break
        if it == max_iter:
            break
        try:
            factor = sla.cho_factor(m_free, check_finite=False)
        except np.linalg.LinAlgError:  # rounding of the rank updates: rebuild, then give up
            m_free = 0.5 * (a[:, free] @ at[free])
            factor = sla.cho_factor(m_free, check_finite=False)
        step = sla.cho_solve(factor, r, check_finite=False)
        v = 0.5 * (at @ step)
        t = exact_step(y, v, lo, hi, step @ b)
        if not t > MIN_STEP:
            status = "stalled"
            break
        lam = lam + t * step
        y = y + t * v
        x = np.clip(y, lo, hi)
        r = b - a @ x
        free_new = (x > lo) & (x < hi)
        changed = free_new != free
        n_changed = int(changed.sum())
        if n_changed > REBUILD_SHARE * free_new.sum():
            m_free = 0.5 * (a[:, free_new] @ at[free_new])
        elif n_changed:
            sign = np.where(free_new[changed], 0.5, -0.5)
            cols = a[:, changed]
            m_free = m_free + (cols * sign) @ cols.T
        free = free_new
    return DualNewtonSolution(
        x,
        lam,
        status,
        it,
        time.perf_counter() - t0,
        float(np.linalg.norm(r)),
    )
