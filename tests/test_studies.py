"""The four validation studies' tables (pedspine.studies) on a reduced set of models.

Expected values are recomputed here from the records (spinal loads, activations, LP feasibility)
and from the tables' CSV files read with the csv module, never taken from the study code.
"""

from __future__ import annotations

import csv

import numpy as np
import pandas as pd
import pytest

from pedspine import load_model
from pedspine.data import tables_dir
from pedspine.statics.static_optimization import StaticOptimization
from pedspine.studies import idp, ldc, mtms, records_frame, tma
from pedspine.tasks import load_task, run_task, strength, task_static_optimization
from pedspine.tasks.strength import StrengthProblem, step_strength

#: the paper's equation (1) correction factor, IDP = F / (CSA x 0.66) (Schmid et al. 2020, 2.3.3)
PAPER_CORRECTION = 0.66
#: Neuschwander et al. 2010: 3 boys and 5 girls (the study's abstract)
LDC_MALE, LDC_FEMALE = 3, 5


def _csv(name):
    with (tables_dir() / f"{name}.csv").open(newline="", encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


def _run(sex, age, tasks):
    model = load_model(sex, age)
    base = StaticOptimization(model)
    out = []
    for name in tasks:
        task = load_task(name)
        out.append(run_task(model, task, solver=task_static_optimization(model, task, base=base)))
    return out


@pytest.fixture(scope="module")
def idp_records():
    return {sex: _run(sex, 18, idp.TASKS) for sex in ("male", "female")}


@pytest.fixture(scope="module")
def ldc_records():
    return {sex: _run(sex, 11, ldc.TASKS) for sex in ("male", "female")}


def _value(table, **where):
    rows = table
    for key, value in where.items():
        rows = rows[rows[key] == value]
    assert len(rows) == 1, (where, len(rows))
    return float(rows["value"].iloc[0])


def test_idp_is_compression_over_endplate_area_times_0_66(idp_records):
    """Every level's IDP equals F_comp / (CSA x 0.66) with F_comp from the record's spinal
    loads and CSA from the CSV files; regions are the mean of their levels; 1:1 weighting."""
    records = [r for rs in idp_records.values() for r in rs]
    table = idp.table(records_frame(records))
    plate = {r["level"]: r["endplate"] for r in _csv("idp_levels")}
    area_cm2 = {(r["level"], r["sex"]): float(r["area_cm2"]) for r in _csv("endplate_areas")}
    checked = 0
    expected_region = {}
    for sex, recs in idp_records.items():
        for rec in recs:
            assert rec.solved, (sex, rec.task_name, rec.status)
            for lv in rec.spinal_loads:
                cm2 = area_cm2.get((plate[lv.label], sex)) or area_cm2[(plate[lv.label], "any")]
                want_MPa = lv.compression_N / (cm2 * 1e-4 * PAPER_CORRECTION) / 1e6
                got = _value(table, sex=sex, task=rec.task_name, level=lv.label,
                             quantity="idp_MPa")  # fmt: skip
                assert got == pytest.approx(want_MPa, rel=1e-12)
                expected_region.setdefault((sex, rec.task_name, plate[lv.label]), []).append(
                    want_MPa
                )
                checked += 1
    assert checked == 2 * (10 * 1 + 8 * 4)  # Schultz: L3/L4; Polga: four thoracic levels
    mid = "mid-thoracic T6/T7-T7/T8"
    for sex in ("male", "female"):
        want = np.mean(expected_region[(sex, "idp_polga_08_trunk_flexion_10kg", "T7-T8")])
        got = _value(table, sex=sex, task="idp_polga_08_trunk_flexion_10kg", level=mid,
                     quantity="idp_region_MPa")  # fmt: skip
        assert got == pytest.approx(want)
    lumbar = table[(table["quantity"] == "idp_region_MPa") & (table["level"] == "lumbar L3/L4")]
    for task, g in lumbar.groupby("task"):
        by_sex = dict(zip(g["sex"], g["value"], strict=True))
        assert by_sex["weighted"] == pytest.approx((by_sex["male"] + by_sex["female"]) / 2), task
    assert (table["status"] == "solved").all()


def test_ldc_compression_rises_with_backpack_mass_at_every_level(ldc_records):
    table = ldc.table(records_frame([r for rs in ldc_records.values() for r in rs]))
    for sex, recs in ldc_records.items():
        comp = {r.task_name: {lv.label: lv.compression_N for lv in r.spinal_loads} for r in recs}
        for level in ldc.LEVELS:
            loads = [comp[t][level] for t in ldc.BACKPACKS]  # 4, 8, 12 kg
            assert loads[0] > comp[ldc.BASELINE][level], (sex, level)
            assert loads[0] < loads[1] < loads[2], (sex, level, loads)
            for task in ldc.BACKPACKS:
                got = _value(table, sex=sex, task=task, level=level,
                             quantity="compression_pct_of_standing")  # fmt: skip
                assert got == pytest.approx(100 * comp[task][level] / comp[ldc.BASELINE][level])
    pct = table[table["quantity"] == "compression_pct_of_standing"]
    for (task, level), g in pct.groupby(["task", "level"]):
        v = dict(zip(g["sex"], g["value"], strict=True))
        want = (LDC_MALE * v["male"] + LDC_FEMALE * v["female"]) / (LDC_MALE + LDC_FEMALE)
        assert v["weighted"] == pytest.approx(want), (task, level)


def test_tma_is_the_left_right_mean_of_the_chosen_fascicles_over_relaxed(idp_records):
    chosen = {r["muscle"]: r["fascicles"].split() for r in _csv("tma_fascicles")}
    assert set(chosen) == {"ES", "RA", "OBL"}
    assert all(r["reason"].strip() for r in _csv("tma_fascicles"))
    table = tma.table(records_frame([r for rs in idp_records.values() for r in rs]))
    for sex, recs in idp_records.items():
        act = {}
        for rec in recs:
            if rec.task_name not in tma.TASKS:
                continue
            a = dict(zip(rec.result.muscle_names, rec.result.activations, strict=True))
            for muscle, stems in chosen.items():
                sides = [np.mean([a[f"{s}_{side}"] for s in stems]) for side in ("r", "l")]
                act[(rec.task_name, muscle)] = np.mean(sides)
        for (task, muscle), value in act.items():
            got = _value(table, sex=sex, task=task, muscle_group=muscle, quantity="activation")
            assert got == pytest.approx(value)
            relaxed = act[("idp_schultz_01_relaxed", muscle)]
            pct = _value(table, sex=sex, task=task, muscle_group=muscle,
                         quantity="activation_pct_of_relaxed")  # fmt: skip
            assert pct == pytest.approx(100 * value / relaxed)
        # the 147.2 N flexion force is resisted by the back: ES well above relaxed standing
        assert (
            act[("idp_schultz_02_flexion_force", "ES")]
            > 1.5 * act[("idp_schultz_01_relaxed", "ES")]
        )


@pytest.mark.parametrize(
    "case",
    [pytest.param(c, marks=pytest.mark.slow) for c in (("female", 6), ("male", 14))],
)
def test_mtms_steps_and_exact_agree_within_one_step(case):
    """On two pediatric models: the interval-derived step protocol gives exactly the steps a
    per-step LP oracle gives; exact - steps in [0, 10) N; exact feasible, exact + 1 N not."""
    model = load_model(*case)
    base = StaticOptimization(model)
    records = []
    for name in mtms.TASKS:
        problem = StrengthProblem(model, load_task(name), base=base)
        exact = problem.exact()
        assert exact.status == "limited", (case, name, exact.status)
        by_lp = step_strength(problem, oracle="lp")
        by_interval = step_strength(problem, oracle="interval", exact=exact)
        assert by_interval.steps == by_lp.steps
        assert 0 <= exact.force_N - by_lp.force_N < 10.0
        assert problem.feasible(exact.force_N * (1 - 1e-9))
        assert not problem.feasible(exact.force_N + 1.0)
        records.append(strength(model, load_task(name), oracle="interval", base=base))
    table = mtms.table(records_frame(records))
    for rec in records:
        rows = table[table["task"] == rec.task_name]
        exact = _value(rows, quantity="strength_exact_N")
        steps = _value(rows, quantity="strength_steps_N")
        assert exact == pytest.approx(rec.exact.force_N)
        assert _value(rows, quantity="bias_N") == pytest.approx(steps - exact)
        assert set(rows["sex"]) == {case[0]} and set(rows["age_years"]) == {case[1]}


def test_mtms_infeasible_at_zero_force_is_reported_as_such():
    """female_14 prone with the arms held in the air (the task without the table under the
    arms, as before docs/fidelity.md): the upper thoracic levels cannot hold the pose even
    without a test force (the feasibility LP says so at 0 N); the protocol's first steps all
    fail. With the table under the arms (the shipped task) the pose holds."""
    import dataclasses

    model = load_model("female", 14)
    shipped = load_task("mtms_prone_extension")
    arms_in_the_air = dataclasses.replace(shipped, loads=shipped.loads[:1])
    assert StrengthProblem(model, shipped).feasible(0.0)
    problem = StrengthProblem(model, arms_in_the_air)
    assert not problem.feasible(0.0)
    rec = strength(model, arms_in_the_air, oracle="lp")
    assert rec.exact.status == "infeasible at 0 N"
    assert rec.steps.force_N == 0 and [ok for _, ok in rec.steps.steps] == [False] * 3
    table = mtms.table(records_frame([rec]))
    assert set(table["status"]) == {"infeasible at 0 N"}
    assert table["value"].isna().all(), table  # no strength, not a strength of 0 N


@pytest.fixture(scope="module")
def prone_records():
    """female_14 prone with the arms held in the air (infeasible at 0 N, see
    test_mtms_infeasible_at_zero_force_is_reported_as_such) and female_10 prone as shipped
    (limited)."""
    import dataclasses

    task = load_task("mtms_prone_extension")
    arms_in_the_air = dataclasses.replace(task, loads=task.loads[:1])
    return [
        strength(load_model("female", 14), arms_in_the_air, oracle="interval"),
        strength(load_model("female", 10), task, oracle="interval"),
    ]


def _tables(records):
    from pedspine.studies.validate import study_tables

    return study_tables(records_frame(records))


def _offsets(ax) -> np.ndarray:
    points = [c.get_offsets() for c in ax.collections if len(c.get_offsets())]
    return np.concatenate(points) if points else np.zeros((0, 2))


def _texts(fig) -> str:
    return "\n".join(t.get_text() for t in [*fig.texts, *(t for ax in fig.axes for t in ax.texts)])


def test_fig3_leaves_out_the_models_without_strength_and_says_so(prone_records):
    from pedspine.studies import figures

    fig = figures.mtms_bias(_tables(prone_records))
    points = _offsets(fig.axes[0])
    limited = prone_records[1]
    assert points.shape == (1, 2), points  # female_10 only, not female_14 at (0, 0)
    assert list(points[0]) == pytest.approx([limited.exact.force_N, limited.bias_N])
    assert "prone extension, female 14: infeasible at 0 N" in _texts(fig)


def test_a_single_age_is_drawn_as_a_point(prone_records):
    from pedspine.studies import figures

    limited = prone_records[1]
    fig = figures.mtms_prone_supine(_tables([limited]))
    ax = fig.axes[0]
    points = [ln for ln in ax.lines if ln.get_marker() not in ("None", None, "")
              and ln.get_markerfacecolor() != "none" and len(ln.get_xdata()) == 1]  # fmt: skip
    assert len(points) == 1, [(ln.get_marker(), ln.get_xdata()) for ln in ax.lines]
    assert points[0].get_xdata()[0] == 10 and points[0].get_ydata()[0] == pytest.approx(
        limited.exact.force_N
    )
    assert "supine" in fig.axes[1].get_title()
    assert figures.NOT_RUN in _texts(fig)  # supine flexion: not run for these records


def test_panels_of_studies_not_run_say_so(prone_records):
    from pedspine.studies import figures

    tables = _tables(prone_records)
    for make in (figures.ldc, figures.idp, figures.tma):
        fig = make(tables)
        said = [ax for ax in fig.axes if any(figures.NOT_RUN in t.get_text() for t in ax.texts)]
        assert said == fig.axes, make.__name__


def _bar(ax, sex: str, index: int):
    """The vertical bar of ``sex`` at category ``index`` (bars at index + (k - 1) * 0.27)."""
    k = ("male", "female", "weighted").index(sex)
    centre = index + (k - 1) * 0.27
    found = [b for b in ax.patches if abs(b.get_x() + b.get_width() / 2 - centre) < 1e-9]
    assert len(found) == 1, (sex, index)
    return found[0]


def _spinal_flags(rec) -> set[str]:
    """Flagged reserves on intervertebral coordinates, from the result's arrays: more than 5 %
    of the required generalised force and more than 1 (the check's documented limits)."""
    r = rec.result
    model = load_model(*{"male_18": ("male", 18), "female_18": ("female", 18)}[rec.model_name])
    joints = {lv.level for lv in r.spinal_loads.levels}
    out = set()
    for k, c in enumerate(r.coordinate_names):
        big = abs(r.reserve_torques[k]) > max(0.05 * abs(r.tau_required[k]), 1.0)
        if big and r.muscle_actuated[k] and model.coordinate(c).joint in joints:
            out.add(c)
    return out


def test_warnings_table_names_reserves_and_clamps_with_integer_counts(idp_records):
    from pedspine.studies.flags import warnings_table

    records = [r for rs in idp_records.values() for r in rs]
    table = warnings_table(records_frame(records)).set_index(["model", "task"])
    assert pd.api.types.is_integer_dtype(table["n_warnings"])
    for rec in records:
        key = (rec.model_name, rec.task_name)
        if not rec.warnings:
            assert key not in table.index, key
            continue
        row = table.loc[key]
        assert row["n_warnings"] == len(rec.warnings), key
        spinal = _spinal_flags(rec)
        assert set(row["spinal_reserves"].split()) == spinal, key
        if spinal:
            largest = max(abs(rec.result.reserve(c)) for c in spinal)
            assert row["largest_spinal_reserve_Nm"] == pytest.approx(largest), key
        for text in rec.warnings:
            assert "N·m or N" not in text and ("N·m of the required" in text
                                              or text.startswith("posture:")), text  # fmt: skip
    clamped = table[table["clamped"] != ""]
    schultz_9_10 = {"idp_schultz_09_hip_flexion_arms_forward",
                    "idp_schultz_10_hip_flexion_arms_forward_8kg"}  # fmt: skip
    assert {t for _, t in clamped.index} == schultz_9_10
    assert set(clamped["clamped"]) == {"elv_angle_r elv_angle_l"}
    assert table.loc[("female_18", "idp_polga_07_elbows_flexed_10kg"), "spinal_reserves"] != ""


def test_fig5_marks_reserve_and_clamp_results_on_their_bars(idp_records):
    from pedspine.studies import figures

    records = [r for rs in idp_records.values() for r in rs]
    tables = _tables(records)
    fig = figures.idp(tables)
    lumbar, middle = fig.axes[0], fig.axes[1]
    polga = [n for n in idp.TASKS if n.startswith("idp_polga_")]
    schultz = [n for n in idp.TASKS if n.startswith("idp_schultz_")]
    by_name = {(r.model_name.split("_")[0], r.task_name): r for r in records}
    for sex in ("male", "female"):
        for i, task in enumerate(polga):
            rec = by_name[(sex, task)]
            hatch = _bar(middle, sex, i).get_hatch() or ""
            want = "xxxx" if _spinal_flags(rec) else "////" if rec.reserve_flags else ""
            assert hatch == want, (sex, task, hatch)
    tops = {(round(ln.get_xdata()[0], 6)) for ln in lumbar.lines if ln.get_marker() == "v"}
    for sex in ("male", "female", "weighted"):
        k = ("male", "female", "weighted").index(sex)
        for i, task in enumerate(schultz):
            clamped = bool(by_name[("male", task)].clamps or by_name[("female", task)].clamps)
            assert (round(i + (k - 1) * 0.27, 6) in tops) == clamped, (sex, task)
    assert "idp_schultz_09" in schultz[8] and by_name[("female", schultz[8])].clamps


@pytest.mark.slow
def test_figure_legends_cover_no_panel(idp_records, ldc_records, prone_records):
    """fig4's legend covered the 12 kg panel's L5/S1 bars: every figure has one legend, above
    its panels, overlapping none of them."""
    from pedspine.studies.figures import FIGURES

    records = [r for rs in [*idp_records.values(), *ldc_records.values()] for r in rs]
    tables = _tables(records + prone_records)
    for stem, (make, _) in FIGURES.items():
        fig = make(tables)
        fig.canvas.draw()
        assert [ax for ax in fig.axes if ax.get_legend()] == [], stem
        assert len(fig.legends) == 1, stem
        box = fig.legends[0].get_window_extent()
        for ax in fig.axes:
            assert not box.overlaps(ax.get_window_extent()), stem


def test_the_studies_tables_cite_a_source_or_say_none_is_available():
    for name in ("study_sex_weights", "tma_fascicles", "in_vivo_public"):
        for row in _csv(name):
            assert row["source"].strip(), (name, row)
    weights = {r["study"]: r for r in _csv("study_sex_weights")}
    assert (weights["LDC"]["male"], weights["LDC"]["female"]) == ("3", "5")
    assert "Neuschwander" in weights["LDC"]["source"]
    for study in ("IDP_lumbar", "IDP_thoracic", "TMA"):
        assert "not available to us" in weights[study]["source"], study
