"""``pedspine run``: one task on one subject from the command line, and the user's own task
folders (``--tasks-dir``, ``$PEDSPINE_TASKS_DIR``) for ``run`` and ``tasks`` (issue 17 §5).

Every bad input is one line (exit status 2) before any model is built, and nothing is written
or overwritten."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest
from conftest import REPO

import pedspine.models
from pedspine.cli import main
from pedspine.tasks.task import tasks_dir

STANDARD_GRAVITY = 9.80665  # m/s², the models' gravity (ISO 80000-3)
SUBJECT = ["--sex", "female", "--age", "12.5", "--height-m", "1.52", "--mass-kg", "43"]
MASS_KG = 43.0
TASK = "ldc_backpack_8kg"
#: Printed values are rounded to 0.1 N, 0.01 BW.
PRINTED_N = 0.051
PRINTED_BW = 0.0051
ROW = re.compile(
    r"^([TL]\d+/[TLS]\d+)\s+(-?[\d.]+)\s+(-?[\d.]+)\s+(-?[\d.]+)\s+(-?[\d.]+)\s+(-?[\d.]+)$"
)
#: The column header `pedspine stand` prints (tests/test_stand.py), the same table.
HEADER = "level      compression N     BW  AP shear N  lat. shear N  FE moment N·m"
#: The articulated thoracolumbar spine's joints, top first (T1/T2 ... L5/S1: 17).
LEVELS_TOP_FIRST = [
    *(f"T{i}/T{i + 1}" for i in range(1, 12)), "T12/L1", *(f"L{i}/L{i + 1}" for i in range(1, 5)),
    "L5/S1",
]  # fmt: skip
RECORD_HEADER = "model,task,study,status,kind,name,quantity,value,unit"


def one_error_line(err: str) -> str:
    assert err.startswith("pedspine: error: ") and err.count("\n") == 1, err
    return err.strip()


def snapshot(folder: Path) -> dict[str, bytes | None]:
    return {
        str(p.relative_to(folder)): (p.read_bytes() if p.is_file() else None)
        for p in sorted(folder.rglob("*"))
    }


def printed_loads(stdout: str) -> dict[str, tuple[float, ...]]:
    rows = {}
    for line in stdout.splitlines():
        m = ROW.match(line.strip())
        if m:
            rows[m.group(1)] = tuple(float(v) for v in m.groups()[1:])
    return rows


def user_task(folder: Path, name: str, title: str = "My standing, no load") -> Path:
    """A user task file: the library's relaxed standing under another name and title."""
    folder.mkdir(parents=True, exist_ok=True)
    text = (tasks_dir() / "standing_relaxed.toml").read_text(encoding="utf-8")
    path = folder / f"{name}.toml"
    path.write_text(re.sub(r'^title = ".*"$', f'title = "{title}"', text, count=1, flags=re.M))
    return path


@pytest.fixture(scope="module")
def cli_run(tmp_path_factory):
    """``python -m pedspine run ldc_backpack_8kg (a 12.5-year-old girl) --out result.csv``."""
    cwd = tmp_path_factory.mktemp("run")
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(REPO), env.get("PYTHONPATH")]))
    env.pop("PEDSPINE_TASKS_DIR", None)
    run = subprocess.run(
        [sys.executable, "-m", "pedspine", "run", TASK, *SUBJECT, "--out", "result.csv"],
        capture_output=True, text=True, timeout=300, cwd=cwd, env=env,
    )  # fmt: skip
    return run, cwd / "result.csv"


