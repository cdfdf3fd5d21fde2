"""Clinical sagittal parameters as spine input (issue 21): thoracic kyphosis (T4-T12), lumbar
lordosis (L1-S1), pelvic incidence, tilt and sacral slope.

Measured back here from Pinocchio's placements and markers, independently of the code under
test: a vertebra's endplate line on the lateral view is its body's anterior axis projected on
the sagittal plane; the sacral endplate is the line through its two markers; pelvic tilt is
the angle between the vertical and the line from the hip centres' mid-point to the endplate
centre (docs/spine_alignment.md). Expected values are the inputs and Table A4.
"""

from __future__ import annotations

import math
from functools import cache

import numpy as np
import pytest

from pedspine import load_model
from pedspine.exceptions import SpineInputError
from pedspine.models import paper_tables as pt
from pedspine.models.sagittal import Sagittal
from pedspine.models.spine_measures import measure_spine

ANGLE_TOL_DEG = 0.5  # measured back (issue 21)
ZERO_TOL_DEG = 1e-9  # a sagittal profile bends nothing laterally
SEX, AGE = "female", 12
PROFILE = Sagittal(thoracic_kyphosis_deg=48.0, lumbar_lordosis_deg=58.0, pelvic_tilt_deg=12.0)


@cache
def model(kind: str):
    if kind == "straight":
        return load_model(SEX, AGE)
    if kind == "profile":
        return load_model(SEX, AGE, spine=PROFILE)
    return load_model(SEX, AGE, spine=Sagittal(pelvic_incidence_deg=55.0, sacral_slope_deg=44.0))


def line_deg(x, body: str) -> float:
    r = x[body][:3, :3]
    return math.degrees(math.atan2(r[1, 0], r[0, 0]))


def measured(m) -> dict[str, float]:
    q = m.pose()
    x, mk = m.body_placements(q), m.marker_positions(q)
    a, p = mk["sacral_endplate_anterior"], mk["sacral_endplate_posterior"]
    ss = math.degrees(math.atan2(p[1] - a[1], a[0] - p[0]))
    hips = (x["femur_r"][:3, 3] + x["femur_l"][:3, 3]) / 2
    centre = (a + p) / 2
    tilt = math.degrees(math.atan2(hips[0] - centre[0], centre[1] - hips[1]))
    return {
        "TK": line_deg(x, "thoracic12") - line_deg(x, "thoracic4"),
        "LL": line_deg(x, "lumbar1") + ss,
        "SS": ss,
        "PT": tilt,
        "PI": tilt + ss,
    }


def test_a_profile_is_measured_back():
    got = measured(model("profile"))
    table = pt.alignment_deg(AGE)
    want = {"TK": 48.0, "LL": 58.0, "PT": 12.0}
    # PT alone keeps Table A4's pelvic incidence (a person's morphological constant)
    want["PI"] = table.pelvic_incidence_deg
    want["SS"] = want["PI"] - want["PT"]
    for k, v in want.items():
        assert abs(got[k] - v) < ANGLE_TOL_DEG, f"{SEX} {AGE} {PROFILE.label()}: {k} {got[k]:.4f}"
    mine = measure_spine(model("profile"))
    assert abs(mine.thoracic_kyphosis_deg - got["TK"]) < 1e-9, mine.thoracic_kyphosis_deg
    assert abs(mine.lumbar_lordosis_deg - got["LL"]) < 1e-9, mine.lumbar_lordosis_deg


@pytest.mark.slow
def test_pelvic_incidence_and_slope_give_the_tilt():
    got = measured(model("pelvis"))
    for k, v in {"PI": 55.0, "SS": 44.0, "PT": 11.0}.items():
        assert abs(got[k] - v) < ANGLE_TOL_DEG, f"{SEX} {AGE} PI 55 SS 44: {k} {got[k]:.4f}"


def test_the_rule_keeps_table_a4s_shape_and_bends_nothing_laterally():
    """Equal shares: each thoracic (lumbar) level differs from the straight model's by the same
    angle; no level gains lateral bending or axial rotation."""
    a, b = measure_spine(model("straight")), measure_spine(model("profile"))
    for region in (
        [f"T{i}/T{i + 1}" for i in range(4, 12)],
        ["L1/L2", "L2/L3", "L3/L4", "L4/L5"],
    ):
        d = [b.levels_deg[lv][0] - a.levels_deg[lv][0] for lv in region]
        assert max(d) - min(d) < 1e-6, f"{PROFILE.label()}: unequal shares {d}"
    lateral = [abs(v) for lb_ar in b.levels_deg.values() for v in lb_ar[1:]]
    assert max(lateral) < ZERO_TOL_DEG, max(lateral)


BALANCE_TOL_M = 1e-3  # issue 21: centres within 1 mm
LEVEL_TOL_DEG = 0.1  # issue 21: per-level angles within 0.1 deg


