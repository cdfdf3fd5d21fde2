"""Intervertebral loads: a hand-computed two-body example and free-body equilibrium above every
level of the full-body model (its wrapping muscles pulling at their tangent points too)."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np
import pytest
from two_vertebrae_osim import COM_M, GRAVITY, MASS_KG, MUSCLE_X_M, two_vertebrae_osim_text

from pedspine import spatial
from pedspine.frame import Frame
from pedspine.model import Model
from pedspine.muscles.paths import path_points_in_ground
from pedspine.muscles.wrapping import point_forces_per_tension
from pedspine.muscles.wrapping.muscle import muscle_wrapped_path
from pedspine.statics.loads import HeldMass, PointForce, PureMoment
from pedspine.statics.spinal_loads import intervertebral_joints, intervertebral_loads

FORCE_TOL_N = 1e-8
MOMENT_TOL_NM = 1e-8


@pytest.fixture(scope="module")
def two_vertebrae(tmp_path_factory):
    from pedspine.osim import import_osim

    out = tmp_path_factory.mktemp("two_vertebrae")
    (out / "tv.osim").write_text(two_vertebrae_osim_text())
    return Model.load(import_osim(out / "tv.osim", out).sidecar_path)


@pytest.mark.parametrize("flexion_rad", [0.0, 0.3, -0.2])
@pytest.mark.parametrize("tension_N", [0.0, 10.0, 250.0])
def test_two_vertebrae_by_hand(two_vertebrae, flexion_rad, tension_N):
    """Superior vertebra: weight m g at its CoM, muscle pulling from the insertion towards the
    origin; the disc carries the rest. Written out here in the disc frame (= sacrum frame)."""
    c, s = np.cos(flexion_rad), np.sin(flexion_rad)
    rot = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    com = rot @ np.array(COM_M)
    insertion = rot @ np.array([MUSCLE_X_M, 0.05, 0.0])
    origin = np.array([MUSCLE_X_M, -0.05, 0.0])
    pull = tension_N * (origin - insertion) / np.linalg.norm(origin - insertion)
    weight = np.array([0.0, -MASS_KG * GRAVITY, 0.0])
    force = -(weight + pull)  # what the disc applies to the superior vertebra
    moment = -(np.cross(com, weight) + np.cross(insertion, pull))
    q = two_vertebrae.configuration({"L1_S1_FE": flexion_rad})
    row = intervertebral_loads(two_vertebrae, q, np.array([tension_N])).level("L1_S1_IVDjnt")
    got_f = np.array([row.shear_ap_N, row.compression_N, row.shear_ml_N])
    got_m = np.array([row.moment_x_Nm, row.moment_y_Nm, row.moment_z_Nm])
    where = f"two vertebrae, flexion {flexion_rad} rad, tension {tension_N} N"
    assert np.allclose(got_f, force, atol=FORCE_TOL_N), f"{where}: force {got_f} vs {force}"
    assert np.allclose(got_m, moment, atol=MOMENT_TOL_NM), f"{where}: moment {got_m} vs {moment}"


def _urdf_inertials(urdf_path):
    """(mass, CoM in link frame) of every link with an inertial, read from the URDF XML."""
    out = {}
    for link in ET.parse(urdf_path).getroot().iter("link"):
        inertial = link.find("inertial")
        if inertial is not None:
            out[link.get("name")] = (
                float(inertial.find("mass").get("value")),
                np.array([float(v) for v in inertial.find("origin").get("xyz").split()]),
            )
    return out


def _above(model, joint):
    """Bodies above an OpenSim joint, from the sidecar's joint topology."""
    children = {}
    for j in model.sidecar.joints:
        children.setdefault(j.parent, []).append(j.child)
    out, stack = [], [joint.child]
    while stack:
        b = stack.pop()
        out.append(b)
        stack.extend(children.get(b, []))
    return set(out)


