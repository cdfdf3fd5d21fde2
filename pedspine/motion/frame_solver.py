"""The solver of inverse kinematics: a bounded Levenberg-Marquardt per frame (Gauss-Newton
steps far from the minimum, Newton steps near it), run on many frames at once.

A trial's frames are solved in :data:`CHAINS` chains of consecutive frames, side by side: each
chain's first frame starts from the model's default pose (as OpenSim's first frame), every
other frame from its predecessor's solution moved on at the chain's last velocity (linear
extrapolation over one frame) or, where that start costs far more than the predecessor's
minimum (a jump between frames), from whichever of the two costs less. The chains advance
independently (a chain whose frame has converged takes its next frame while the others still
iterate), so the work of every iteration is vectorised over the chains. Then each chain's
first frame (but the trial's) is solved again from its predecessor, the last frame of the
chain before, as OpenSim's frame-by-frame warm start would: where that lands elsewhere than
the chain's start (another minimum), the chain is solved again from there. So every frame
starts from its predecessor's solution (moved on, or as it is after a jump), as OpenSim's
frames do, and no chain's start from the default pose stands where the predecessor's would
lead elsewhere (the tests compare every frame with OpenSim's and with frame-by-frame solves).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from .marker_kinematics import (
    MarkerKinematics,
    MarkerProblem,
    batch_kinematics,
    marker_jacobians,
    normal_equations,
)

MAX_ITERATIONS = 200
#: a frame's step shorter than this (rad or m) starts Newton's method for it
NEWTON_RADIUS = 0.05
#: chains of consecutive frames solved side by side
CHAINS = 16
#: a frame's extrapolated start that costs more than this times its predecessor's minimum is
#: compared with the predecessor's solution as the start (the lower cost is kept)
FAR_START_COST_RATIO = 4.0
#: ... and more than the cost of every marker off by this (m): near-exact markers (a synthetic
#: trial) make the predecessor's minimum about 0, and a start this close is never far
FAR_START_FLOOR_M = 1e-3
#: a chain's first frame and its warm-started solve agree within this (rad or m), or within
#: 100 times the solve's tolerance if that is more: the same minimum (two solves stopping at a
#: step of 1e-5 agree to about 2e-4; another minimum is tenths away)
SAME_MINIMUM = 1e-3


@dataclass(frozen=True)
class FrameData:
    """What the fit of every frame reads: (n_frames, n_markers, 3) measured positions without
    NaN (missing markers have weight 0), (n_frames, n_markers) weights, (n_frames, n_tasks)
    coordinate-task references."""

    measured_m: np.ndarray
    weights: np.ndarray
    references: np.ndarray

    def rows(self, frames):
        """(measured, weights, references) of some frames."""
        return self.measured_m[frames], self.weights[frames], self.references[frames]


def solve_frames(kin, start, measured, weights, refs, tolerance):
    """Every frame of F on its own from its row of ``start`` (one-frame chains of
    :func:`solve_chains`, solved side by side): (values (F, n), iterations (F,))."""
    data = FrameData(measured, weights, refs)
    chains = [(f, f + 1) for f in range(len(start))]
    values, iterations, _ = solve_chains(kin, data, chains, start, tolerance)
    return values, iterations


def bounded_steps(p: MarkerProblem, x, g, h, curv, newton, lam) -> np.ndarray:
    """(F, n) the damped steps of F frames: ``(H + lam diag(h)) step = -g`` with ``H`` the
    Gauss-Newton half Hessian ``h``, plus the curvature where ``newton`` (the damping scaled by
    Gauss-Newton's diagonal, never negative); a Newton step that does not go downhill (the
    Hessian is not positive definite there) is replaced by the Gauss-Newton step. Coordinates
    at a bound that the gradient pushes outward are held (step 0)."""
    eye = np.eye(x.shape[1])
    damping = (lam[:, None] * (np.einsum("fii->fi", h) + 1e-12))[:, :, None] * eye
    held = ((x <= p.lower) & (g > 0)) | ((x >= p.upper) & (g < 0))
    step = held_solve(h + newton[:, None, None] * curv + damping, g, held)
    uphill = newton & (np.einsum("fi,fi->f", g, step) >= 0)
    if uphill.any():
        step[uphill] = held_solve(h[uphill] + damping[uphill], g[uphill], held[uphill])
    return step


def held_solve(hess, g, held) -> np.ndarray:
    """(F, n) the solutions of ``hess step = -g`` with the ``held`` coordinates' steps 0."""
    if held.any():
        free = (~held).astype(float)
        hess = hess * free[:, :, None] * free[:, None, :] + held[:, :, None] * np.eye(g.shape[1])
        g = g * free
    return np.linalg.solve(hess, -g[..., None])[..., 0]