def balance(m) -> tuple[float, float]:
    """(C7/T1 joint centre's distance in front of the L5/S1 one in m, T1's sagittal angle in
    deg) measured from the placements: the joint centres are head_neck's and lumbar5's
    origins."""
    x = m.body_placements(m.pose())
    return float(x["head_neck"][0, 3] - x["lumbar5"][0, 3]), line_deg(x, "thoracic1")


@pytest.mark.parametrize("kind", ["profile", "pelvis"])
def test_the_spine_compensates_back_to_the_straight_models_balance(kind):
    """A profile's kyphosis, lordosis or pelvis moves C7/T1 and turns T1; the free levels
    (T1/T2-T3/T4, T12/L1: equal shares in each) bring C7/T1 back over L5/S1 as far in front as
    in the straight model, and T1 (which carries the head) back to its orientation."""
    m, ref = model(kind), model("straight")
    (x, t1), (x_ref, t1_ref) = balance(m), balance(ref)
    assert abs(x - x_ref) < BALANCE_TOL_M, f"{m.name}: C7/T1 {x * 1e3:.2f} mm vs {x_ref * 1e3:.2f}"
    assert abs(t1 - t1_ref) < LEVEL_TOL_DEG, f"{m.name}: T1 {t1:.3f} deg vs {t1_ref:.3f}"
    a, b = measure_spine(ref), measure_spine(m)
    upper = [b.levels_deg[lv][0] - a.levels_deg[lv][0] for lv in ("T1/T2", "T2/T3", "T3/T4")]
    assert max(upper) - min(upper) < 1e-6, f"{m.name}: unequal upper thoracic shares {upper}"
    moved = abs(upper[0]) + abs(b.levels_deg["T12/L1"][0] - a.levels_deg["T12/L1"][0])
    assert moved > 1.0, f"{m.name}: no compensation ({moved:.3f} deg) to test"


@pytest.mark.slow
def test_the_card_names_the_compensation(tmp_path):
    from pedspine.models.catalogue import write_model

    folder = write_model(tmp_path, SEX, AGE, spine=PROFILE)
    card = (folder / f"{folder.name}.card.md").read_text()
    assert "sagittal compensation (FE, equal share per level): T1/T2-T3/T4" in card, card[-900:]


def test_the_girl_keeps_her_size_and_stands():
    from pedspine.statics.standing import relaxed_standing

    m, ref = model("profile"), model("straight")
    assert abs(m.total_mass_kg() - ref.total_mass_kg()) < 1e-6 * ref.total_mass_kg()
    st = relaxed_standing(m)
    assert st.result.check(reserve_share=0.01) == [], f"{m.name}: {st.result.check(0.01)}"


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("thoracic_kyphosis = 40", r"key thoracic_kyphosis = 'thoracic_kyphosis'.*did you mean"),
        ("lumbar_lordosis_deg = 140", r"key lumbar_lordosis_deg = 140.*-30 to 100"),
        ("pelvic_tilt_deg = 'ten'", r"key pelvic_tilt_deg = 'ten'"),
        ("pelvic_incidence_deg = 50\npelvic_tilt_deg = 10\nsacral_slope_deg = 30",
         r"PI = PT \+ SS"),
    ],
)  # fmt: skip
def test_bad_sagittal_input_is_one_clear_line_before_any_work(tmp_path, monkeypatch, text, match):
    import pedspine.models.load as load_module

    def work(*args, **kwargs):
        raise AssertionError("a model was built from a bad spine")

    monkeypatch.setattr(load_module, "build_pediatric", work)
    path = tmp_path / "spine.toml"
    path.write_text("[sagittal]\n" + text + "\n")
    with pytest.raises(SpineInputError, match=match) as err:
        load_model(SEX, AGE, spine=path)
    assert "\n" not in str(err.value) and str(path) in str(err.value), str(err.value)


def test_a_toml_file_gives_curves_and_a_profile(tmp_path):
    from pedspine.models.spine_input import read_spine

    path = tmp_path / "spine.toml"
    path.write_text(
        '[sagittal]\nthoracic_kyphosis_deg = 30\n\n[[curve]]\nupper_end = "T5"\n'
        'lower_end = "T12"\napex = "T8"\ncobb_deg = 30\nconvex_side = "right"\n'
    )
    spec = read_spine(path)
    assert spec.sagittal == Sagittal(thoracic_kyphosis_deg=30.0)
    assert [c.label() for c in spec.curves] == ["R30T5-T12"]
    path.write_text("[sagital]\nthoracic_kyphosis_deg = 30\n")
    with pytest.raises(SpineInputError, match=r"keys = \['sagital'\]"):
        read_spine(path)
    assert np.isfinite(measure_spine(model("straight")).lumbar_lordosis_deg)
