"""A child's own 3-D spine (issue 21): per-level LB/AR offsets, scoliotic curves from clinical
parameters, and the model measuring itself back.

Independent of the code under test where it matters: per-level angles are decomposed here with
scipy (``Rotation.as_euler("ZXY")``, intrinsic: FE about z, then LB about x, then AR about y) from
Pinocchio's body placements; Cobb angles are measured here from two-point endplate lines (the
lateral ends of a vertebra's endplate, 2 cm either side of its centre along its body's z axis,
projected on the frontal plane y-z, as a radiologist draws them on a PA radiograph); apical
rotation from an anterior point projected on the transverse plane. Expected values are the
inputs (the user's Cobb angle, rotation, offsets) and Table A4 (``paper_tables``).
"""

from __future__ import annotations

import math
from functools import cache

import numpy as np
import pytest
from conftest import requires_opensim, slow_except
from scipy.spatial.transform import Rotation

from pedspine import Model, load_model
from pedspine.exceptions import InvalidValueError, SpineInputError, UnknownNameError
from pedspine.models import paper_tables as pt
from pedspine.models.catalogue import write_model
from pedspine.models.pediatric import build_pediatric
from pedspine.models.recipe import check_offsets, recipe_for, with_offsets
from pedspine.models.scoliosis import (
    Curve,
    compensation_regions,
    curve_offsets_deg,
    read_curves,
    vertebra_offsets_m,
)
from pedspine.models.spine_measures import measure_spine
from pedspine.statics.standing import relaxed_standing

LEVEL_TOL_DEG = 0.1  # per-level angles reproduced (issue 21)
COBB_TOL_DEG = 0.5  # Cobb angle and apical rotation measured back (issue 21)
MIRROR_TOL = 1e-6  # N and N·m: a left curve's loads mirror a right curve's (issue 21)
ZERO_TOL_DEG = 1e-9  # levels without an offset keep LB = AR = 0
RIGID_TOL = 1e-9  # ribs, sternum, shoulder girdle keep their orientation on their vertebra
RESERVE_SHARE = 0.01  # as tests/test_pediatric_models.py: reserves below 1 % of body weight
ENDPLATE_HALF_WIDTH_M = 0.02
PLUMB_TOL_M = 0.001  # compensation: C7/T1 over L5/S1 (as the 1 mm for centres)

SEX, AGE = "female", 12
RIGHT_40 = Curve("T5", "T12", "T8", 40.0, "right", 15.0)
LEFT_40 = Curve("T5", "T12", "T8", 40.0, "left", 15.0)
DOUBLE = (
    Curve("T5", "T11", "T8", 30.0, "right", 10.0),
    Curve("T11", "L4", "L1", 25.0, "left", 8.0),
)
STATURE_REL_TOL = MASS_REL_TOL = 0.005  # as tests/test_load_model.py
OFFSETS = {"T8_T9.LB": 5.0, "T3_T4.LB": -3.0, "T3_T4.AR": 2.0, "L2_L3.AR": -4.0, "L4_L5": 3.0}
BODY = {"T": "thoracic", "L": "lumbar"}


def body(vertebra: str) -> str:
    return "sacrum" if vertebra == "S1" else BODY[vertebra[0]] + vertebra[1:]


@cache
def model(kind: str):
    if kind == "offsets":
        return load_model(SEX, AGE, alignment_offset_deg=OFFSETS)
    if kind == "straight":
        return load_model(SEX, AGE)
    if kind == "double":
        return load_model(SEX, AGE, spine=DOUBLE)
    return load_model(SEX, AGE, spine=[{"right": RIGHT_40, "left": LEFT_40}[kind]])


def placements(m):
    return m.body_placements(m.pose())


def levels_zxy(m) -> dict[str, np.ndarray]:
    """Level label -> (FE, LB, AR) deg, decomposed here (module docstring)."""
    x = placements(m)
    out = {}
    for label in pt.alignment_deg(AGE).segmental_deg:
        sup, inf = label.split("/")
        rel = x[body(inf)][:3, :3].T @ x[body(sup)][:3, :3]
        out[label] = Rotation.from_matrix(rel).as_euler("ZXY", degrees=True)
    return out


def frontal_line_deg(x, vertebra: str) -> float:
    """Angle from horizontal of the endplate line (right end minus left end) on the PA view."""
    t = x[body(vertebra)]
    half = ENDPLATE_HALF_WIDTH_M * t[:3, 2]
    right, left = t[:3, 3] + half, t[:3, 3] - half
    return math.degrees(math.atan2(right[1] - left[1], right[2] - left[2]))


