"""The adult base models in urdf/base/ (reference paper §2.1), checked on the shipped files.

Expected figures are recomputed here from outside the build code: the source .osim files read
with ElementTree, de Leva's table as shipped in ../shared/reference, and Pinocchio forward
kinematics of the shipped URDFs.
"""

from __future__ import annotations

import csv
import json
import math
import re
import xml.etree.ElementTree as ET

import numpy as np
import pytest
from conftest import REPO, SHARED_MODELS, WRITTEN_REL_TOL, source_model

from pedspine import Model
from pedspine.exceptions import InvalidValueError, ModelMismatchError, UnknownNameError

BASE_MODELS = ("adult_male", "adult_female")
SHARED_REFERENCE = SHARED_MODELS.parent / "reference"
LEG_BODY = re.compile(r"^(femur|tibia|patella|talus|calcn|toes)_[rl]$")
STATURE_TOL_M = 1e-6
MASS_TOL_KG = 1e-6
ANGLE_TOL_RAD = 1e-9
#: relaxed standing: a reserve may reach 1% of the gravity torque it stands beside; gravity
#: torques below 1 N·m (lateral bending and axial rotation of symmetric standing are ~1e-4 N·m,
#: numerically zero) count as 1 N·m
RESERVE_SHARE = 0.01
GRAVITY_TORQUE_FLOOR_NM = 1.0
#: reserves 10x costlier than the default (optimal torque 0.1 N·m): what "weak" means here
STANDING_RESERVE_OPTIMAL_NM = 0.1
#: de Leva (1996) Table 4 caption: reference subjects' stature (m) and mass (kg)
DE_LEVA_REFERENCE = {"male": (1.741, 73.0), "female": (1.735, 61.9)}


def report(name: str) -> dict:
    return json.loads((REPO / "urdf" / "base" / name / f"{name}.build_report.json").read_text())


def de_leva(sex: str) -> dict[str, dict[str, float]]:
    """Rows of the shared de Leva table keyed by segment (alternative rows by segment/endpoints)."""
    path = SHARED_REFERENCE / "deleva1996_table4.csv"
    if not path.is_file():
        pytest.skip(reason=f"de Leva's table is not at {path}")
    out = {}
    with path.open(encoding="utf-8") as fh:
        for row in csv.DictReader(fh):
            key = row["segment"] + ("/" + row["endpoints"] if row["alternative"] == "true" else "")
            out[key] = {
                "length_fraction": float(row[f"length_m_{sex}"]) / DE_LEVA_REFERENCE[sex][0],
                "mass_fraction": float(row[f"mass_pct_{sex}"]) / 100.0,
            }
    return out


def osim_body_masses(name: str) -> dict[str, float]:
    root = ET.parse(source_model(name)).getroot()
    return {b.get("name"): float(b.findtext("mass")) for b in root.iter("Body")}


def standing_geometry(model: Model) -> dict[str, float]:
    """Heights and leg segment lengths (right side) at the neutral pose, from Pinocchio."""
    q = model.pose()
    x = model.body_placements(q)
    mk = model.marker_positions(q)
    floor = min(x[f"{b}_{s}"][1, 3] for b in ("calcn", "toes") for s in "rl")
    p = {b: x[b][:3, 3] for b in ("femur_r", "tibia_r", "talus_r", "pelvis")}
    return {
        "floor": floor,
        "stature": mk["vertex"][1] - floor,
        "c7_above_pelvis": mk["c7"][1] - p["pelvis"][1],
        "thigh": float(np.linalg.norm(p["femur_r"] - p["tibia_r"])),
        "shank": float(np.linalg.norm(p["tibia_r"] - p["talus_r"])),
        "foot": float(np.linalg.norm(mk["rcal"] - mk["rtoe"])),
    }


@pytest.mark.parametrize("name", BASE_MODELS)
def test_loads_in_pinocchio_and_yourdfpy(name):
    import yourdfpy

    model = Model.shipped(name)
    urdf = yourdfpy.URDF.load(str(model.urdf_path), build_scene_graph=True, load_meshes=False)
    assert set(model.bodies) <= set(urdf.link_map), f"{name}: bodies missing in yourdfpy"
    assert model.pin_model.nq == len(model.independent_coordinates), name
    assert len(model.sidecar.muscles) == report(name)["counts"]["muscles"], name
    q0 = model.configuration()
    for c, v in model.coordinate_values(q0).items():
        lo, hi = model.coordinates[c].range_si
        assert lo <= v <= hi, f"{name}: default of {c} ({v}) outside [{lo}, {hi}]"


