"""The scoliosis study of ``pedspine validate`` (issue 21): its models stand, its table says
what the curves do.

Every curve's tasks are run through validate's own worker (:func:`run_job`), so what is tested
is what the report shows. Expected values come from outside the code under test: the
static optimisation's own ``check()`` (reserves below its threshold), the symmetry of a straight
spine (its convex/concave ratios are 1 to the base models' left-right asymmetry) and the
plan the issue asks for (ages, curves, tasks).
"""

from __future__ import annotations

from functools import cache

import numpy as np
import pandas as pd
import pytest

from pedspine.studies import scoliosis
from pedspine.studies.records import COLUMNS
from pedspine.studies.validate import Job, plan, run_job

#: straight spine: activations of mirrored fascicles agree to the base models' asymmetry
#: (paired muscles' maximal forces differ by up to 0.08 %; measured ratios 0.991-1.003)
STRAIGHT_RATIO_TOL = 0.02
#: (age, curve label, task) whose static optimisation needs a reserve above check()'s
#: threshold on an intervertebral coordinate (measured; docs/spine_alignment.md): the models
#: have no passive spinal structures and no deep rotators; at the apex of a 60 deg curve with
#: a backpack no activation pattern holds axial rotation and lateral bending, in the other
#: cases static optimisation's cost prefers the reserve (NO_PATTERN_HOLDS below)
NEEDS_RESERVES = {
    (age, label, task)
    for age in scoliosis.AGES
    for label, tasks in (
        ("R40T5-T12", ("scoliosis_backpack_8kg",)),
        ("R60T5-T12", scoliosis.TASKS),
    )
    for task in tasks
}


@cache
def rows_of(age: int, label: str) -> pd.DataFrame:
    spine = next((s for s in scoliosis.spines() if s[0].label() == label), ())
    _, rows, _ = run_job(Job("female", age, scoliosis.TASKS, spine))
    return pd.DataFrame(rows, columns=list(COLUMNS))


LABELS = (scoliosis.STRAIGHT, *(s[0].label() for s in scoliosis.spines()))
#: the curve ``-m "not slow"`` keeps (the 12-year-old's 40 deg thoracic curve); all run in the
#: full suite
FAST_LABEL = "R40T5-T12"
CASES = [
    pytest.param(
        age, label, task, marks=[] if (age, label) == (12, FAST_LABEL) else [pytest.mark.slow]
    )
    for age in scoliosis.AGES
    for label in LABELS
    for task in scoliosis.TASKS
]


def test_the_plan_builds_every_curve_for_the_girls_only():
    jobs = plan([("female", 12), ("male", 12), ("female", 15), ("female", 11)])
    names = [j.model_name for j in jobs]
    for age in scoliosis.AGES:
        for s in scoliosis.spines():
            assert f"female_{age}_scoliosis_{s[0].label()}" in names, names
    assert not any(n.startswith(("male_12_scoliosis", "female_11_scoliosis")) for n in names)
    by_name = {j.model_name: j.tasks for j in jobs}
    assert set(scoliosis.TASKS) <= set(by_name["female_12"]), by_name["female_12"]
    assert not set(scoliosis.TASKS) & set(by_name["male_12"]), by_name["male_12"]
    assert [c.cobb_deg for (c,) in scoliosis.spines()] == [20.0, 40.0, 60.0, 40.0]


@pytest.mark.parametrize(("age", "label", "task"), CASES)
def test_every_curve_of_the_study_stands(age, label, task):
    """Solved, and check() clean, except the known cases (NEEDS_RESERVES): there only
    intervertebral reserves are flagged (the limitation is tested, so a fix shows)."""
    f = rows_of(age, "" if label == scoliosis.STRAIGHT else label)
    mine = f[f["task"] == task]
    where = f"female {age} {label} {task}"
    assert (mine["kind"] != "error").all(), mine[mine["kind"] == "error"]["note"].tolist()
    assert set(mine["status"]) == {"solved"}, where
    n = float(mine[(mine["kind"] == "summary") & (mine["name"] == "warnings")]["value"].iloc[0])
    flagged = mine[mine["kind"] == "warning"]
    if (age, label, task) not in NEEDS_RESERVES:
        assert n == 0, f"{where}: " + "; ".join(flagged["note"])
    else:
        assert n > 0, f"{where} no longer needs reserves: update NEEDS_RESERVES and the docs"
        assert set(flagged["quantity"]) == {"spinal_reserve_Nm"}, (where, flagged["note"].tolist())


