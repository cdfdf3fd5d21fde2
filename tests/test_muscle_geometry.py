"""Moment arms r = -dL/dq: finite differences, the skeleton's sparsity, and OpenSim.

Finite differences difference path lengths only (no Jacobians); those lengths are checked at
every pose against the simple per-muscle implementation of ``pedspine.muscles.paths``. Muscles
with wraps (the cyclist's 66) are left out here: OpenSim's moment arm, which pedspine follows, is
not the derivative of its length where its tangent points are approximate (docs/wrapping.md);
tests/test_wrapped_geometry.py checks them against OpenSim and the single-muscle wrapping code.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from conftest import requires_opensim, slow_except

from pedspine.frame import Frame
from pedspine.model import Model
from pedspine.muscles.geometry import MuscleGeometry
from pedspine.muscles.paths import path_lengths_m

FD_STEP = 1e-5  # rad or m; central differences
MOMENT_ARM_TOL_M = 1e-6
N_POSES = 3


#: Translational coordinates with wider ranges than this (the cyclist's sternum: +-9999 m)
#: are sampled within PLAUSIBLE_SPAN_M of their default instead.
WIDE_RANGE_M = 10.0
PLAUSIBLE_SPAN_M = 0.05


def random_values(model: Model, rng) -> dict[str, float]:
    values = {}
    for c in model.independent_coordinates:
        spec = model.coordinates[c]
        lo, hi = spec.range_si
        if spec.motion == "translational" and hi - lo > WIDE_RANGE_M:
            lo, hi = spec.default_si - PLAUSIBLE_SPAN_M, spec.default_si + PLAUSIBLE_SPAN_M
        values[c] = float(rng.uniform(lo + 2 * FD_STEP, hi - 2 * FD_STEP))
    return values


@pytest.fixture(scope="module")
def synthetic_model(tmp_path_factory):
    from synthetic_osim import synthetic_osim_text

    from pedspine.osim import import_osim

    out = tmp_path_factory.mktemp("synthetic")
    (out / "synthetic.osim").write_text(synthetic_osim_text())
    return Model.load(import_osim(out / "synthetic.osim", out).sidecar_path)


def load(name, synthetic_model):
    return synthetic_model if name == "synthetic" else Model.shipped(name)


@pytest.mark.parametrize(
    "name",
    slow_except(
        ["gait2354_simbody", "cyclistFullBodyMuscle", "synthetic"],
        ["gait2354_simbody", "synthetic"],
    ),
)
def test_moment_arms_match_finite_differences(name, synthetic_model):
    """The straight-line muscles' moment arms equal central differences of their lengths (the
    wrapping muscles' are checked in test_wrapped_geometry.py: here their wraps are ignored,
    which leaves the straight muscles' numbers as they are and saves their cost)."""
    model = load(name, synthetic_model)
    geometry = MuscleGeometry(model, wrapping=False)
    names = [m.name for m in model.sidecar.muscles]
    straight = np.array([not m.wraps for m in model.sidecar.muscles])
    rng = np.random.default_rng(11)
    # one Pinocchio Data for every frame, as the solvers keep theirs (a new Data costs about
    # 50 ms on the cyclist model with Pinocchio 4.1; each Frame recomputes all it reads)
    data = model.pin_model.createData()

    def lengths_m(values):
        frame = Frame(model, model.configuration(values), data=data)
        return geometry.at(frame, with_moment_arms=False).lengths_m

    for k in range(N_POSES):
        values = random_values(model, rng)
        state = geometry.at(model.configuration(values))
        lengths = path_lengths_m(model, model.configuration(values))
        per_muscle = np.array([lengths[n] for n in names])
        assert np.allclose(
            state.lengths_m[straight], per_muscle[straight], rtol=1e-12, atol=1e-12
        ), f"{name} pose {k}: batched and per-muscle lengths differ"
        arms = state.moment_arms.toarray()
        for j, c in enumerate(geometry.coordinates):
            plus, minus = dict(values), dict(values)
            plus[c] += FD_STEP
            minus[c] -= FD_STEP
            # batched lengths (checked against the per-muscle ones above), not its Jacobians
            fd = -(lengths_m(plus) - lengths_m(minus)) / (2 * FD_STEP)
            err = np.where(straight, np.abs(fd - arms[:, j]), 0.0)
            worst = int(np.argmax(err))
            assert err[worst] < MOMENT_ARM_TOL_M, (
                f"{name} pose {k}: moment arm of {names[worst]} about {c}: {arms[worst, j]:.9f} "
                f"vs finite differences {fd[worst]:.9f}"
            )


