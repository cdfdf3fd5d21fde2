"""The spine rhythm (pedspine.motion.spine_rhythm): shares from the reference paper's tables,
the coupled model's kinematics, OpenSim 4.6 on the written .osim, and inverse kinematics of a
child's trial synthesised from the model itself through the rhythm, with 1 mm marker noise.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from conftest import REPO, requires_opensim
from motion_data import DATA, REFERENCE_IK

from pedspine.exceptions import InvalidValueError, UnknownNameError
from pedspine.models.paper_tables import validation_posture_deg
from pedspine.motion.coordinates import coordinate_table
from pedspine.motion.inverse_kinematics import inverse_kinematics
from pedspine.motion.marker_set import place_marker_set, read_marker_set
from pedspine.motion.scale_tool import loaded_model
from pedspine.motion.setup import CoordinateTask, InverseKinematicsSetup
from pedspine.motion.spine_rhythm import (
    REGIONS,
    spine_rhythm,
    uncoupled_values,
    with_spine_rhythm,
)
from pedspine.motion.storage import read_storage
from pedspine.motion.synthetic import marker_trajectories
from pedspine.motion.trc import MarkerTrajectories
from pedspine.osim import read_osim, write_osim_file

CHILD = "male_10"
LEVELS = {c for g in spine_rhythm("lumbar+thoracic").groups for c in g.coordinates}
TASKS = {"FE": "Extension", "LB": "Lateral bending", "AR": "Axial rotation (twisting)"}
SAME_TOL = 1e-12  # rad, m: the same numbers through another route
NOISE_M = 1e-3  # standard deviation of each marker coordinate (issue 20: "1 mm noise")
TARGET_RMS_DEG = 0.5  # issue 20: scale + IK recover the angles within 0.5 deg RMS
#: coordinates no marker of the set resolves, held at their defaults by coordinate tasks (as
#: an OpenSim set-up would): the abdomen bodies and the head's axial rotation (the vertex
#: marker lies near its axis)
HELD = ("Abs_FE", "Abs_LB", "Abs_AR", "T1_head_neck_AR")
#: forearm rotation seen only through the two wrist markers (about 50 mm apart): 1 mm of noise
#: leaves it about 1.6 deg off whatever the fit; checked against that limit, not the 0.5 deg
FOREARM_ROTATIONS = {"pro_sup_r": ("rdr", "rdu"), "pro_sup_l": ("ldr", "ldu")}
#: the synthetic trunk and arm motion over the trial (deg: between 0.2 and 1 times these, off
#: the ranges' bounds); the legs and the
#: pelvis follow OpenSim's IK of the Gait2354 walk
MOTION_DEG = {
    "L1_L2_FE": 4.0,
    "T11_T12_LB": 2.0,
    "T9_T10_AR": 3.0,
    "T1_head_neck_FE": 5.0,
    "shoulder_elv_r": 20.0,
    "shoulder_elv_l": 20.0,
    "elv_angle_r": 30.0,
    "elv_angle_l": 30.0,
    "elbow_flex_r": 30.0,
    "elbow_flex_l": 30.0,
    "pro_sup_r": 40.0,
    "pro_sup_l": 40.0,
}


@pytest.mark.parametrize("regions", REGIONS)
def test_the_rhythm_gives_the_papers_polga_postures(regions):
    """Driven by the paper's own driver angles, the rhythm reproduces every level of the
    paper's extension, lateral bending and twisting postures (Tables A6-A8)."""
    rhythm = spine_rhythm(regions)
    for group in rhythm.groups:
        paper = validation_posture_deg("Polga", TASKS[group.direction])
        values = rhythm.level_values({group.driver: np.deg2rad(paper[group.driver])})
        for c in group.coordinates:
            assert abs(values[c] - np.deg2rad(paper[c])) < SAME_TOL, (regions, c)
        assert abs(sum(group.shares) - 1.0) < SAME_TOL, (regions, group.direction)
        assert max(group.shares) == group.shares[group.coordinates.index(group.driver)]
    assert len(rhythm.couplings()) == 51 - len(rhythm.drivers), regions


def test_unknown_regions_and_models_without_a_spine_are_refused():
    with pytest.raises(InvalidValueError, match="whole"):
        spine_rhythm("lumbar")
    gait = read_osim(REPO / "urdf" / "sources" / "gait2354_simbody.osim")
    with pytest.raises(UnknownNameError, match="L5_S1_FE"):
        with_spine_rhythm(gait)
    osim = read_osim(REPO / "urdf" / "pediatric" / CHILD / f"{CHILD}.osim")
    with pytest.raises(InvalidValueError, match="coupled"):
        with_spine_rhythm(with_spine_rhythm(osim))


