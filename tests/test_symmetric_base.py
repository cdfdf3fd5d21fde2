"""A left-right symmetric model (``load_model(..., symmetric=True)``,
:mod:`pedspine.models.base.symmetric`): the left half is the mirror image of the right half.

Proved outside the symmetriser: Pinocchio's placements of the built model and the muscle
geometry (wraps included) at a pose and its mirror image, the spinal loads of a straight model
standing relaxed (lateral ones 0), and OpenSim 4.6 on the written ``.osim``.
"""

from __future__ import annotations

import copy
from functools import cache

import numpy as np
import pytest
from conftest import requires_opensim

from pedspine import load_model
from pedspine.exceptions import InvalidValueError, SymmetryError
from pedspine.models.base.symmetric import symmetrised
from pedspine.models.base.twins import MIRROR_4, twins
from pedspine.models.pediatric import base_model
from pedspine.muscles.geometry import MuscleGeometry
from pedspine.statics.standing import relaxed_standing

SEX, AGE = "female", 12
#: placements of a body and its twin's mirror image agree to this (m, rotation entries)
PLACEMENT_TOL = 1e-9
#: a left fascicle's length and moment arms equal its right twin's to this (m)
LENGTH_TOL = 1e-9
#: lateral spinal loads of a straight symmetric model standing (N, N·m)
LATERAL_TOL = 1e-6
#: midline coordinates whose value changes sign in the mirror image (lateral translation,
#: lateral bending, axial rotation); any other midline coordinate keeps its value
LATERAL_COORDINATE_SUFFIXES = ("_LB", "_AR", "pelvis_list", "pelvis_rotation", "pelvis_tz")


@cache
def symmetric_model():
    return load_model(SEX, AGE, symmetric=True)


def loaded(osim_model):
    from pedspine.models.base.build import loaded as load

    return load(osim_model)[0]


@cache
def base_twins():
    base = base_model(SEX)
    return base, twins(base, loaded(base))


def mirror_values(values: dict[str, float]) -> dict[str, float]:
    """The mirror image of a pose: ``_r`` and ``_l`` coordinates swap, times the left one's
    sign (the source's left shoulder elevation and rotation turn the other way), lateral
    midline ones change sign (the test's own rule, from the coordinates' names)."""
    sign = base_twins()[1].sign
    out = {}
    for name, v in values.items():
        if name.endswith("_r"):
            out[name[:-2] + "_l"] = sign(name[:-2] + "_l") * v
        elif name.endswith("_l"):
            out[name[:-2] + "_r"] = sign(name) * v
        else:
            out[name] = -v if name.endswith(LATERAL_COORDINATE_SUFFIXES) else v
    return out


def random_pose(model, seed: int) -> dict[str, float]:
    """Every independent coordinate but the pelvis's translations within 40 % of its range
    around the middle (rad, m)."""
    rng = np.random.default_rng(seed)
    out = {}
    for name in model.independent_coordinates:
        if name in ("pelvis_tx", "pelvis_ty", "pelvis_tz"):
            continue
        lo, hi = model.coordinate(name).range_si
        lo, hi = max(lo, -1.0), min(hi, 1.0)
        mid, half = 0.5 * (lo + hi), 0.2 * (hi - lo)
        out[name] = float(rng.uniform(mid - half, mid + half))
    return out


def test_every_element_has_its_twin():
    base, pairs = base_twins()
    sizes = {k: len(getattr(pairs, k)) for k in ("bodies", "joints", "muscles", "wrap_objects",
                                                  "markers", "actuators")}  # fmt: skip
    assert sizes == {"bodies": 28, "joints": 28, "muscles": 243, "wrap_objects": 11,
                     "markers": 14, "actuators": 4}, sizes  # fmt: skip
    assert len(pairs.bodies) * 2 + len(pairs.midline_bodies) == len(base.bodies)
    assert len(pairs.muscles) * 2 == len(base.muscles)
    for right, left, kind in [
        ("femur_r", "femur_l", "bodies"),
        ("rib1_R", "rib1_L", "bodies"),
        ("Abd_R_L1", "Abd_L_L1", "bodies"),
        ("DELT1", "DELT1_l", "muscles"),
        ("trap_cl", "trap_cl_L", "muscles"),
        ("LTpT_T12_r", "LTpT_T12_l", "muscles"),
        ("Cylinder4", "Cylinder9", "wrap_objects"),
        ("TRI_r", "TRI_l", "wrap_objects"),
        ("rasi", "lasi", "markers"),
        ("elbow_r_actuator", "elbow_l_actuator", "actuators"),
    ]:
        assert getattr(pairs, kind)[right] == left, (kind, right, getattr(pairs, kind).get(right))
    assert {"sternum", "pelvis", "thoracic8", "head_neck"} <= set(pairs.midline_bodies)