def test_run_prints_the_loads_as_stand_does_and_writes_the_record(cli_run):
    run, csv = cli_run
    assert run.returncode == 0, run.stderr
    assert run.stderr == ""  # the task gives no warnings on this subject
    out = run.stdout
    assert f"task {TASK!r}" in out and "female, 12.5 years" in out and "43.00 kg" in out
    assert HEADER in out
    weight_N = MASS_KG * STANDARD_GRAVITY
    assert f"weight {weight_N:.1f} N" in out
    rows = printed_loads(out)
    assert list(rows) == LEVELS_TOP_FIRST, out  # every level, as `pedspine stand` prints them
    record = pd.read_csv(csv)
    assert csv.read_text().splitlines()[0] == RECORD_HEADER
    assert set(record["status"]) == {"solved"} and set(record["task"]) == {TASK}
    compression = record[record["quantity"] == "compression_N"].set_index("name")["value"]
    assert list(compression.index) == ["T12/L1", "L1/L2", "L2/L3", "L3/L4", "L4/L5", "L5/S1"]
    for level, value in compression.items():
        printed, bw = rows[level][0], rows[level][1]
        assert printed == pytest.approx(value, abs=PRINTED_N), level
        assert bw == pytest.approx(value / weight_N, abs=PRINTED_BW), level
    # physical sense: the disc under the trunk carries more than the trunk's share of the weight
    assert compression["L5/S1"] > 0.5 * weight_N


def test_the_record_is_the_librarys_own(cli_run):
    """The file holds what pedspine.load_model + pedspine.tasks.run_task give (CLI == API)."""
    from pedspine.tasks import load_task, run_task

    _, csv = cli_run
    model = pedspine.models.load_model("female", 12.5, height_m=1.52, mass_kg=MASS_KG)
    expected = run_task(model, load_task(TASK)).to_dataframe()
    got = pd.read_csv(csv)
    assert list(got.columns) == list(expected.columns)
    spinal = got["kind"] == "spinal_load"
    assert got[spinal]["value"].to_numpy() == pytest.approx(
        expected[expected["kind"] == "spinal_load"]["value"].to_numpy(), abs=1e-6
    )


def test_a_file_pedspine_wrote_is_replaced_and_a_path_task_runs(cli_run, tmp_path, capsys):
    _, csv = cli_run
    again = tmp_path / "result.csv"
    again.write_bytes(csv.read_bytes())
    path_task = str(tasks_dir() / f"{TASK}.toml")  # TASK as a path to its file
    assert main(["run", path_task, *SUBJECT, "--out", str(again)]) == 0
    assert f"wrote {again}" in capsys.readouterr().out
    assert sorted(p.name for p in tmp_path.iterdir()) == ["result.csv"]  # no temporary left