@pytest.fixture(scope="module")
def child():
    """(the child's model, its rhythm model, the rhythm model as read: both with the Gait2354
    thigh, shank and foot markers placed on them)."""
    osim = read_osim(REPO / "urdf" / "pediatric" / CHILD / f"{CHILD}.osim")
    legs = [
        m
        for m in read_marker_set(DATA / "gait2354_Scale_MarkerSet.xml")
        if m.body.split("_")[0] in ("femur", "tibia", "calcn")
    ]
    osim = place_marker_set(osim, legs)
    rhythm = with_spine_rhythm(osim)
    return loaded_model(osim), loaded_model(rhythm), rhythm


def written_child(child, folder):
    """(model, rhythm model, the rhythm model written as .osim in ``folder``)."""
    model, coupled, rhythm = child
    return model, coupled, write_osim_file(rhythm, folder / f"{rhythm.name}.osim")


def test_the_coupled_model_moves_as_the_model_at_the_level_values(child):
    """Through the mimic joints, the rhythm model's bodies lie where the model without the
    rhythm puts them at the levels' values (every body, a pose with all three drivers)."""
    model, coupled, _ = child
    pose = {"L1_L2_FE": 0.2, "T11_T12_LB": -0.05, "T9_T10_AR": 0.08, "hip_flexion_r": 0.3}
    q = coupled.configuration(pose)
    every = coupled.coordinate_values(q)
    values = uncoupled_values(coupled, [every[c] for c in coupled.independent_coordinates], model)
    ours = coupled.body_placements(q)
    theirs = model.body_placements(
        model.configuration(dict(zip(model.independent_coordinates, values[0], strict=True)))
    )
    worst = max(float(np.abs(ours[b] - theirs[b]).max()) for b in model.bodies)
    assert worst < SAME_TOL, f"{CHILD}: bodies differ by {worst:.3g}"


def synthetic_trial(model, every: int = 5):
    """(true values (n_frames, n_coordinates), the markers with noise): the walk's legs
    and pelvis (OpenSim's IK of Gait2354 subject01, 73 frames: every ``every``-th) and
    :data:`MOTION_DEG` on the trunk and arms, the markers of ``model`` at those poses."""
    walk = read_storage(REFERENCE_IK)
    rows = np.arange(0, len(walk.time_s), every)
    times = walk.time_s[rows]
    values = coordinate_table(model, walk)[rows]
    coords = model.independent_coordinates
    phase = 2 * np.pi * (times - times[0]) / (times[-1] - times[0])
    for k, (c, amplitude) in enumerate(MOTION_DEG.items()):
        lo, hi = model.coordinate(c).range_si
        sign = 1.0 if hi >= -lo else -1.0  # into the side the range allows
        values[:, coords.index(c)] += sign * np.deg2rad(amplitude) * (0.6 + 0.4 * np.sin(phase + k))
    names = [m.name for m in model.sidecar.markers if not m.name.startswith("sacral_endplate")]
    trc = marker_trajectories(
        model, times, values, markers=names, noise_m=NOISE_M, seed=2024, data_rate_hz=60.0
    )
    return values, trc


def ik_setup(trc: MarkerTrajectories, held=HELD) -> InverseKinematicsSetup:
    tasks = tuple(CoordinateTask(c, 1.0, "default_value", 0.0) for c in held)
    return InverseKinematicsSetup(
        "synthetic", None, None, None, (float(trc.time_s[0]), float(trc.time_s[-1])),
        dict.fromkeys(trc.names, 1.0), tasks, 1e-5, 20.0, "synthetic_ik.mot",
        REPO / "synthetic_setup.xml",
    )  # fmt: skip


