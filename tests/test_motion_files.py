"""OpenSim's motion files read and written: .mot/.sto (Storage), .trc, ExternalLoads, tool
set-ups. Read values are checked against the files' own text and, where the opensim wheel is
installed, against OpenSim 4.6's own readers of the same files (and of files pedspine wrote)."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import requires_opensim
from motion_data import GRF, GRF_XML, ID_SETUP, IK_SETUP, REFERENCE_ID, REFERENCE_IK, TRC

from pedspine.exceptions import MotionFileError
from pedspine.motion.external_loads import evaluate_loads, load_data, read_external_loads
from pedspine.motion.setup import read_id_setup, read_ik_setup
from pedspine.motion.storage import Storage, coordinate_name, read_storage, write_storage
from pedspine.motion.trc import read_trc, trc_text

PRINTED_TOL = 1e-8  # the files print 8 decimals


def test_storage_header_and_values():
    ik = read_storage(REFERENCE_IK)
    assert ik.name == "Coordinates" and ik.in_degrees and ik.header["version"] == "1"
    assert ik.values.shape == (73, 23) and ik.labels[0] == "pelvis_tilt"
    assert ik.column("knee_angle_r")[0] == -54.91982332  # first row of the file's text
    sto = read_storage(REFERENCE_ID)
    assert not sto.in_degrees and sto.time_s[0] == 0.39999976


def test_storage_4x_states_labels(tmp_path):
    path = tmp_path / "states.sto"
    path.write_text(
        "version=1\nOpenSimVersion=4.6\nDataType=double\ninDegrees=no\nendheader\n"
        "time\t/jointset/knee_r/knee_angle_r/value\n0.0\t-0.5\n0.01\t-0.4\n"
    )
    st = read_storage(path)
    assert coordinate_name(st.labels[0]) == "knee_angle_r" and st.values[1, 0] == -0.4


def test_storage_missing_column_is_one_clear_line():
    with pytest.raises(MotionFileError) as err:
        read_storage(REFERENCE_IK).column("knee_angle")
    msg = str(err.value)
    assert str(REFERENCE_IK) in msg and "'knee_angle'" in msg and "knee_angle_r" in msg, msg
    assert "\n" not in msg


def test_storage_time_range_outside_the_data():
    with pytest.raises(MotionFileError, match=r"time range 0-2 s: expected a range within the"):
        read_storage(REFERENCE_IK).check_time_range(0.0, 2.0)


def test_storage_written_reads_back(tmp_path):
    st = Storage("Test", ("a", "b"), np.array([0.0, 0.5]), np.array([[1.0, 2.0], [3.0, -4.5]]))
    back = read_storage(write_storage(st, tmp_path / "t.sto"))
    assert back.labels == ("a", "b") and np.array_equal(back.values, st.values)
    assert [p.name for p in tmp_path.iterdir()] == ["t.sto"]  # no temporary file left


@requires_opensim
@pytest.mark.opensim
def test_storage_written_is_read_by_opensim(tmp_path):
    from pedspine.osim.peer import import_opensim

    osim = import_opensim()
    ours = read_storage(REFERENCE_IK)
    path = write_storage(ours, tmp_path / "copy.mot")
    theirs = osim.Storage(str(path))
    assert theirs.isInDegrees() and theirs.getSize() == 73
    labels = theirs.getColumnLabels()
    assert [labels.get(i) for i in range(labels.getSize())] == ["time", *ours.labels]
    col = osim.ArrayDouble()
    theirs.getDataColumn("knee_angle_r", col)
    got = np.array([col.get(i) for i in range(col.getSize())])
    assert np.allclose(got, ours.column("knee_angle_r"), atol=PRINTED_TOL, rtol=0)


def test_trc_in_metres():
    trc = read_trc(TRC)
    assert trc.units == "mm" and trc.data_rate_hz == 60.0 and trc.positions_m.shape == (151, 41, 3)
    # R.ASIS of frame 1 in the file: 617.247620 1055.275020 170.781980 (mm)
    assert np.allclose(trc.positions_m[0, 0], [0.61724762, 1.05527502, 0.17078198], atol=1e-12)
    assert trc.gaps == {} and trc.gap_report() == "no gaps"


def test_trc_written_in_other_units_reads_back(tmp_path):
    trc = read_trc(TRC)
    path = tmp_path / "walk_m.trc"
    path.write_text(trc_text(trc, units="m"))
    back = read_trc(path)
    assert back.units == "m" and back.names == trc.names
    assert np.allclose(back.positions_m, trc.positions_m, atol=1e-6, rtol=0)


@requires_opensim
@pytest.mark.opensim
def test_trc_matches_opensims_reader():
    from pedspine.osim.peer import import_opensim

    osim = import_opensim()
    table = osim.TimeSeriesTableVec3(str(TRC))
    trc = read_trc(TRC)
    labels = list(table.getColumnLabels())
    assert tuple(labels) == trc.names
    row = table.getRowAtIndex(100)
    k = labels.index("L.Heel")
    theirs = np.array([row[k][i] for i in range(3)]) * 1e-3  # the table keeps mm
    assert np.allclose(theirs, trc.positions_m[100, k], atol=1e-12)


def trc_rows_changed(tmp_path, name: str, change) -> np.ndarray:
    """Positions (m) of the walk's .trc with its first three data rows changed."""
    lines = TRC.read_text().splitlines()
    first = 6  # the first data row (after the header and a blank line)
    assert lines[first].startswith("1\t"), lines[first][:20]
    rows = [line.rstrip("\t").split("\t") for line in lines[first : first + 3]]
    for k, row in enumerate(change(rows)):
        lines[first + k] = "\t".join(row)
    path = tmp_path / name
    path.write_text("\n".join(lines) + "\n")
    return read_trc(path).positions_m