def cobb_here(m, upper: str, lower: str) -> float:
    x = placements(m)
    return abs(frontal_line_deg(x, upper) - frontal_line_deg(x, lower))


def rotation_to_right_deg(m, vertebra: str) -> float:
    t = placements(m)[body(vertebra)]
    front = t[:3, 3] + 0.03 * t[:3, 0]
    return math.degrees(math.atan2(front[2] - t[2, 3], front[0] - t[0, 3]))


# --- offsets per level and axis -----------------------------------------------------------------


def test_offset_keys_name_level_and_axis():
    got = check_offsets({"T8_T9": 1, "T7/T8.FE": 2, "T8_T9.LB": 3, "L1_L2.AR": -4})
    assert got == {"T8/T9": 1.0, "T7/T8": 2.0, "T8/T9.LB": 3.0, "L1/L2.AR": -4.0}
    with pytest.raises(UnknownNameError, match="alignment axis 'XX'"):
        check_offsets({"T8_T9.XX": 1})
    with pytest.raises(UnknownNameError, match="T13_T14"):
        check_offsets({"T13_T14.LB": 1})
    with pytest.raises(InvalidValueError, match="twice"):
        check_offsets({"T8_T9": 1, "T8/T9.FE": 2})


def test_given_offsets_are_reproduced_per_level_and_axis():
    """FE = Table A4 + offset, LB and AR = the offsets, every other LB/AR 0 (L5/S1's FE is
    relative to the sacral endplate, checked by the sagittal tests; its LB/AR here)."""
    got = levels_zxy(model("offsets"))
    table = pt.alignment_deg(AGE).segmental_deg
    offsets = check_offsets(OFFSETS)
    bad = []
    for label, (fe, lb, ar) in got.items():
        want_fe = table[label] + offsets.get(label, 0.0)
        want_lb, want_ar = offsets.get(f"{label}.LB", 0.0), offsets.get(f"{label}.AR", 0.0)
        tol = LEVEL_TOL_DEG if (want_lb or want_ar) else ZERO_TOL_DEG
        if label != "L5/S1" and abs(fe - want_fe) > LEVEL_TOL_DEG:
            bad.append(f"{label} FE {fe:.4f} vs {want_fe}")
        if abs(lb - want_lb) > tol or abs(ar - want_ar) > tol:
            bad.append(f"{label} LB {lb:.4f} vs {want_lb}, AR {ar:.4f} vs {want_ar}")
    assert not bad, f"{SEX} {AGE} with {OFFSETS}: " + "; ".join(bad)


@pytest.mark.parametrize("kind", ["offsets", "right"])
def test_ribs_sternum_and_shoulder_girdle_move_with_their_vertebrae(kind):
    """Each rib keeps its orientation relative to its vertebra, the sternum, clavicles and
    scapulae theirs relative to T1 (their welds move with the bodies)."""
    x0, x1 = placements(model("straight")), placements(model(kind))
    carried = {f"rib{i}_{s}": f"thoracic{i}" for i in range(1, 13) for s in "RL"}
    carried.update(dict.fromkeys(["sternum", "clavicle_R", "clavicle_L"], "thoracic1"))
    carried.update(dict.fromkeys(["scapula_R", "scapula_L"], "thoracic1"))
    worst = max(
        float(np.abs(x0[v][:3, :3].T @ x0[b][:3, :3] - x1[v][:3, :3].T @ x1[b][:3, :3]).max())
        for b, v in carried.items()
    )
    assert worst < RIGID_TOL, f"{SEX} {AGE} {kind}: a carried body turned on its vertebra {worst}"


@pytest.mark.slow
def test_a_straight_spine_is_todays_model_byte_for_byte():
    """Zero LB and AR at every level (and a Cobb-0 curve) build the same URDF, sidecar and
    .osim as the sagittal-only recipe."""
    plain = recipe_for(SEX, 6)
    zeros = {f"{lv}.{ax}": 0.0 for lv in plain.segmental_deg for ax in ("LB", "AR")}
    flat = Curve("T5", "T12", "T8", 0.0, "right", 0.0)
    curve = curve_offsets_deg([flat], plain.segmental_deg, plain.sacral_slope_deg)
    assert curve and all(v == 0 for v in curve.values()), curve
    want = build_pediatric(plain, "female_06").files()
    for offsets in (zeros, curve):
        got = build_pediatric(with_offsets(plain, offsets), "female_06").files()
        for f in ("female_06.urdf", "female_06.sidecar.json", "female_06.osim"):
            assert got[f] == want[f], f"female_06 with zero LB/AR: {f} differs"


