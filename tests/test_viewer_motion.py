"""``pedspine view --motion``: a coordinates file (OpenSim's IK output of the Gait2354 walk,
tests/data/gait2354_subject01) played on the model: the chosen rows, their configurations
against the file read independently here, the page's frames, and bad input in one line."""

from __future__ import annotations

import importlib.util

import numpy as np
import pytest
from conftest import REPO

from pedspine import Model
from pedspine.cli import main
from pedspine.viewer.motion import chosen_rows, motion_frames

IK_MOT = REPO / "tests/data/gait2354_subject01/OutputReference/subject01_walk1_ik.mot"
GRF_MOT = REPO / "tests/data/gait2354_subject01/subject01_walk1_grf.mot"
#: coordinates values agree with the file to rounding of deg -> rad and the q maps
Q_TOL = 1e-12
needs_meshcat = pytest.mark.skipif(
    importlib.util.find_spec("meshcat") is None,
    reason="meshcat is not installed: pip install 'pedspine[viewer]'",
)


def read_mot(path) -> tuple[list[str], np.ndarray]:
    """(labels, rows) of a .mot, read with plain numpy (not pedspine's reader)."""
    lines = path.read_text().splitlines()
    start = next(i for i, line in enumerate(lines) if line.strip() == "endheader") + 1
    return lines[start].split("\t"), np.loadtxt(lines[start + 1 :], ndmin=2)


@pytest.mark.parametrize("n_rows, most", [(151, 30), (73, 10), (5, 30), (1, 3), (10, 1)])
def test_chosen_rows_are_evenly_spread_and_keep_the_ends(n_rows, most):
    rows = chosen_rows(n_rows, most)
    assert len(rows) == min(n_rows, most), rows
    assert rows[0] == 0 and (most == 1 or rows[-1] == n_rows - 1), rows
    assert np.all(np.diff(rows) > 0), rows


def test_frames_are_the_files_rows_on_the_model():
    model = Model.shipped("gait2354_simbody")
    motion = motion_frames(model, IK_MOT, max_frames=10)
    labels, table = read_mot(IK_MOT)
    assert len(motion.configurations) == 10 and set(motion.matched) == set(labels[1:])
    np.testing.assert_allclose(motion.time_s, table[motion.rows, 0])
    for k, q in zip(motion.rows, motion.configurations, strict=True):
        values = model.coordinate_values(q)
        for name in ("knee_angle_r", "hip_flexion_l", "pelvis_tilt"):
            expected = np.deg2rad(table[k, labels.index(name)])
            assert abs(values[name] - expected) < Q_TOL, f"row {k} {name}"
        assert abs(values["pelvis_tx"] - table[k, labels.index("pelvis_tx")]) < Q_TOL, k
    duration = table[motion.rows[-1], 0] - table[0, 0]
    assert motion.fps == pytest.approx(9 / duration), "the page plays at the file's pace"


@needs_meshcat
def test_view_motion_writes_a_page_with_one_frame_per_chosen_row(tmp_path, capsys):
    from test_viewer_meshcat import commands_of

    out = tmp_path / "walk.html"
    argv = ["view", "--model", "gait2354_simbody", "--motion", str(IK_MOT), "--frames", "4"]
    assert main([*argv, "--html", str(out)]) == 0
    assert "4 frames of 0.4-1.6 s" in capsys.readouterr().out
    (animation,) = [c for c in commands_of(out.read_text()) if c["type"] == "set_animation"]
    paths = sorted(a["path"] for a in animation["animations"])
    assert paths == [f"/meshcat/pedspine/frames/{i}" for i in range(4)], paths


@needs_meshcat
@pytest.mark.parametrize(
    "extra, says",
    [
        (["--motion", str(GRF_MOT)], "columns named after gait2354_simbody's coordinates"),
        (["--motion", str(IK_MOT), "--frames", "0"], "--frames = 0 is invalid"),
        (["--motion", str(IK_MOT), "--solve"], "a motion alone"),
        (["--motion", str(IK_MOT), "--pose", "knee_angle_r=-20"], "a motion alone"),
    ],
)
def test_bad_motion_input_is_one_line_and_writes_nothing(tmp_path, capsys, extra, says):
    out = tmp_path / "walk.html"
    rc = main(["view", "--model", "gait2354_simbody", *extra, "--html", str(out)])
    err = capsys.readouterr().err
    assert rc == 2 and says in err and len(err.strip().splitlines()) == 1, err
    assert not out.exists()
