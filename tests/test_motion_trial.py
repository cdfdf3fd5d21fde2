"""``pedspine trial trial.toml``: every step of a trial from one file (the example in
tests/data/gait2354_subject01/subject01_walk1_trial.toml, also shown in docs/motion.md), each
step's result the same as the step run alone; bad input one line, exit 2, nothing written."""

from __future__ import annotations

import csv
import shutil

import numpy as np
import pytest
from conftest import HAVE_OPENSIM, OPENSIM_REASON
from motion_data import DATA, GRF, GRF_XML, IK_SETUP, OSIM, TRC

from pedspine.cli import main

TRIAL = DATA / "subject01_walk1_trial.toml"
SAME_TOL = 1e-9


@pytest.fixture
def folder(tmp_path):
    """The example trial laid out as in tests/data (paths relative to the .toml)."""
    (tmp_path / "OutputReference").mkdir()
    shutil.copy(OSIM, tmp_path / "OutputReference" / OSIM.name)
    for f in (TRIAL, TRC, GRF, GRF_XML, IK_SETUP):
        shutil.copy(f, tmp_path / f.name)
    return tmp_path


@pytest.mark.slow
def test_trial_writes_every_step_as_the_steps_alone(folder, capsys):
    from pedspine.motion.external_loads import read_external_loads
    from pedspine.motion.inverse_dynamics import inverse_dynamics_of_motion
    from pedspine.motion.storage import read_storage
    from pedspine.motion.trial import read_trial, run_trial

    assert main(["trial", str(folder / TRIAL.name)]) == 0
    out = folder / "subject01_walk1_results"
    names = {p.name for p in out.iterdir()}
    assert names == {
        "subject01_walk1_ik.mot", "inverse_dynamics.sto", "subject01_walk1.csv",
        "subject01_walk1.html", "subject01_walk1_StaticOptimization_activation.sto",
        "subject01_walk1_StaticOptimization_force.sto",
    }  # fmt: skip
    assert "pedspine trial: subject01_walk1" in capsys.readouterr().out
    result = run_trial(read_trial(folder / TRIAL.name))
    ik = read_storage(out / "subject01_walk1_ik.mot")
    assert ik.values.shape[0] == len(result.ik.time_s) == 25  # 0.8-1.2 s at 60 Hz
    assert np.allclose(ik.values, result.ik.storage(result.model).values, atol=1e-8)
    # ID of the trial's IK, run alone over the IK's frames, equals the trial's
    alone = inverse_dynamics_of_motion(
        result.model, result.ik.storage(result.model),
        external_loads=read_external_loads(folder / GRF_XML.name), lowpass_cutoff_hz=6.0,
        time_range_s=(0.8, 1.2),
    )  # fmt: skip
    sto = read_storage(out / "inverse_dynamics.sto")
    # OpenSim's frames: the IK's (uneven) times resampled evenly, within the IK's range
    assert np.allclose(sto.time_s, alone.time_s, atol=1e-8)
    dt = np.diff(result.ik.time_s).max()
    assert result.ik.time_s[0] - dt <= sto.time_s[0] and sto.time_s[-1] <= result.ik.time_s[-1]
    assert np.allclose(sto.values, alone.forces, atol=1e-8)  # the .sto prints 8 decimals
    act = read_storage(out / "subject01_walk1_StaticOptimization_activation.sto")
    assert np.allclose(
        act.values[:, : len(result.so.muscle_names)], result.so.activations, atol=1e-7
    )
    with (out / "subject01_walk1.csv").open(newline="", encoding="utf-8") as fh:
        quantities = {row["quantity"] for row in csv.DictReader(fh)}
    assert {
        "coordinate",
        "marker_error",
        "generalized_force",
        "activation",
        "reserve",
    } <= quantities
    page = (out / "subject01_walk1.html").read_text()
    assert page.count("<img") == 3  # markers, angles, ground reactions (no spine in Gait2354)


@pytest.mark.skipif(not HAVE_OPENSIM, reason=OPENSIM_REASON)
def test_trial_storages_load_in_opensim(folder):
    from pedspine.osim.peer import import_opensim

    osim = import_opensim()
    assert main(["trial", str(folder / TRIAL.name)]) == 0
    out = folder / "subject01_walk1_results"
    for name in ("subject01_walk1_ik.mot", "subject01_walk1_StaticOptimization_activation.sto"):
        assert osim.Storage(str(out / name)).getSize() > 0, name


@pytest.mark.parametrize(
    ("change", "expected"),
    [
        (("[filter]", "[filtr]"), "'filtr'"),
        (('markers = "subject01_walk1.trc"', 'markers = "walk.trc"'), "walk.trc"),
        (("time_range_s = [0.8, 1.2]", "time_range_s = [8, 9]"), "time_range 8-9 s"),
        (('osim = "OutputReference/subject01_simbody.osim"', 'sex = "male"'), "age_years"),
    ],
)
def test_bad_trial_file_is_one_line_and_nothing_written(folder, capsys, change, expected):
    path = folder / TRIAL.name
    path.write_text(path.read_text().replace(*change))
    before = set(folder.rglob("*"))
    assert main(["trial", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and expected in err, err
    assert set(folder.rglob("*")) == before


def test_trial_over_the_whole_walk_keeps_the_frames_within_the_force_data(folder):
    """0-2.5 s: the filter's resampled first frame (-0.002 s) precedes the force plates'
    data; the trial leaves it out instead of failing."""
    from pedspine.motion.storage import read_storage
    from pedspine.motion.trial import read_trial, run_trial

    path = folder / TRIAL.name
    path.write_text(path.read_text().replace("time_range_s = [0.8, 1.2]", "time_range_s = [0, 3]"))
    result = run_trial(read_trial(path))
    grf = read_storage(folder / GRF.name)
    assert len(result.ik.time_s) == 151
    assert grf.time_s[0] <= result.id.time_s[0] and result.id.time_s[-1] <= grf.time_s[-1]
    assert len(result.id.time_s) == len(result.so.results) >= 145
    assert np.array_equal(result.id.time_s, result.so.time_s)


def test_trial_writes_the_tidy_table_as_parquet_too(folder):
    pd = pytest.importorskip("pandas", reason="Parquet output needs pandas")
    pytest.importorskip("pyarrow", reason="Parquet output needs pyarrow (pedspine[sweep])")
    path = folder / TRIAL.name
    path.write_text(path.read_text() + "parquet = true\n")
    assert main(["trial", str(path)]) == 0
    out = folder / "subject01_walk1_results"
    table = pd.read_parquet(out / "subject01_walk1.parquet")
    with (out / "subject01_walk1.csv").open(newline="", encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    assert list(table.columns) == ["trial", "time_s", "quantity", "name", "value", "unit"]
    assert len(table) == len(rows)
    assert np.allclose(table["value"], [float(r["value"]) for r in rows], equal_nan=True)
