"""``pedspine.load_model``: whole ages are the shipped files, fractional ages lie between their
neighbours, subject models have the asked size, the shipped files rebuild (up to rounding; in
place byte for byte), and bad
input is refused before any work.

Measured with the landmarks of ``tests/test_pediatric_models.py`` (stature: vertex above the
lowest calcn/toes origin; thigh: femur to tibia origin; Table A4 angles from the body frames and
the sacral endplate markers); expectations from :mod:`pedspine.models.paper_tables`.
"""

from __future__ import annotations

import math

import pytest
from conftest import REPO
from test_pediatric_models import (
    MASS_REL_TOL,
    SEGMENT_REL_TOL,
    STATURE_REL_TOL,
    alignment,
    measure_model,
    rel_err,
)

import pedspine
from pedspine.exceptions import PedspineError
from pedspine.models import paper_tables as pt

PEDIATRIC = REPO / "urdf" / "pediatric"
#: slack for "between" (measured values of the neighbours are exact to ~1e-12)
BETWEEN_SLACK = 1e-9
SUBJECT = {"sex": "female", "age_years": 12, "height_m": 1.5, "mass_kg": 42.0}


def thigh_m(m, side: str = "r") -> float:
    return float(math.dist(m.point(f"femur_{side}"), m.point(f"tibia_{side}")))


def figures(model) -> dict[str, float]:
    """Stature (m), mass (kg), right thigh length (m) and every Table A4 angle (deg)."""
    m = measure_model(model)
    out = {
        "stature_m": m.stature_m(),
        "mass_kg": sum(p.mass_kg for p in m.inertials.values()),
        "thigh_m": thigh_m(m),
    }
    angles = alignment(m, pt.alignment_deg(10).segmental_deg)
    out.update({f"{k}_deg": v for k, v in angles.items()})
    return out


def test_whole_age_is_the_shipped_model():
    model = pedspine.load_model("male", 10)
    assert model.name == "male_10"
    assert model.urdf_path.parts[-3:-1] == ("pediatric", "male_10"), f"male_10: {model.urdf_path}"


@pytest.mark.slow
def test_fractional_age_lies_between_its_neighbours():
    """male 10.5 lies between male_10 and male_11 in every figure; stature and mass are the
    midpoints of Tables A1 and A2 (linear interpolation); where the neighbours differ
    (stature, mass, thigh, pelvic incidence) it lies strictly between them."""
    mid = figures(pedspine.load_model("male", 10.5))
    low, high = (figures(pedspine.load_model("male", a)) for a in (10, 11))
    outside = [
        f"{k} {mid[k]:.6g} not within [{low[k]:.6g}, {high[k]:.6g}]"
        for k in mid
        if not min(low[k], high[k]) - BETWEEN_SLACK
        <= mid[k]
        <= max(low[k], high[k]) + BETWEEN_SLACK
    ]
    assert not outside, "male_10.50: " + "; ".join(outside)
    for k in ("stature_m", "mass_kg", "thigh_m", "PI_deg"):
        assert min(low[k], high[k]) < mid[k] < max(low[k], high[k]), f"male_10.50: {k} {mid[k]}"
    h = (pt.height_m("male", 10) + pt.height_m("male", 11)) / 2
    mass = (pt.mass_kg("male", 10) + pt.mass_kg("male", 11)) / 2
    assert rel_err(mid["stature_m"], h) < STATURE_REL_TOL, f"male_10.50: stature {mid}"
    assert rel_err(mid["mass_kg"], mass) < MASS_REL_TOL, f"male_10.50: mass {mid['mass_kg']}"