def test_free_body_above_every_level_is_in_equilibrium():
    """Cyclist model, a flexed and twisted pose, arbitrary muscle tensions and external loads:
    for every intervertebral joint, the reported disc wrench balances gravity, the muscle forces
    and the loads acting on the bodies above it (forces and moments about the joint centre)."""
    model = Model.shipped("cyclistFullBodyMuscle")
    q = model.pose(L3_L4_FE=-10, T8_T9_AR=5, L1_L2_LB=4, hip_flexion_r=30, shoulder_elv_r=40)
    rng = np.random.default_rng(8)
    tensions = rng.uniform(0, 300, len(model.sidecar.muscles))
    loads = [
        PointForce("thoracic5", (-0.08, 0.0, 0.0), (60.0, -20.0, 5.0)),
        PureMoment("head_neck", (1.0, -2.0, 3.0), frame="body"),
        HeldMass("hand_r", (0.0, -0.05, 0.0), 8.0),
    ]
    result = intervertebral_loads(model, q, tensions, loads)
    placements = model.body_placements(q)
    values = model.coordinate_values(q)
    inertials = _urdf_inertials(model.urdf_path)
    g = model.sidecar.gravity_m_per_s2
    import pinocchio as pin

    data = model.pin_model.createData()
    pin.framesForwardKinematics(model.pin_model, data, q)
    joints = {j.name: j for j in intervertebral_joints(model)}
    assert len(joints) >= 17, sorted(joints)
    frame_state = Frame(model, q)
    wrapping_crossed = 0  # (level, wrapping muscle) pairs where the muscle crosses the level
    for row in result.levels:
        joint = joints[row.level]
        above = _above(model, joint)
        pm = model.pin_model
        first = pm.getJointId(joint.urdf_joints[0])
        frame = data.oMi[pm.parents[first]] * pm.jointPlacements[first]
        centre, axes = frame.translation, frame.rotation
        forces, moments = [], []
        for body in above:  # gravity
            mass, com = inertials.get(body, (0.0, np.zeros(3)))
            p = spatial.transform(placements[body][:3, :3], placements[body][:3, 3]) @ np.r_[com, 1]
            forces.append(mass * g)
            moments.append(np.cross(p[:3] - centre, mass * g))
        for load in loads:  # external loads
            if load.body not in above:
                continue
            t = placements[load.body]
            if isinstance(load, PointForce):
                p = t[:3, :3] @ np.array(load.point_m) + t[:3, 3]
                forces.append(np.array(load.force_N))
                moments.append(np.cross(p - centre, np.array(load.force_N)))
            elif isinstance(load, HeldMass):
                p = t[:3, :3] @ np.array(load.point_m) + t[:3, 3]
                forces.append(load.mass_kg * g)
                moments.append(np.cross(p - centre, load.mass_kg * g))
            else:
                moments.append(t[:3, :3] @ np.array(load.moment_Nm))
        for i, m in enumerate(model.sidecar.muscles):  # muscles, point by point
            if m.wraps:  # where the wrapping code puts its forces (tangent points included)
                path = muscle_wrapped_path(frame_state, m)
                pulls = tensions[i] * point_forces_per_tension(path)
                for body, x, f in zip(path.bodies, path.points_m, pulls, strict=True):
                    if body in above:
                        forces.append(f)
                        moments.append(np.cross(x - centre, f))
                wrapping_crossed += any(b in above for b in path.bodies) and not all(
                    b in above for b in path.bodies
                )
                continue
            active = [
                p
                for p in m.path
                if p.kind != "conditional"
                or p.active_range_si[0] <= values[p.coordinate] <= p.active_range_si[1]
            ]
            pts = path_points_in_ground(model, data, m, values)
            for k, (p, x) in enumerate(zip(active, pts, strict=True)):
                if p.link not in above:
                    continue
                f = np.zeros(3)
                if k > 0:
                    f += tensions[i] * (pts[k - 1] - x) / np.linalg.norm(pts[k - 1] - x)
                if k + 1 < len(pts):
                    f += tensions[i] * (pts[k + 1] - x) / np.linalg.norm(pts[k + 1] - x)
                forces.append(f)
                moments.append(np.cross(x - centre, f))
        disc_force = axes @ np.array([row.shear_ap_N, row.compression_N, row.shear_ml_N])
        disc_moment = axes @ np.array([row.moment_x_Nm, row.moment_y_Nm, row.moment_z_Nm])
        total_f = disc_force + np.sum(forces, axis=0)
        total_m = disc_moment + np.sum(moments, axis=0)
        scale = 1 + np.abs(disc_force).max()
        assert np.abs(total_f).max() < 1e-9 * scale, f"{row.level}: net force {total_f} N"
        assert np.abs(total_m).max() < 1e-9 * scale, f"{row.level}: net moment {total_m} N·m"
    assert wrapping_crossed > 0, "no wrapping muscle crosses a level: wrapping is untested"


def test_levels_of_the_cyclist_model():
    model = Model.shipped("cyclistFullBodyMuscle")
    names = [j.name for j in intervertebral_joints(model)]
    assert names[0] == "L5_S1_IVDjnt" and "T1_T2_IVDjnt" in names
    assert len(names) == 17  # L5/S1 ... T1/T2


def test_relaxed_standing_end_to_end():
    """Static optimisation then spinal loads on the cyclist model standing relaxed: every level
    compressed, L3/L4 between 0.4 and 1.5 body weights (the bar the base-model issue sets), and
    the residual forces are the reserves static optimisation reported."""
    from pedspine.statics.static_optimization import PointActuator, StaticOptimization

    model = Model.shipped("cyclistFullBodyMuscle")
    floor = [
        PointActuator("floor_r", "calcn_r", (0.05, -0.02, 0.0)),
        PointActuator("floor_l", "calcn_l", (0.05, -0.02, 0.0)),
    ]
    so = StaticOptimization(model, point_actuators=floor)
    q = model.pose()
    result = so.solve(q)
    # the cyclist's unlocked ribs keep ~1.2 N·m reserves against intercostal moments (flagged)
    assert result.check(reserve_share=None) == [], result.check()
    loads = intervertebral_loads(model, q, result.muscle_forces_N, geometry=so.geometry)
    table = loads.to_dataframe()
    assert list(table.columns) == [
        "level",
        "label",
        "inferior",
        "superior",
        "endplate",
        "compression_N",
        "shear_ap_N",
        "shear_ml_N",
        "moment_x_Nm",
        "moment_y_Nm",
        "moment_z_Nm",
    ]
    assert (table["compression_N"] > 0).all(), table[["level", "compression_N"]]
    body_weight = model.total_mass_kg() * 9.80665
    l3l4 = loads.level("L3_L4_IVDjnt").compression_N / body_weight
    assert 0.4 < l3l4 < 1.5, f"cyclist standing: L3/L4 compression {l3l4:.2f} BW"
    # what is left after muscles, gravity and no external load is carried by the floor
    # actuators and the reserves; on the spine it is the reserves alone
    spine = [c for c in model.independent_coordinates if c.endswith(("_FE", "_LB", "_AR"))]
    for c in spine:
        k = model.independent_coordinates.index(c)
        assert loads.residual_forces[k] == pytest.approx(result.reserve(c), abs=1e-6), c
