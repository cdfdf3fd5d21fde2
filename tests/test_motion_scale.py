"""pedspine's ScaleTool (pedspine.motion.scale_tool) against OpenSim 4.6's ScaleTool, run in the
test on the same inputs: OpenSim's example set-up (subject01_Setup_Scale.xml, its MarkerSet, the
static trial) on Gait2354 with its knee splines replaced by the importer's lines (the same model
for both), and against OpenSim's OutputReference scale factors (made with the spline knee).

Marker placement: OpenSim's static-pose fit stops at its assembler's accuracy (its weighted
objective is higher than pedspine's, checked here), so the placed markers are compared twice:
placed by pedspine at OpenSim's static pose (OpenSim's semantics, tight) and at pedspine's own
(better) pose (the difference that fit makes, bounded by what was measured).
"""

from __future__ import annotations

import json
import shutil
import xml.etree.ElementTree as ET

import numpy as np
import pytest
from conftest import requires_opensim, source_model
from motion_data import DATA, REFERENCE

SCALE_SETUP = DATA / "subject01_Setup_Scale.xml"
MARKER_SET = DATA / "gait2354_Scale_MarkerSet.xml"
STATIC_TRC = DATA / "subject01_static.trc"
REFERENCE_SCALES = REFERENCE / "subject01_scaleSet_applied.xml"
FACTOR_TOL = 1e-4  # the issue's; OutputReference prints 6 significant digits
PRINTED_REL_TOL = 5e-6  # OpenSim prints a ScaleSet's factors to 6 significant digits
MASS_REL_TOL = 1e-9  # model files carry 12 digits; OpenSim prints ~17
PLACEMENT_TOL_M = 1e-6  # OpenSim prints .osim numbers to about 8 significant digits
MARKER_AT_THEIR_POSE_TOL_M = 1e-6  # the static pose .mot carries 6 decimals (rad, m)
#: placed at pedspine's own (lower-objective) static pose, markers moved up to 8.8 mm from
#: OpenSim's (measured; torso markers of weight 1 follow the lumbar joint, where OpenSim's
#: assembler stops first)
MARKER_AT_OUR_POSE_TOL_M = 0.01
N_POSES = 4

pytestmark = [requires_opensim, pytest.mark.opensim]


def reference_factors() -> dict[str, float]:
    root = ET.parse(REFERENCE_SCALES).getroot()
    return {
        s.findtext("segment").strip(): float(s.findtext("scales").split()[0])
        for s in root.iter("Scale")
    }


#: the per-axis variant of the set-up: the pelvis measurement scales the pelvis along Z only
#: (its width), the torso measurement the torso along Y only (its height), the foot
#: measurement the calcanei along X and Z (OpenSim's non-uniform ScaleSet entries; the other
#: axes keep 1). Not the femurs and tibias: the set-up's manual scales, applied after the
#: measurements, set them uniformly.
PER_AXIS_EDITS = (("pelvis", " Z "), ("torso", " Y "), ("calcn_r", " X Z "), ("calcn_l", " X Z "))


def per_axis_setup(text: str) -> str:
    """The set-up's XML with :data:`PER_AXIS_EDITS` applied to its BodyScales."""
    root = ET.fromstring(text)
    for body, axes in PER_AXIS_EDITS:
        found = [b for b in root.iter("BodyScale") if b.get("name") == body]
        assert found, body
        for b in found:
            b.find("axes").text = axes
    return ET.tostring(root, encoding="unicode")


@pytest.fixture(scope="module", params=["uniform", "per_axis"])
def both(tmp_path_factory, request):
    """(pedspine ScaleResult, OpenSim's scaled model, its state, the folder) on one model:
    OpenSim's example set-up, or its per-axis variant (:data:`PER_AXIS_EDITS`)."""
    from test_osim_vs_opensim import linearise

    from pedspine.motion.scale_tool import scale_tool
    from pedspine.motion.setup import read_scale_setup
    from pedspine.osim import import_osim, read_osim
    from pedspine.osim.peer import import_opensim

    tmp = tmp_path_factory.mktemp("scale_tool")
    source = source_model("gait2354_simbody")
    report = json.loads(import_osim(source, tmp / "import").report_path.read_text())
    linearise(source, report, tmp / "gait2354_simbody.osim")
    for f in (SCALE_SETUP, MARKER_SET, STATIC_TRC):
        shutil.copy(f, tmp / f.name)
    if request.param == "per_axis":
        text = per_axis_setup(SCALE_SETUP.read_text(encoding="utf-8"))
        (tmp / SCALE_SETUP.name).write_text(text, encoding="utf-8")
    osim = import_opensim()
    osim.ScaleTool(str(tmp / SCALE_SETUP.name)).run()
    theirs = osim.Model(str(tmp / "subject01_simbody.osim"))
    state = theirs.initSystem()
    setup = read_scale_setup(tmp / SCALE_SETUP.name)
    ours = scale_tool(setup, read_osim(tmp / "gait2354_simbody.osim"))
    return ours, theirs, state, tmp


@pytest.mark.parametrize("both", ["uniform"], indirect=True)  # OutputReference is of it
def test_scale_factors_equal_opensims_reference(both):
    ours = both[0]
    for body, expected in reference_factors().items():
        got = ours.scales[body]
        assert np.all(np.abs(got - expected) < FACTOR_TOL), (
            f"Gait2354 subject01: scale of {body} {got} vs OpenSim's OutputReference {expected}"
        )