def test_male_mass_is_the_trunk_subjects():
    """Upper body masses of the trunk model kept, legs de Leva's fractions of body mass:
    M = m_upper / (1 - 2 (thigh + shank + foot))."""
    masses = osim_body_masses("cyclistFullBodyMuscle")
    m_upper = sum(m for b, m in masses.items() if not LEG_BODY.match(b))
    table = de_leva("male")
    legs = 2 * sum(table[s]["mass_fraction"] for s in ("thigh", "shank", "foot"))
    expected = m_upper / (1 - legs)
    model = Model.shipped("adult_male")
    assert model.total_mass_kg() == pytest.approx(expected, abs=MASS_TOL_KG), "adult_male"
    assert report("adult_male")["subject"]["mass_kg"] == pytest.approx(expected, abs=MASS_TOL_KG)
    # each leg segment carries its de Leva share (masses read from the URDF's links)
    links = {
        link.get("name"): float(link.find("inertial/mass").get("value"))
        for link in ET.parse(model.urdf_path).getroot().iter("link")
        if link.find("inertial/mass") is not None
    }
    for seg, bodies in (
        ("thigh", ["femur"]),
        ("shank", ["tibia"]),
        ("foot", ["talus", "calcn", "toes"]),
    ):
        for s in "rl":
            got = sum(links[f"{b}_{s}"] for b in bodies)
            want = table[seg]["mass_fraction"] * expected
            assert got == pytest.approx(want, abs=1e-9), f"adult_male: {seg}_{s} mass {got} kg"


@pytest.mark.parametrize("name", BASE_MODELS)
def test_leg_segments_and_stature_follow_de_leva(name):
    """Thigh, shank and foot are de Leva's fractions of the model's own stature, and the
    stature (floor to vertex) is the subject's; the vertex sits de Leva's vertex-C7 head
    length above C7."""
    sex = name.split("_")[1]
    model = Model.shipped(name)
    g = standing_geometry(model)
    subject = report(name)["subject"]
    assert g["stature"] == pytest.approx(subject["stature_m"], abs=STATURE_TOL_M), name
    assert g["floor"] == pytest.approx(0.0, abs=STATURE_TOL_M), f"{name}: feet off the floor"
    table = de_leva(sex)
    rows = {"thigh": "thigh", "shank": "shank/knee JC–ankle JC", "foot": "foot"}
    for seg, row in rows.items():
        if name == "adult_female" and seg == "thigh":
            continue  # the female's thigh shares the trunk's factor (test below)
        expected = table[row]["length_fraction"] * g["stature"]
        assert g[seg] == pytest.approx(expected, abs=1e-6), f"{name}: {seg} {g[seg]:.5f} m"
    q = model.pose()
    mk = model.marker_positions(q)
    head = table["head/vertex–C7"]["length_fraction"] * g["stature"]
    assert mk["vertex"][1] - mk["c7"][1] == pytest.approx(head, abs=1e-9), name


@pytest.mark.parametrize("name", BASE_MODELS)
def test_pelvis_and_sacrum_centres_of_mass_are_gait2354s(name):
    """Pelvis and sacrum CoM (URDF inertial origins, placed by Pinocchio) sit at Gait2354's
    pelvis CoM (read from its .osim), scaled with the trunk for the female."""
    root = ET.parse(source_model("gait2354_simbody")).getroot()
    pelvis = next(b for b in root.iter("Body") if b.get("name") == "pelvis")
    gait_com = np.array([float(v) for v in pelvis.findtext("mass_center").split()])
    model = Model.shipped(name)
    links = {
        link.get("name"): np.array(
            [float(v) for v in link.find("inertial/origin").get("xyz").split()]
        )
        for link in ET.parse(model.urdf_path).getroot().iter("link")
        if link.find("inertial/origin") is not None
    }
    x = model.body_placements(model.pose())
    factor = 1.0
    if name == "adult_female":
        factor = report(name)["female_length_factors"]["trunk_and_thigh"]
    expected = x["pelvis"][:3, :3] @ (factor * gait_com) + x["pelvis"][:3, 3]
    for body in ("pelvis", "sacrum"):
        com = x[body][:3, :3] @ links[body] + x[body][:3, 3]
        assert np.allclose(com, expected, atol=1e-12), f"{name}: {body} CoM {com} vs {expected}"


