"""pedspine's per-body scaling (pedspine.osim.scale) against OpenSim 4.6's Model.scale.

Both scale the same model, Gait2354 with its knee splines replaced by the importer's lines (so
that the URDF is exact at every pose), by the same per-body factors: one per body, and (the
second parameter) three per body, different on each axis. OpenSim then rescales
each muscle's optimal fibre and tendon slack lengths by its path length ratio at the pose it was
scaled in; pedspine does the same with ``scale_muscle_lengths``. Compared: body placements and
muscle path lengths at seeded random poses, and the muscles' scaled lengths.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from conftest import requires_opensim, source_model

from pedspine import spatial

#: per-body uniform length factors: both legs, differently, and the pelvis
FACTORS = {
    "femur_r": 1.1,
    "tibia_r": 1.07,
    "femur_l": 0.92,
    "tibia_l": 0.95,
    "calcn_l": 1.15,
    "talus_l": 1.15,
    "toes_l": 1.15,
    "pelvis": 1.04,
}
#: the same bodies with a factor per body axis (OpenSim's non-uniform ScaleSet entries)
PER_AXIS_FACTORS = {
    "femur_r": (1.05, 1.1, 0.95),
    "tibia_r": (1.12, 1.07, 0.9),
    "femur_l": (0.92, 0.97, 1.08),
    "tibia_l": (0.95, 0.9, 1.1),
    "calcn_l": (1.15, 1.05, 1.0),
    "talus_l": (1.1, 1.15, 0.95),
    "toes_l": (1.15, 1.0, 1.2),
    "pelvis": (1.04, 0.96, 1.1),
}
POSITION_TOL_M = 1e-9
ORIENTATION_TOL_RAD = 1e-9
LENGTH_TOL_M = 1e-9
N_POSES = 8

pytestmark = [requires_opensim, pytest.mark.opensim]


@pytest.fixture(scope="module", params=["uniform", "per_axis"])
def scaled_pair(tmp_path_factory, request):
    """(pedspine model, OpenSim peer) of the scaled model: one factor per body, or three."""
    from test_osim_vs_opensim import linearise

    from pedspine.models.base.build import loaded
    from pedspine.muscles.geometry import MuscleGeometry
    from pedspine.osim import import_osim, read_osim
    from pedspine.osim.peer import OpenSimPeer, import_opensim
    from pedspine.osim.scale import scale_bodies, scale_muscle_lengths

    tmp = tmp_path_factory.mktemp("scale")
    source = source_model("gait2354_simbody")
    report = json.loads(import_osim(source, tmp / "import").report_path.read_text())
    linear = tmp / "gait2354_linearised.osim"
    linearise(source, report, linear)

    osim = import_opensim()
    model = osim.Model(str(linear))
    state = model.initSystem()
    scale_set = osim.ScaleSet()
    factors = FACTORS if request.param == "uniform" else PER_AXIS_FACTORS
    for body, s in factors.items():
        scale = osim.Scale()
        scale.setSegmentName(body)
        scale.setScaleFactors(osim.Vec3(*np.broadcast_to(s, 3)))
        scale.setApply(True)
        scale_set.cloneAndAppend(scale)
    model.scale(state, scale_set, True, -1.0)

    read = read_osim(linear)
    before, _ = loaded(read)
    scaled = scale_bodies(read, factors)
    after, _ = loaded(scaled)

    def lengths(m):
        return MuscleGeometry(m).at(m.pose(), with_moment_arms=False).lengths_m

    ratios = dict(
        zip([m.name for m in read.muscles], lengths(after) / lengths(before), strict=True)
    )
    ours, _ = loaded(scale_muscle_lengths(scaled, ratios))
    return ours, OpenSimPeer(model)


def test_scaled_body_placements_match_opensim(scaled_pair):
    from test_osim_vs_opensim import pose_both, random_poses

    model, peer = scaled_pair
    worst = (0.0, 0.0, "")
    for k, pose in enumerate(random_poses(model)[:N_POSES]):
        q, _, data = pose_both(model, peer, pose)
        ours, theirs = model.body_placements(q, data), peer.body_placements()
        for body in model.bodies:
            p = float(np.linalg.norm(ours[body][:3, 3] - theirs[body][:3, 3]))
            r = spatial.rotation_angle_rad(ours[body][:3, :3].T @ theirs[body][:3, :3])
            if p > worst[0] or r > worst[1]:
                worst = (max(p, worst[0]), max(r, worst[1]), f"pose {k} body {body}")
    assert worst[0] < POSITION_TOL_M and worst[1] < ORIENTATION_TOL_RAD, (
        f"scaled Gait2354: position error {worst[0]:.3g} m, orientation error {worst[1]:.3g} "
        f"rad (worst at {worst[2]})"
    )


def test_scaled_muscle_paths_and_lengths_match_opensim(scaled_pair):
    from test_osim_vs_opensim import pose_both, random_poses

    from pedspine.muscles.geometry import MuscleGeometry

    model, peer = scaled_pair
    geometry = MuscleGeometry(model)
    muscles = peer.model.getMuscles()
    for k, pose in enumerate(random_poses(model)[:N_POSES]):
        q, _, _ = pose_both(model, peer, pose)
        ours = geometry.at(q, with_moment_arms=False).lengths_m
        for m, length in zip(model.sidecar.muscles, ours, strict=True):
            theirs = muscles.get(m.name).getLength(peer.state)
            assert abs(length - theirs) < LENGTH_TOL_M, (
                f"scaled Gait2354 pose {k}: {m.name} path {length:.9f} m vs OpenSim {theirs:.9f} m"
            )
    for m in model.sidecar.muscles:
        om = muscles.get(m.name)
        assert m.optimal_fiber_length_m == pytest.approx(om.getOptimalFiberLength(), rel=1e-12), (
            f"scaled Gait2354: {m.name} optimal fibre length"
        )
        assert m.tendon_slack_length_m == pytest.approx(om.getTendonSlackLength(), rel=1e-12), (
            f"scaled Gait2354: {m.name} tendon slack length"
        )
