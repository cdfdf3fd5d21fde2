"""The batched muscle geometry with wrapping (``MuscleGeometry``), against the single-muscle
wrapping code and against OpenSim 4.6.

On the small single-wrap models of tests/wrap_cases.py (every surface kind in every quadrant,
and the special cases: inactive surfaces, ranges, several wraps) at their 20 seeded poses, the
batched lengths and moment arms equal those of ``muscle_wrapped_path`` / ``muscle_moment_arms``
(to rounding) and OpenSim's ``GeometryPath.getLength`` / ``Muscle.computeMomentArm`` (1e-6 m,
1e-5 m); (slow) on every muscle of the cyclist model, the single-muscle code at its 20 poses
and OpenSim at 1 of them.
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import requires_opensim
from wrap_cases import KINDS, load_case, random_poses

from pedspine.frame import Frame
from pedspine.muscles.geometry import MuscleGeometry
from pedspine.muscles.wrapping.muscle import muscle_moment_arms, muscle_wrapped_path

#: batched and single-muscle code: the same path, moment arms summed in another grouping (about
#: the ground origin, points up to 2 m from it: 3e-12 m seen on the cyclist)
SAME_CODE_TOL_M = 1e-10
LENGTH_TOL_M = 1e-6
ARM_TOL_M = 1e-5  # m per rad


def _against_single_muscle(model, frame, state) -> list[str]:
    """Differences of the batched state from the single-muscle wrapping code."""
    arms = state.moment_arms.toarray()
    out = []
    for i, m in enumerate(model.sidecar.muscles):
        if not m.wraps:
            continue
        path = muscle_wrapped_path(frame, m)
        single = muscle_moment_arms(frame, m, path)
        dl = abs(path.length_m - state.lengths_m[i])
        da = float(np.max(np.abs(single - arms[i])))
        if dl > SAME_CODE_TOL_M or da > SAME_CODE_TOL_M:
            out.append(f"{model.name} {m.name}: length off by {dl:.3g} m, moment arm by {da:.3g} m")
    return out


def _against_opensim(model, peer, state, muscles, coordinates) -> list[str]:
    """Differences of the batched lengths and moment arms (the given coordinates, per muscle
    index) from OpenSim's at the peer's current pose."""
    arms = state.moment_arms.toarray()
    theirs = peer.model.getMuscles()
    out = []
    for i in muscles:
        name = model.sidecar.muscles[i].name
        om = theirs.get(name)
        dl = abs(state.lengths_m[i] - om.getLength(peer.state))
        if dl > LENGTH_TOL_M:
            out.append(f"{model.name} {name}: length off by {dl:.3g} m")
        for j in coordinates(i):
            c = model.independent_coordinates[j]
            r = om.computeMomentArm(peer.state, peer.coordinates[c])
            if abs(r - arms[i, j]) > ARM_TOL_M:
                out.append(f"{model.name} {name} {c}: moment arm {arms[i, j]} vs OpenSim {r}")
    return out


@pytest.mark.parametrize("name", (*KINDS, "special"))
def test_batched_geometry_equals_single_muscle_wrapping(name):
    case = load_case(name)
    model = case.model
    geometry = MuscleGeometry(model)
    assert sum(bool(m.wraps) for m in model.sidecar.muscles) == len(case.muscles)
    failures, wrapped = [], 0
    for k, pose in enumerate(random_poses()):
        frame = Frame(model, model.configuration(pose))
        state = geometry.at(frame)
        wrapped += sum(any(w is not None for w in p.wraps) for p in state.wrapped_paths.values())
        failures += [f"pose {k}: {f}" for f in _against_single_muscle(model, frame, state)]
    assert wrapped > 100, f"{name}: only {wrapped} wrapped muscle-poses"
    assert not failures, f"{len(failures)} differences: " + "; ".join(failures[:5])


@requires_opensim
@pytest.mark.opensim
@pytest.mark.parametrize("name", (*KINDS, "special"))
def test_batched_geometry_matches_opensim(name):
    case = load_case(name)
    model, peer = case.model, case.peer
    geometry = MuscleGeometry(model)
    every = range(len(model.independent_coordinates))
    failures = []
    for k, pose in enumerate(random_poses()):
        q = model.configuration(pose)
        state = geometry.at(Frame(model, q))
        peer.set_pose(model.coordinate_values(q))
        muscles = range(len(model.sidecar.muscles))
        failures += [
            f"pose {k}: {f}" for f in _against_opensim(model, peer, state, muscles, lambda i: every)
        ]
    assert not failures, f"{len(failures)} differences: " + "; ".join(failures[:5])


#: of the cyclist's 20 seeded poses, those at which every muscle's moment arms are asked of
#: OpenSim (``computeMomentArm`` on 520 muscles' patterns takes about 10 s a pose); the wrapping
#: muscles are compared with OpenSim at all 20 by test_wrapping_vs_opensim.py's cyclist test,
#: through the single-muscle code this test equates with the batched one at all 20
CYCLIST_OPENSIM_POSES = (0,)


@requires_opensim
@pytest.mark.opensim
@pytest.mark.slow
def test_cyclist_batched_geometry_matches_opensim_and_single_muscle_code():
    """Every muscle of the cyclist model (520, 66 of them wrapping), linearised knee: at its 20
    seeded poses the batched geometry equals the single-muscle wrapping code on the wrapping
    muscles; at 1 of them (:data:`CYCLIST_OPENSIM_POSES`) OpenSim's lengths and moment arms
    (every coordinate of the skeleton's pattern) on all muscles."""
    from test_osim_vs_opensim import pose_both, setup
    from test_osim_vs_opensim import random_poses as model_poses

    model, peer, _ = setup("cyclistFullBodyMuscle", True)
    geometry = MuscleGeometry(model)
    pattern = geometry.moment_arm_pattern.tolil().rows
    failures = []
    for k, pose in enumerate(model_poses(model)):
        q, _, _ = pose_both(model, peer, pose)
        frame = Frame(model, q)
        state = geometry.at(frame)
        found = _against_single_muscle(model, frame, state)
        if k in CYCLIST_OPENSIM_POSES:
            found += _against_opensim(
                model, peer, state, range(geometry.n_muscles), lambda i: pattern[i]
            )
        failures += [f"pose {k}: {f}" for f in found]
    assert not failures, f"{len(failures)} differences: " + "; ".join(failures[:5])