def test_the_left_half_moves_as_the_right_halfs_mirror_image():
    """Pinocchio's placements of every body at a pose, against its twin's (its own, for a
    midline body) at the mirror pose, mirrored: equal, on the scaled 12-year-old."""
    model = symmetric_model()
    _, pairs = base_twins()
    twin = {**pairs.bodies, **{lf: r for r, lf in pairs.bodies.items()}}
    neutral = model.body_placements(model.configuration({}))
    for seed in (0, 1):
        values = random_pose(model, seed)
        a = model.body_placements(model.configuration(values))
        b = model.body_placements(model.configuration(mirror_values(values)))
        worst = max(
            (float(np.abs(MIRROR_4 @ b[twin.get(n, n)] @ MIRROR_4 - a[n]).max()), n)
            for n in a if n != "sternum"
        )  # fmt: skip
        assert worst[0] < PLACEMENT_TOL, f"{model.name} pose seed {seed}: {worst}"
        # the sternum's frame is not itself symmetric (it hangs from rib 1 right, rigidly):
        # a point fixed in it mirrors onto the point its default-pose mirror map gives
        s0 = neutral["sternum"]
        mirror_map = np.linalg.inv(s0) @ MIRROR_4 @ s0
        point = np.array([0.01, 0.02, 0.03, 1.0])
        off = np.abs(MIRROR_4 @ a["sternum"] @ point - b["sternum"] @ mirror_map @ point).max()
        assert off < PLACEMENT_TOL, f"{model.name} pose seed {seed}: sternum point off by {off}"


def test_a_left_fascicle_is_its_right_twins_mirror_image():
    """Lengths (wraps included) at a pose equal the twin's at the mirror pose; moment arms
    about twin coordinates equal, about lateral midline ones opposite."""
    model = symmetric_model()
    _, pairs = base_twins()
    geometry = MuscleGeometry(model)
    index = {m.name: i for i, m in enumerate(model.sidecar.muscles)}
    coords = list(model.independent_coordinates)
    mirror_coord = {c: next(iter(mirror_values({c: 1.0}))) for c in coords}
    sign = np.array([mirror_values({c: 1.0})[mirror_coord[c]] for c in coords])
    for seed in (2, 3):
        values = random_pose(model, seed)
        a = geometry.at(model.configuration(values))
        b = geometry.at(model.configuration(mirror_values(values)))
        ma, mb = a.moment_arms.toarray(), b.moment_arms.toarray()
        permuted = [coords.index(mirror_coord[c]) for c in coords]
        worst_length = worst_arm = (0.0, "-")
        for r, lf in pairs.muscles.items():
            for x, y in ((r, lf), (lf, r)):
                d = abs(a.lengths_m[index[x]] - b.lengths_m[index[y]])
                worst_length = max(worst_length, (float(d), x))
                arm = np.abs(ma[index[x]] - sign * mb[index[y], permuted]).max()
                worst_arm = max(worst_arm, (float(arm), x))
        assert worst_length[0] < LENGTH_TOL, f"{model.name} seed {seed}: length {worst_length}"
        assert worst_arm[0] < LENGTH_TOL, f"{model.name} seed {seed}: moment arm {worst_arm}"


def test_a_straight_symmetric_model_stands_with_no_lateral_load():
    st = relaxed_standing(symmetric_model())
    assert st.result.check(reserve_share=0.01) == [], st.result.check(reserve_share=0.01)
    worst = max(
        (abs(getattr(lv, q)), f"{lv.label} {q}")
        for lv in st.result.spinal_loads.levels
        for q in ("shear_ml_N", "moment_x_Nm", "moment_y_Nm")
    )
    assert worst[0] < LATERAL_TOL, f"{symmetric_model().name} relaxed standing: {worst}"


def test_left_coordinates_keep_the_sources_signs():
    """Only the source's left shoulder elevation and rotation turn opposite to the mirror of
    their twins (their axes are the right's own vectors); a task written in the source's
    convention (Table A8, Schultz "Hands in front": shoulder rotation +20 right, -20 left)
    puts the symmetric model's hands at mirror images, and the left hand where the shipped
    model puts it (the sources' left arm lies within cm of the mirror image)."""
    from pedspine.tasks import load_task
    from pedspine.tasks.run import task_static_optimization

    _, pairs = base_twins()
    assert {c for c, v in pairs.coordinate_signs.items() if v < 0} == {
        "shoulder_elv_l",
        "shoulder_rot_l",
    }, pairs.coordinate_signs
    task = load_task("idp_schultz_07_arms_forward")
    hands = {}
    for model in (symmetric_model(), load_model(SEX, AGE)):
        _, q, _, _ = task_static_optimization(model, task, age_years=AGE)
        hands[model.name] = model.body_placements(q)
    sym = hands[symmetric_model().name]
    off = float(np.abs(MIRROR_4 @ sym["hand_r"] @ MIRROR_4 - sym["hand_l"])[:3, 3].max())
    assert off < PLACEMENT_TOL, f"{symmetric_model().name} Schultz 7: hands {off} m apart"
    shipped = hands[f"{SEX}_{AGE}"]
    gap = float(np.linalg.norm(sym["hand_l"][:3, 3] - shipped["hand_l"][:3, 3]))
    assert gap < SOURCE_ARM_TOL_M, f"left hand {gap} m from the shipped model's"