def test_pattern_follows_the_skeleton():
    """Entries only between a muscle's bodies: a hip muscle has none on the spine or the other
    leg, and outside the pattern the lengths do not change."""
    model = Model.shipped("cyclistFullBodyMuscle")
    geometry = MuscleGeometry(model)
    arms = geometry.at(model.configuration()).moment_arms
    cols = {c: i for i, c in enumerate(geometry.coordinates)}
    rows = {m.name: i for i, m in enumerate(model.sidecar.muscles)}
    glmed = set(arms[rows["glmed1_r"]].indices)
    assert cols["hip_flexion_r"] in glmed and cols["hip_adduction_r"] in glmed
    assert not glmed & {
        cols["L4_L5_FE"],
        cols["hip_flexion_l"],
        cols["pelvis_tx"],
        cols["pelvis_tilt"],
    }, "a right hip muscle has spine, left-leg or pelvis entries"
    density = arms.nnz / (arms.shape[0] * arms.shape[1])
    assert density < 0.2, f"pattern is {density:.0%} full"
    # outside the pattern, perturbing a coordinate leaves the muscle length unchanged
    rng = np.random.default_rng(3)
    values = random_values(model, rng)
    base = path_lengths_m(model, model.configuration(values))
    dense_pattern = arms.toarray() != 0
    for c in ("L3_L4_FE", "knee_angle_l", "pelvis_list"):
        moved = dict(values)
        moved[c] += 0.05
        after = path_lengths_m(model, model.configuration(moved))
        for m, i in rows.items():
            if not dense_pattern[i, cols[c]]:
                assert abs(after[m] - base[m]) < 1e-12, f"{m} changes with {c} off the pattern"


@requires_opensim
@pytest.mark.opensim
@pytest.mark.parametrize("linearised", [False, True], ids=["source", "linearised"])
def test_gait2354_moment_arms_match_opensim(linearised, tmp_path):
    """OpenSim's computeMomentArm on Gait2354 (no muscle wraps). On the linearised model
    (approximated knee functions replaced by the importer's lines) every moment arm agrees
    within 1e-6 m; on the source model the muscles crossing an approximated knee agree within
    the bound that follows from the report (first order in its position and slope errors)."""
    from conftest import source_model
    from test_osim_vs_opensim import linearise

    from pedspine.osim import import_osim
    from pedspine.osim.peer import OpenSimPeer

    osim_path = source_model("gait2354_simbody")
    result = import_osim(osim_path, tmp_path)
    report = json.loads(result.report_path.read_text())
    model = Model.load(result.sidecar_path)
    peer_path = osim_path
    if linearised:
        peer_path = tmp_path / "linearised.osim"
        linearise(osim_path, report, peer_path)
    peer = OpenSimPeer(peer_path)
    geometry = MuscleGeometry(model)
    assert not [a for a in report["approximations"] if a["kind"] == "rotation"]
    approx = {}
    for j in report["approximated_joints"]:
        slopes = [
            a["max_derivative_error"] for a in report["approximations"] if a["joint"] == j["joint"]
        ]
        approx[j["child_body"]] = (
            j["coordinates"],
            j["max_position_error_m"],
            float(np.linalg.norm(slopes)),
        )
    rng = np.random.default_rng(17)
    failures = []
    for k in range(N_POSES):
        values = random_values(model, rng)
        q = model.configuration(values)
        state = geometry.at(q)
        arms = state.moment_arms.toarray()
        peer.set_pose(model.coordinate_values(q))
        muscles = peer.model.getMuscles()
        for i, m in enumerate(model.sidecar.muscles):
            om = muscles.get(m.name)
            for j, c in enumerate(geometry.coordinates):
                theirs = om.computeMomentArm(peer.state, peer.coordinates[c])
                tol = MOMENT_ARM_TOL_M
                if not linearised:
                    tol += _crossing_bound(model, geometry, state, i, j, c, approx)
                if abs(arms[i, j] - theirs) > tol:
                    failures.append(
                        f"pose {k} {m.name}/{c}: {arms[i, j]:.6f} vs OpenSim "
                        f"{theirs:.6f} (allowed {tol:.2g})"
                    )
    assert not failures, "; ".join(failures[:5])


