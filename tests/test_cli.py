"""The ``pedspine`` command line."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import REPO
from synthetic_osim import synthetic_osim_text

from pedspine.cli import main

EMPTY_MODEL = (
    '<?xml version="1.0"?><OpenSimDocument Version="40000"><Model name="empty">'
    "<BodySet><objects /></BodySet></Model></OpenSimDocument>"
)


def run_pedspine(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    """``python -m pedspine ARGS`` with this checkout's pedspine first on the path."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(REPO), env.get("PYTHONPATH")]))
    return subprocess.run(
        [sys.executable, "-m", "pedspine", *args],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=cwd,
        env=env,
    )


def snapshot(folder: Path) -> dict[str, bytes | None]:
    """Every path under ``folder`` with its bytes (None for folders)."""
    return {
        str(p.relative_to(folder)): (p.read_bytes() if p.is_file() else None)
        for p in sorted(folder.rglob("*"))
    }


def test_import_osim_writes_the_files_and_prints_the_report(tmp_path, capsys):
    model = tmp_path / "syn.osim"
    model.write_text(synthetic_osim_text())
    assert main(["import-osim", str(model), "--out", str(tmp_path / "out")]) == 0
    printed = capsys.readouterr().out
    assert "pedspine import report: synthetic" in printed
    assert "custom.translation1: PolynomialFunction of c1 -> line" in printed
    names = sorted(p.name for p in (tmp_path / "out").iterdir())
    assert names == [
        "syn.import_report.json",
        "syn.import_report.txt",
        "syn.sidecar.json",
        "syn.urdf",
    ]
    assert (tmp_path / "out" / "syn.import_report.txt").read_text() in printed


def test_bad_input_exits_2_with_the_reason(tmp_path, capsys):
    bad = tmp_path / "bad.osim"
    bad.write_text("<nope")
    assert main(["import-osim", str(bad), "--out", str(tmp_path / "out")]) == 2
    assert "not an XML file" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


NO_SCRIPT = "the pedspine console script is not installed (pip install -e .)"


@pytest.mark.skipif(shutil.which("pedspine") is None, reason=NO_SCRIPT)
def test_console_script_is_installed(tmp_path):
    model = tmp_path / "syn.osim"
    model.write_text(synthetic_osim_text())
    run = subprocess.run(
        ["pedspine", "import-osim", str(model), "--out", str(tmp_path / "o")],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert run.returncode == 0, run.stderr
    assert (tmp_path / "o" / "syn.urdf").is_file()


def test_module_entry_point_shows_help():
    run = subprocess.run(
        [sys.executable, "-m", "pedspine.cli", "--help"], capture_output=True, text=True, timeout=60
    )
    assert run.returncode == 0 and "import-osim" in run.stdout


def test_python_dash_m_pedspine_imports_a_model(tmp_path):
    (tmp_path / "syn.osim").write_text(synthetic_osim_text())
    run = run_pedspine("import-osim", "syn.osim", "--out", "o", cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    assert (tmp_path / "o" / "syn.urdf").is_file() and "wrote o/syn.urdf" in run.stdout


def test_version(tmp_path):
    run = run_pedspine("--version", cwd=tmp_path)
    assert (run.returncode, run.stdout) == (0, "pedspine 0.1.0\n"), run.stderr


@pytest.mark.parametrize("args", [["--help"], ["import-osim", "--help"]])
def test_help_has_no_rest_markup(args, tmp_path):
    run = run_pedspine(*args, cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    for markup in ("``", ":func:", ":mod:", ":class:", "**"):
        assert markup not in run.stdout, f"{markup!r} in the help of {args}"


# (arguments after the model, files to create first, words the message must hold)
BAD_OUTPUT = {
    "out_is_a_file": (["--out", "afile"], ["afile"], ["--out", "'afile'", "existing file"]),
    "out_below_a_file": (
        ["--out", "afile/sub"],
        ["afile"],
        ["--out", "'afile/sub'", "'afile' is a file"],
    ),
    "name_escapes": (
        ["--out", "out", "--name", "../escaped"],
        [],
        ["--name", "'../escaped'", "'..'", "plain file name"],
    ),
    "name_with_separator": (
        ["--out", "out", "--name", "sub/model"],
        [],
        ["--name", "'sub/model'", "'/'", "plain file name"],
    ),
}


@pytest.mark.parametrize("case", BAD_OUTPUT)
def test_bad_output_exits_2_with_one_line_and_writes_nothing(case, tmp_path):
    args, files, words = BAD_OUTPUT[case]
    (tmp_path / "syn.osim").write_text(synthetic_osim_text())
    for f in files:
        (tmp_path / f).write_text("keep me")
    before = snapshot(tmp_path)
    run = run_pedspine("import-osim", "syn.osim", *args, cwd=tmp_path)
    assert run.returncode == 2, run.stderr
    lines = run.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("pedspine: error: "), run.stderr
    for word in words:
        assert word in lines[0], f"{case}: {word!r} not in {lines[0]!r}"
    assert run.stdout == ""
    assert snapshot(tmp_path) == before, f"{case}: files were written"


def test_model_without_bodies_exits_2_naming_the_file(tmp_path):
    (tmp_path / "empty.osim").write_text(EMPTY_MODEL)
    before = snapshot(tmp_path)
    run = run_pedspine("import-osim", "empty.osim", "--out", "out", cwd=tmp_path)
    assert run.returncode == 2, run.stderr
    lines = run.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("pedspine: error: empty.osim"), run.stderr
    assert "no bodies" in lines[0] and "<Body>" in lines[0], lines[0]
    assert snapshot(tmp_path) == before
