"""The scoliosis knobs of a sweep (``scoliosis.*``, :mod:`pedspine.sweep.spine_knobs`) and the
sweep spec of docs/ with its figure (``scripts/scoliosis_sweep.py``), issue 21.

The plumbing is proved against ``load_model(spine=...)`` run directly: a sweep case gives the
same loads as the curve built by hand.
"""

from __future__ import annotations

import pytest
from conftest import REPO
from test_scripts import load_script

from pedspine import load_model
from pedspine.exceptions import SweepSpecError
from pedspine.studies.scoliosis import curve
from pedspine.sweep import run_sweep
from pedspine.sweep.spec import parse_spec
from pedspine.sweep.task_runner import TaskCaseRunner, model_cache_key
from pedspine.tasks import load_task, run_task

#: a sweep case and the same model built by hand agree to this (N)
SAME_TOL_N = 1e-9
BASE = {"sexes": ["female"], "ages_years": [12], "tasks": ["scoliosis_standing_relaxed"]}


def spec_with(**parameters):
    return parse_spec({**BASE, "parameters": parameters})


def test_the_docs_spec_sweeps_cobb_and_apex():
    spec = parse_spec(REPO / "docs" / "scoliosis_sweep.toml")
    TaskCaseRunner().check_spec(spec)
    cases = spec.cases()
    assert len(cases) == 12, len(cases)
    assert {c.parameter("scoliosis.apex") for c in cases} == {6.0, 8.0, 10.0}
    assert {c.parameter("scoliosis.cobb_deg") for c in cases} == {0.0, 15.0, 30.0, 45.0}
    # the three straight cases are one model
    straight = {model_cache_key(c) for c in cases if c.parameter("scoliosis.cobb_deg") == 0}
    assert len(straight) == 1, straight


@pytest.mark.parametrize(
    ("parameters", "match"),
    [
        ({"scoliosis.apex": [8.5]}, r"'parameters.scoliosis.apex'.*8.5 is not a whole number"),
        (
            {"scoliosis.cobb_deg": [30], "scoliosis.apex": [15]},
            r"apex 15, 3 above, 4 below: the curve reaches vertebra number 19.*T1-L5",
        ),
        ({"scoliosis.levels_above_apex": [8.0]}, r"reaches vertebra number 0 .*T1-L5"),
        ({"scoliosis.cobb_deg": [95]}, r"scoliosis.cobb_deg"),
    ],
)
def test_a_curve_off_the_spine_is_refused_before_any_case_runs(parameters, match):
    with pytest.raises(SweepSpecError, match=match):
        TaskCaseRunner().check_spec(spec_with(**parameters))


def test_a_sweep_case_is_the_curve_built_by_hand(tmp_path):
    """Cobb -40 (convex left), apex T8, the default span: the scoliosis study's left 40 deg
    curve T5-T12, solved directly."""
    table = run_sweep(
        {**BASE, "parameters": {"scoliosis.cobb_deg": [-40]}},
        tmp_path / "sweep",
        executor="inprocess",
        progress=False,
    )
    model = load_model("female", 12, spine=[curve("T5", "T12", "T8", "left", 40.0)])
    record = run_task(model, load_task("scoliosis_standing_relaxed"), warm_start=False)
    by_level = {lv.label: lv.compression_N for lv in record.result.spinal_loads.levels}
    for level in ("T8/T9", "L4/L5"):
        swept = table.loc[table["output"] == f"spinal_load.{level}.compression_N", "value"]
        assert abs(float(swept.iloc[0]) - by_level[level]) < SAME_TOL_N, (level, swept, by_level)


def test_the_script_draws_the_sweep(tmp_path, capsys):
    script = load_script("scoliosis_sweep")
    spec = tmp_path / "spec.toml"
    spec.write_text(
        'sexes = ["female"]\nages_years = [12]\ntasks = ["scoliosis_standing_relaxed"]\n'
        '[parameters]\n"scoliosis.cobb_deg" = [0, 40]\n'
    )
    figure = tmp_path / "sweep.png"
    frame = script.main(
        ["--spec", str(spec), "--figure", str(figure), "--out", str(tmp_path / "out"),
         "--executor", "inprocess"]
    )  # fmt: skip
    assert figure.stat().st_size > 10_000
    assert list(frame["apical_level"]) == ["T8/T9", "T8/T9"], frame
    ratio = dict(zip(frame["cobb_deg"], frame["es_convex_concave"], strict=True))
    assert abs(ratio[0.0] - 1.0) < 0.02 and ratio[40.0] > 5.0, ratio  # the study's 1.0 and 15
    assert "T8/T9" in capsys.readouterr().out


#: a left and a right curve of a symmetric sweep mirror each other to this (N), issue 21's
MIRROR_TOL_N = 1e-6


def test_a_symmetric_sweep_mirrors_a_left_curve_onto_a_right_one(tmp_path):
    """``symmetric = true``: the models are built left-right symmetric, so Cobb -40 and +40
    give the same compressions and opposite lateral shears; the cases' ids differ from those
    of the same sweep on the shipped models (the symmetry is an input)."""
    spec = {**BASE, "symmetric": True, "parameters": {"scoliosis.cobb_deg": [-40, 40]}}
    table = run_sweep(spec, tmp_path / "sweep", executor="inprocess", progress=False)
    by = table.set_index(["scoliosis.cobb_deg", "output"])["value"]
    worst = 0.0
    for level in ("T8/T9", "T12/L1", "L4/L5"):
        left, right = (by[(c, f"spinal_load.{level}.compression_N")] for c in (-40.0, 40.0))
        worst = max(worst, abs(left - right))
        left, right = (by[(c, f"spinal_load.{level}.shear_ml_N")] for c in (-40.0, 40.0))
        worst = max(worst, abs(left + right))
    assert worst < MIRROR_TOL_N, worst
    plain = parse_spec({**spec, "symmetric": False}).cases()
    assert {c.case_id for c in plain}.isdisjoint(set(table["case_id"]))
    with pytest.raises(SweepSpecError, match="symmetric"):
        parse_spec({**spec, "symmetric": "yes"})