# --- a scoliosis from clinical parameters -------------------------------------------------------


@pytest.mark.parametrize("kind", ["right", "left"])
def test_a_curve_is_measured_back(kind):
    curve = {"right": RIGHT_40, "left": LEFT_40}[kind]
    m = model(kind)
    cobb = cobb_here(m, curve.upper_end, curve.lower_end)
    rot = rotation_to_right_deg(m, curve.apex) * (1 if kind == "right" else -1)
    assert abs(cobb - curve.cobb_deg) < COBB_TOL_DEG, f"{m.name}: Cobb {cobb:.4f} deg"
    assert abs(rot - curve.apical_rotation_deg) < COBB_TOL_DEG, f"{m.name}: apex turned {rot}"
    mine = measure_spine(m, [curve]).curves[0]
    assert mine.convex_side == kind and abs(mine.cobb_deg - cobb) < 1e-9, (m.name, mine)
    # the curve's levels carry what the rule gave, the rest none
    recipe = recipe_for(SEX, AGE)
    straight = vertebra_offsets_m(model("straight"))
    want = curve_offsets_deg(
        [curve], recipe.segmental_deg, recipe.sacral_slope_deg, offsets_m=straight
    )
    got = levels_zxy(m)
    lb = [got[lv][1] for lv in curve.levels]
    assert max(lb) - min(lb) < LEVEL_TOL_DEG, f"{m.name}: unequal LB shares {lb}"
    assert (np.array(lb) < 0).all() == (kind == "right"), f"{m.name}: LB signs {lb}"
    for label, (_, lb_, ar_) in got.items():
        w_lb, w_ar = want.get(f"{label}.LB", 0.0), want.get(f"{label}.AR", 0.0)
        assert abs(lb_ - w_lb) < LEVEL_TOL_DEG and abs(ar_ - w_ar) < LEVEL_TOL_DEG, (
            f"{m.name} {label}: LB {lb_:.4f} vs {w_lb:.4f}, AR {ar_:.4f} vs {w_ar:.4f}"
        )


@pytest.mark.parametrize("kind", slow_except(["right", "left", "double"], ["right", "left"]))
def test_the_trunk_is_brought_back_over_the_pelvis(kind):
    """Compensation (docs/spine_alignment.md): the C7/T1 joint centre over the L5/S1 one and
    T1's endplate line level on the PA view, measured here from the placements; the levels
    above and below the curves bend by equal shares."""
    m = model(kind)
    curves = DOUBLE if kind == "double" else [{"right": RIGHT_40, "left": LEFT_40}[kind]]
    x = placements(m)
    offset_m = x["head_neck"][2, 3] - x["lumbar5"][2, 3]
    assert abs(offset_m) < PLUMB_TOL_M, f"{m.name}: C7/T1 {offset_m * 1000:.3f} mm off the CSVL"
    tilt = frontal_line_deg(x, "T1")
    assert abs(tilt) < LEVEL_TOL_DEG, f"{m.name}: T1 endplate line {tilt:.4f} deg"
    got = levels_zxy(m)
    for region in compensation_regions(curves):
        lb = [got[lv][1] for lv in region]
        assert max(lb) - min(lb) < LEVEL_TOL_DEG, f"{m.name}: unequal compensation {lb}"
        assert abs(lb[0]) > LEVEL_TOL_DEG, f"{m.name}: no compensation over {region}"


def test_a_double_curve_is_measured_back_and_the_girl_keeps_her_size():
    """A right thoracic and a left thoracolumbar curve sharing T11: each Cobb angle and apical
    rotation measured back; stature (vertex above the lowest foot origin) and mass Table A1/A2's."""
    m = model("double")
    for c in DOUBLE:
        cobb = cobb_here(m, c.upper_end, c.lower_end)
        rot = rotation_to_right_deg(m, c.apex) * (1 if c.convex_side == "right" else -1)
        assert abs(cobb - c.cobb_deg) < COBB_TOL_DEG, f"{m.name} {c.label()}: Cobb {cobb:.4f}"
        assert abs(rot - c.apical_rotation_deg) < COBB_TOL_DEG, f"{m.name} {c.label()}: {rot}"
    q = m.pose()
    x, mk = m.body_placements(q), m.marker_positions(q)
    floor = min(float(x[b][1, 3]) for b in x if b.startswith(("calcn", "toes")))
    stature = float(mk["vertex"][1]) - floor
    want_h, want_m = pt.height_m(SEX, AGE), pt.mass_kg(SEX, AGE)
    assert abs(stature / want_h - 1) < STATURE_REL_TOL, f"{m.name}: stature {stature:.4f} m"
    assert abs(m.total_mass_kg() / want_m - 1) < MASS_REL_TOL, f"{m.name}: {m.total_mass_kg()} kg"


