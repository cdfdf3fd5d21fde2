"""The scripts under scripts/ are importable and run (on small settings)."""

from __future__ import annotations

import importlib.util
import json
import os

import pytest
from conftest import HAVE_OPENSIM, REPO

#: Folders that Python, pytest and ruff write by themselves (ignored by git): not the scripts'.
TOOL_FOLDERS = {".git", "__pycache__", ".pytest_cache", ".ruff_cache", ".venv", ".venv-ci"}


def repository_files() -> dict[str, int]:
    """Every file of the checkout (tool folders left out) with its modification time (ns)."""
    out = {}
    for folder, subfolders, files in os.walk(REPO):
        subfolders[:] = [d for d in subfolders if d not in TOOL_FOLDERS]
        for name in files:
            path = os.path.join(folder, name)
            out[os.path.relpath(path, REPO)] = os.stat(path).st_mtime_ns
    return out


@pytest.fixture(autouse=True)
def nothing_written_into_the_repository():
    """Each script writes outside the repository (temporary folders, or where it is told)."""
    before = repository_files()
    yield
    after = repository_files()
    new = sorted(set(after) - set(before))
    changed = sorted(p for p in set(after) & set(before) if after[p] != before[p])
    assert (new, changed) == ([], []), f"written into the repository: {new + changed}"


