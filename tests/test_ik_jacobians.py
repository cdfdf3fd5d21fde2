"""The batched marker kinematics of inverse kinematics against central finite differences of
the markers' positions (Model.marker_positions, pedspine's forward kinematics through the
model's markers), the batched Gauss-Newton normal equations (gathered per joint) against the
one-frame residuals and Jacobian, and the residuals' curvature that completes them to Newton's
Hessian against central differences of the gradient, on OpenSim's Gait2354 subject01 and on
adult_male through the spine rhythm (the fit's variables are then the rhythm's drivers).
Then the solver: Newton's and Gauss-Newton's steps reach the same minimum from perturbed
starts."""

from __future__ import annotations

import copy
import dataclasses

import numpy as np
import pytest
from motion_data import IK_SETUP, import_model

from pedspine.motion.coordinates import pin_configuration
from pedspine.motion.frame_solver import (
    CHAINS,
    FrameData,
    chain_bounds,
    residuals,
    solve_frame,
    solve_frames,
    solve_trial,
)
from pedspine.motion.inverse_kinematics import prepare
from pedspine.motion.marker_kinematics import batch_kinematics, marker_jacobians, normal_equations
from pedspine.motion.setup import read_ik_setup

FD_STEP = 1e-6  # rad or m
FD_TOL = 1e-7  # m per rad (central differences: error ~ step^2 * curvature)
SAME_TOL = 1e-10  # two formulations of the same numbers
HESSIAN_FD_TOL = 1e-6  # m^2 per rad^2: central differences of the gradient (step 1e-6)
SAME_MINIMUM_TOL = 1e-6  # rad or m: two solvers' answers to a tolerance of 1e-9
SAME_CONVERGENCE = 5e-4  # rad or m: two orders of solving, each stopping at a step of 1e-5


@pytest.fixture(scope="module")
def gait(tmp_path_factory):
    model = import_model(tmp_path_factory.mktemp("subject01"))
    setup = dataclasses.replace(read_ik_setup(IK_SETUP), time_range_s=(0.5, 0.6))
    return model, prepare(model, setup, None, "clamped", "error")


@pytest.fixture(scope="module")
def adult_trial():
    from motion_data import TRC
    from test_spine_rhythm import ADULT_HELD, adult_with_trial_markers, ik_setup

    from pedspine.motion.scale_tool import loaded_model
    from pedspine.motion.spine_rhythm import spine_rhythm
    from pedspine.motion.trc import read_trc

    model = loaded_model(adult_with_trial_markers())
    walk = read_trc(TRC)
    setup = ik_setup(walk, ADULT_HELD)
    names = {m.name for m in model.sidecar.markers}
    weights = {n: w for n, w in setup.marker_weights.items() if n in names and w > 0}
    setup = dataclasses.replace(setup, marker_weights=weights, time_range_s=(0.5, 0.55))
    trial = prepare(model, setup, walk, "clamped", "skip", spine_rhythm("whole"))
    assert trial.kinematics.problem.expand is not None
    return model, trial


def poses(trial, n: int, seed: int) -> np.ndarray:
    """n seeded values of the fit's variables within their bounds (+-0.4 where unbounded)."""
    p = trial.kinematics.problem
    lo = np.where(np.isfinite(p.lower), p.lower, -0.4)
    hi = np.where(np.isfinite(p.upper), p.upper, 0.4)
    return np.random.default_rng(seed).uniform(lo, hi, size=(n, len(lo)))


def marker_positions(model, trial, variables):
    coords = trial.kinematics.problem.coordinate_values(variables)
    pos = model.marker_positions(pin_configuration(model, coords))
    return np.array([pos[name] for name in trial.markers])


def check_jacobian(model, trial, label: str):
    values = poses(trial, 3, seed=20)
    batch = batch_kinematics(trial.kinematics, values)
    pos, jac = batch.positions_m, marker_jacobians(trial.kinematics, batch)
    for f, x in enumerate(values):
        assert np.allclose(pos[f], marker_positions(model, trial, x), rtol=0, atol=1e-12), label
        fd = np.empty_like(jac[f])
        for i in range(len(x)):
            dx = np.zeros_like(x)
            dx[i] = FD_STEP
            up = marker_positions(model, trial, x + dx)
            down = marker_positions(model, trial, x - dx)
            fd[:, i] = ((up - down) / (2 * FD_STEP)).reshape(-1)
        worst = np.abs(jac[f] - fd).max()
        assert worst < FD_TOL, f"{label}, pose {f}: marker Jacobian off FD by {worst:.2e}"


def test_marker_jacobians_equal_finite_differences(gait):
    check_jacobian(*gait, "subject01")


