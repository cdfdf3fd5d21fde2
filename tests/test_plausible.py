"""Plausible subject sizes (pedspine.models.plausible): our WHO 2007 z-scores are WHO's, the
reference paper's own sizes pass, unit mistakes and impossible subjects are refused in one line
with the range and a hint, before any work, and the override builds them anyway.

Independent of our code: WHO's z-scores for the example survey of WHO's R package anthroplus
(``data-raw/survey_who2007_z.csv``, commit 4a303d40, printed to 2 decimals; see
``tables/SOURCES.md``), the reference paper's Tables A1/A2, and ranges worked out here from the
raw L, M, S rows of ``tables/who2007_growth_reference.csv``.
"""

from __future__ import annotations

import csv
import math

import pytest
from conftest import REPO

import pedspine
from pedspine.exceptions import ImplausibleSizeError, InvalidValueError, PedspineError
from pedspine.models import paper_tables as pt
from pedspine.models import plausible

TABLE = REPO / "tables" / "who2007_growth_reference.csv"
#: WHO prints z-scores to 2 decimals: ours may differ by half a unit of the last digit
WHO_PRINTED_Z_TOL = 0.005 + 1e-9
#: inverse functions meet to rounding
INVERSE_TOL = 1e-9
SEX = {1: "male", 2: "female"}

# WHO's output for its example survey (anthroplus data-raw/survey_who2007_z.csv): id, sex,
# agemons, weight (kg), height (cm), zhfa, zbfa, fbfa (1: flagged biologically implausible).
# Chosen for both sexes, 7-18 years, and z beyond +-3 (WHO's restricted BMI z) and +-5 (flags).
WHO_SURVEY = [
    (1, 1, 166.59, 50.7, 153.7, -1.13, 0.94, 0),
    (2, 1, 184.09, 84.6, 181.7, 1.43, 1.66, 0),
    (4, 2, 133.88, 46.5, 144.3, -0.25, 1.65, 0),
    (5, 1, 188.57, 126.4, 171.4, -0.07, 4.21, 0),
    (20, 1, 149.48, 77.2, 156.1, 0.55, 3.14, 0),
    (61, 2, 87.96, 39.5, 144.3, 3.87, 1.63, 0),
    (125, 1, 124.41, 58.3, 166.4, 4.1, 1.8, 0),
    (230, 1, 144.13, 27.7, 145.2, -0.56, -3.24, 0),
    (262, 2, 207.64, 169.7, 171.7, 1.32, 6.07, 1),
    (323, 1, 187.34, 181.3, 170.0, -0.2, 7.04, 1),
    (465, 1, 101.29, 66.2, 150.0, 3.51, 4.77, 0),
    (798, 1, 174.08, 42.2, 171.7, 0.69, -3.14, 0),
    (803, 2, 211.73, 157.1, 175.8, 1.93, 5.12, 1),
]


def raw_row(sex: str, months: int) -> dict[str, float]:
    with TABLE.open(newline="", encoding="utf-8") as fh:
        for row in csv.DictReader(fh):
            if row["sex"] == sex and int(row["age_months"]) == months:
                return {k: float(v) for k, v in row.items() if k != "sex"}
    raise AssertionError(f"no row {sex} {months} in {TABLE}")