def residuals(kin: MarkerKinematics, values, measured, weights, refs):
    """Weighted residual vector and its Jacobian for one frame (``measured`` without NaN:
    missing markers have weight 0)."""
    p = kin.problem
    batch = batch_kinematics(kin, values[None])
    pos, jac = batch.positions_m[0], marker_jacobians(kin, batch)[0]
    sw = np.sqrt(np.repeat(weights, 3))
    r_m = sw * (pos - measured).reshape(-1)
    st = np.sqrt(p.task_weights)
    r = np.concatenate([r_m, st * (values[p.task_index] - refs)])
    j_c = np.zeros((len(p.task_index), len(values)))
    j_c[np.arange(len(p.task_index)), p.task_index] = st
    return r, np.vstack([sw[:, None] * jac, j_c])


def solve_frame(kin, start, measured, weights, refs, tolerance, max_iterations=MAX_ITERATIONS):
    """Bounded Levenberg-Marquardt from ``start`` (Gauss-Newton while the cost falls):
    (values, iterations). Coordinates at a bound that the gradient pushes outward are held."""
    p = kin.problem
    x = np.clip(start, p.lower, p.upper)
    r, jac = residuals(kin, x, measured, weights, refs)
    cost = r @ r
    lam = 1e-9
    for it in range(1, max_iterations + 1):
        g = jac.T @ r
        free = ~(((x <= p.lower) & (g > 0)) | ((x >= p.upper) & (g < 0)))
        jf = jac[:, free]
        h = jf.T @ jf
        step = np.zeros_like(x)
        step[free] = np.linalg.solve(h + lam * np.diag(np.diag(h) + 1e-12), -g[free])
        x_new = np.clip(x + step, p.lower, p.upper)
        if np.abs(x_new - x).max() < tolerance:  # the last step, its end not evaluated
            return x_new, it
        r_new, jac_new = residuals(kin, x_new, measured, weights, refs)
        cost_new = r_new @ r_new
        if cost_new <= cost * (1.0 + 1e-12):
            x, r, jac, cost = x_new, r_new, jac_new, cost_new
            lam = max(lam * 0.1, 1e-12)
        else:
            lam *= 10.0
            if lam > 1e10:
                return x, it
    return x, max_iterations