def test_marker_jacobians_through_the_spine_rhythm(adult_trial):
    check_jacobian(*adult_trial, "adult_male, whole rhythm")


def test_normal_equations_equal_the_residuals_they_come_from(gait):
    _, trial = gait
    kin = trial.kinematics
    values = poses(trial, 4, seed=21)
    n_f = len(values)
    measured = np.nan_to_num(trial.measured_m[:n_f])
    weights = kin.problem.weights * trial.present[:n_f]
    refs = trial.references[:n_f]
    cost, g, h, _ = normal_equations(
        kin, batch_kinematics(kin, values), values, measured, weights, refs
    )
    for f in range(n_f):
        r, jac = residuals(kin, values[f], measured[f], weights[f], refs[f])
        assert abs(cost[f] - r @ r) < SAME_TOL * max(1.0, r @ r), f"subject01 pose {f}: cost"
        assert np.allclose(g[f], jac.T @ r, rtol=0, atol=SAME_TOL), f"subject01 pose {f}: g"
        assert np.allclose(h[f], jac.T @ jac, rtol=0, atol=SAME_TOL), f"subject01 pose {f}: h"


def frame_inputs(trial, frames):
    """(measured without NaN, weights, coordinate-task references) of some frames."""
    kin = trial.kinematics
    measured = np.nan_to_num(trial.measured_m[frames])
    return measured, kin.problem.weights * trial.present[frames], trial.references[frames]


def gradient(kin, x, measured, weights, refs):
    batch = batch_kinematics(kin, x[None])
    return normal_equations(kin, batch, x[None], measured[None], weights[None], refs[None])[1][0]


def check_hessian(trial, label: str):
    kin = trial.kinematics
    assert kin.has_curvature, label
    values = poses(trial, 3, seed=22)
    measured, weights, refs = frame_inputs(trial, np.arange(3) % len(trial.time_s))
    batch = batch_kinematics(kin, values)
    _, _, h, s = normal_equations(
        kin, batch, values, measured, weights, refs, curvature=np.array([True, True, True])
    )
    for f, x in enumerate(values):
        fd = np.empty_like(h[f])
        for i in range(len(x)):
            dx = np.zeros_like(x)
            dx[i] = FD_STEP
            up = gradient(kin, x + dx, measured[f], weights[f], refs[f])
            down = gradient(kin, x - dx, measured[f], weights[f], refs[f])
            fd[:, i] = (up - down) / (2 * FD_STEP)
        worst = np.abs(h[f] + s[f] - fd).max()
        assert worst < HESSIAN_FD_TOL, f"{label}, pose {f}: Newton Hessian off FD by {worst:.2e}"
        gn_only = np.abs(h[f] - fd).max()  # the curvature is there to be found
        assert gn_only > 100 * HESSIAN_FD_TOL, f"{label}, pose {f}: curvature {gn_only:.1e}"


def test_newton_hessian_equals_finite_differences_of_the_gradient(gait):
    check_hessian(gait[1], "subject01")


def test_curvature_only_where_asked(gait):
    """A mixed mask (as the solver passes it): the frames asked get the curvature they get
    alone, the others none; the rest of the normal equations does not change."""
    _, trial = gait
    kin = trial.kinematics
    values = poses(trial, 3, seed=25)
    inputs = frame_inputs(trial, np.arange(3) % len(trial.time_s))
    batch = batch_kinematics(kin, values)
    every = normal_equations(kin, batch, values, *inputs, curvature=np.array([True] * 3))
    mixed = normal_equations(kin, batch, values, *inputs, curvature=np.array([True, False, True]))
    for a, b in zip(every[:3], mixed[:3], strict=True):
        assert np.array_equal(a, b), "cost, g or h changed with the mask"
    assert np.array_equal(mixed[3][[0, 2]], every[3][[0, 2]]), "subject01: curvature rows 0, 2"
    assert not mixed[3][1].any() and np.abs(every[3][1]).max() > 0, "subject01: row 1"


def test_newton_hessian_through_the_spine_rhythm(adult_trial):
    check_hessian(adult_trial[1], "adult_male, whole rhythm")


