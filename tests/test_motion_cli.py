"""``pedspine scale|ik|id SETUP.xml``: OpenSim's example set-ups run unchanged from a folder
laid out as OpenSim's pipeline (paths relative to the set-up), OpenSim's files and a tidy CSV
written; bad input one line, exit 2, nothing written."""

from __future__ import annotations

import csv
import shutil

import numpy as np
import pytest
from conftest import HAVE_OPENSIM, OPENSIM_REASON, source_model
from motion_data import DATA, GRF, GRF_XML, ID_SETUP, IK_SETUP, REFERENCE_IK, TRC

from pedspine.cli import main

SCALE_FILES = ("subject01_Setup_Scale.xml", "gait2354_Scale_MarkerSet.xml", "subject01_static.trc")
MASS_REL_TOL = 1e-9


@pytest.fixture
def pipeline(tmp_path):
    """A folder as OpenSim's Gait2354 pipeline: the generic model beside the set-ups."""
    shutil.copy(source_model("gait2354_simbody"), tmp_path / "gait2354_simbody.osim")
    for f in (*SCALE_FILES, IK_SETUP.name, ID_SETUP.name):
        shutil.copy(DATA / f, tmp_path / f)
    for f in (TRC, GRF, GRF_XML, REFERENCE_IK):
        shutil.copy(f, tmp_path / f.name)
    return tmp_path


def _rows(path):
    with path.open(newline="", encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


def test_scale_ik_id_run_the_pipeline(pipeline, capsys):
    from pedspine.motion.storage import read_storage

    assert main(["scale", str(pipeline / "subject01_Setup_Scale.xml")]) == 0
    for name in (
        "subject01_scaleSet_applied.xml",
        "subject01_scaledOnly.osim",
        "subject01_simbody.osim",
        "subject01_static_output.mot",
    ):
        assert (pipeline / name).is_file(), f"pedspine scale did not write {name}"
    rows = _rows(pipeline / "subject01_scale.csv")
    factors = {r["name"]: float(r["value"]) for r in rows if r["quantity"] == "scale_factor"}
    assert factors["pelvis"] == pytest.approx(1.02458, abs=1e-5)  # OpenSim's OutputReference
    # the IK set-up names the model the scale set-up wrote
    assert main(["ik", str(pipeline / IK_SETUP.name)]) == 0
    ik = read_storage(pipeline / "subject01_walk1_ik.mot")
    assert ik.values.shape[0] == 73
    assert {r["quantity"] for r in _rows(pipeline / "subject01_walk1_ik.csv")} == {
        "coordinate", "marker_error",
    }  # fmt: skip
    assert main(["id", str(pipeline / ID_SETUP.name)]) == 0
    sto = read_storage(pipeline / "ResultsInverseDynamics" / "inverse_dynamics.sto")
    assert np.isfinite(sto.values).all() and sto.values.shape[1] == 23
    assert "pedspine id" in capsys.readouterr().out


def test_parquet_beside_every_csv_holds_the_same_rows(pipeline, capsys):
    """``--parquet`` on scale, ik and id: a .parquet beside each tidy CSV with the same rows;
    units one per row (rad or m by the coordinate's motion, never both)."""
    import pandas as pd

    ik_out, id_out = pipeline / "subject01_walk1_ik", pipeline / "ResultsInverseDynamics"
    for command, setup in (
        ("scale", "subject01_Setup_Scale.xml"), ("ik", IK_SETUP.name), ("id", ID_SETUP.name),
    ):  # fmt: skip
        assert main([command, str(pipeline / setup), "--parquet"]) == 0, command
    for csv_path in (
        pipeline / "subject01_scale.csv",
        ik_out.with_suffix(".csv"),
        id_out / "inverse_dynamics.csv",
    ):
        table = pd.read_parquet(csv_path.with_suffix(".parquet"))
        rows = _rows(csv_path)
        assert list(table.columns) == list(rows[0]), csv_path.name
        assert len(table) == len(rows), csv_path.name
        assert np.allclose(table["value"], [float(r["value"]) for r in rows], rtol=0, atol=0)
        assert list(table["name"]) == [r["name"] for r in rows], csv_path.name
    units = {(r["quantity"], r["unit"]) for r in _rows(ik_out.with_suffix(".csv"))}
    assert units == {("coordinate", "rad"), ("coordinate", "m"), ("marker_error", "m")}
    assert "parquet" in capsys.readouterr().out


def test_parquet_without_pyarrow_is_one_line_before_any_work(pipeline, capsys, monkeypatch):
    import sys

    monkeypatch.setitem(sys.modules, "pyarrow", None)  # import pyarrow now raises ImportError
    before = sorted(p.name for p in pipeline.iterdir())
    assert main(["ik", str(pipeline / IK_SETUP.name), "--parquet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "pyarrow" in err[0] and "pip install" in err[0], err
    assert sorted(p.name for p in pipeline.iterdir()) == before, "nothing written"


@pytest.mark.skipif(not HAVE_OPENSIM, reason=OPENSIM_REASON)
def test_scaled_model_file_loads_in_opensim_with_its_mass(pipeline):
    from pedspine.osim.peer import import_opensim

    assert main(["scale", str(pipeline / "subject01_Setup_Scale.xml")]) == 0
    osim = import_opensim()
    model = osim.Model(str(pipeline / "subject01_simbody.osim"))
    state = model.initSystem()
    assert model.getTotalMass(state) == pytest.approx(72.6, rel=MASS_REL_TOL)
    assert model.getMarkerSet().getSize() == 39


def test_setup_marker_missing_from_the_model_is_one_line_and_nothing_written(pipeline, capsys):
    setup = pipeline / "subject01_Setup_Scale.xml"
    setup.write_text(setup.read_text().replace("V.Sacral Top.Head", "V.Sacral Top.Hed"))
    before = set(pipeline.iterdir())
    assert main(["scale", str(setup)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "'Top.Hed'" in err and "Top.Head" in err, err
    assert set(pipeline.iterdir()) == before


def test_time_range_outside_the_static_trial_is_one_line(pipeline, capsys):
    setup = pipeline / "subject01_Setup_Scale.xml"
    text = setup.read_text()
    start = text.index("<time_range>", text.index("<MarkerPlacer"))
    end = text.index("</time_range>", start)
    setup.write_text(text[:start] + "<time_range> 20 21 " + text[end:])
    before = set(pipeline.iterdir())
    assert main(["scale", str(setup)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "time_range 20-21 s" in err, err
    assert set(pipeline.iterdir()) == before


def test_missing_model_file_is_one_line(pipeline, capsys):
    (pipeline / "gait2354_simbody.osim").unlink()
    assert main(["scale", str(pipeline / "subject01_Setup_Scale.xml")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "gait2354_simbody.osim" in err, err