def test_trc_rows_with_missing_and_extra_fields(tmp_path):
    """The whole-table reading (every row complete) and the row-by-row one give the same
    numbers where rows differ: frame 1 without its last marker (empty fields, so its trailing
    fields vanish) and frame 2 with three fields too many (the totals match: read at once,
    every later row would shift); then frame 3 with an empty field in the middle."""
    whole = read_trc(TRC).positions_m
    got = trc_rows_changed(
        tmp_path, "short_and_long.trc",
        lambda r: [[*r[0][:-3], "", "", ""], [*r[1], "1", "2", "3"], r[2]],
    )  # fmt: skip
    assert np.isnan(got[0, -1]).all() and np.array_equal(got[0, :-1], whole[0, :-1])
    assert np.array_equal(got[1:], whole[1:]), "the rows after a short and a long one"
    got = trc_rows_changed(
        tmp_path, "empty_field.trc", lambda r: [r[0], r[1], [*r[2][:2], "", *r[2][3:]]]
    )
    assert np.isnan(got[2, 0, 0]) and np.array_equal(got[2, 0, 1:], whole[2, 0, 1:])
    assert np.array_equal(np.delete(got, 2, axis=0), np.delete(whole, 2, axis=0))


def test_trc_unknown_units(tmp_path):
    bad = tmp_path / "inches.trc"
    bad.write_text(TRC.read_text().replace("\tmm\t", "\tin\t", 1))
    with pytest.raises(MotionFileError, match=r"inches.trc: Units 'in': expected one of"):
        read_trc(bad)


def test_external_loads():
    loads = read_external_loads(GRF_XML)
    right, left = loads.forces
    assert (right.name, right.applied_to_body, right.force_identifier) == (
        "right", "calcn_r", "ground_force_v",
    )  # fmt: skip
    assert left.torque_identifier == "1_ground_torque_" and left.point_expressed_in_body == "ground"
    assert loads.datafile == GRF_XML.parent / "subject01_walk1_grf.mot"
    data = load_data(loads)
    applied = evaluate_loads(loads, data, data.time_s[[0, 300]])
    # at the samples the interpolant is the data (OpenSim's GCVSpline interpolates)
    assert np.allclose(applied[0].force_N[1], data.values[300, :3], atol=1e-9)
    assert np.allclose(applied[1].torque_Nm[0], data.values[0, 15:18], atol=1e-9)


def test_external_loads_datafile_missing(tmp_path):
    (tmp_path / GRF_XML.name).write_text(GRF_XML.read_text())
    with pytest.raises(MotionFileError, match=r"datafile .*subject01_walk1_grf.mot"):
        load_data(read_external_loads(tmp_path / GRF_XML.name))
    assert GRF.is_file()


def test_setups():
    ik = read_ik_setup(IK_SETUP)
    assert ik.time_range_s == (0.4, 1.6) and ik.accuracy == 1e-5 and ik.constraint_weight == 20
    assert ik.marker_weights["R.ASIS"] == 10 and ik.marker_weights["Top.Head"] == 0.1
    assert [t.name for t in ik.coordinate_tasks] == [
        "subtalar_angle_r", "mtp_angle_r", "subtalar_angle_l", "mtp_angle_l",
    ]  # fmt: skip
    assert ik.marker_file == IK_SETUP.parent / "subject01_walk1.trc"
    idt = read_id_setup(ID_SETUP)
    assert idt.lowpass_cutoff_hz == 6.0 and idt.time_range_s == (0.4, 1.6)
    assert idt.external_loads_file == ID_SETUP.parent / "subject01_walk1_grf.xml"
    assert idt.forces_to_exclude == ("Muscles",)


def test_external_loads_written_read_back(tmp_path):
    from pedspine.motion.external_loads import external_loads_text

    loads = read_external_loads(GRF_XML)
    path = tmp_path / "grf.xml"
    path.write_text(external_loads_text(loads))
    back = read_external_loads(path)
    assert back.forces == loads.forces and back.datafile == tmp_path / GRF.name


@requires_opensim
@pytest.mark.opensim
def test_external_loads_written_are_read_by_opensim(tmp_path):
    from pedspine.motion.external_loads import external_loads_text
    from pedspine.osim.peer import import_opensim

    osim = import_opensim()
    path = tmp_path / "grf.xml"
    path.write_text(external_loads_text(read_external_loads(GRF_XML)))
    theirs = osim.ExternalLoads(str(path), True)
    assert theirs.getSize() == 2 and theirs.getDataFileName() == GRF.name
    left = theirs.get(1)
    assert (left.getName(), left.get_applied_to_body(), left.get_torque_identifier()) == (
        "left", "calcn_l", "1_ground_torque_",
    )  # fmt: skip