def test_male_upper_body_is_the_trunk_models():
    """C7 stands as high above the pelvis as in the trunk model: its geometry is kept."""
    base = standing_geometry(Model.shipped("adult_male"))
    trunk = Model.shipped("cyclistFullBodyMuscle")
    q = trunk.pose()
    c7 = trunk.marker_positions(q)["c7"][1] - trunk.body_placements(q)["pelvis"][1, 3]
    assert base["c7_above_pelvis"] == pytest.approx(c7, abs=1e-12)


def test_female_is_the_male_with_de_levas_female_ratios():
    male, female = report("adult_male")["subject"], report("adult_female")["subject"]
    k_h = DE_LEVA_REFERENCE["female"][0] / DE_LEVA_REFERENCE["male"][0]
    k_m = DE_LEVA_REFERENCE["female"][1] / DE_LEVA_REFERENCE["male"][1]
    assert female["stature_m"] == pytest.approx(male["stature_m"] * k_h, rel=WRITTEN_REL_TOL)
    assert female["mass_kg"] == pytest.approx(male["mass_kg"] * k_m, rel=WRITTEN_REL_TOL)
    model = Model.shipped("adult_female")
    assert model.total_mass_kg() == pytest.approx(female["mass_kg"], abs=MASS_TOL_KG)
    gm = standing_geometry(Model.shipped("adult_male"))
    gf = standing_geometry(model)
    tm, tf = de_leva("male"), de_leva("female")
    ratio = (
        tf["shank/knee JC–ankle JC"]["length_fraction"]
        / tm["shank/knee JC–ankle JC"]["length_fraction"]
    )
    assert gf["shank"] / gm["shank"] == pytest.approx(ratio * k_h, rel=1e-9)
    # trunk and thigh share one factor
    factor = gf["c7_above_pelvis"] / gm["c7_above_pelvis"]
    assert gf["thigh"] / gm["thigh"] == pytest.approx(factor, rel=1e-9)
    recorded = report("adult_female")["female_length_factors"]["trunk_and_thigh"]
    assert factor == pytest.approx(recorded, rel=1e-9)


def _sagittal_angles(model: Model) -> dict[str, float]:
    """Angle (rad) about the pelvis z axis of every vertebra's frame, neutral pose."""
    q = model.pose()
    x = model.body_placements(q)
    r_pelvis = x["pelvis"][:3, :3]
    out = {}
    for b in x:
        if re.fullmatch(r"(sacrum|lumbar\d|thoracic\d+|head_neck)", b):
            r = r_pelvis.T @ x[b][:3, :3]
            out[b] = math.atan2(r[1, 0], r[0, 0])
    return out


@pytest.mark.parametrize("name", BASE_MODELS)
def test_spine_sagittal_curvature_equals_the_trunk_models(name):
    """Every vertebra's sagittal angle (so every intervertebral angle, lordosis and kyphosis)
    at the neutral pose is the trunk model's, and so are the directions between successive
    joint centres (the shape of the curve; the female's is scaled)."""
    base, trunk = Model.shipped(name), Model.shipped("cyclistFullBodyMuscle")
    a, b = _sagittal_angles(base), _sagittal_angles(trunk)
    assert set(a) == set(b) and len(a) == 19, sorted(a)
    for k in a:
        assert a[k] == pytest.approx(b[k], abs=ANGLE_TOL_RAD), f"{name}: {k}"

    def centres(model):
        x = model.body_placements(model.pose())
        r = x["pelvis"][:3, :3]
        names = ["sacrum", *[f"lumbar{i}" for i in range(5, 0, -1)]]
        names += [f"thoracic{i}" for i in range(12, 0, -1)]
        return np.array([r.T @ (x[n][:3, 3] - x["pelvis"][:3, 3]) for n in names])

    db, dt = np.diff(centres(base), axis=0), np.diff(centres(trunk), axis=0)
    cos = np.sum(db * dt, axis=1) / np.linalg.norm(db, axis=1) / np.linalg.norm(dt, axis=1)
    assert np.all(cos > 1 - 1e-12), f"{name}: spine shape differs: {cos.min()}"