def test_straight_model_has_no_curve_and_no_plumb_offset():
    s = measure_spine(model("straight"), [RIGHT_40])
    assert s.curves[0].cobb_deg < ZERO_TOL_DEG and abs(s.c7_coronal_offset_m) < 1e-12, s.curves


def test_a_left_curve_is_the_exact_mirror_image_of_a_right_one():
    """Every vertebra of the left-curve model is the right-curve model's mirrored in the
    sagittal plane (z -> -z): positions and orientations, to rounding."""
    xr, xl = placements(model("right")), placements(model("left"))
    mirror = np.diag([1.0, 1.0, -1.0])
    worst = max(
        max(
            float(np.abs(mirror @ xr[b][:3, 3] - xl[b][:3, 3]).max()),
            float(np.abs(mirror @ xr[b][:3, :3] @ mirror - xl[b][:3, :3]).max()),
        )
        for b in xr
        if b.startswith(("thoracic", "lumbar"))
    )
    assert worst < MIRROR_TOL, f"{SEX} {AGE}: left curve off the right one's mirror by {worst}"
    sr, sl = (measure_spine(model(k), [RIGHT_40]) for k in ("right", "left"))
    assert abs(sr.c7_coronal_offset_m + sl.c7_coronal_offset_m) < MIRROR_TOL


@cache
def standing(kind: str):
    return relaxed_standing(model(kind))


def mirror_defects(right, left) -> list[tuple[float, str]]:
    """(|right -/+ left|, where) per level and load: lateral ones should change sign."""
    lateral = ("shear_ml_N", "moment_x_Nm", "moment_y_Nm")
    out = []
    for r, lf in zip(
        right.result.spinal_loads.levels, left.result.spinal_loads.levels, strict=True
    ):
        for q in (*lateral, "compression_N", "shear_ap_N", "moment_z_Nm"):
            a, b = getattr(r, q), getattr(lf, q)
            out.append((abs(a - (-b if q in lateral else b)), f"{r.label} {q} {a:.6g} vs {b:.6g}"))
    return out


def test_the_scoliotic_girl_stands():
    for kind in ("right", "left"):
        st = standing(kind)
        problems = st.result.check(reserve_share=RESERVE_SHARE)
        assert problems == [], f"{st.model_name} relaxed standing: {problems}"


#: the base models are not exactly left-right symmetric (the adult sources: paired muscles'
#: maximal forces differ by up to 0.08 %, a straight female_12 standing relaxed carries lateral
#: shears of up to 0.08 N and lateral gravity moments of up to 1e-4 N·m where symmetry gives 0),
#: so mirrored curves agree only to this: 1 % of the level's compression, 0.05 N·m
MIRROR_SOURCE_REL, MIRROR_SOURCE_NM = 0.01, 0.05


def test_a_left_curve_mirrors_a_right_ones_loads_to_the_base_models_symmetry():
    right, left = standing("right"), standing("left")
    bad = []
    for (d, where), r in zip(
        mirror_defects(right, left),
        [r for r in right.result.spinal_loads.levels for _ in range(6)],
        strict=True,
    ):
        tol = MIRROR_SOURCE_NM if "Nm" in where else MIRROR_SOURCE_REL * r.compression_N
        if d > tol:
            bad.append(where)
    assert not bad, "left vs right 40 deg thoracic curve, relaxed standing: " + "; ".join(bad)


@cache
def symmetric_standing(kind: str):
    curve = {"right": RIGHT_40, "left": LEFT_40}[kind]
    return relaxed_standing(load_model(SEX, AGE, spine=[curve], symmetric=True))


def test_a_left_curve_mirrors_a_right_ones_loads_within_1e_6_on_a_symmetric_model():
    """Issue 21's 1e-6, on models built with ``symmetric=True`` (the base model's left half
    the mirror image of its right half: pedspine.models.base.symmetric)."""
    right, left = symmetric_standing("right"), symmetric_standing("left")
    for st in (right, left):
        assert st.result.check(reserve_share=RESERVE_SHARE) == [], st.model_name
    worst = max(mirror_defects(right, left))
    assert worst[0] < MIRROR_TOL, f"{right.model_name} vs {left.model_name}: {worst}"