def test_newton_and_gauss_newton_reach_the_same_minimum(gait):
    """Three frames of the walk solved tightly, then again from that minimum perturbed by up
    to 0.1 rad (m): with Newton's steps near the minimum (the default) and with
    Gauss-Newton's alone; both return to it, Newton in fewer iterations."""
    _, trial = gait
    kin = trial.kinematics
    p = kin.problem
    frames = np.array([0, 3, 6])
    measured, weights, refs = frame_inputs(trial, frames)
    start = np.clip(np.zeros((3, len(p.lower))), p.lower, p.upper)
    minimum, _ = solve_frames(kin, start, measured, weights, refs, 1e-11)
    rng = np.random.default_rng(24)
    start = np.clip(minimum + rng.uniform(-0.1, 0.1, minimum.shape), p.lower, p.upper)
    newton, it_newton = solve_frames(kin, start, measured, weights, refs, 1e-9)
    kin_gn = copy.copy(kin)
    kin_gn.has_curvature = False
    gauss, it_gauss = solve_frames(kin_gn, start, measured, weights, refs, 1e-9)
    for label, x in (("Newton", newton), ("Gauss-Newton", gauss)):
        worst = np.abs(x - minimum).max()
        assert worst < SAME_MINIMUM_TOL, f"subject01 frames {frames}: {label} off by {worst:.1e}"
    assert it_newton.sum() < it_gauss.sum(), f"iterations: Newton {it_newton}, GN {it_gauss}"


@pytest.fixture(scope="module")
def walk_frames(tmp_path_factory):
    """subject01's walk 0.4-1.6 s (73 frames) as the frame solver reads it, and the start."""
    model = import_model(tmp_path_factory.mktemp("subject01_walk"))
    setup = dataclasses.replace(read_ik_setup(IK_SETUP), time_range_s=(0.4, 1.6))
    trial = prepare(model, setup, None, "clamped", "error")
    p = trial.kinematics.problem
    data = FrameData(np.nan_to_num(trial.measured_m), p.weights * trial.present, trial.references)
    default = np.array([model.coordinate(c).default_si for c in model.independent_coordinates])
    return trial.kinematics, data, default, model.independent_coordinates


def frame_by_frame(kin, data: FrameData, default) -> np.ndarray:
    """Every frame solved from its predecessor's solution (the first from ``default``), one
    after the other with solve_frame: OpenSim's warm start."""
    out, x = [], default
    for k in range(len(data.weights)):
        x, _ = solve_frame(kin, x, *data.rows(k), 1e-5)
        out.append(x)
    return np.array(out)


def test_chains_reach_the_frame_by_frame_warm_starts(walk_frames):
    """The walk's 73 frames solved in chains side by side (9 here: at least 8 frames each)
    equal every frame solved from its predecessor's solution, one after the other (OpenSim's
    warm start), to the solver's convergence."""
    kin, data, default, _ = walk_frames
    chained = solve_trial(kin, data, default, 1e-5)
    assert len(chained.chains) > 1, chained.chains
    worst = np.abs(chained.values - frame_by_frame(kin, data, default)).max()
    assert worst < SAME_CONVERGENCE, f"subject01 walk: chains vs frame by frame {worst:.1e}"
    assert chained.restarted == (), f"chains started elsewhere: {chained.restarted}"


def test_a_chain_started_elsewhere_is_solved_again_from_its_predecessor(walk_frames):
    """Chains whose own start (here the default pose turned 180 deg about the vertical and
    shifted 1 m) leads elsewhere are solved again from a warm start: the answer is one
    chain's."""
    kin, data, default, names = walk_frames
    p = kin.problem
    bad = default.copy()
    for name, value in (("pelvis_rotation", np.pi), ("pelvis_tx", 1.0), ("pelvis_tz", 1.0)):
        bad[names.index(name)] = value  # rad, m
    n_chains = len(chain_bounds(len(data.weights), CHAINS))
    seeds = np.tile(np.clip(bad, p.lower, p.upper), (n_chains, 1))
    seeds[0] = default
    solution = solve_trial(kin, data, default, 1e-5, seeds=seeds)
    single = solve_trial(kin, data, default, 1e-5, chains=1)
    assert solution.restarted, "no chain was started elsewhere: the test tests nothing"
    worst = np.abs(solution.values - single.values).max()
    assert worst < SAME_CONVERGENCE, f"subject01 walk, bad seeds: vs one chain {worst:.1e}"


def test_frames_far_apart_follow_their_predecessors(walk_frames):
    """Every 24th frame of the walk (0.4 s apart): the chains' far-start rule keeps each frame
    at the minimum that a start from its predecessor's solution reaches (OpenSim's warm
    start, solved here frame by frame). Without the rule the extrapolated start of frame 48
    leads to a minimum 4 pi away (tried)."""
    kin, data, default, _ = walk_frames
    rows = np.arange(0, len(data.weights), 24)
    sparse = FrameData(*data.rows(rows))
    chained = solve_trial(kin, sparse, default, 1e-5)
    assert chained.far_starts > 0, "no start was far: the rule was not exercised"
    worst = np.abs(chained.values - frame_by_frame(kin, sparse, default)).max(axis=1)
    k = int(np.argmax(worst))
    assert worst[k] < SAME_CONVERGENCE, f"subject01 walk frame {rows[k]}: {worst[k]:.1e} off"
