"""The ``pedspine`` command line."""

from __future__ import annotations

import shutil
import subprocess
import sys

import pytest
from synthetic_osim import synthetic_osim_text

from pedspine.cli import main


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
