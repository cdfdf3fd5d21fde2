"""``pedspine validate``: failures recorded, interrupted runs resumed, the report complete."""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from pedspine.cli import main
from pedspine.exceptions import InvalidValueError
from pedspine.studies.figures import FIGURES
from pedspine.studies.validate import Job, plan, validate
from pedspine.tasks.task import tasks_dir

ROOT = Path(__file__).resolve().parents[1]


def _broken_task(tmp_path: Path) -> Path:
    """A schema-valid task whose posture names a coordinate no model has."""
    text = (tasks_dir() / "standing_relaxed.toml").read_text(encoding="utf-8")
    text = text.replace("[posture]\n", "[posture]\ndegrees = { no_such_coordinate = 5.0 }\n", 1)
    path = tmp_path / "broken_posture.toml"
    path.write_text(text, encoding="utf-8")
    return path


def _unsupported_task(tmp_path: Path) -> Path:
    """Relaxed standing without the floor and without reserves on the muscle-crossed and
    ground coordinates: its QP cannot be solved (nothing holds the body up)."""
    text = (tasks_dir() / "standing_relaxed.toml").read_text(encoding="utf-8")
    text = text[: text.index("[[supports]]")] + '[reserves]\nmode = "feasibility"\n'
    path = tmp_path / "unsupported.toml"
    path.write_text(text, encoding="utf-8")
    return path


def test_an_unsolved_task_is_a_failure(tmp_path):
    """A task whose QP does not solve raises nothing, but validate lists it in failures.csv
    (error "unsolved", the solver's status) and counts it among the failed tasks."""
    unsupported = _unsupported_task(tmp_path)
    jobs = [Job("male", 10, ("standing_relaxed", str(unsupported)))]
    run = validate([], tmp_path / "out", jobs=jobs, workers=1, progress=False, report=False)
    failures = run.tables["failures"]
    assert list(zip(failures["model"], failures["task"], failures["error"], strict=True)) == [
        ("male_10", "unsupported", "unsolved")
    ], failures
    assert failures["message"].iloc[0] != "solved", failures
    assert run.failures == 1


def test_plan_gives_each_study_its_ages():
    jobs = {j.model_name: set(j.tasks) for j in plan([("male", 10), ("male", 11), ("female", 18)])}
    assert {t for t in jobs["male_10"] if not t.startswith("mtms_")} == set()
    assert {"ldc_backpack_4kg", "standing_relaxed"} <= jobs["male_11"]
    assert {"idp_schultz_01_relaxed", "idp_polga_08_trunk_flexion_10kg"} <= jobs["female_18"]
    assert all("mtms_prone_extension" in tasks for tasks in jobs.values())


def test_a_failed_task_or_model_is_recorded_and_the_others_complete(tmp_path):
    broken = _broken_task(tmp_path)
    jobs = [
        Job("male", 10, ("standing_relaxed", str(broken), "mtms_supine_flexion")),
        Job("male", 5, ("standing_relaxed",)),  # no 5-year-old model: load_model raises
    ]
    run = validate([], tmp_path / "out", jobs=jobs, workers=1, progress=False, report=False)
    failures = run.tables["failures"]
    assert set(zip(failures["model"], failures["task"], strict=True)) == {
        ("male_10", str(broken)),
        ("male_05", "standing_relaxed"),
    }
    assert "no_such_coordinate" in failures[failures["model"] == "male_10"]["message"].iloc[0]
    assert "age" in failures[failures["model"] == "male_05"]["message"].iloc[0]
    records = pd.read_csv(tmp_path / "out" / "records" / "male_10.csv")
    solved = records[(records["task"] == "standing_relaxed") & (records["kind"] == "summary")]
    assert set(solved["status"]) == {"solved"}
    strength = run.tables["MTMS"]
    assert len(strength[strength["quantity"] == "strength_exact_N"]) == 1
    assert run.failures == 2


def _chunks(out: Path) -> dict[str, float]:
    return {p.stem: p.stat().st_mtime_ns for p in (out / "records").glob("*.csv")}