@pytest.mark.parametrize("name", BASE_MODELS)
def test_relaxed_standing(name):
    """Relaxed upright standing on two floor actuators (10 kN, at the soles): the reserves of
    muscle-actuated coordinates stay below 1% of the gravity torques they stand beside
    (coordinates the build report leaves to reserves are exempt), and L3/L4 compression is
    between 0.4 and 1.5 body weights."""
    from pedspine.statics.spinal_loads import intervertebral_loads
    from pedspine.statics.static_optimization import (
        CoordinateReserves,
        PointActuator,
        StaticOptimization,
    )

    model = Model.shipped(name)
    exempt = {r["coordinate"] for r in report(name)["reserve_actuated_coordinates"]}
    floor = [PointActuator(f"floor_{s}", f"calcn_{s}", (0.05, 0.0, 0.0)) for s in "rl"]
    so = StaticOptimization(
        model,
        point_actuators=floor,
        reserves=CoordinateReserves(STANDING_RESERVE_OPTIMAL_NM),
    )
    q = model.pose()
    result = so.solve(q)
    assert result.check() == [], f"{name} standing: {result.check()}"
    too_big = []
    for k, c in enumerate(result.coordinate_names):
        if c in exempt:
            continue
        gravity = result.tau_required[k]
        allowed = RESERVE_SHARE * max(abs(gravity), GRAVITY_TORQUE_FLOOR_NM)
        if abs(result.reserve(c)) > allowed:
            too_big.append(f"{c}: reserve {result.reserve(c):.4g} vs gravity {gravity:.4g}")
    assert not too_big, f"{name} standing: " + "; ".join(too_big)
    loads = intervertebral_loads(model, q, result.muscle_forces_N, geometry=so.geometry)
    bw = model.total_mass_kg() * 9.80665
    l3l4 = loads.level("L3_L4_IVDjnt").compression_N / bw
    assert 0.4 < l3l4 < 1.5, f"{name} standing: L3/L4 compression {l3l4:.3f} BW"


def _source_muscles(name: str) -> dict[str, ET.Element]:
    root = ET.parse(source_model(name)).getroot()
    forces = root.find(".//ForceSet/objects")
    return {f.get("name"): f for f in forces if f.tag.endswith("Muscle")}


def _osim_bodies(muscle: ET.Element) -> set[str]:
    return {(s.text or "").strip().rsplit("/", 1)[-1] for s in muscle.iter("socket_parent_frame")}


@pytest.mark.parametrize("name", BASE_MODELS)
def test_muscles_come_from_the_source_the_rules_name(name):
    """Pelvis-to-leg muscles are Gait2354's, pelvis-to-trunk ones the trunk model's; no
    Gait2354 muscle reaches above the pelvis; psoas fascicles run from the lumbar spine to
    the femur over Gait2354's four most inferior psoas points."""
    trunk, gait = _source_muscles("cyclistFullBodyMuscle"), _source_muscles("gait2354_simbody")
    model = Model.shipped(name)
    for m in model.sidecar.muscles:
        bodies = {p.link for p in m.path}
        if m.group == "Ps":
            femur = f"femur_{m.side}"
            assert [p.link for p in m.path[-4:]] == ["pelvis", "pelvis", femur, femur], m.name
            assert m.path[0].link.startswith("lumbar"), m.name
        elif bodies & {"pelvis", "sacrum"} and any(LEG_BODY.match(b) for b in bodies):
            assert m.name in gait, f"{name}: {m.name} crosses the hip but is not Gait2354's"
        elif any(LEG_BODY.match(b) for b in bodies):
            assert m.name in gait, f"{name}: leg muscle {m.name} is not Gait2354's"
        else:
            assert m.name in trunk, f"{name}: trunk muscle {m.name} is not the trunk model's"
        assert m.uses_wrapping == bool(m.wraps), f"{name}: {m.name} needs a wrap it lacks"


def test_psoas_fibres_keep_their_length_at_neutral():
    """Rigid tendon: fibre-along-tendon length L - l_ts of each psoas fascicle at the neutral
    pose is the trunk model's (the tendon took up the added path)."""
    from pedspine.muscles.geometry import MuscleGeometry

    base, trunk = Model.shipped("adult_male"), Model.shipped("cyclistFullBodyMuscle")

    def fibre(model):
        lengths = MuscleGeometry(model).at(model.pose(), with_moment_arms=False).lengths_m
        return {
            m.name: lengths[i] - m.tendon_slack_length_m
            for i, m in enumerate(model.sidecar.muscles)
            if m.group == "Ps"
        }

    fb, ft = fibre(base), fibre(trunk)
    assert len(fb) == 22 and set(fb) == set(ft)
    for k in fb:
        assert fb[k] == pytest.approx(ft[k], abs=1e-9), k


