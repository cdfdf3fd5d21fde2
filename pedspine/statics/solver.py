"""Solve a :class:`StaticOptimizationProblem`: ProxQP (dense with box constraints, or sparse
with the bounds as inequalities), or pedspine's semismooth Newton method on the problem's dual
(:mod:`.dual_newton`, for this problem's structure: identity Hessian, box bounds, a reserve on
every coordinate), each warm-started from the previous solution. When the dual method does not
converge, ProxQP (sparse) solves the problem instead.

Never hangs: iterations are bounded, and a problem ProxQP cannot solve returns its status and
residual instead of raising.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from .dual_newton import MAX_ITER as DUAL_MAX_ITER
from .dual_newton import solve_dual_newton
from .problem import StaticOptimizationProblem

BACKENDS = ("dense", "sparse", "dual", "auto")
#: Up to this many variables "auto" takes ProxQP's dense backend, above it the dual method.
#: Measured here (median of 7 solves of the default pose): 17 variables dense 0.17 ms / sparse
#: 0.29 ms; Gait2354's 77 variables dense 2.0 / sparse 1.8 ms; the cyclist's 635 variables
#: dense 145 / sparse 97 ms; the dual method: see scripts/bench_statics.py.
AUTO_DENSE_MAX_VARIABLES = 50
EPS_ABS = 1e-9
MAX_ITER = 1000


def _import_proxsuite():
    try:
        import proxsuite
    except ImportError as exc:  # pragma: no cover - hard dependency
        raise ImportError("pedspine needs ProxQP: pip install proxsuite") from exc
    return proxsuite


@dataclass(frozen=True)
class QPSolution:
    x: np.ndarray
    status: str  # "solved", "max_iterations", "primal_infeasible", "dual_infeasible", ...
    iterations: int
    solve_time_s: float
    residual_norm: float
    backend: str


def choose_backend(problem: StaticOptimizationProblem, backend: str) -> str:
    if backend not in BACKENDS:
        from ..exceptions import InvalidValueError

        raise InvalidValueError("backend", backend, f"one of {BACKENDS}")
    if backend != "auto":
        return backend
    return "dense" if problem.n_variables <= AUTO_DENSE_MAX_VARIABLES else "dual"


def _status(info) -> str:
    name = str(info.status).rsplit(".", 1)[-1]
    return {
        "PROXQP_SOLVED": "solved",
        "PROXQP_MAX_ITER_REACHED": "max_iterations",
        "PROXQP_PRIMAL_INFEASIBLE": "primal_infeasible",
        "PROXQP_DUAL_INFEASIBLE": "dual_infeasible",
        "PROXQP_SOLVED_CLOSEST_PRIMAL_FEASIBLE": "closest_primal_feasible",
    }.get(name, name)


class QPSolver:
    """Solves a sequence of problems with fixed settings and backend: the dual method (the
    default above 50 variables) warm-starts from the previous solution's active set; ProxQP
    builds its QP object anew for each problem and warm-starts from the previous solution."""

    def __init__(
        self, backend: str = "auto", *, eps_abs: float = EPS_ABS, max_iter: int = MAX_ITER
    ):
        if backend not in BACKENDS:
            from ..exceptions import InvalidValueError

            raise InvalidValueError("backend", backend, f"one of {BACKENDS}")
        self.backend = backend
        self.eps_abs = eps_abs
        self.max_iter = max_iter

    def solve(
        self, problem: StaticOptimizationProblem, warm_start: np.ndarray | None = None
    ) -> QPSolution:
        """Solve ``problem``, warm-started from ``warm_start`` (the previous solution) if given."""
        backend = choose_backend(problem, self.backend)
        if backend == "dual":
            t0 = time.perf_counter()
            try:
                dual = solve_dual_newton(
                    problem, warm_start, max_iter=min(self.max_iter, DUAL_MAX_ITER)
                )
            except np.linalg.LinAlgError:
                dual = None
            if dual is not None and dual.status == "solved":
                return QPSolution(
                    dual.x, "solved", dual.iterations, dual.solve_time_s, dual.residual_norm, "dual"
                )
            fallback = self._solve_proxqp(problem, warm_start, "sparse")
            return QPSolution(
                fallback.x,
                fallback.status,
                fallback.iterations,
                time.perf_counter() - t0,
                fallback.residual_norm,
                "dual, then sparse",
            )
        return self._solve_proxqp(problem, warm_start, backend)

    def _solve_proxqp(
        self, problem: StaticOptimizationProblem, warm_start: np.ndarray | None, backend: str
    ) -> QPSolution:
        proxsuite = _import_proxsuite()
        proxqp = proxsuite.proxqp
        n, m = problem.n_variables, problem.A.shape[0]
        t0 = time.perf_counter()
        if backend == "dense":
            dense = proxqp.dense
            qp = dense.QP(
                n, m, 0, True, dense.HessianType.Diagonal, dense.DenseBackend.PrimalDualLDLT
            )
            self._settings(qp)
            qp.init(
                np.diag(np.full(n, 2.0)),
                np.zeros(n),
                problem.A.toarray(),
                problem.b,
                None,
                None,
                None,
                problem.lower,
                problem.upper,
            )
        else:
            qp = proxqp.sparse.QP(n, m, n)
            self._settings(qp)
            qp.init(
                sp.identity(n, format="csc") * 2.0,
                np.zeros(n),
                problem.A,
                problem.b,
                sp.identity(n, format="csc"),
                problem.lower,
                problem.upper,
            )
        if warm_start is not None and warm_start.shape == (n,):
            qp.settings.initial_guess = proxqp.InitialGuess.WARM_START
            qp.solve(warm_start, None, None)
        else:
            qp.solve()
        elapsed = time.perf_counter() - t0
        x = np.array(qp.results.x)
        return QPSolution(
            x,
            _status(qp.results.info),
            int(qp.results.info.iter),
            elapsed,
            float(np.linalg.norm(problem.residual(x))),
            backend,
        )

    def _settings(self, qp) -> None:
        qp.settings.eps_abs = self.eps_abs
        qp.settings.eps_rel = 0.0
        qp.settings.max_iter = self.max_iter
        qp.settings.verbose = False