#: Upper bound on a path point's distance from any joint axis of Gait2354 (m): it bounds the
#: rate |d'| at which a segment vector turns with a rotational coordinate.
MAX_LEVER_M = 2.0


def _crossing_bound(model, geometry, state, i, j, c, approx) -> float:
    """First-order bound on the moment-arm error of muscle i about coordinate c from the
    approximated joints its path crosses. A crossing segment d (one end above the joint, one
    below) is off by at most e_pos, its direction by 2 e_pos / |d|, its rate of change by the
    slope error (on the joint's own coordinate) + e_pos; so the moment arm is off by at most
    slope error + e_pos + 2 e_pos |d'| / |d| per crossing segment, |d'| <= MAX_LEVER_M."""
    pm = model.pin_model
    pts = [
        k
        for k in range(len(state.active))
        if geometry.point_muscle_index[k] == i and state.active[k]
    ]
    supports = [
        list(
            pm.supports[
                pm.frames[
                    model.body_frame_id(geometry.bodies[geometry.point_body_index[k]])
                ].parentJoint
            ]
        )
        for k in pts
    ]
    bound = 0.0
    for child, (coords, e_pos, e_slope) in approx.items():
        joint = pm.frames[model.body_frame_id(child)].parentJoint
        for a in range(len(pts) - 1):
            if (joint in supports[a]) == (joint in supports[a + 1]):
                continue
            d = np.linalg.norm(
                state.points_in_ground_m[pts[a + 1]] - state.points_in_ground_m[pts[a]]
            )
            lever = 0.0 if model.coordinates[c].motion == "translational" else MAX_LEVER_M
            bound += (e_slope if c in coords else 0.0) + e_pos + 2 * e_pos * lever / d
    return bound


@requires_opensim
@pytest.mark.opensim
def test_tangent_import_is_exact_at_the_default_knee_angle(tmp_path):
    """With approximation="tangent", positions and moment arms are exact wherever the knees
    are at their default angle, even on the source model (no linearisation)."""
    from conftest import source_model

    from pedspine.osim import import_osim
    from pedspine.osim.peer import OpenSimPeer

    osim_path = source_model("gait2354_simbody")
    model = Model.load(import_osim(osim_path, tmp_path, approximation="tangent").sidecar_path)
    peer = OpenSimPeer(osim_path)
    geometry = MuscleGeometry(model)
    rng = np.random.default_rng(23)
    for k in range(N_POSES):
        values = random_values(model, rng)
        values["knee_angle_r"] = model.coordinates["knee_angle_r"].default_si
        values["knee_angle_l"] = model.coordinates["knee_angle_l"].default_si
        q = model.configuration(values)
        arms = geometry.at(q).moment_arms.toarray()
        peer.set_pose(model.coordinate_values(q))
        muscles = peer.model.getMuscles()
        for i, m in enumerate(model.sidecar.muscles):
            for j, c in enumerate(geometry.coordinates):
                theirs = muscles.get(m.name).computeMomentArm(peer.state, peer.coordinates[c])
                assert abs(arms[i, j] - theirs) < MOMENT_ARM_TOL_M, (
                    f"gait2354 (tangent) pose {k}: {m.name}/{c}: {arms[i, j]} vs {theirs}"
                )


def test_segment_lengths_are_numpys_norm_bit_for_bit():
    """Path lengths feed the shipped builds' bytes: the fast lengths must equal
    ``np.linalg.norm(d, axis=1)`` exactly, on seeded vectors over many magnitudes."""
    from pedspine.muscles.geometry import segment_lengths

    rng = np.random.default_rng(11)
    for scale in (1e-9, 1e-3, 1.0, 1e3, 1e100):
        d = rng.normal(size=(500, 3)) * scale
        assert np.array_equal(segment_lengths(d), np.linalg.norm(d, axis=1)), scale