@requires_opensim
@pytest.mark.opensim
@pytest.mark.slow
def test_opensim_measures_the_same_curve(tmp_path):
    """The scoliotic model's written .osim (write_model) in OpenSim 4.6 at its default pose:
    body placements equal the written URDF + sidecar's, and the Cobb angle measured on
    OpenSim's vertebrae is the input's."""
    from test_osim_vs_opensim import pose_both

    from pedspine.osim.peer import OpenSimPeer

    folder = write_model(tmp_path, SEX, AGE, spine=[RIGHT_40])
    peer = OpenSimPeer(folder / f"{folder.name}.osim")
    m = Model.load(folder / f"{folder.name}.sidecar.json", check_schema=False)
    q, _, data = pose_both(m, peer, {})
    ours, theirs = m.body_placements(q, data), peer.body_placements()
    worst = max(float(np.abs(ours[b] - theirs[b]).max()) for b in m.bodies)
    assert worst < 1e-6, f"scoliotic {SEX} {AGE}: OpenSim differs by {worst}"
    tilt = {v: frontal_line_deg(theirs, v) for v in (RIGHT_40.upper_end, RIGHT_40.lower_end)}
    cobb = abs(tilt[RIGHT_40.upper_end] - tilt[RIGHT_40.lower_end])
    assert abs(cobb - RIGHT_40.cobb_deg) < COBB_TOL_DEG, f"OpenSim measures Cobb {cobb:.4f} deg"


@pytest.mark.slow
def test_a_spine_model_is_written_with_its_card(tmp_path):
    """write_model: the files of the model load_model builds, the card with the spine as
    measured back (the Cobb angle and rotation given, C7/T1 over the sacrum)."""
    folder = write_model(tmp_path, SEX, AGE, spine=[RIGHT_40])
    assert folder.name == model("right").name
    names = {p.name for p in folder.iterdir()}
    for suffix in (".urdf", ".sidecar.json", ".osim", ".card.md", ".build_report.json"):
        assert folder.name + suffix in names, names
    written = Model.load(folder / f"{folder.name}.sidecar.json", check_schema=False)
    a, b = placements(written), placements(model("right"))
    worst = max(float(np.abs(a[k] - b[k]).max()) for k in b)
    assert worst < 1e-9, f"{folder.name}: written model differs by {worst}"
    card = (folder / f"{folder.name}.card.md").read_text()
    assert "| T5-T12 (apex T8) | 40.00 | right | 15.00 |" in card, card[-600:]
    assert "C7/T1 plumb line +0.00 mm to the right" in card, card[-600:]


# --- bad input ----------------------------------------------------------------------------------

GOOD = "upper_end,lower_end,apex,cobb_deg,convex_side,apical_rotation_deg\n"


@pytest.mark.parametrize(
    ("row", "match"),
    [
        ("T13,T12,T8,40,right,10", r"spine.csv row 1, column upper_end = 'T13'.*did you mean"),
        ("T5,T12,T8,95,right,10", r"spine.csv row 1, column cobb_deg = '95'.*0 to 90"),
        ("T5,T12,T8,-1,right,10", r"column cobb_deg = '-1'"),
        ("T12,T5,T8,40,right,10", r"columns upper_end/lower_end = 'T12-T5'.*cranial"),
        ("T5,T12,T12,40,right,10", r"column apex = 'T12'.*strictly between"),
        ("T5,T12,T8,40,rigth,10", r"column convex_side = 'rigth'.*'right'"),
    ],
)
def test_bad_curves_are_one_clear_line_before_any_work(tmp_path, monkeypatch, row, match):
    import pedspine.models.load as load_module

    def work(*args, **kwargs):
        raise AssertionError("a model was built from a bad spine")

    monkeypatch.setattr(load_module, "build_pediatric", work)
    path = tmp_path / "spine.csv"
    path.write_text(GOOD + row + "\n")
    with pytest.raises(SpineInputError, match=match) as err:
        load_model(SEX, AGE, spine=path)
    assert "\n" not in str(err.value) and err.value.value is not None


def test_toml_curves_and_overlaps(tmp_path):
    path = tmp_path / "spine.toml"
    path.write_text(
        '[[curve]]\nupper_end = "T5"\nlower_end = "T11"\napex = "T8"\ncobb_deg = 30\n'
        'convex_side = "right"\napical_rotation_deg = 10\n'
        '[[curve]]\nupper_end = "T11"\nlower_end = "L4"\napex = "L1"\ncobb_deg = 25\n'
        'convex_side = "left"\n'
    )
    curves = read_curves(path)
    assert [c.label() for c in curves] == ["R30T5-T11", "L25T11-L4"]
    path.write_text(path.read_text().replace('upper_end = "T11"', 'upper_end = "T10"'))
    with pytest.raises(SpineInputError, match=r"row 2.*share no level \(T10/T11"):
        read_curves(path)