def test_a_childs_angles_are_recovered_through_the_rhythm(child):
    """Markers of male_10 (its own 32 skin markers and Gait2354's thigh, shank and foot
    markers) moving through the walk (15 frames) with the trunk following the rhythm, 1 mm
    noise: IK on the rhythm model recovers the rotations within 0.5 deg RMS over all frames and
    coordinates (the forearm rotations within their markers' noise limit), each spine driver
    and the 51 level angles within 0.5 deg RMS (measured: 0.02
    deg RMS over the levels; IK on the model without the rhythm fits the same markers as well,
    1.5 mm RMS, with the levels 7.3 deg RMS off, 23 deg at worst)."""
    _, coupled, _ = child
    truth, trc = synthetic_trial(coupled)
    result = inverse_kinematics(coupled, ik_setup(trc), trc, limits="all")
    coords = coupled.independent_coordinates
    error = np.rad2deg(result.values - truth)
    rotational = [
        j
        for j, c in enumerate(coords)
        if coupled.coordinate(c).motion == "rotational" and c not in FOREARM_ROTATIONS
    ]
    overall = float(np.sqrt(np.mean(error[:, rotational] ** 2)))
    assert overall < TARGET_RMS_DEG, f"{CHILD} walk: {overall:.3f} deg RMS over the rotations"
    marker = coupled.marker_positions(coupled.pose())
    for c, (a, b) in FOREARM_ROTATIONS.items():
        # two markers a baseline apart, each off by NOISE_M: about sqrt(2) NOISE_M / baseline
        limit = 2.0 * np.rad2deg(np.sqrt(2.0) * NOISE_M / np.linalg.norm(marker[a] - marker[b]))
        rms = float(np.sqrt(np.mean(error[:, coords.index(c)] ** 2)))
        assert rms < limit, f"{CHILD} walk: {c} {rms:.3f} deg RMS (noise limit {limit:.2f})"
    for driver in spine_rhythm().drivers:
        rms = float(np.sqrt(np.mean(error[:, coords.index(driver)] ** 2)))
        assert rms < TARGET_RMS_DEG, f"{CHILD} walk: spine driver {driver} {rms:.3f} deg RMS"
    assert float(result.marker_rms_m.max()) < 2.5 * NOISE_M, result.marker_rms_m.max()
    model, _, _ = child
    levels = [j for j, c in enumerate(model.independent_coordinates) if c in LEVELS]
    level_error = np.rad2deg(
        uncoupled_values(coupled, result.values, model) - uncoupled_values(coupled, truth, model)
    )[:, levels]
    rms = float(np.sqrt(np.mean(level_error**2)))
    assert rms < TARGET_RMS_DEG, f"{CHILD} walk: the 51 level angles {rms:.3f} deg RMS"


@requires_opensim
@pytest.mark.opensim
def test_opensim_holds_the_written_rhythm(child, tmp_path):
    """The rhythm model written as .osim: with pedspine's level values OpenSim 4.6 finds its
    CoordinateCouplerConstraints satisfied (position errors below 1e-12) and puts every marker
    where pedspine does (1e-9 m)."""
    _, coupled, path = written_child(child, tmp_path)
    from pedspine.osim.peer import import_opensim

    osim = import_opensim()
    model = osim.Model(str(path))
    state = model.initSystem()
    pose = {"L1_L2_FE": 0.2, "T11_T12_LB": -0.05, "T9_T10_AR": 0.08, "hip_flexion_r": 0.3}
    q = coupled.configuration(pose)
    coordinates = model.getCoordinateSet()
    for c, v in coupled.coordinate_values(q).items():
        coordinates.get(c).setValue(state, v, False)
    model.realizePosition(state)
    errors = state.getQErr()
    worst = max(abs(errors.get(i)) for i in range(errors.size()))
    assert worst < 1e-12, f"{CHILD}: OpenSim's constraint errors up to {worst:.3g}"
    markers = model.getMarkerSet()
    ours = coupled.marker_positions(q)
    off = max(
        np.linalg.norm(np.array(list(markers.get(n).getLocationInGround(state).to_numpy())) - p)
        for n, p in ours.items()
    )
    assert off < 1e-9, f"{CHILD}: markers {off:.3g} m from OpenSim's"


#: OpenSim's IK: the frames compared (every 30th of the walk's 73: 3; OpenSim takes about 3 s
#: a frame) and its accuracy (tighter than its default 1e-5, at which it stops a degree or more
#: from its optimum at the forearms here)
OPENSIM_EVERY = 30
OPENSIM_ACCURACY = 1e-6
SAME_MODEL_RMS_DEG = 0.5  # issue 20: pedspine IK and OpenSim IK of the same .osim agree
OBJECTIVE_SLACK = 1e-9  # relative: pedspine's optimum is no worse than OpenSim's


