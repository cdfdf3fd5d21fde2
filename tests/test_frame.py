"""The frame state against direct, per-point computations on Pinocchio (reference_statics):
placements, point Jacobians, moment arms, generalised forces and spinal loads, on the cyclist,
adult_male and Gait2354 models at seeded poses."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from reference_statics import generalized_forces_of_points, muscle_point_forces, spinal_wrenches

from pedspine import Frame, HeldMass, Model, MuscleGeometry, PointForce, intervertebral_loads
from pedspine.statics.inverse_dynamics import generalized_forces
from pedspine.statics.spinal_loads import intervertebral_joints

MODELS = ("cyclistFullBodyMuscle", "adult_male", "gait2354_simbody")
SEEDS = (0, 1)
REL_TOL = 1e-12  # relative to the largest magnitude of the quantity compared
# moment arms: the frame sums p x c about the ground origin, the reference about each body's
# origin; rounding grows with the distance (points stand up to ~2 m from the origin)
ARM_TOL_M = 5e-12


@pytest.fixture(scope="module", params=MODELS)
def model(request):
    return Model.shipped(request.param)


def seeded_pose(model, seed):
    """A random pose within the coordinates' ranges (middle half of each range)."""
    rng = np.random.default_rng(seed)
    values = {}
    for name in model.independent_coordinates:
        lo, hi = model.coordinates[name].range_si
        mid, half = (lo + hi) / 2, (hi - lo) / 4
        values[name] = mid + half * rng.uniform(-1, 1)
    return model.configuration(values)


def close(a, b, what, rel_tol=REL_TOL):
    scale = max(1.0, float(np.max(np.abs(b))))
    err = float(np.max(np.abs(np.asarray(a) - np.asarray(b)))) if np.size(b) else 0.0
    assert err <= rel_tol * scale, f"{what}: max difference {err:.3g} (scale {scale:.3g})"


@pytest.mark.parametrize("seed", SEEDS)
def test_placements_and_point_jacobians(model, seed):
    q = seeded_pose(model, seed)
    frame = Frame(model, q)
    pm = model.pin_model
    data = pm.createData()
    pin.computeJointJacobians(pm, data, q)
    pin.updateFramePlacements(pm, data)
    point = np.array([0.03, -0.02, 0.05])
    for body in model.bodies:
        f = model.body_frame_id(body)
        where = f"{model.name} seed {seed} body {body}"
        close(frame.transform_body_to_ground(body), data.oMf[f].homogeneous, where)
        jac = pin.getFrameJacobian(pm, data, f, pin.LOCAL_WORLD_ALIGNED)
        r = data.oMf[f].rotation @ point
        ref = model.columns_from_pin(jac[:3] - np.cross(r[:, None], jac[3:], axis=0))
        close(frame.point_jacobian(body, point), ref, f"{where}: point Jacobian")


def test_joint_placements_of_the_joints_asked_for(model):
    """A frame asked for some joints has Pinocchio's oMi on those rows and NaN on the others
    (a consumer reading a joint it did not ask for fails loudly)."""
    q = seeded_pose(model, 0)
    pm = model.pin_model
    data = pm.createData()
    pin.forwardKinematics(pm, data, q)
    joints = [0, 1, pm.njoints - 1]
    frame = Frame(model, q, joints=joints)
    for j in range(pm.njoints):
        if j in joints:
            close(frame.joint_placements[j], data.oMi[j].homogeneous, f"{model.name} joint {j}")
        else:
            assert np.isnan(frame.joint_placements[j]).all(), j


@pytest.mark.parametrize("seed", SEEDS[:1])
def test_moment_arms_are_the_generalised_forces_of_unit_tensions(model, seed):
    """r = -dL/dq = sum_k J_k^T f_k for a tension of 1 N (muscles without moving points: those
    are checked by finite differences in test_muscle_geometry)."""
    q = seeded_pose(model, seed)
    arms = MuscleGeometry(model).at(Frame(model, q)).moment_arms.toarray()
    checked = 0
    for i, m in enumerate(model.sidecar.muscles):
        if any(p.kind == "moving" for p in m.path) or i % 7:
            continue  # every seventh muscle keeps the test quick
        unit = np.zeros(len(model.sidecar.muscles))
        unit[i] = 1.0
        points = [p for p in muscle_point_forces(model, q, unit) if np.any(p[2])]
        ref = generalized_forces_of_points(model, q, points)
        close(arms[i], ref, f"{model.name} seed {seed} muscle {m.name}", ARM_TOL_M)
        checked += 1
    assert checked >= 5, f"{model.name}: only {checked} muscles compared"


@pytest.mark.parametrize("seed", SEEDS)
def test_generalised_forces_equal_pinocchio_rnea(model, seed):
    q = seeded_pose(model, seed)
    rng = np.random.default_rng(seed + 10)
    n = model.n_coordinates
    speed, acc = rng.normal(size=n), rng.normal(size=n)
    body = model.bodies[-1]
    loads = [HeldMass(body, (0.01, 0.02, 0.0), 3.0), PointForce(body, (0, 0.1, 0), (5, -2, 1))]
    frame = Frame(model, q, velocity=speed, acceleration=acc)
    ours = generalized_forces(frame, loads).forces
    pm = model.pin_model
    data = pm.createData()
    ref = pin.rnea(pm, data, q, model.rates_to_pin(speed), model.rates_to_pin(acc))
    ref = model.forces_from_pin(ref)
    pin.framesForwardKinematics(pm, data, q)
    g = pm.gravity.linear
    placement = data.oMf[model.body_frame_id(body)]
    point_forces = [
        (body, placement.act(np.array([0.01, 0.02, 0.0])), 3.0 * g),
        (body, placement.act(np.array([0.0, 0.1, 0.0])), np.array([5.0, -2.0, 1.0])),
    ]
    ref = ref - generalized_forces_of_points(model, q, point_forces)
    close(ours, ref, f"{model.name} seed {seed}: generalised forces")


@pytest.mark.parametrize("seed", SEEDS)
def test_spinal_loads_equal_rnea_with_every_muscle_point_as_an_external_force(model, seed):
    levels = intervertebral_joints(model)
    if not levels:
        pytest.skip(reason=f"{model.name} has no intervertebral joints")
    q = seeded_pose(model, seed)
    rng = np.random.default_rng(seed + 20)
    tensions = rng.uniform(0, 300, size=len(model.sidecar.muscles))
    ours = intervertebral_loads(model, q, tensions)
    got = np.array(
        [
            [
                r.shear_ap_N,
                r.compression_N,
                r.shear_ml_N,
                r.moment_x_Nm,
                r.moment_y_Nm,
                r.moment_z_Nm,
            ]
            for r in ours.levels
        ]
    )
    ref = spinal_wrenches(model, q, muscle_point_forces(model, q, tensions), levels)
    close(got, ref, f"{model.name} seed {seed}: spinal loads")
    assert [r.level for r in ours.levels] == [j.name for j in levels]


def test_wrong_configuration_size_names_the_expected_size():
    from pedspine import InvalidValueError

    model = Model.shipped("gait2354_simbody")
    with pytest.raises(InvalidValueError, match=r"shape \(23,\)"):
        Frame(model, np.zeros(5))
    with pytest.raises(InvalidValueError, match=r"shape \(23,\)"):
        MuscleGeometry(model).at(np.zeros(24))