def test_the_table_covers_every_month_of_the_models_ages():
    with TABLE.open(newline="", encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    for sex in ("male", "female"):
        months = [int(r["age_months"]) for r in rows if r["sex"] == sex]
        assert months == list(range(12 * 6, 12 * 18 + 1)), f"{sex}: months {months[:3]}..."
    assert {r["height_L"] for r in rows} == {"1"}, "height-for-age is normal (L = 1)"
    sources = (REPO / "tables" / "SOURCES.md").read_text(encoding="utf-8")
    assert "`who2007_growth_reference.csv`" in sources and "Bull World Health Organ" in sources


@pytest.mark.parametrize("row", WHO_SURVEY, ids=[f"survey id {r[0]}" for r in WHO_SURVEY])
def test_z_scores_are_whos(row):
    """Our height-for-age and (restricted) BMI-for-age z-scores equal WHO's printed ones."""
    ident, sex, months, weight_kg, height_cm, zhfa, zbfa, _ = row
    age, height_m = months / 12, height_cm / 100
    got_h = plausible.height_for_age_z(SEX[sex], age, height_m)
    got_b = plausible.bmi_for_age_z(SEX[sex], age, weight_kg / height_m**2)
    assert abs(got_h - zhfa) <= WHO_PRINTED_Z_TOL, f"survey id {ident}: zhfa {got_h} vs {zhfa}"
    assert abs(got_b - zbfa) <= WHO_PRINTED_Z_TOL, f"survey id {ident}: zbfa {got_b} vs {zbfa}"


@pytest.mark.parametrize("row", WHO_SURVEY, ids=[f"survey id {r[0]}" for r in WHO_SURVEY])
def test_refusals_are_whos_implausible_flags(row):
    """A subject is refused exactly when WHO flags it (these rows: BMI flags only)."""
    ident, sex, months, weight_kg, height_cm, _, _, flagged = row
    subject = (SEX[sex], months / 12, height_cm / 100, weight_kg)
    if flagged:
        with pytest.raises(ImplausibleSizeError) as info:
            plausible.check_subject_size(*subject)
        assert info.value.what == "mass_kg", f"survey id {ident}: {info.value}"
    else:
        size = plausible.check_subject_size(*subject)
        assert size.mass_kg == weight_kg, f"survey id {ident}"


def test_ranges_from_the_raw_table():
    """female, 10 years (month 120): heights M (1 +- 6 S); the mass range's BMI z-scores are
    -5 and +5."""
    row = raw_row("female", 120)
    m_cm, s = row["height_M_cm"], row["height_S"]
    low, high = plausible.height_range_m("female", 10)
    assert low == pytest.approx(m_cm * (1 - 6 * s) / 100, rel=INVERSE_TOL)
    assert high == pytest.approx(m_cm * (1 + 6 * s) / 100, rel=INVERSE_TOL)
    lo_kg, hi_kg = plausible.mass_range_kg("female", 10, 1.4)
    for kg, z in ((lo_kg, -5.0), (hi_kg, 5.0)):
        got = plausible.bmi_for_age_z("female", 10, kg / 1.4**2)
        assert got == pytest.approx(z, abs=INVERSE_TOL), f"female 10, 1.4 m: {kg} kg z {got}"
    # a fractional age lies between its months (linear, as WHO's software)
    mid = plausible.lms("height", "female", 10 + 0.5 / 12).M
    assert mid == pytest.approx((m_cm + raw_row("female", 121)["height_M_cm"]) / 2, rel=1e-12)


@pytest.mark.parametrize("sex", ["male", "female"])
@pytest.mark.parametrize("age", pt.AGES_YEARS)
def test_the_papers_own_sizes_are_plausible(sex, age):
    """Tables A1 (stature) and A2 (mass) of the reference paper, every age and sex."""
    size = plausible.check_subject_size(sex, age, pt.height_m(sex, age), pt.mass_kg(sex, age))
    assert abs(size.height_z) < 1 and abs(size.bmi_z) < 1, f"{sex}_{age:02d}: {size}"


@pytest.mark.parametrize(
    ("sex", "age", "height_m", "mass_kg"),
    [("female", 12.5, 1.52, 43.0), ("female", 12, 1.50, 42.0), ("male", 6, 1.0, 15.0)],
    ids=["README example", "docs example", "a short light 6-year-old"],
)
def test_ordinary_subjects_are_accepted(sex, age, height_m, mass_kg):
    size = plausible.check_subject_size(sex, age, height_m, mass_kg)
    assert (size.height_m, size.mass_kg) == (height_m, mass_kg)


BAD = [
    ({"height_m": 140}, "height_m", 140, "did you give centimetres? (140 cm = 1.4 m)"),
    ({"height_m": 1.9}, "height_m", 1.9, ""),  # z +6.5
    ({"height_m": 0.9}, "height_m", 0.9, ""),  # z -7.5
    ({"height_m": 1.4, "mass_kg": 300}, "mass_kg", 300, ""),  # BMI 153
    ({"height_m": 1.4, "mass_kg": 15}, "mass_kg", 15, ""),  # BMI 7.7
    ({"height_m": 1.4, "mass_kg": 35000}, "mass_kg", 35000, "did you give grams?"),
    ({"height_m": 1.4, "mass_kg": 150}, "mass_kg", 150, "did you give pounds?"),
    ({"mass_kg": 200}, "mass_kg", 200, ""),  # with Table A1's 1.403 m
]


@pytest.mark.parametrize(("kwargs", "what", "value", "hint"), BAD, ids=[str(b[0]) for b in BAD])
def test_implausible_sizes_are_refused_with_range_and_hint(kwargs, what, value, hint):
    with pytest.raises(ImplausibleSizeError) as info:
        plausible.check_subject_size("female", 10, **kwargs)
    err = info.value
    assert isinstance(err, InvalidValueError) and isinstance(err, PedspineError)
    assert (err.what, err.value) == (what, value), str(err)
    assert not err.low <= err.value <= err.high, f"the range holds the value: {err}"
    message = str(err)
    assert "\n" not in message and message.startswith(f"{what} = {float(value)!r} is implausible")
    assert f"{err.low:.3f} to {err.high:.3f} {err.unit}" in message
    assert "a female of 10 years" in message and "allow_unusual_size=True" in message
    assert hint in message and (hint or "did you give" not in message), message


def test_a_height_alone_is_checked_with_the_papers_mass():
    """A short 6-year-old girl (0.85 m, z -5.8) with Table A2's 21.5 kg: BMI 29.8 kg/m2."""
    with pytest.raises(ImplausibleSizeError) as info:
        plausible.check_subject_size("female", 6, height_m=0.85)
    assert (info.value.what, info.value.value) == ("mass_kg", pt.mass_kg("female", 6))
    assert "mass_kg not given" in str(info.value)


def test_centimetres_are_refused_before_any_table_of_the_paper_is_read(monkeypatch):
    import pedspine.models.recipe as recipe_module

    def work(*args, **kwargs):
        raise AssertionError("read the paper's tables before refusing the height")

    monkeypatch.setattr(recipe_module, "_whole_age_recipe", work)
    with pytest.raises(ImplausibleSizeError, match="did you give centimetres"):
        pedspine.load_model("female", 10, height_m=140)


@pytest.fixture
def no_build(monkeypatch):
    """Building or loading a model fails the test: the size must be refused first."""
    import pedspine.models.load as load_module

    def work(*args, **kwargs):
        raise AssertionError("load_model started building before refusing the size")

    monkeypatch.setattr(load_module, "build_pediatric", work)
    monkeypatch.setattr(load_module.Model, "shipped", work)
    monkeypatch.setattr(load_module.Model, "from_documents", work)


@pytest.mark.parametrize(("kwargs", "what", "value", "hint"), BAD, ids=[str(b[0]) for b in BAD])
def test_load_model_refuses_before_building(no_build, kwargs, what, value, hint):
    with pytest.raises(ImplausibleSizeError) as info:
        pedspine.load_model("female", 10, **kwargs)
    assert (info.value.what, info.value.value) == (what, value)
    assert hint in str(info.value)


def test_load_model_guard_sees_the_build(no_build):
    """The guard above is not blind: a plausible subject reaches the build."""
    with pytest.raises(AssertionError, match="started building"):
        pedspine.load_model("female", 10, height_m=1.4, mass_kg=33.0)


@pytest.mark.slow
def test_the_override_builds_an_unusual_subject():
    """A tall, light ten-year-old (z +5.6 in height, BMI 9.3 kg/m2: z -5.9) builds with
    ``allow_unusual_size=True`` and has the asked size."""
    height_m, mass_kg = 1.74, 28.0
    with pytest.raises(ImplausibleSizeError, match=r"mass_kg = 28\.0"):
        pedspine.load_model("female", 10, height_m=height_m, mass_kg=mass_kg)
    model = pedspine.load_model(
        "female", 10, height_m=height_m, mass_kg=mass_kg, allow_unusual_size=True
    )
    assert math.isclose(model.total_mass_kg(), mass_kg, rel_tol=1e-9), model.name
    assert model.name == "female_10_1.740m_28.0kg"


def test_the_override_still_refuses_what_is_not_a_size():
    with pytest.raises(InvalidValueError, match="height_m"):
        pedspine.load_model("female", 10, height_m=-1.4, allow_unusual_size=True)


def test_the_docs_table_of_ranges_is_the_functions():
    """docs/pediatric_models.md prints the plausible ranges at whole ages: in sync."""
    text = (REPO / "docs" / "pediatric_models.md").read_text(encoding="utf-8")
    rows = [line for line in text.splitlines() if line.startswith("| ") and "-" in line]
    printed = {}
    for line in rows:
        cells = [c.strip() for c in line.strip("|").split("|")]
        if cells[0].isdigit():
            printed[int(cells[0])] = cells[1:]
    assert sorted(printed) == list(pt.AGES_YEARS), f"ages in the docs table: {sorted(printed)}"
    for age, cells in printed.items():
        want = []
        for sex in ("male", "female"):
            h, b = plausible.height_range_m(sex, age), plausible.bmi_range_kg_per_m2(sex, age)
            want += [f"{h[0]:.2f}-{h[1]:.2f}", f"{b[0]:.1f}-{b[1]:.1f}"]
        assert cells == want, f"age {age}: docs {cells}, functions {want}"