def opensim_ik(path, trc: MarkerTrajectories, coordinates, weights=None, held=HELD):
    """OpenSim 4.6's InverseKinematicsSolver on the .osim at ``path``: every marker of ``trc``
    (weight 1 unless ``weights`` says), the ``held`` coordinates at 0 weight 1, markers
    exactly as given (no file); (n_frames, n) values of ``coordinates``."""
    from pedspine.osim.peer import import_opensim

    osim = import_opensim()
    model = osim.Model(str(path))
    table = osim.TimeSeriesTableVec3()
    table.setColumnLabels(list(trc.names))
    for k, time in enumerate(trc.time_s):
        row = osim.RowVectorVec3(len(trc.names))
        for j, x in enumerate(trc.positions_m[k]):
            row[j] = osim.Vec3(*(float(v) for v in x))
        table.appendRow(float(time), row)
    marker_weights = osim.SetMarkerWeights()
    for name in trc.names:
        marker_weights.cloneAndAppend(osim.MarkerWeight(name, (weights or {}).get(name, 1.0)))
    tasks = osim.SimTKArrayCoordinateReference()
    for c in held:
        task = osim.CoordinateReference(c, osim.Constant(0.0))
        task.setWeight(1.0)
        tasks.push_back(task)
    state = model.initSystem()
    solver = osim.InverseKinematicsSolver(
        model, osim.MarkersReference(table, marker_weights), tasks, float("inf")
    )
    solver.setAccuracy(OPENSIM_ACCURACY)
    found = model.getCoordinateSet()
    out = []
    for k, time in enumerate(trc.time_s):
        state.setTime(float(time))
        solver.assemble(state) if k == 0 else solver.track(state)
        out.append([found.get(c).getValue(state) for c in coordinates])
    return np.array(out)


@requires_opensim
@pytest.mark.opensim
@pytest.mark.slow
def test_opensim_ik_of_the_written_rhythm_model_agrees(child, tmp_path):
    """OpenSim's IK of the written rhythm model on the synthetic child trial (3 frames) and
    pedspine's: the rotations within 0.5 deg RMS of each other, and pedspine's objective no
    larger than OpenSim's at any frame (measured: 0.23 deg RMS, 1.7 deg at worst on a forearm
    rotation, OpenSim's objective 0.1-1 % above pedspine's; OpenSim 10 s, pedspine 0.06 s;
    at OpenSim's accuracy 1e-7 on 5 frames: 0.03 deg RMS, 23 s)."""
    from pedspine.motion.inverse_kinematics import objective_of

    _, coupled, path = written_child(child, tmp_path)
    _, trc = synthetic_trial(coupled, every=OPENSIM_EVERY)
    setup = ik_setup(trc)
    ours = inverse_kinematics(coupled, setup, trc, limits="all").values
    theirs = opensim_ik(path, trc, coupled.independent_coordinates)
    coords = coupled.independent_coordinates
    rotational = [j for j, c in enumerate(coords) if coupled.coordinate(c).motion == "rotational"]
    d = np.rad2deg(ours - theirs)[:, rotational]
    rms = float(np.sqrt(np.mean(d**2)))
    assert rms < SAME_MODEL_RMS_DEG, f"{CHILD}: pedspine vs OpenSim IK {rms:.3f} deg RMS"
    ratio = objective_of(coupled, setup, ours, trc) / objective_of(coupled, setup, theirs, trc)
    assert (ratio <= 1 + OBJECTIVE_SLACK).all(), f"{CHILD}: objective / OpenSim's {ratio}"


#: IK through the rhythm's expansion and through the coupled model's mimic joints: the same
#: problem by two routes, solved to the same tolerance
ROUTES_TOL_RAD = 1e-6


@pytest.mark.parametrize("regions", REGIONS)
def test_ik_with_a_rhythm_on_the_model_equals_ik_on_the_coupled_model(child, regions):
    """``inverse_kinematics(model, ..., spine_rhythm=regions)`` on the model without couplers
    gives every coordinate (the levels included) that IK on the model with the rhythm's
    couplers written in (mimic joints) gives."""
    model, _, _ = child
    osim = read_osim(REPO / "urdf" / "pediatric" / CHILD / f"{CHILD}.osim")
    legs = [
        m
        for m in read_marker_set(DATA / "gait2354_Scale_MarkerSet.xml")
        if m.body.split("_")[0] in ("femur", "tibia", "calcn")
    ]
    coupled = loaded_model(with_spine_rhythm(place_marker_set(osim, legs), spine_rhythm(regions)))
    _, trc = synthetic_trial(coupled, every=10)
    setup = dataclasses.replace(ik_setup(trc), accuracy=1e-10)
    expanded = inverse_kinematics(model, setup, trc, limits="all", spine_rhythm=regions)
    mimic = inverse_kinematics(coupled, setup, trc, limits="all")
    levels = uncoupled_values(coupled, mimic.values, model)
    worst = float(np.abs(expanded.values - levels).max())
    assert worst < ROUTES_TOL_RAD, f"{CHILD} {regions}: the two routes differ by {worst:.3g}"
    assert expanded.coordinates == model.independent_coordinates