def test_scale_factors_equal_opensims_run(both):
    ours, _, _, tmp = both
    root = ET.parse(tmp / "subject01_scaleSet_applied.xml").getroot()
    theirs = {  # OpenSim 4.6 also lists offset frames (ground_offset...): bodies compared
        s.findtext("segment").strip(): np.array([float(v) for v in s.findtext("scales").split()])
        for s in root.iter("Scale")
    }
    for body, got in ours.scales.items():
        expected = theirs[body]
        assert np.allclose(got, expected, rtol=0, atol=PRINTED_REL_TOL * expected.max()), (
            f"Gait2354 subject01: scale of {body} {got} vs OpenSim's {expected}"
        )
    per_axis = (tmp / SCALE_SETUP.name).read_bytes() != SCALE_SETUP.read_bytes()
    for body, _ in PER_AXIS_EDITS:
        distinct = np.unique(ours.scales[body].round(9)).size
        assert (distinct > 1) == per_axis, (
            f"Gait2354 subject01 ({'per-axis' if per_axis else 'uniform'} set-up): "
            f"{body} scaled {ours.scales[body]}"
        )


def test_masses_and_inertias_equal_opensims(both):
    ours, theirs, _, _ = both
    assert ours.model.total_mass_kg() == pytest.approx(72.6, rel=MASS_REL_TOL)
    for body in theirs.getBodySet():
        name = body.getName()
        b = ours.osim.bodies[name]
        assert b.mass_kg == pytest.approx(body.getMass(), rel=MASS_REL_TOL), f"mass of {name}"
        inertia = body.getInertia()
        moments, products = inertia.getMoments(), inertia.getProducts()
        expected = np.array([moments[i] for i in range(3)])
        assert np.allclose(np.diag(b.inertia_kg_m2), expected, rtol=1e-7, atol=0), (
            f"Gait2354 subject01: inertia of {name} {np.diag(b.inertia_kg_m2)} vs {expected}"
        )
        ours_products = b.inertia_kg_m2[[0, 0, 1], [1, 2, 2]]
        expected = np.array([products[i] for i in range(3)])
        assert np.allclose(ours_products, expected, rtol=1e-7, atol=1e-12), (
            f"Gait2354 subject01: products of inertia of {name} {ours_products} vs {expected}"
        )


def test_scaled_body_placements_equal_opensims(both):
    from test_osim_vs_opensim import pose_both, random_poses

    from pedspine.osim.peer import OpenSimPeer

    ours, theirs, _, _ = both
    model, peer = ours.model, OpenSimPeer(theirs)
    worst = (0.0, "")
    for k, pose in enumerate([{}, *random_poses(model)[:N_POSES]]):
        q, _, data = pose_both(model, peer, pose)
        a, b = model.body_placements(q, data), peer.body_placements()
        for body in model.bodies:
            d = float(np.linalg.norm(a[body][:3, 3] - b[body][:3, 3]))
            worst = max(worst, (d, f"pose {k} body {body}"))
    assert worst[0] < PLACEMENT_TOL_M, (
        f"scaled subject01: body placed {worst[0]:.3g} m off at {worst[1]}"
    )


def _their_static_pose(model, tmp) -> np.ndarray:
    from pedspine.motion.storage import read_storage

    st = read_storage(tmp / "subject01_static_output.mot")
    labels = {lab.split("/")[-2]: lab for lab in st.labels if lab.endswith("/value")}
    return np.array([st.column(labels[c])[0] for c in model.independent_coordinates])


def _their_markers(theirs) -> dict[str, np.ndarray]:
    return {
        m.getName(): np.array([m.get_location()[i] for i in range(3)])
        for m in theirs.getMarkerSet()
    }


def test_markers_placed_at_opensims_pose_equal_opensims(both):
    from pedspine.motion.scale_tool import (
        averaged_frames,
        loaded_model,
        moved_markers,
        placer_range,
    )
    from pedspine.motion.setup import read_scale_setup
    from pedspine.motion.trc import read_trc

    ours, theirs, _, tmp = both
    setup = read_scale_setup(tmp / SCALE_SETUP.name)
    trc = read_trc(tmp / STATIC_TRC.name)
    scaled = loaded_model(ours.scaled_only)
    targets = dict(zip(trc.names, averaged_frames(trc, *placer_range(setup, trc)), strict=True))
    placed, _ = moved_markers(
        ours.scaled_only, scaled, _their_static_pose(scaled, tmp), targets, set()
    )
    expected = _their_markers(theirs)
    assert {n for n, _, _ in placed.markers} == set(expected)
    for name, _, loc in placed.markers:
        d = np.linalg.norm(loc - expected[name])
        assert d < MARKER_AT_THEIR_POSE_TOL_M, f"subject01 marker {name} placed {d:.3g} m off"


def test_static_pose_fit_no_worse_than_opensims(both):
    from pedspine.motion.inverse_kinematics import objective_of
    from pedspine.motion.scale_tool import loaded_model, static_problem
    from pedspine.motion.setup import read_scale_setup
    from pedspine.motion.trc import read_trc

    ours, theirs, _, tmp = both
    setup = read_scale_setup(tmp / SCALE_SETUP.name)
    scaled = loaded_model(ours.scaled_only)
    frame, ik_setup, _ = static_problem(scaled, setup, read_trc(tmp / STATIC_TRC.name))
    mine = objective_of(scaled, ik_setup, ours.placement.static_pose.values, frame)[0]
    their = objective_of(scaled, ik_setup, _their_static_pose(scaled, tmp)[None], frame)[0]
    assert mine <= their * (1 + 1e-9), f"subject01 static fit: objective {mine} vs OpenSim {their}"
    expected = _their_markers(theirs)
    for name, _, loc in ours.osim.markers:
        d = np.linalg.norm(loc - expected[name])
        assert d < MARKER_AT_OUR_POSE_TOL_M, f"subject01 marker {name} placed {d:.3g} m off"