#: the sources' left arm lies this close to the mirror image of the right (its points and
#: wraps up to 2.7-5 cm off): a left coordinate of the wrong sign puts the hand 0.34 m away
SOURCE_ARM_TOL_M = 0.1
#: a left fascicle's points move at most this far (m) from the source's left fascicle when the
#: mirror of its right twin replaces it, but for the one the sources put on the wrong side
PAIRED_FASCICLE_TOL_M = 0.06


def test_every_left_fascicle_replaces_the_one_beside_it():
    """An independent check of the pairing: each left fascicle's new path lies within a few
    cm of the source's left fascicle of that name (a wrong twin would be far away), but
    ``LTpT_T12_l``, which the sources run on the right (10 cm from its mirror image)."""
    from pedspine.models.base.symmetric import moved_m, new_placements

    base, pairs = base_twins()
    model = loaded(base)
    placements = model.body_placements(model.configuration({}))
    sym, _ = symmetrised(base, model)
    after = new_placements(pairs, placements)
    old, new = ({m.name: m for m in x.muscles} for x in (base, sym))
    moved = {
        lf: moved_m([(p.body, p.location_m) for p in old[lf].path],
                    [(p.body, p.location_m) for p in new[lf].path], placements, after)
        for lf in pairs.muscles.values()
    }  # fmt: skip
    far = {n: round(d, 4) for n, d in moved.items() if d > PAIRED_FASCICLE_TOL_M}
    assert set(far) == {"LTpT_T12_l"} and far["LTpT_T12_l"] > 0.09, far


@pytest.mark.parametrize("value", ["yes", 1, None])
def test_symmetric_must_be_a_bool(value):
    with pytest.raises(InvalidValueError, match="symmetric"):
        load_model(SEX, AGE, symmetric=value)


def test_an_asymmetric_midline_or_a_lone_element_is_refused():
    base, _ = base_twins()
    bent = copy.deepcopy(base)
    joint = next(j for j in bent.joints if j.name == "L3_L4_IVDjnt")
    joint.transform_parent_body_to_parent_frame[2, 3] += 1e-3
    with pytest.raises(
        SymmetryError,
        match=r"midline joint 'L3_L4_IVDjnt': its frames or axes are up to 0\.001 \(m",
    ):
        symmetrised(bent, loaded(bent))
    leaning = copy.deepcopy(base)
    leaning.coordinates["pelvis_list"].default_si = 0.01
    with pytest.raises(
        SymmetryError, match=r"midline body 'pelvis': lies 0.01 .* at the default pose"
    ):
        symmetrised(leaning, loaded(leaning))
    lone = copy.deepcopy(base)
    lone.muscles = [m for m in lone.muscles if m.name != "DELT1_l"]
    with pytest.raises(SymmetryError, match=r"muscles: no left-right twin for \['DELT1'\]"):
        symmetrised(lone, loaded(lone))


@requires_opensim
@pytest.mark.opensim
@pytest.mark.slow
def test_opensim_moves_the_written_model_symmetrically(tmp_path):
    """The written ``.osim`` of a symmetric model in OpenSim 4.6, at a pose and at its mirror
    image: every body's placement the mirror image of its twin's."""
    from test_osim_vs_opensim import pose_both

    from pedspine.models.catalogue import write_model
    from pedspine.osim.peer import OpenSimPeer

    folder = write_model(tmp_path, SEX, AGE, symmetric=True)
    peer = OpenSimPeer(folder / f"{folder.name}.osim")
    model = symmetric_model()
    _, pairs = base_twins()
    twin = {**pairs.bodies, **{lf: r for r, lf in pairs.bodies.items()}}
    values = random_pose(model, 4)
    pose_both(model, peer, values)
    a = peer.body_placements()
    pose_both(model, peer, mirror_values(values))
    b = peer.body_placements()
    worst = max(
        (float(np.abs(MIRROR_4 @ b[twin.get(n, n)] @ MIRROR_4 - a[n]).max()), n)
        for n in a if n != "sternum"
    )  # fmt: skip
    assert worst[0] < 1e-6, f"{folder.name} in OpenSim: {worst}"
    text = (folder / f"{folder.name}.build_report.json").read_text()
    assert "left-right symmetry" in text and "LTpT_T12_l" in text
    assert "shoulder_elv_l, shoulder_rot_l opposite" in text
    assert (
        "Left-right symmetric: the base model's left half"
        in (folder / f"{folder.name}.card.md").read_text()
    )
