"""tables/in_vivo_public.csv and validation_r_reported.csv, their loader and the correlation.

The in vivo table is checked for what can be checked without the sources: every row parses,
cites a source and where in it the number stands, has a known unit and an existing task, and
the number itself is written in the quoted location (a typo in either column fails). The
reported correlations are checked against the paper's text where it is present. ``pearson`` is
checked against scipy's own ``pearsonr`` and ``linregress``.
"""

from __future__ import annotations

import csv
import math
import re

import numpy as np
import pytest
from conftest import REPO
from scipy import stats

from pedspine.exceptions import InvalidValueError, UnknownNameError
from pedspine.studies import invivo
from pedspine.tasks import task_names

PAPER = REPO.parent / "shared" / "reference" / "000_7345ba304787c34a.txt"
R_TOL = 1e-12  # our r, slope, intercept against scipy's (same formula, float rounding)
P_TOL = 1e-9


def _rows(name):
    with (REPO / "tables" / f"{name}.csv").open(newline="", encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


def test_every_in_vivo_row_parses_cites_and_locates():
    values = invivo.in_vivo_values()
    assert len(values) == len(_rows("in_vivo_public"))
    tasks = set(task_names())
    for v in values:
        where = f"{v.study} {v.task or '-'} {v.quantity} {v.text}"
        assert v.source and v.location and v.population, where
        assert v.url.startswith("http"), where
        assert invivo.QUANTITY_UNITS[v.quantity] == v.unit, where
        assert v.sex in invivo.SEXES, where
        assert not v.task or v.task in tasks, where


def test_every_number_is_written_in_its_quoted_location():
    """The value (or both bounds) appears, as printed, in the location's quotation."""
    for v in invivo.in_vivo_values():
        numbers = [x for x in (v.value, v.low, v.high) if x is not None]
        for x in numbers:
            printed = f"{abs(x):g}"
            assert re.search(rf"(?<![\d.]){re.escape(printed)}(?![\d])", v.location), (
                f"{v.study} {v.quantity}: {printed} not in its location {v.location!r}"
            )


def test_the_public_group_means_are_the_abstracts():
    """Spot values against the abstracts' sentences (transcribed once more, by hand)."""
    by = {(v.study, v.task, v.sex): v for v in invivo.mapped_values()}
    assert by[("AndersenHenckel1987", "mtms_standing_extension", "male")].value == 664
    assert by[("AndersenHenckel1987", "mtms_standing_flexion", "female")].value == 404
    assert by[("Sinaki1996", "mtms_prone_extension", "female")].value == 153
    sinaki = by[("Sinaki1996", "mtms_supine_flexion", "both")]
    assert (sinaki.low, sinaki.high) == (80, 774)
    wilke = by[("Wilke1999", "standing_relaxed", "male")]
    assert (wilke.value, wilke.unit, wilke.level) == (0.5, "MPa", "L4/L5")


def test_value_helpers():
    sinaki = invivo.mapped_values(task="mtms_supine_flexion")[0]
    assert sinaki.center == pytest.approx((80 + 774) / 2)
    assert sinaki.text == "80 to 774"
    assert sinaki.ages_covered(range(6, 19)) == tuple(range(6, 19))
    girls = next(v for v in invivo.mapped_values(task="mtms_prone_extension")
                 if v.sex == "female")  # fmt: skip
    assert girls.ages_covered(range(6, 19)) == (6, 7)
    lower = next(v for v in invivo.in_vivo_values() if v.low is not None and v.high is None)
    assert lower.text.startswith(">= ")


def _row(**changes):
    row = dict(_rows("in_vivo_public")[2])
    for key in ("age_low_years", "age_high_years", "value", "low", "high"):
        row[key] = float(row[key]) if row[key] else ""
    row.update(changes)
    return row


@pytest.mark.parametrize(
    ("changes", "error", "said"),
    [
        ({"unit": "kN"}, InvalidValueError, "'N' for strength_N"),
        ({"quantity": "strenght_N"}, UnknownNameError, "strength_N"),
        ({"task": "mtms_prone_extensoin"}, UnknownNameError, "mtms_prone_extension"),
        ({"sex": "girls"}, UnknownNameError, "female"),
        ({"source": ""}, InvalidValueError, "a citation"),
        ({"location": ""}, InvalidValueError, "a citation"),
        ({"value": ""}, InvalidValueError, "a value or a range"),
        ({"low": 1.0}, InvalidValueError, "not both"),
        ({"value": "", "low": 5.0, "high": 1.0}, InvalidValueError, "low <= high"),
        ({"value": "12 N"}, InvalidValueError, "a finite number"),
        ({"age_high_years": ""}, InvalidValueError, "the population's ages"),
        ({"endplate": "L9"}, UnknownNameError, "L4"),
    ],
)
def test_a_bad_row_is_refused_in_one_line_naming_it(changes, error, said):
    with pytest.raises(error) as info:
        invivo.parse_row(_row(**changes), "in_vivo_public.csv row 4", task_names())
    message = str(info.value)
    assert "row 4" in message and said in message and "\n" not in message


def test_reported_correlations_parse():
    reported = invivo.reported_correlations()
    assert set(reported) == {"mtms_standing_extension", "mtms_standing_flexion",
                             "mtms_prone_supine", "ldc", "idp", "tma"}  # fmt: skip
    assert reported["mtms_standing_extension"].r == 0.82
    assert reported["idp"].text == "r ≥ 0.78 (p<0.001)"
    for r in reported.values():
        assert r.source and r.location and "§3.2" in r.location, r.key


@pytest.mark.skipif(not PAPER.is_file(), reason=f"the reference paper is not at {PAPER}")
def test_reported_correlations_are_the_papers():
    text = PAPER.read_text(encoding="utf-8")
    results = text[text.index("*3.2. Validation studies*") : text.index("## 4. DISCUSSION")]
    printed = {float(m) for m in re.findall(r"r\s*(?:=|≥|\\geq)\s*(0\.\d\d)", results)}
    for r in invivo.reported_correlations().values():
        assert r.r in printed, (r.key, r.r, sorted(printed))


def test_pearson_matches_scipy():
    rng = np.random.default_rng(18)
    for n in (3, 5, 26):
        x = rng.uniform(50, 700, n)
        y = 0.8 * x + rng.normal(0, 60, n)
        ours = invivo.pearson(x, y)
        ref = stats.pearsonr(x, y)
        line = stats.linregress(x, y)
        assert ours.n == n
        assert ours.r == pytest.approx(ref.statistic, abs=R_TOL)
        assert ours.p == pytest.approx(ref.pvalue, rel=P_TOL, abs=1e-15)
        assert ours.slope == pytest.approx(line.slope, rel=R_TOL)
        assert ours.intercept == pytest.approx(line.intercept, rel=1e-9, abs=1e-9)


def test_pearson_on_known_data():
    """Exact line: r = 1, slope and intercept as built; anti-correlated: r = -1."""
    x = [1.0, 2.0, 3.0, 4.0]
    c = invivo.pearson(x, [3.0 + 2.0 * v for v in x])
    assert (c.r, c.slope, c.intercept, c.p) == (pytest.approx(1.0), pytest.approx(2.0),
                                                 pytest.approx(3.0), 0.0)  # fmt: skip
    assert invivo.pearson(x, [-v for v in x]).r == pytest.approx(-1.0)


def test_pearson_needs_three_varying_pairs():
    assert math.isnan(invivo.pearson([1.0, 2.0], [2.0, 4.0]).r)
    assert "too few pairs" in invivo.pearson([1.0, 2.0], [2.0, 4.0]).text
    assert math.isnan(invivo.pearson([1.0, 1.0, 1.0], [1.0, 2.0, 3.0]).r)
    c = invivo.pearson([1.0, 2.0, np.nan, 3.0], [1.0, 2.5, 9.0, 2.9])  # NaN pairs dropped
    assert c.n == 3
    with pytest.raises(InvalidValueError, match="same length"):
        invivo.pearson([1.0, 2.0, 3.0], [1.0, 2.0])


# ------------------------------------------------------- the model beside the values (synthetic)

BW_TOL = 1e-12
MPA_TOL = 1e-12


def _study_row(study, sex, age, task, quantity, value, status, level=""):
    return {"study": study, "sex": sex, "age_years": float(age), "task": task,
            "level": level, "quantity": quantity, "value": value, "unit": "", "status": status,
            "note": ""}  # fmt: skip


@pytest.fixture()
def synthetic_tables():
    """MTMS strengths 100 x age (+50 for boys), female 17 infeasible; a PROFILE with 660 N /
    550 N at L4/L5 for the 18-year-olds."""
    import pandas as pd

    mtms = []
    for task in invivo.STRENGTH_KEYS:
        for sex in ("male", "female"):
            for age in range(6, 19):
                ok = not (sex == "female" and age == 17)
                value = 100.0 * age + (50.0 if sex == "male" else 0.0) if ok else np.nan
                mtms.append(_study_row("MTMS", sex, age, task, "strength_exact_N", value,
                                       "limited" if ok else "infeasible at 0 N"))  # fmt: skip
    profile = [_study_row("PROFILE", sex, 18, "standing_relaxed", "compression_N", force,
                          "solved", "L4/L5") for sex, force in (("male", 660.0),
                                                                 ("female", 550.0))]  # fmt: skip
    return {"MTMS": pd.DataFrame(mtms), "PROFILE": pd.DataFrame(profile)}


def one_row(table, study: str, task: str, sex: str):
    """The one comparison row of a study, task and sex, as a Series. (Not ``.loc`` on a
    (study, task, sex) index: that index is not unique, unmapped values all have task "", and
    on a non-unique MultiIndex pandas 2.2 returns a one-row DataFrame where 3.x returns a
    Series.)"""
    rows = table[(table["study"] == study) & (table["task"] == task) & (table["sex"] == sex)]
    assert len(rows) == 1, f"{study} {task} {sex}: {len(rows)} comparison rows, not 1"
    return rows.iloc[0]


def test_each_value_is_compared_with_the_models_of_its_sex_and_ages(synthetic_tables):
    c = invivo.comparison_table(synthetic_tables)
    boys = one_row(c, "AndersenHenckel1987", "mtms_standing_extension", "male")
    assert boys["model_ages"] == "16-18" and boys["model_n"] == 3
    assert boys["model_value"] == pytest.approx(np.mean([1650.0, 1750.0, 1850.0]))
    assert boys["ratio"] == pytest.approx(boys["model_value"] / 664)
    girls = one_row(c, "AndersenHenckel1987", "mtms_standing_flexion", "female")
    assert girls["model_n"] == 2 and girls["model_ages"] == "16-18"  # 17 cannot hold the pose
    assert girls["model_value"] == pytest.approx(1700.0)
    assert "female 17 (infeasible at 0 N)" in girls["note"]
    small = one_row(c, "Sinaki1996", "mtms_prone_extension", "female")
    assert (small["model_min"], small["model_max"]) == (600.0, 700.0)  # ages 6, 7 of 5-7
    ranges = c[c["in_vivo"] == "80 to 774"]
    assert len(ranges) == 2 and not ranges["within"].any()  # 600-1850 N is outside 80-774


def test_an_adult_pressure_is_compared_with_the_18_year_olds_by_equation_1(synthetic_tables):
    c = invivo.comparison_table(synthetic_tables)
    wilke = c[(c["study"] == "Wilke1999") & (c["task"] == "standing_relaxed")].iloc[0]
    by_hand = 660.0 / (17.4e-4 * 0.66) / 1e6  # L4 17.4 cm², factor 0.66: tables/, SOURCES.md
    assert wilke["model_value"] == pytest.approx(by_hand, rel=MPA_TOL)
    assert wilke["model_ages"] == "18" and "adult population" in wilke["note"]
    unmapped = c[c["task"] == ""]
    assert (unmapped["model_n"] == 0).all() and unmapped["note"].str.startswith(
        "not compared"
    ).all()


def test_correlations_pool_the_single_values_and_say_when_too_few(synthetic_tables):
    c = invivo.comparison_table(synthetic_tables)
    corr = invivo.correlation_table(c).set_index("key")
    single = c[c["key"].isin(list(invivo.STRENGTH_KEYS.values())) & c["in_vivo_low"].isna()]
    ref = stats.pearsonr(single["in_vivo_value"], single["model_value"])
    pooled = corr.loc[invivo.POOLED_STRENGTH_KEY]
    assert pooled["n"] == 6 and pooled["r"] == pytest.approx(ref.statistic, abs=R_TOL)
    assert corr.loc["mtms_standing_extension", "n"] == 2
    assert "too few" in corr.loc["mtms_standing_extension", "ours"]
    assert corr.loc["ldc", "ours"] == invivo.NO_VALUES
    assert corr.loc["idp", "paper_r"] == "r ≥ 0.78 (p<0.001)"


def test_the_standing_load_in_body_weights_is_equation_1_over_the_subjects_weight():
    by_hand = 0.5e6 * 17.4e-4 * 0.66 / (70.0 * 9.80665)  # abstract values, tables/ constants
    assert invivo.standing_load_BW() == pytest.approx(by_hand, rel=BW_TOL)
    with pytest.raises(UnknownNameError, match="Wilke1999"):
        invivo.standing_load_BW("Nachemson1981")


# ------------------------------------------------------------------ the profile and the figures


@pytest.fixture(scope="module")
def standing_6():
    """standing_relaxed on the 6-year-old girl (one static optimisation)."""
    from pedspine import load_model
    from pedspine.tasks import load_task, run_task

    return run_task(load_model("female", 6), load_task("standing_relaxed"))


def _tables(records):
    from pedspine.studies import records_frame
    from pedspine.studies.validate import study_tables

    return study_tables(records_frame(records))


def test_the_profile_is_each_levels_compression_over_the_body_weight(standing_6):
    from pedspine.studies import profile

    rec = standing_6
    assert rec.solved, rec.status
    table = _tables([rec])["PROFILE"]
    bw = table[table["quantity"] == "compression_BW"]
    assert list(bw["level"]) == list(profile.LEVELS), "17 levels, cranial to caudal"
    loads = {lv.label: lv.compression_N for lv in rec.spinal_loads}
    for r in bw.itertuples():
        assert r.value == pytest.approx(loads[r.level] / rec.body_weight_N, rel=BW_TOL), r.level


def test_the_body_weight_is_the_models_mass_times_gravity(standing_6):
    from pedspine import load_model

    model = load_model("female", 6)
    mass_kg = sum(float(i.mass) for i in model.pin_model.inertias)
    g = float(np.linalg.norm(model.pin_model.gravity.linear))
    assert standing_6.body_weight_N == pytest.approx(mass_kg * g, rel=1e-12)


def test_fig8_draws_the_profile_table_and_the_in_vivo_star(standing_6):
    from pedspine.studies import figures, profile

    tables = _tables([standing_6])
    fig = figures.standing_profile(tables)
    male, female = fig.axes
    bw = tables["PROFILE"].query("quantity == 'compression_BW'")
    lines = [ln for ln in female.lines if len(ln.get_xdata()) == len(profile.LEVELS)]
    assert len(lines) == 1 and lines[0].get_linestyle() == ":"  # the 6-year-old's style
    assert list(lines[0].get_xdata()) == pytest.approx(list(bw["value"]), rel=BW_TOL)
    assert list(lines[0].get_ydata()) == list(range(len(profile.LEVELS)))
    star = np.concatenate([c.get_offsets() for c in male.collections])
    assert star.tolist() == [[pytest.approx(invivo.standing_load_BW()),
                              profile.LEVELS.index("L4/L5")]]  # fmt: skip
    texts = [t.get_text() for t in (*fig.texts, *male.texts)]
    assert any(figures.NOT_RUN in t for t in texts)  # no male model in these records
    assert any("Polga" in t and "not available to us" in t for t in texts)


def test_fig2_draws_the_sinaki_means_and_range(synthetic_tables):
    from pedspine.studies import figures

    fig = figures.mtms_prone_supine(synthetic_tables)
    prone, supine = fig.axes
    from matplotlib.collections import PathCollection, PolyCollection

    stars = sorted(map(tuple, np.concatenate([c.get_offsets() for c in prone.collections
                                              if isinstance(c, PathCollection)])))  # fmt: skip
    assert stars == [(6.0, 153.0), (17.0, 504.0)]  # centre of 5-7 and 16-18 y
    band = [c for c in supine.collections if isinstance(c, PolyCollection)]
    ys = np.concatenate([p.vertices[:, 1] for c in band for p in c.get_paths()])
    assert (ys.min(), ys.max()) == (80.0, 774.0)


def test_fig7_draws_every_compared_single_value(synthetic_tables):
    from pedspine.studies import figures

    c = invivo.comparison_table(synthetic_tables)
    want = c[(c["model_n"] > 0) & c["in_vivo_low"].isna() & c["in_vivo_high"].isna()]
    fig = figures.in_vivo_comparison(synthetic_tables)
    drawn = sorted((ln.get_xdata()[0], ln.get_ydata()[0]) for ax in fig.axes for ln in ax.lines
                   if ln.get_marker() in figures.TASK_MARKERS.values())  # fmt: skip
    assert drawn == sorted(zip(want["in_vivo_value"], want["model_value"], strict=True))
    text = "\n".join(t.get_text() for ax in fig.axes for t in ax.texts)
    assert "paper r = 0.82 (p=0.03); here n = 2: too few pairs" in text