def test_the_table_has_every_level_and_the_apex_ratios():
    frame = pd.concat([rows_of(12, ""), rows_of(12, "R40T5-T12")], ignore_index=True)
    t = scoliosis.table(frame)
    for (curve, task), g in t.groupby(["curve", "task"]):
        for q in scoliosis.LEVEL_QUANTITIES:
            levels = g[g["quantity"] == q]["level"].tolist()
            assert levels and set(levels) == set(scoliosis.LEVELS), (curve, task, q)
    ratio = t[t["quantity"] == "ES_ratio_convex_concave"]
    assert set(ratio["level"]) == {"T8/T9"}, ratio
    straight = t[
        (t["curve"] == scoliosis.STRAIGHT) & t["quantity"].str.endswith("_ratio_convex_concave")
    ]
    assert len(straight) == 4 and np.all(np.abs(straight["value"] - 1) < STRAIGHT_RATIO_TOL), (
        straight
    )
    # a right thoracic curve: the convex (right) erector spinae works harder at the apex
    curved = ratio[ratio["curve"] == "R40T5-T12"]["value"]
    assert len(curved) == 2 and (curved > 1).all(), curved


#: the flagged cases no activation pattern holds within check()'s thresholds (the least
#: reserve's linear programme: share of the threshold > 1); the others flagged are the cost
#: function's choice (share <= 1: some pattern holds them)
NO_PATTERN_HOLDS = {(age, "R60T5-T12", "scoliosis_backpack_8kg") for age in scoliosis.AGES}


@pytest.mark.parametrize(
    ("age", "label", "task"),
    [
        pytest.param(*case, marks=[] if case[0] == 12 else [pytest.mark.slow])
        for case in sorted(NEEDS_RESERVES)
    ],
)
def test_which_flags_the_muscles_could_avoid(age, label, task):
    """pedspine.statics.least_reserve on each flagged case: the 60 deg curve with the
    backpack is beyond these muscles whatever the cost function; the 60 deg curve standing
    and the 40 deg curve with the backpack are not (an activation pattern holds them), and
    static optimisation with weaker intervertebral reserves (0.1 and 0.01 N·m) still flags the
    60 deg curve standing (docs/spine_alignment.md)."""
    from pedspine import load_model
    from pedspine.statics.least_reserve import least_reserve
    from pedspine.statics.reserves import CoordinateReserves
    from pedspine.tasks import load_task
    from pedspine.tasks.run import task_static_optimization

    spine = next(s for s in scoliosis.spines() if s[0].label() == label)
    model = load_model("female", age, spine=list(spine))
    t = load_task(task)
    so, q, _, _ = task_static_optimization(model, t, age_years=age)
    loads = [s.to_load(model, 1.0) for s in t.loads]
    lr = least_reserve(so, q, loads)
    where = f"{model.name} {task}"
    assert lr.status == "solved" and lr.qp_share_of_limit > 1.0, (where, lr)
    assert lr.muscles_can_hold == ((age, label, task) not in NO_PATTERN_HOLDS), (where, lr)
    if label == "R60T5-T12":  # what binds is the apex: T8/T9's axial rotation
        assert lr.limiting_coordinates[0] == "T8_T9_AR", (where, lr.limiting_coordinates)
    if label == "R60T5-T12" and task == "scoliosis_standing_relaxed":
        first = so.solve(q, loads)
        spine_levels = {lv.level for lv in first.spinal_loads.levels}
        spinal = [c for c, j in zip(first.coordinate_names, first.coordinate_joints, strict=True)
                  if j in spine_levels]  # fmt: skip
        for tau in (0.1, 0.01):
            weak = so.with_actuators(
                point_actuators=so.point_actuators,
                reserves=CoordinateReserves(per_coordinate=dict.fromkeys(spinal, tau)),
            ).solve(q, loads)
            assert weak.status == "solved" and weak.flagged_reserves(), (where, tau)