def test_a_user_task_from_the_environment_runs_into_parquet(tmp_path, monkeypatch, capsys):
    pytest.importorskip("pyarrow", reason="pyarrow is not installed: pip install pyarrow")
    import pyarrow.parquet as pq

    user_task(tmp_path / "mine", "my_standing")
    monkeypatch.setenv("PEDSPINE_TASKS_DIR", os.pathsep.join(["", str(tmp_path / "mine")]))
    out = tmp_path / "r.parquet"
    assert main(["run", "my_standing", "--sex", "male", "--age", "10", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "My standing, no load" in printed and HEADER in printed
    table = pd.read_parquet(out)
    assert set(table["task"]) == {"my_standing"} and set(table["model"]) == {"male_10"}
    assert b"pedspine" in pq.read_schema(out).metadata
    assert main(["run", "my_standing", "--sex", "male", "--age", "10", "--out", str(out)]) == 0


# --- bad input: one line, before any work, nothing written -----------------------------------


@pytest.fixture
def no_model(monkeypatch):
    """Fail the test if a model is built: refusals come before any work."""

    def refuse(*args, **kwargs):
        raise AssertionError("a model was built before the input was refused")

    monkeypatch.setattr(pedspine.models, "load_model", refuse)


def _bad_cases(tmp: Path) -> dict[str, tuple[list[str], str]]:
    (tmp / "mine.csv").write_text("a,b\n1,2\n")
    (tmp / "theirs.csv").write_text("model,task,value\nmale_10,x,1\n")  # close, not ours
    (tmp / "folder").mkdir()
    (tmp / "a_file").write_text("x")
    (tmp / "broken.toml").write_text("title = 'x'\n[[loads\n")
    user_task(tmp / "clash", "standing_relaxed")
    run = ["run", TASK, "--sex", "female", "--age", "10"]
    return {
        "user csv": ([*run, "--out", str(tmp / "mine.csv")], "was not written by pedspine"),
        "pandas csv": ([*run, "--out", str(tmp / "theirs.csv")], "was not written by pedspine"),
        "folder": ([*run, "--out", str(tmp / "folder")], "is a folder"),
        "suffix": ([*run, "--out", str(tmp / "r.txt")], "expected a .csv or .parquet file"),
        "under a file": ([*run, "--out", str(tmp / "a_file" / "r.csv")], "is a file, not a folder"),
        "unknown task": (["run", "ldc_backpack_8k", "--sex", "male", "--age", "10"],
                         "did you mean 'ldc_backpack_8kg'"),
        "missing file": (["run", str(tmp / "nope.toml"), "--sex", "male", "--age", "10"],
                         "expected an existing task file"),
        "no suffix": (["run", str(tmp / "nope"), "--sex", "male", "--age", "10"],
                      "expected an existing task file"),
        "broken file": (["run", str(tmp / "broken.toml"), "--sex", "male", "--age", "10"],
                        "valid TOML"),
        "missing dir": ([*run, "--tasks-dir", str(tmp / "nowhere")], "--tasks-dir"),
        "name clash": (["run", "standing_relaxed", "--sex", "male", "--age", "10",
                        "--tasks-dir", str(tmp / "clash")], "rename it"),
    }  # fmt: skip


BAD = [
    "user csv", "pandas csv", "folder", "suffix", "under a file", "unknown task", "missing file",
    "no suffix", "broken file", "missing dir", "name clash",
]  # fmt: skip


@pytest.mark.parametrize("case", BAD)
def test_bad_input_is_one_line_before_any_work(tmp_path, capsys, no_model, case, monkeypatch):
    monkeypatch.delenv("PEDSPINE_TASKS_DIR", raising=False)
    args, words = _bad_cases(tmp_path)[case]
    before = snapshot(tmp_path)
    assert main(args) == 2
    line = one_error_line(capsys.readouterr().err)
    assert words in line, line
    assert snapshot(tmp_path) == before


def test_a_missing_folder_in_the_environment_is_one_line(tmp_path, capsys, no_model, monkeypatch):
    monkeypatch.setenv("PEDSPINE_TASKS_DIR", str(tmp_path / "nowhere"))
    assert main(["run", TASK, "--sex", "male", "--age", "10"]) == 2
    assert "$PEDSPINE_TASKS_DIR entry" in one_error_line(capsys.readouterr().err)


def test_a_parquet_file_pedspine_did_not_write_is_refused(tmp_path, capsys, no_model):
    pytest.importorskip("pyarrow", reason="pyarrow is not installed: pip install pyarrow")
    theirs = tmp_path / "theirs.parquet"
    pd.DataFrame({"a": [1.0]}).to_parquet(theirs)
    (tmp_path / "fake.parquet").write_text("not parquet")
    before = snapshot(tmp_path)
    for path in (theirs, tmp_path / "fake.parquet"):
        assert main(["run", TASK, "--sex", "male", "--age", "10", "--out", str(path)]) == 2
        assert "was not written by pedspine" in one_error_line(capsys.readouterr().err)
    assert snapshot(tmp_path) == before


def test_parquet_without_pyarrow_names_the_install(tmp_path, capsys, no_model, monkeypatch):
    monkeypatch.setitem(sys.modules, "pyarrow", None)  # import pyarrow raises ImportError
    out = tmp_path / "r.parquet"
    assert main(["run", TASK, "--sex", "male", "--age", "10", "--out", str(out)]) == 2
    assert "pip install pyarrow" in one_error_line(capsys.readouterr().err)
    assert not out.exists()


def test_an_implausible_subject_is_one_line(tmp_path, capsys):
    out = tmp_path / "r.csv"
    assert main(["run", TASK, "--sex", "female", "--age", "19", "--out", str(out)]) == 2
    assert "age" in one_error_line(capsys.readouterr().err)
    assert not out.exists()


def test_a_failed_write_leaves_nothing(tmp_path):
    from pedspine.outputs import write_file_atomically

    target = tmp_path / "new" / "deeper" / "r.csv"

    def half_then_fail(tmp: Path) -> None:
        tmp.write_text("model,task\nhalf")
        raise OSError(28, "No space left on device", str(tmp))

    with pytest.raises(OSError, match="No space"):
        write_file_atomically(target, half_then_fail)
    assert list(tmp_path.iterdir()) == []  # neither the file, its temporary, nor the folders
    kept = tmp_path / "kept.csv"
    kept.write_text("previous")
    with pytest.raises(OSError):
        write_file_atomically(kept, half_then_fail)
    assert kept.read_text() == "previous" and sorted(os.listdir(tmp_path)) == ["kept.csv"]


# --- pedspine tasks with user folders ---------------------------------------------------------


def test_tasks_lists_user_folders_and_names_a_broken_file(tmp_path, capsys, monkeypatch):
    user_task(tmp_path / "a", "my_standing")
    user_task(tmp_path / "b", "other_standing", title="Another standing")
    (tmp_path / "a" / "broken.toml").write_text("title = 'x'\nstudy = 'LDC'\n")  # no source...
    user_task(tmp_path / "b", "standing_relaxed")  # the name of a library task
    monkeypatch.setenv("PEDSPINE_TASKS_DIR", str(tmp_path / "b"))
    library = len(list(tasks_dir().glob("*.toml")))
    assert main(["tasks", "--tasks-dir", str(tmp_path / "a")]) == 1
    captured = capsys.readouterr()
    lines = captured.out.splitlines()
    assert any(line.startswith("my_standing ") and "My standing" in line for line in lines)
    assert any(line.startswith("other_standing ") and "Another standing" in line for line in lines)
    assert lines[-1] == (
        f"{library + 2} tasks: {library} in {tasks_dir()}; 1 in {tmp_path / 'a'}; "
        f"1 in {tmp_path / 'b'}"
    )
    err = captured.err.splitlines()
    assert len(err) == 2, captured.err
    assert any(str(tmp_path / "a" / "broken.toml") in e for e in err), err
    assert any(str(tmp_path / "b" / "standing_relaxed.toml") in e and "rename" in e for e in err)


def test_tasks_without_user_folders_is_unchanged(capsys, monkeypatch):
    monkeypatch.delenv("PEDSPINE_TASKS_DIR", raising=False)
    assert main(["tasks"]) == 0
    captured = capsys.readouterr()
    n = len(list(tasks_dir().glob("*.toml")))
    assert captured.out.splitlines()[-1] == f"{n} tasks in {tasks_dir()}" and captured.err == ""


@pytest.mark.slow
def test_a_weight_in_the_hands_runs_on_a_subject_built_in_memory(tmp_path, capsys):
    """A fractional age is built in memory (no URDF file): the hand grip point (the hand's
    centre of mass, ``com:hand_r``) comes from its URDF text as a shipped model's does from its
    file (before, ``pedspine run`` of Schultz 8 on male 10.5 ended in an AttributeError)."""
    import xml.etree.ElementTree as ET

    import numpy as np

    from pedspine.tasks.points import task_point

    out = tmp_path / "schultz8.csv"
    argv = ["run", "idp_schultz_08_arms_forward_8kg", "--sex", "male", "--age", "10.5"]
    assert main([*argv, "--out", str(out)]) == 0, capsys.readouterr().err
    built, shipped = (
        pedspine.models.load_model("male", 10.5),
        pedspine.models.load_model("male", 10),
    )
    assert built.urdf_path is None and shipped.urdf_path is not None
    for model in (built, shipped):
        urdf = model.urdf_text if model.urdf_path is None else model.urdf_path.read_text()
        (link,) = [k for k in ET.fromstring(urdf).iter("link") if k.get("name") == "hand_r"]
        com = np.array([float(v) for v in link.find("inertial/origin").get("xyz").split()])
        body, point = task_point(model, "hand_r_grip")
        assert body == "hand_r", model.name
        np.testing.assert_allclose(point, com, atol=1e-12, err_msg=model.name)