@pytest.mark.slow
def test_an_interrupted_run_keeps_what_finished_and_a_rerun_does_the_rest(tmp_path):
    out = tmp_path / "out"
    models = "male:6,male:7,male:8,male:9,female:6"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    cmd = [sys.executable, "-m", "pedspine", "validate", "--models", models, "--out", str(out),
           "--workers", "1", "--no-progress"]  # fmt: skip
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 60
    while not _chunks(out) and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.05)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=30)
    finished = _chunks(out)
    assert proc.returncode == 130, err.decode()
    assert b"interrupted" in err
    assert 1 <= len(finished) < 5, finished
    assert not list((out / "records").glob("*.tmp"))
    cases = [("male", 6), ("male", 7), ("male", 8), ("male", 9), ("female", 6)]
    run = validate(cases, out, workers=1, progress=False, report=False)
    assert sorted(run.reused) == sorted(finished)
    assert sorted(run.computed) == sorted({"male_06", "male_07", "male_08", "male_09",
                                           "female_06"} - set(finished))  # fmt: skip
    after = _chunks(out)
    assert all(after[name] == mtime for name, mtime in finished.items())  # not rewritten
    exact = run.tables["MTMS"].query("quantity == 'strength_exact_N'")
    assert len(exact) == 5 * 4


def _named(html: str, kind: str) -> list[str]:
    return re.findall(rf'<a href="#{kind}-([^"]+)">', html)


@pytest.mark.parametrize(
    "models",
    # male:11,female:18 runs every study (strength, disc compression, IDP, muscle activity)
    [
        pytest.param("male:10,female:10", marks=pytest.mark.slow),
        pytest.param("male:11,female:18", marks=pytest.mark.slow),
    ],
)
def test_the_report_is_regenerated_and_holds_every_figure_and_table_it_names(
    tmp_path, capsys, models
):
    out = tmp_path / "out"
    assert main(["validate", "--models", models, "--out", str(out), "--no-progress"]) == 0
    printed = capsys.readouterr().out
    assert re.search(r"total time \d+\.\d s", printed)
    warned = len(pd.read_csv(out / "tables" / "warnings.csv"))
    assert f"\n{warned} tasks with warnings (a reserve doing" in printed, printed
    html = (out / "report.html").read_text(encoding="utf-8")
    figures, tables = _named(html, "fig"), _named(html, "table")
    assert figures == list(FIGURES)
    for stem in figures:
        assert re.search(rf'<h3 id="fig-{stem}">.*?<img alt="{stem}" src="data:image/png;base64,'
                         r"[A-Za-z0-9+/=]{1000,}", html, re.S), stem  # fmt: skip
        assert (out / "figures" / f"{stem}.png").stat().st_size > 1000
    assert {"mtms", "ldc", "idp", "tma", "failures", "warnings", "tma_fascicles"} <= set(tables)
    for name in tables:
        assert re.search(rf'<h3 id="table-{name}">[^<]*</h3>\s*<table', html), name
    for name in ("mtms", "ldc", "idp", "tma", "failures", "warnings"):
        frame = pd.read_csv(out / "tables" / f"{name}.csv")
        where = "muscle_group" if name == "tma" else "level"
        if name not in ("failures", "warnings"):
            assert {"sex", "age_years", "task", where, "value", "unit", "status"} <= set(frame)
    warned = pd.read_csv(out / "tables" / "warnings.csv")
    assert warned.empty == ("18" not in models)  # the 18-year-olds' arms need reserves
    assert warned.empty or pd.api.types.is_integer_dtype(warned["n_warnings"]), warned.dtypes
    assert not warned["warnings"].str.contains("N·m or N").any()
    for body in re.findall(r"<tbody>(.*?)</tbody>", html, re.S):
        assert not re.search(r"<tr>\s*<th", body), body[:200]  # no pandas index column
    assert "not available to us" in html and "Python " in html
    ldc_rows = pd.read_csv(out / "tables" / "ldc.csv")
    assert ldc_rows.empty == ("11" not in models)
    # a second run reuses every finished model, and the figures drawn from the same tables
    drawn = {p.name: p.stat().st_mtime_ns for p in (out / "figures").glob("*.png")}
    assert main(["validate", "--models", models, "--out", str(out), "--no-progress"]) == 0
    assert "reused 2 finished models" in capsys.readouterr().out
    kept = {p.name: p.stat().st_mtime_ns for p in (out / "figures").glob("*.png")}
    assert kept == drawn, "figures redrawn from unchanged tables"
    again = (out / "report.html").read_text(encoding="utf-8")  # rewritten, with the kept figures
    assert _named(again, "fig") == list(FIGURES) and again.count("data:image/png;base64,") == len(
        FIGURES
    )


def test_readme_main_job_is_validate_on_the_shipped_files_alone():
    readme = (ROOT / "README.md").read_text()
    setup = readme.split("## Set up", 1)[1].split("\n## ", 1)[0]
    first_block = re.findall(r"```bash\n(.*?)```", setup, flags=re.S)[0]
    main_job = next(ln for ln in first_block.splitlines() if ln and not ln.startswith("#"))
    assert main_job == "pip install -e . && pedspine validate", main_job
    assert "scripts/" not in first_block and "../shared" not in first_block
    assert "## Rebuilding the models" in readme