def _source_wraps(muscle: ET.Element) -> list[tuple[str, tuple[int, int]]]:
    """(wrap object, range) of each PathWrap of a source muscle, in PathWrapSet order."""
    wraps = muscle.find(".//PathWrapSet/objects")
    out = []
    for w in [] if wraps is None else wraps:
        obj = (w.findtext("wrap_object") or "").strip()
        lo, hi = (int(v) for v in (w.findtext("range") or "-1 -1").split())
        out.append((obj, (lo, hi)))
    return out


def _source_wrap_bodies(name: str) -> dict[str, str]:
    """Wrap object -> the body it is on, from a source .osim."""
    root = ET.parse(source_model(name)).getroot()
    out = {}
    for body in root.iter("Body"):
        for w in body.findall("./WrapObjectSet/objects/*"):
            out[w.get("name")] = body.get("name")
    return out


@pytest.mark.parametrize("name", BASE_MODELS)
def test_every_wrapping_muscle_is_kept_with_its_wraps(name):
    """Each muscle of the trunk model that wraps is kept with the source's PathWrapSet (same
    wrap objects, order and ranges, read from the .osim) unless it is a leg muscle, removed with
    the trunk model's legs; the wrap objects are exactly those the kept muscles use, on the
    bodies the source puts them on (none on a replaced leg body); no spinal coordinate and no
    elbow is left to reserves (the triceps and the elbow flexors actuate it both ways)."""
    rep = report(name)
    removed: dict[str, str] = {}
    for c in rep["changes"]:
        if c["kind"] == "muscle" and c["action"] == "removed":
            removed[c["name"]] = removed.get(c["name"], "") + c["reason"] + "; "
    model = Model.shipped(name)
    kept = {m.name: m for m in model.sidecar.muscles}
    n_wrapping = 0
    for mname, el in _source_muscles("cyclistFullBodyMuscle").items():
        source = _source_wraps(el)
        if not source:
            continue
        if any(LEG_BODY.match(b) for b in _osim_bodies(el)):
            assert "leg muscle" in removed.get(mname, ""), f"{name}: {mname} vanished silently"
            continue
        n_wrapping += 1
        assert mname in kept, f"{name}: wrapping muscle {mname} was not kept"
        ours = [(w.surface, w.range) for w in kept[mname].wraps]
        assert ours == source, f"{name}: {mname} wraps {ours}, source {source}"
    assert n_wrapping == 24, f"{name}: {n_wrapping} wrapping trunk-model muscles kept"
    used = {w.surface for m in model.sidecar.muscles for w in m.wraps}
    surfaces = {s.name: s for s in model.sidecar.wrap_surfaces}
    assert set(surfaces) == used, f"{name}: wrap surfaces {sorted(set(surfaces) ^ used)}"
    where = _source_wrap_bodies("cyclistFullBodyMuscle")
    for s in surfaces.values():
        assert s.link == where[s.name], f"{name}: {s.name} on {s.link}, source {where[s.name]}"
        assert not LEG_BODY.match(s.link), f"{name}: {s.name} on a replaced leg body"
    listed = {r["coordinate"] for r in rep["reserve_actuated_coordinates"]}
    assert not listed & {"elbow_flex_r", "elbow_flex_l"}, f"{name}: {sorted(listed)}"
    spine = [c for c in listed if c.endswith(("_FE", "_LB", "_AR"))]
    assert not spine, f"{name}: spine coordinates left to reserves: {spine}"


@pytest.mark.parametrize("name", BASE_MODELS)
def test_muscles_are_paired_left_and_right(name):
    """Every muscle group has as many right as left fascicles and none on no side (midline
    bodies' muscles take the side their points lie on)."""
    groups = report(name)["muscles_per_group_and_side"]
    odd = {g: n for g, n in groups.items() if n.get("none") or n.get("r") != n.get("l")}
    assert not odd, f"{name}: unpaired muscle groups {odd}"


def test_rib_cage_moves_with_the_thoracic_spine():
    """Rib and sternum coordinates are locked: flexing T6/T7 moves rib 7 with thoracic7."""
    model = Model.shipped("adult_male")
    for c in model.coordinates.values():
        if re.match(r"(T\d+_r\d+[RL]_[XYZ]|Sternum)", c.name):
            assert c.pinocchio is None, f"{c.name} is not locked"
    q = model.pose(T6_T7_FE=10.0)
    x = model.body_placements(q)
    rel = np.linalg.inv(x["thoracic7"]) @ x["rib7_R"]
    x0 = model.body_placements(model.pose())
    rel0 = np.linalg.inv(x0["thoracic7"]) @ x0["rib7_R"]
    assert np.allclose(rel, rel0, atol=1e-12)