def load_script(name):
    spec = importlib.util.spec_from_file_location(name, REPO / "scripts" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_import_shared_models_main_job(tmp_path, capsys):
    script = load_script("import_shared_models")
    assert script.main(["--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "cyclistFullBodyMuscle: Pinocchio nq=115, 520 muscles" in out
    assert (tmp_path / "cyclistFullBodyMuscle" / "LICENSE").is_file()
    report = json.loads(
        (tmp_path / "gait2354_simbody" / "gait2354_simbody.import_report.json").read_text()
    )
    assert report["counts"]["muscles"] == 54


def test_bench_import_prints_its_figures(capsys):
    assert load_script("bench_import").main(["--repeat", "1"]) == 0
    assert "pedspine import of cyclistFullBodyMuscle.osim: median" in capsys.readouterr().out


@pytest.mark.slow
@pytest.mark.skipif(not HAVE_OPENSIM, reason="the opensim wheel is not installed")
def test_bench_statics_on_gait2354(tmp_path, capsys):
    csv_path = tmp_path / "bench.csv"
    assert (
        load_script("bench_statics").main(
            ["--models", "gait2354", "--repeat", "1", "--out", str(csv_path)]
        )
        == 0
    )
    out = capsys.readouterr().out
    assert "gait2354 agreement: max |da|" in out and "faster" in out
    assert csv_path.read_text().startswith("model,")
    # every target line says whether it is met
    targets = [line for line in out.splitlines() if "target" in line]
    assert len(targets) == 2, out
    assert all(line.count("met") >= 1 for line in targets), targets
    agreement = next(line for line in targets if "agreement" in line)
    assert agreement.count("met") == 2, agreement  # all muscles, and without wrapping


def test_bench_statics_writes_outside_the_repository_by_default():
    out = load_script("bench_statics").DEFAULT_OUT
    assert REPO not in out.resolve().parents, out


def test_bench_startup_prints_its_figures(capsys):
    script = load_script("bench_startup")
    assert script.main(["--repeat", "1"]) == 0
    out = capsys.readouterr().out
    for args in script.COMMANDS:
        line = next(x for x in out.splitlines() if x.startswith(f"pedspine {' '.join(args)}:"))
        assert "s (target < 0.5 s: " in line and line.endswith("met)"), line


def test_bench_wrapping_measures_both_readings(capsys):
    """The wrapped geometry against this checkout's straight one (in process) and against a
    baseline checkout's (worker subprocesses; the repository itself stands in for one)."""
    script = load_script("bench_wrapping")
    script.report_geometry(script.BURST, REPO)
    out = capsys.readouterr().out
    assert "(150 of 264 wrapping muscle-poses wrap)" in out, out
    assert f"cyclist muscle geometry at {REPO}: " in out, out
    assert "(default threads)" in out and "(one BLAS thread)" in out, out


def test_bench_frame_measures_both_models():
    figures = load_script("bench_frame").measure(1)
    for name, (total_ms, spinal_ms, qp_ms) in figures.items():
        assert 0 < spinal_ms < total_ms and 0 < qp_ms < total_ms, (name, figures[name])


@pytest.mark.slow
def test_bench_models_prints_its_figures(capsys):
    """Reduced mode: one model built, one timed call of each load_model kind."""
    script = load_script("bench_models")
    assert script.main(["--cases", "male:6", "--workers", "1", "--repeat", "1"]) == 0
    out = capsys.readouterr().out
    assert "build of 1 models (1 workers):" in out, out
    for label in script.LOADS:
        assert f"load_model {label}: first" in out, out


def test_torque_reach_is_the_largest_share_the_muscles_give():
    """Two muscles on two coordinates (unit moment arms, capacities 2 and 3 N): the torques
    (1, 1) N·m can be scaled by 2 before the first muscle saturates; a torque no muscle can
    give (negative on the first coordinate) has reach 0."""
    import numpy as np

    script = load_script("fidelity_tables")
    arms = np.eye(2)
    assert abs(script.torque_reach(arms, [2.0, 3.0], [1.0, 1.0]) - 2.0) < 1e-9
    assert script.torque_reach(arms, [2.0, 3.0], [-1.0, 1.0]) == 0.0


def test_fidelity_shoulder_table_agrees_with_the_flagged_reserves():
    """docs/fidelity.md's shoulder table: male_18's left shoulder muscles give less than the
    arms-forward torques (reach < 1), and static optimisation without the model's arm
    actuators flags a left shoulder reserve (with them, none)."""
    import pedspine
    from pedspine.statics.static_optimization import StaticOptimization
    from pedspine.tasks import load_task
    from pedspine.tasks.run import task_static_optimization

    script = load_script("fidelity_tables")
    model, task = pedspine.load_model("male", 18), load_task("idp_schultz_07_arms_forward")
    reach = script.shoulder_reach(model, task)
    assert reach["l"][0] < 1.0 and reach["l"][2] > 20, reach
    flagged = {}
    for actuators in (False, True):
        base = StaticOptimization(model, coordinate_actuators=actuators)
        solver, q, _, _ = task_static_optimization(model, task, base=base)
        flagged[actuators] = {f.coordinate for f in solver.solve(q).flagged_reserves()}
    assert flagged[False] & {"elv_angle_l", "shoulder_elv_l", "shoulder_rot_l"}, flagged
    assert flagged[True] == set(), flagged


def test_fidelity_arms_table_compares_without_and_with_the_actuators():
    table = load_script("fidelity_tables").arms_table([("male", 6)])
    rows = [line for line in table.splitlines() if line.startswith("| male_06")]
    assert len(rows) == 4 and all(row.count("->") == 3 for row in rows), table


def test_fidelity_tables_print_the_load_paths(capsys):
    """docs/fidelity.md's load-path table (one model, relaxed standing twice)."""
    assert load_script("fidelity_tables").main(["--only", "paths"]) == 0
    out = capsys.readouterr().out
    assert "Load paths of male_18 in relaxed standing" in out
    assert out.count("\n| T") == 4 and "| L5/S1 |" in out, out


@pytest.mark.skipif(not HAVE_OPENSIM, reason="the opensim wheel is not installed")
@pytest.mark.opensim
@pytest.mark.slow
def test_bench_motion_prints_its_figures(capsys):
    assert load_script("bench_motion").main(["--repeat", "1"]) == 0
    out = capsys.readouterr().out
    assert "IK of the 151-frame walk" in out and ("target 20x: met" in out or "NOT met" in out)
    assert "Static optimisation of a full-body spine model (adult_male, 10 frames" in out