def test_an_output_path_that_is_a_file_is_refused_in_one_line(tmp_path, capsys):
    out = tmp_path / "a_file"
    out.write_text("not a folder")
    assert main(["validate", "--models", "male:10", "--out", str(out), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("pedspine: error: ") and err.count("\n") == 1 and "a_file" in err, err


def _tables(out: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted((out / "tables").glob("*.csv"))}


@pytest.mark.slow
def test_a_run_on_some_models_of_a_folder_reports_every_finished_model(tmp_path, capsys):
    """The selection decides what is computed, the folder what is reported: a run on one model
    of a fuller folder rewrites the same tables (byte for byte) and says what they cover."""
    out = tmp_path / "out"
    assert main(["validate", "--models", "male:10,male:11", "--out", str(out), "--no-progress",
                 "--workers", "1"]) == 0  # fmt: skip
    capsys.readouterr()
    full = _tables(out)
    ldc_rows = pd.read_csv(out / "tables" / "ldc.csv")
    assert set(ldc_rows["age_years"]) == {11}, "male_11's LDC rows missing from the full run"
    (out / "validation.json").unlink()  # a folder an earlier pedspine wrote has no marker
    assert main(["validate", "--models", "male:10", "--out", str(out), "--no-progress"]) == 0
    printed = capsys.readouterr().out
    assert "reused 1 finished models: male_10" in printed
    covered = ("tables and report cover 2 models: male_10, male_11 (1 of them from earlier runs "
               "into this folder, not in this run's selection: male_11)")  # fmt: skip
    assert covered in printed, printed
    assert _tables(out) == full
    html = (out / "report.html").read_text(encoding="utf-8")
    assert "<li>LDC (ages 11): male_11</li>" in html
    assert "cover every finished model in the folder, 2 models: male_10, male_11" in html
    assert (out / "validation.json").is_file()


@pytest.mark.parametrize("own", ["report.html", "figures/fig1_mtms_standing.png", "notes.txt"])
def test_a_folder_pedspine_did_not_write_is_refused_and_left_alone(tmp_path, capsys, own):
    out = tmp_path / "mine"
    path = out / own
    path.parent.mkdir(parents=True)
    path.write_bytes(b"the user's own file")
    before = sorted(p.relative_to(out) for p in out.rglob("*"))
    assert main(["validate", "--models", "male:10", "--out", str(out), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("pedspine: error: argument --out: ") and err.count("\n") == 1, err
    assert "did not write" in err and own.split("/")[0] in err, err
    assert sorted(p.relative_to(out) for p in out.rglob("*")) == before
    assert path.read_bytes() == b"the user's own file"


def test_an_empty_folder_is_accepted_and_marked(tmp_path):
    run = validate([("male", 10)], tmp_path, workers=1, progress=False, report=False)
    assert run.covered == ["male_10"]
    assert (tmp_path / "validation.json").is_file()


@pytest.mark.parametrize("argv", [["validate", "--models", ""], ["validate", "--models", " "],
                                  ["build-models", "--only", ""]])  # fmt: skip
def test_an_empty_model_selection_is_refused_in_one_line(tmp_path, capsys, argv):
    out = tmp_path / "out"
    assert main([*argv, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("pedspine: error: ") and err.count("\n") == 1, err
    assert "leave out" in err and "26 models" in err, err
    assert not out.exists()


def test_validate_without_a_case_is_refused_before_any_work(tmp_path):
    with pytest.raises(InvalidValueError, match="at least one"):
        validate([], tmp_path / "out", workers=1, progress=False)
    assert not (tmp_path / "out").exists()


@pytest.mark.slow
def test_a_chunk_of_an_earlier_records_format_is_recomputed(tmp_path):
    """Chunks written before the structured warning rows have no format row: the model runs
    again when selected (else its figures would lack the reserve and clamp marks)."""
    validate([("male", 10)], tmp_path, workers=1, progress=False, report=False)
    path = tmp_path / "records" / "male_10.csv"
    rows = pd.read_csv(path, keep_default_na=False)
    assert (rows["kind"] == "format").sum() == 1
    rows[rows["kind"] != "format"].to_csv(path, index=False)  # as an earlier pedspine wrote it
    run = validate([("male", 10)], tmp_path, workers=1, progress=False, report=False)
    assert run.computed == ["male_10"] and run.reused == []
    again = validate([("male", 10)], tmp_path, workers=1, progress=False, report=False)
    assert again.reused == ["male_10"]