def test_subject_model_has_the_asked_stature_and_mass():
    model = pedspine.load_model(**SUBJECT)
    got = figures(model)
    name = model.name
    assert rel_err(got["stature_m"], SUBJECT["height_m"]) < STATURE_REL_TOL, (
        f"{name}: stature {got['stature_m']:.4f} m, asked {SUBJECT['height_m']}"
    )
    assert rel_err(got["mass_kg"], SUBJECT["mass_kg"]) < MASS_REL_TOL, (
        f"{name}: mass {got['mass_kg']:.4f} kg, asked {SUBJECT['mass_kg']}"
    )
    # segment proportions are the age's (Table A1 fraction of the subject's stature)
    thigh = pt.segment_length_fractions("female", 12)["thigh"] * SUBJECT["height_m"]
    assert rel_err(got["thigh_m"], thigh) < SEGMENT_REL_TOL, f"{name}: thigh {got['thigh_m']}"
    assert "vertex" in {mk.name for mk in model.sidecar.markers}, f"{name}: no vertex marker"


def test_rebuilding_a_model_gives_the_shipped_files(tmp_path):
    """female_09 built in memory equals its shipped folder up to rounding (outside numbers byte
    for byte, every number within pedspine.number_text's tolerance); written over a copy of the
    shipped folder it changes no byte."""
    from shipped_files import assert_rebuilt_as_shipped, changed_bytes_in_place

    from pedspine.models.catalogue import model_files_text
    from pedspine.osim.files import write_all_or_nothing

    name, files = model_files_text("female", 9)
    assert name == "female_09"
    assert_rebuilt_as_shipped(PEDIATRIC / name, files, "pedspine build-models --only female:9")
    changed = changed_bytes_in_place(
        PEDIATRIC / name, tmp_path / name, lambda d: write_all_or_nothing(d, files)
    )
    assert not changed, f"{name}: rebuilding over the shipped files rewrote {changed}"


BAD_INPUT = [
    ({"sex": "male", "age_years": 5}, "5"),
    ({"sex": "male", "age_years": 18.5}, "18.5"),  # outside 6-18, the documented range
    ({"sex": "female", "age_years": 19}, "19"),
    ({"sex": "male", "age_years": math.nan}, "nan"),
    ({"sex": "x", "age_years": 10}, "'x'"),
    ({"sex": "male", "age_years": 10, "height_m": 0.0}, "0.0"),
    ({"sex": "male", "age_years": 10, "mass_kg": -1.0}, "-1.0"),
    ({"sex": "female", "age_years": 12, "height_m": math.nan}, "nan"),
    ({"sex": "female", "age_years": 12, "mass_kg": math.nan}, "nan"),
    ({"sex": "female", "age_years": 10, "height_m": 140}, "did you give centimetres?"),
    ({"sex": "male", "age_years": 10, "height_m": 1.4, "mass_kg": 300}, "300"),
]


@pytest.fixture
def no_work(monkeypatch):
    """Any table read, build or file load fails the test: bad input must be refused first."""
    import pedspine.models.load as load_module
    import pedspine.models.recipe as recipe_module

    def work(*args, **kwargs):
        raise AssertionError("load_model started work before refusing its input")

    monkeypatch.setattr(recipe_module, "_whole_age_recipe", work)
    monkeypatch.setattr(load_module, "build_pediatric", work)
    monkeypatch.setattr(load_module, "shipped_models", work)
    monkeypatch.setattr(load_module.Model, "shipped", work)
    monkeypatch.setattr(load_module.Model, "from_documents", work)


@pytest.mark.parametrize(("kwargs", "shown"), BAD_INPUT, ids=[str(k) for k, _ in BAD_INPUT])
def test_bad_input_is_refused_before_any_work(no_work, kwargs, shown):
    sex, age = kwargs.pop("sex"), kwargs.pop("age_years")
    with pytest.raises(PedspineError) as info:
        pedspine.load_model(sex, age, **kwargs)
    assert type(info.value) is not PedspineError, "raise a PedspineError subclass"
    assert shown in str(info.value), f"the message names the bad value {shown}: {info.value}"


@pytest.mark.parametrize("kwargs", [{}, {"height_m": 1.4}], ids=["whole age", "subject"])
def test_the_no_work_guard_sees_work(no_work, kwargs):
    """The guard above is not blind: valid input reaches the work and trips it."""
    with pytest.raises(AssertionError, match="started work"):
        pedspine.load_model("male", 10, **kwargs)