def test_a_task_on_a_coupled_level_is_refused(child):
    model, coupled, _ = child
    _, trc = synthetic_trial(coupled, every=30)
    setup = ik_setup(trc)
    setup = dataclasses.replace(
        setup, coordinate_tasks=(CoordinateTask("L3_L4_FE", 1.0, "default_value", 0.0),)
    )
    with pytest.raises(InvalidValueError, match="L3_L4_FE"):
        inverse_kinematics(model, setup, trc, spine_rhythm="whole")


def leg_marker_set(path):
    """Gait2354's MarkerSet file without the markers on bodies the pediatric models name
    otherwise (the torso's and the pelvis's: the models carry their own there)."""
    import xml.etree.ElementTree as ET

    tree = ET.parse(DATA / "gait2354_Scale_MarkerSet.xml")
    for parent in tree.getroot().iter():
        for marker in [m for m in parent if m.tag == "Marker"]:
            body = marker.findtext("body") or marker.findtext("socket_parent_frame") or ""
            body = body.strip().rsplit("/", 1)[-1]
            if body.split("_")[0] not in ("femur", "tibia", "calcn"):
                parent.remove(marker)
    tree.write(path)
    return path


def test_a_childs_trial_runs_from_its_file_through_the_rhythm(child, tmp_path, capsys):
    """``pedspine trial`` on a trial.toml for a 10-year-old boy (``sex``/``age_years``), his
    markers in a .trc and the leg markers in a MarkerSet, ``[ik] spine_rhythm = "whole"``: the
    64 markers are met to their noise and the written ``_ik.mot`` holds the walk's level
    angles within 0.5 deg RMS."""
    from pedspine.cli import main
    from pedspine.motion.trc import trc_text

    model, coupled, _ = child
    truth, trc = synthetic_trial(coupled)
    (tmp_path / "walk.trc").write_text(trc_text(trc), encoding="utf-8")
    assert len(read_marker_set(leg_marker_set(tmp_path / "legs.xml"))) == 32
    (tmp_path / "walk.toml").write_text(
        '[model]\nsex = "male"\nage_years = 10\n'
        '[files]\nmarkers = "walk.trc"\nmarker_set = "legs.xml"\n'
        '[ik]\nspine_rhythm = "whole"\n',
        encoding="utf-8",
    )
    assert main(["trial", str(tmp_path / "walk.toml")]) == 0, capsys.readouterr().err
    printed = capsys.readouterr().out
    rms_mm = float(printed.split("marker RMS mean ")[1].split(" mm")[0])
    assert rms_mm < 2.5 * NOISE_M * 1e3, printed
    written = read_storage(tmp_path / "walk_results" / "walk_ik.mot")
    levels = sorted(LEVELS)
    want = uncoupled_values(coupled, truth, model)
    index = {c: j for j, c in enumerate(model.independent_coordinates)}
    got = np.array([written.column(c) for c in levels]).T
    error = got - np.rad2deg(want[:, [index[c] for c in levels]])
    rms = float(np.sqrt(np.mean(error**2)))
    assert rms < TARGET_RMS_DEG, f"{CHILD} trial: the 51 level angles {rms:.3f} deg RMS"


