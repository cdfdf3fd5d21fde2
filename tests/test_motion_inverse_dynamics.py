"""Inverse dynamics of OpenSim's Gait2354 walk (subject01) with its ground reactions, against
OpenSim 4.6's InverseDynamicsTool.

On the same model (the scaled model as pedspine converts it, knee splines as lines, written back
as .osim) OpenSim and pedspine must agree to the .sto's printed digits: this proves the
filtering (pad, resample, IIR low-pass), the differentiation (quintic splines), the frame times
and the external loads (centre of pressure, free moment, interpolation) all follow OpenSim.
Against OpenSim's own OutputReference (the spline knee) the issue's target (1 N·m RMS or 2 % of
the range) must hold for every coordinate whose dynamics do not pass through the knee's
approximated translation; for those that do, a looser bound stating why.
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import requires_opensim
from motion_data import (
    GRF_XML,
    ID_SETUP,
    REFERENCE_ID,
    REFERENCE_IK,
    import_model,
    opensim_folder,
    opensim_id,
)

from pedspine.motion.inverse_dynamics import run_id_setup
from pedspine.motion.storage import read_storage

SAME_MODEL_TOL = 1e-6  # N·m or N: OpenSim's .sto prints 8 decimals
TARGET_RMS = 1.0  # N·m or N (issue 20)
TARGET_RANGE_SHARE = 0.02  # or 2 % of the coordinate's range (issue 20)
# coordinates whose generalised force carries the knee's linearised translation (up to 9.5 mm
# off the spline, import report): the shank and foot's weight, inertia and the ground reaction
# act through a moved knee, so the knee moment and the pelvis's residuals change by a few N·m
KNEE_AFFECTED = {"knee_angle_r", "knee_angle_l", "pelvis_tx", "pelvis_tilt"}
KNEE_AFFECTED_RANGE_SHARE = 0.05


@pytest.fixture(scope="module")
def model(tmp_path_factory):
    return import_model(tmp_path_factory.mktemp("subject01"))


@pytest.fixture(scope="module")
def result(model):
    return run_id_setup(ID_SETUP, model, coordinates_file=REFERENCE_IK)


@requires_opensim
@pytest.mark.opensim
def test_equals_opensim_on_the_same_model(result, tmp_path):
    reference = read_storage(opensim_id(opensim_folder(tmp_path)))
    assert np.allclose(result.time_s, reference.time_s, atol=1e-12, rtol=0), "frame times"
    for k, label in enumerate(result.labels):
        err = np.abs(result.forces[:, k] - reference.column(label)).max()
        assert err < SAME_MODEL_TOL, f"subject01 walk: {label} differs from OpenSim by {err:.2e}"


def test_against_opensims_reference_output(result):
    reference = read_storage(REFERENCE_ID)
    assert np.allclose(result.time_s, reference.time_s, atol=1e-7, rtol=0), "frame times"
    for k, (c, label) in enumerate(zip(result.coordinates, result.labels, strict=True)):
        ref = reference.column(label)
        rms = float(np.sqrt(np.mean((result.forces[:, k] - ref) ** 2)))
        share = KNEE_AFFECTED_RANGE_SHARE if c in KNEE_AFFECTED else TARGET_RANGE_SHARE
        bound = max(TARGET_RMS, share * float(np.ptp(ref)))
        assert rms <= bound, f"subject01 walk: {label} RMS {rms:.3f} > {bound:.3f}"


def test_residuals_are_the_pelvis_forces(result):
    assert result.residual_coordinates == (
        "pelvis_tilt", "pelvis_list", "pelvis_rotation", "pelvis_tx", "pelvis_ty", "pelvis_tz",
    )  # fmt: skip
    i = result.coordinates.index("pelvis_ty")
    assert np.array_equal(result.residuals[:, 4], result.forces[:, i])


def test_without_ground_reactions_the_pelvis_carries_the_weight(model):
    """No external loads: the vertical residual is the body's weight plus its vertical
    momentum change (a physical invariant, not OpenSim): its mean over the stride is the
    weight within the momentum change over the window divided by its duration."""
    from pedspine.motion.inverse_dynamics import inverse_dynamics_of_motion

    res = inverse_dynamics_of_motion(
        model, read_storage(REFERENCE_IK), time_range_s=(0.4, 1.6), lowpass_cutoff_hz=6.0
    )
    weight = model.total_mass_kg() * 9.80665
    mean_ty = float(np.mean(res.forces[:, res.coordinates.index("pelvis_ty")]))
    assert abs(mean_ty - weight) < 0.05 * weight, f"mean vertical residual {mean_ty} vs {weight}"


def test_writes_sto_that_reads_back_and_csv(result, tmp_path):
    path = result.write_sto(tmp_path / "inverse_dynamics.sto")
    back = read_storage(path)
    assert back.labels == result.labels and back.name == "Inverse Dynamics Generalized Forces"
    assert np.allclose(back.values, result.forces, atol=1e-8, rtol=0)
    csv_path = result.write_csv(tmp_path / "id.csv", trial="walk1")
    lines = csv_path.read_text().splitlines()
    assert lines[0] == "trial,time_s,quantity,name,value,unit"
    assert len(lines) == 1 + result.forces.size
    assert sorted(p.name for p in tmp_path.iterdir()) == ["id.csv", "inverse_dynamics.sto"]


def test_grf_columns_must_match_external_loads(model, tmp_path):
    from pedspine.exceptions import MotionFileError
    from pedspine.motion.external_loads import read_external_loads
    from pedspine.motion.inverse_dynamics import inverse_dynamics_of_motion

    grf = read_storage(GRF_XML.parent / "subject01_walk1_grf.mot")
    text = (GRF_XML.parent / "subject01_walk1_grf.mot").read_text()
    bad = tmp_path / "subject01_walk1_grf.mot"
    bad.write_text(text.replace("1_ground_torque_z", "1_ground_moment_z"))
    (tmp_path / GRF_XML.name).write_text(GRF_XML.read_text())
    loads = read_external_loads(tmp_path / GRF_XML.name)
    with pytest.raises(MotionFileError) as err:
        inverse_dynamics_of_motion(
            model, read_storage(REFERENCE_IK), external_loads=loads, time_range_s=(0.4, 1.6)
        )
    msg = str(err.value)
    assert str(bad) in msg and "'1_ground_torque_'" in msg and "exactly 3 columns" in msg, msg
    assert "\n" not in msg
    assert grf.labels  # the original file is untouched


def test_time_range_outside_the_data(model):
    from pedspine.exceptions import MotionFileError
    from pedspine.motion.inverse_dynamics import inverse_dynamics_of_motion

    with pytest.raises(MotionFileError, match=r"time range 3-4 s: expected a range within"):
        inverse_dynamics_of_motion(model, read_storage(REFERENCE_IK), time_range_s=(3.0, 4.0))