@pytest.mark.slow
def test_rebuild_gives_the_shipped_files(tmp_path):
    """The build script, on its default sources (urdf/sources), into an empty folder writes
    urdf/base's files up to rounding (outside numbers byte for byte, every number within
    pedspine.number_text's tolerance); written over the shipped files it changes no byte."""
    import importlib.util

    from shipped_files import assert_rebuilt_as_shipped, changed_bytes_in_place, folder_texts

    from pedspine.osim.files import write_all_or_nothing

    spec = importlib.util.spec_from_file_location(
        "build_base_models", REPO / "scripts" / "build_base_models.py"
    )
    script = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(script)
    assert script.main(["--out", str(tmp_path / "empty")]) == 0
    for name in BASE_MODELS:
        shipped = REPO / "urdf" / "base" / name
        built = folder_texts(tmp_path / "empty" / name)
        assert_rebuilt_as_shipped(shipped, built, "python scripts/build_base_models.py")
        changed = changed_bytes_in_place(
            shipped,
            tmp_path / "in_place" / name,
            lambda d, built=built: write_all_or_nothing(d, built),
        )
        assert not changed, f"{name}: rebuilding over the shipped files rewrote {changed}"


def test_build_report_lists_counts_and_changes():
    rep = report("adult_male")
    side = json.loads(
        (REPO / "urdf" / "base" / "adult_male" / "adult_male.sidecar.json").read_text()
    )
    per_group = sum(n for g in rep["muscles_per_group_and_side"].values() for n in g.values())
    assert per_group == len(side["muscles"]) == rep["counts"]["muscles"]
    assert rep["counts"]["bodies"] == len(side["bodies"])
    actions = {(c["kind"], c["action"]) for c in rep["changes"]}
    for need in [("body", "replaced"), ("muscle", "modified"), ("coordinate", "locked")]:
        assert need in actions, need
    assert {c["role"] for c in side["source"]["components"]} == {"trunk", "lower limbs"}
    segments = rep["segments"]
    assert set(segments) == {
        "head",
        "trunk",
        "upper_arm",
        "forearm",
        "hand",
        "thigh",
        "shank",
        "foot",
    }
    total = sum(v["mass_kg"] for k, v in segments.items() if k in ("head", "trunk")) + 2 * sum(
        v["mass_kg"] for k, v in segments.items() if k not in ("head", "trunk")
    )
    assert total == pytest.approx(rep["total_mass_kg"], abs=1e-9), "segments miss a body"
    assert segments["thigh"]["length_m"] == pytest.approx(
        rep["segment_lengths_m"]["thigh"]["model"], abs=1e-12
    )


def test_wrong_sources_are_refused_before_any_work():
    from pedspine.models.base import build_male
    from pedspine.osim import read_osim

    gait = read_osim(source_model("gait2354_simbody"))
    with pytest.raises(ModelMismatchError, match="trunk model has no bodies"):
        build_male(gait, gait)


def test_scale_bodies_moves_what_the_body_carries():
    from pedspine.osim import read_osim
    from pedspine.osim.scale import scale_bodies

    gait = read_osim(source_model("gait2354_simbody"))
    out = scale_bodies(gait, {"tibia_r": 1.1}, {"tibia_r": 4.0})
    ankle = next(j for j in out.joints if j.name == "ankle_r")
    ankle0 = next(j for j in gait.joints if j.name == "ankle_r")
    assert np.allclose(
        ankle.transform_parent_body_to_parent_frame[:3, 3],
        1.1 * ankle0.transform_parent_body_to_parent_frame[:3, 3],
    )
    b, b0 = out.bodies["tibia_r"], gait.bodies["tibia_r"]
    assert np.allclose(b.com_m, 1.1 * b0.com_m)
    assert np.allclose(b.inertia_kg_m2, b0.inertia_kg_m2 * 4.0 / b0.mass_kg)
    assert gait.bodies["tibia_r"].mass_kg == b0.mass_kg  # input untouched
    with pytest.raises(UnknownNameError, match="tibia_x"):
        scale_bodies(gait, {"tibia_x": 1.1})
    with pytest.raises(InvalidValueError, match="tibia_r"):
        scale_bodies(gait, {"tibia_r": -1.0})