def test_a_trials_unknown_rhythm_is_one_line(tmp_path, capsys):
    from pedspine.cli import main

    (tmp_path / "walk.trc").write_text("", encoding="utf-8")
    (tmp_path / "walk.toml").write_text(
        '[model]\nsex = "male"\nage_years = 10\n[files]\nmarkers = "walk.trc"\n'
        '[ik]\nspine_rhythm = "thoracic"\n',
        encoding="utf-8",
    )
    assert main(["trial", str(tmp_path / "walk.toml")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "spine_rhythm" in err and "lumbar+thoracic" in err, err


def test_the_clis_rhythm_choices_are_the_modules():
    from pedspine.motion.command import RHYTHM_REGIONS

    assert RHYTHM_REGIONS == REGIONS


ARM_COORDINATES = ("shoulder_elv", "shoulder_rot", "elv_angle", "elbow_flex", "pro_sup")
#: the trial's trunk markers (Gait2354's on its torso) placed where the adult model's own
#: markers of the same landmarks are
TRUNK_MARKERS = {"Sternum": "jug", "R.Acromium": "racr", "L.Acromium": "lacr", "Top.Head": "vertex"}
ADULT_FRAMES = 3  # of the walk (0.4-1.6 s), evenly spread: OpenSim takes about 3 s a frame
#: the walk has no arm markers: the arms held at their defaults as well (else OpenSim's
#: assembler leaves an unseen clamped coordinate mid-range and pedspine at its default)
ADULT_HELD = (
    *HELD,
    *(f"{c}_{side}" for side in "rl" for c in ARM_COORDINATES),
)


def adult_with_trial_markers():
    """adult_male's .osim with the Gait2354 walk's markers: those of the pelvis and the legs
    from Gait2354's MarkerSet (the base models' pelvis and legs are Gait2354's), the torso's at
    the adult's own sternum, acromion and vertex markers."""
    from pedspine.motion.marker_set import MarkerSpec

    osim = read_osim(REPO / "urdf" / "base" / "adult_male" / "adult_male.osim")
    gait = [m for m in read_marker_set(DATA / "gait2354_Scale_MarkerSet.xml") if m.body != "torso"]
    own = {name: (body, location) for name, body, location in osim.markers}
    trunk = [MarkerSpec(n, *own[m], False) for n, m in TRUNK_MARKERS.items()]
    return place_marker_set(osim, [*gait, *trunk])


@requires_opensim
@pytest.mark.opensim
@pytest.mark.slow
def test_adult_ik_of_the_walk_through_the_rhythm_agrees_with_opensim(tmp_path):
    """The full-body spine model (adult_male, the walk's markers placed on it, the ``whole``
    rhythm written in): pedspine's IK of OpenSim's Gait2354 walk (subject01, 3 frames, the
    set-up's marker weights, OpenSim's clamped limits; the unscaled model meets the markers to
    about 40 mm RMS) and OpenSim 4.6's IK of the written .osim agree within 0.5 deg RMS,
    pedspine's objective no larger at any frame (measured: 0.007 deg RMS, 0.017 at worst;
    OpenSim 4.9 s)."""
    from pedspine.motion.inverse_kinematics import objective_of
    from pedspine.motion.setup import read_ik_setup
    from pedspine.motion.trc import read_trc

    rhythm = with_spine_rhythm(adult_with_trial_markers())
    path = write_osim_file(rhythm, tmp_path / f"{rhythm.name}.osim")
    coupled = loaded_model(rhythm)
    walk = read_trc(DATA / "subject01_walk1.trc")
    inside = np.flatnonzero((walk.time_s >= 0.4) & (walk.time_s <= 1.6))
    rows = inside[np.linspace(0, len(inside) - 1, ADULT_FRAMES).round().astype(int)]
    trc = MarkerTrajectories(walk.names, walk.time_s[rows], walk.positions_m[rows], 60.0, "m")
    weights = read_ik_setup(DATA / "subject01_Setup_IK.xml").marker_weights
    model_markers = {m.name for m in coupled.sidecar.markers}
    setup = dataclasses.replace(
        ik_setup(trc, ADULT_HELD),
        marker_weights={n: w for n, w in weights.items() if n in model_markers and w > 0},
    )
    tracked = MarkerTrajectories(
        tuple(setup.marker_weights), trc.time_s,
        trc.positions_m[:, [trc.names.index(n) for n in setup.marker_weights]], 60.0, "m",
    )  # fmt: skip
    ours = inverse_kinematics(coupled, setup, tracked).values
    theirs = opensim_ik(
        path, tracked, coupled.independent_coordinates, setup.marker_weights, ADULT_HELD
    )
    coords = coupled.independent_coordinates
    rotational = [j for j, c in enumerate(coords) if coupled.coordinate(c).motion == "rotational"]
    d = np.rad2deg(ours - theirs)[:, rotational]
    rms = float(np.sqrt(np.mean(d**2)))
    assert rms < SAME_MODEL_RMS_DEG, f"adult_male walk: pedspine vs OpenSim IK {rms:.3f} deg RMS"
    ratio = objective_of(coupled, setup, ours, tracked) / objective_of(
        coupled, setup, theirs, tracked
    )
    assert (ratio <= 1 + OBJECTIVE_SLACK).all(), f"adult_male walk: objective / OpenSim's {ratio}"