def chain_bounds(n_frames: int, chains: int) -> list[tuple[int, int]]:
    """(first, end) of up to ``chains`` chains of consecutive frames covering the trial, each
    at least :data:`MIN_CHAIN_FRAMES` long (one chain for a short trial)."""
    n = max(1, min(chains, n_frames // MIN_CHAIN_FRAMES))
    edges = np.linspace(0, n_frames, n + 1).round().astype(int)
    return [(int(a), int(b)) for a, b in itertools.pairwise(edges) if b > a]


#: the shortest chain: its start from the default pose costs about as much as 3 frames
MIN_CHAIN_FRAMES = 8


class ChainSolver:
    """The state of :func:`solve_chains`: one slot per chain, holding its current frame."""

    def __init__(self, kin: MarkerKinematics, data: FrameData, tolerance: float, n_slots: int):
        self.kin, self.data, self.tolerance = kin, data, tolerance
        n = kin.n_coordinates
        self.frame = np.zeros(n_slots, dtype=int)
        self.x = np.zeros((n_slots, n))
        self.g = np.zeros((n_slots, n))
        self.h = np.zeros((n_slots, n, n))
        self.curv = np.zeros((n_slots, n, n))
        self.cost = np.zeros(n_slots)
        self.lam = np.zeros(n_slots)
        self.newton = np.zeros(n_slots, dtype=bool)
        self.allowed = np.zeros(n_slots, dtype=bool)
        self.iterations = np.zeros(n_slots, dtype=int)

    def load(self, slots, frames, starts) -> None:
        """Put frames into slots, started at ``starts`` (evaluated by :meth:`evaluate`)."""
        p = self.kin.problem
        self.frame[slots] = frames
        self.x[slots] = np.clip(starts, p.lower, p.upper)
        self.lam[slots] = 1e-9
        self.newton[slots] = False
        self.allowed[slots] = self.kin.has_curvature
        self.iterations[slots] = 0

    def evaluate(self, slots, points, curvature):
        """normal_equations of the slots' frames at ``points``."""
        kin = self.kin
        measured, weights, refs = self.data.rows(self.frame[slots])
        batch = batch_kinematics(kin, points)
        return normal_equations(kin, batch, points, measured, weights, refs, curvature)

    def step(self, slots) -> tuple[np.ndarray, np.ndarray]:
        """One step of every slot: (the new points, which slots' frames end with it)."""
        p = self.kin.problem
        x = self.x[slots]
        step = bounded_steps(
            p, x, self.g[slots], self.h[slots], self.curv[slots], self.newton[slots],
            self.lam[slots],
        )  # fmt: skip
        x_new = np.clip(x + step, p.lower, p.upper)
        self.iterations[slots] += 1
        size = np.abs(x_new - x).max(axis=1)
        # no step lowers the cost, or no convergence: the frame stays at its last accepted
        # point (a frame at the step limit is solved again, solve_trial)
        stuck = (self.lam[slots] > 1e10) | (self.iterations[slots] >= MAX_ITERATIONS)
        x_new[stuck] = x[stuck]
        return x_new, (size < self.tolerance) | stuck

    def near(self, slots, x_new) -> np.ndarray:
        """Which slots' next step is Newton's if their new points are taken."""
        return self.allowed[slots] & (np.abs(x_new - self.x[slots]).max(axis=1) < NEWTON_RADIUS)

    def accept(self, slots, x_new, evaluated, near) -> None:
        """Levenberg-Marquardt's test of the slots' new points and the damping's update."""
        cost_new, g_new, h_new, s_new = evaluated
        better = cost_new <= self.cost[slots] * (1.0 + 1e-12)
        take = slots[better]
        self.x[take], self.g[take], self.h[take], self.cost[take] = (
            x_new[better], g_new[better], h_new[better], cost_new[better],
        )  # fmt: skip
        if s_new is not None:
            self.curv[take] = s_new[better]
        self.lam[take] = np.maximum(self.lam[take] * 0.1, 1e-12)
        worse = slots[~better]
        self.lam[worse[~self.newton[worse]]] *= 10.0  # a failed Newton step: Gauss-Newton
        self.allowed[worse[self.newton[worse]]] = False
        self.newton[worse] = False
        self.newton[take] = near[better]

    def set_start(self, slots, points, evaluated) -> None:
        """The state of freshly loaded slots from their start's evaluation."""
        cost, g, h, _ = evaluated
        self.x[slots] = points
        self.cost[slots], self.g[slots], self.h[slots] = cost, g, h
        self.curv[slots] = 0.0

    def prefer(self, slots, points, evaluated) -> None:
        """Start the slots from ``points`` instead where they cost less than their start."""
        lower = evaluated[0] < self.cost[slots]
        self.set_start(slots[lower], points[lower], split_rows(evaluated, lower))


def split_rows(evaluated, rows):
    """Some rows (index, mask or slice) of :func:`normal_equations`' answer (its curvature
    may be None)."""
    return tuple(None if a is None else a[rows] for a in evaluated)


def solve_chains(kin, data: FrameData, chains, starts, tolerance):
    """Solve the frames of ``chains`` ((first, end) ranges), each chain's first frame from its
    row of ``starts``, each later frame from its predecessor moved on at the chain's velocity
    or, where that start costs more than :data:`FAR_START_COST_RATIO` times the predecessor's
    minimum, from whichever of it and the predecessor's solution costs less:
    (values (n_frames, n), iterations (n_frames,), how many starts were far) with the chains'
    frames filled (NaN and 0 elsewhere). One evaluation of the markers per iteration for every
    chain at once."""
    n_frames = len(data.weights)
    values = np.full((n_frames, kin.n_coordinates), np.nan)
    iterations = np.zeros(n_frames, dtype=int)
    first = np.array([a for a, _ in chains])
    end = np.array([b for _, b in chains])
    solver = ChainSolver(kin, data, tolerance, len(chains))
    slots = np.arange(len(chains))
    solver.load(slots, first, starts)
    solver.set_start(slots, solver.x[slots], solver.evaluate(slots, solver.x[slots], None))
    running = slots
    far_starts = 0
    pending = np.zeros(len(chains), dtype=bool)  # also to be tried from the predecessor
    pending_start = np.zeros_like(solver.x)
    while running.size:
        waiting = running[pending[running]]
        stepping = running[~pending[running]]
        x_new, ends = solver.step(stepping)
        finished, going = stepping[ends], stepping[~ends]
        values[solver.frame[finished]] = x_new[ends]
        iterations[solver.frame[finished]] = solver.iterations[finished]
        refill = finished[solver.frame[finished] + 1 < end[finished]]
        nxt = solver.frame[refill] + 1
        last = values[nxt - 1]
        before = np.where((nxt - 2 >= first[refill])[:, None], values[np.maximum(nxt - 2, 0)], last)
        settled_cost = solver.cost[refill]  # the predecessor's, at its last evaluation
        solver.load(refill, nxt, last + (last - before))
        # one evaluation: the going slots' new points, the refilled slots' starts (the
        # predecessor moved on at the chain's velocity) and the waiting slots' predecessors
        both = np.concatenate([going, refill, waiting])
        if both.size:
            near = solver.near(going, x_new[~ends])
            curvature = np.concatenate([near, np.zeros(len(refill) + len(waiting), dtype=bool)])
            points = np.concatenate([x_new[~ends], solver.x[refill], pending_start[waiting]])
            evaluated = solver.evaluate(both, points, curvature)
            k, r = len(going), len(refill)
            solver.accept(going, x_new[~ends], split_rows(evaluated, slice(0, k)), near)
            started = split_rows(evaluated, slice(k, k + r))
            solver.set_start(refill, solver.x[refill], started)
            solver.prefer(
                waiting, pending_start[waiting], split_rows(evaluated, slice(k + r, None))
            )
            pending[waiting] = False
            # a start that costs much more than the predecessor's minimum (a far jump): the
            # predecessor's solution is tried too, next round
            floor = FAR_START_FLOOR_M**2 * data.weights[solver.frame[refill]].sum(axis=1)
            far = started[0] > FAR_START_COST_RATIO * settled_cost + floor
            far_starts += int(far.sum())
            pending[refill[far]] = True
            pending_start[refill[far]] = last[far]
        running = np.concatenate([going, refill, waiting])
    return values, iterations, far_starts


@dataclass(frozen=True)
class TrialSolution:
    """:func:`solve_trial`'s answer: (n_frames, n) values of the fit's variables, (n_frames,)
    iterations, the chains' (first, end) frames and the chains solved again from a warm
    start because their own start had led elsewhere."""

    values: np.ndarray
    iterations: np.ndarray
    chains: tuple[tuple[int, int], ...]
    restarted: tuple[int, ...]
    far_starts: int = 0  # frames whose extrapolated start was far (the predecessor's tried too)


def solve_trial(kin, data: FrameData, default, tolerance, chains=None, seeds=None):
    """Every frame of a trial (module docstring): a :class:`TrialSolution`. ``chains``: how
    many (default :data:`CHAINS`); ``seeds``: (n_chains, n) the chains' first starts (default:
    all ``default``, the model's default pose)."""
    bounds = chain_bounds(len(data.weights), CHAINS if chains is None else chains)
    starts = np.tile(default, (len(bounds), 1)) if seeds is None else np.asarray(seeds)
    values, iterations, far_starts = solve_chains(kin, data, bounds, starts, tolerance)
    restarted = []
    c = 1
    while c < len(bounds):  # each chain's first frame from its predecessor's solution
        later = bounds[c:]
        frames = np.array([a for a, _ in later])
        warm, _ = solve_frames(kin, values[frames - 1], *data.rows(frames), tolerance)
        off = np.abs(warm - values[frames]).max(axis=1) > max(SAME_MINIMUM, 100 * tolerance)
        if not off.any():
            break
        j = int(np.argmax(off))  # the first chain that started elsewhere: again, warm
        again, it_again, far = solve_chains(kin, data, [later[j]], warm[j][None], tolerance)
        far_starts += far
        a, b = later[j]
        values[a:b], iterations[a:b] = again[a:b], it_again[a:b]
        restarted.append(c + j)
        c += j + 1
    for j in np.flatnonzero(iterations >= MAX_ITERATIONS):  # not converged: from its predecessor
        start = values[j - 1] if j > 0 else default
        values[j], iterations[j] = solve_frame(kin, start, *data.rows(j), tolerance)
    return TrialSolution(values, iterations, tuple(bounds), tuple(restarted), far_starts)
