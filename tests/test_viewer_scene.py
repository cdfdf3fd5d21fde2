"""The viewer's scene description, without a browser: names, counts, placements, colours.

Expected values come from the model itself (sidecar names, Model.body_placements, marker
positions, pedspine.muscles.paths) or from the documented drawing rules, never from the scene
code under test.
"""

from __future__ import annotations

import dataclasses
import re

import numpy as np
import pinocchio as pin
import pytest

from pedspine import HeldMass, Model, PointActuator, StaticOptimization
from pedspine.muscles.paths import path_points_in_ground
from pedspine.viewer import build_scene

SPINE = re.compile(r"^(sacrum|lumbar\d+|thoracic\d+)$")
VERTEBRA = re.compile(r"^(lumbar\d+|thoracic\d+)$")
RIB = re.compile(r"^rib\d+_[RL]$")


@pytest.fixture(scope="module")
def male():
    return Model.shipped("adult_male")


@pytest.fixture(scope="module")
def standing(male):
    """A real solution: relaxed standing with 5 kg on the back (docs/statics.md)."""
    floor = [
        PointActuator(f"{where}_{side}", f"calcn_{side}", point)
        for side in "rl"
        for where, point in (("heel", (0.0, -0.02, 0.0)), ("toe", (0.18, -0.02, 0.0)))
    ]
    q = male.pose(L3_L4_FE=-5)
    result = StaticOptimization(male, point_actuators=floor).solve(
        q, [HeldMass("thoracic6", (-0.15, 0.0, 0.0), 5.0)]
    )
    assert result.solved
    return q, result


def axis_end(obj, sign):
    """An end of a cylinder/capsule's axis (ground, m)."""
    return obj.transform[:3, 3] + sign * obj.transform[:3, 1] * obj.size[0] / 2


def test_one_object_per_vertebra_disc_and_muscle(male):
    scene = build_scene(male, male.pose())
    vertebrae = {b for b in male.bodies if VERTEBRA.match(b)}
    assert len(vertebrae) == 17  # T1-T12, L1-L5
    assert {o.name for o in scene.under("spine/vertebrae")} == {
        f"spine/vertebrae/{b}" for b in vertebrae
    }
    levels = {j.name for j in male.sidecar.joints if SPINE.match(j.parent) and SPINE.match(j.child)}
    levels = {n for n in levels if n.endswith("IVDjnt")}
    assert len(levels) == 17
    assert {o.name for o in scene.under("spine/discs")} == {f"spine/discs/{n}" for n in levels}
    muscles = scene.under("muscles")
    assert [o.name for o in muscles] == [f"muscles/{m.name}" for m in male.sidecar.muscles]
    assert all(o.kind == "polyline" for o in muscles)
    ribs = {o.name.split("/")[2] for o in scene.under("skeleton/ribs")}
    assert ribs == {b for b in male.bodies if RIB.match(b)} and len(ribs) == 24
    for name in ("skeleton/head/skull", "skeleton/sternum", "skeleton/bones/femur_r"):
        scene.object(name)
    assert not scene.under("supports") and not scene.under("loads")


def test_muscle_polylines_follow_the_path_points(male):
    q = male.pose(hip_flexion_r=40, knee_angle_r=-50, L3_L4_FE=-15)
    scene = build_scene(male, q)
    data = male.pin_model.createData()
    pin.framesForwardKinematics(male.pin_model, data, q)
    values = male.coordinate_values(q)
    straight = [m for m in male.sidecar.muscles if not m.wraps]
    assert len(straight) == len(male.sidecar.muscles) - 24
    for m in straight:  # the 24 wrapping muscles are drawn wrapped: tests/test_viewer_wraps.py
        expected = path_points_in_ground(male, data, m, values)
        obj = scene.object(f"muscles/{m.name}")
        np.testing.assert_allclose(obj.points_m, expected, atol=1e-12)
        np.testing.assert_allclose(obj.transform, np.eye(4))


@pytest.mark.parametrize("pose", [{}, {"hip_flexion_r": 60, "L2_L3_FE": -20, "elbow_flex_r": 90}])
def test_placements_follow_forward_kinematics(male, pose):
    q = male.pose(**pose)
    scene = build_scene(male, q)
    placements = male.body_placements(q)
    origin = {b: t[:3, 3] for b, t in placements.items()}
    for o in scene.objects:  # rigid transforms
        r = o.transform[:3, :3]
        np.testing.assert_allclose(r.T @ r, np.eye(3), atol=1e-12)
        assert np.linalg.det(r) == pytest.approx(1.0)
    # a vertebra spans its own origin to its superior neighbour's, on its axis
    above = {j.parent: j.child for j in male.sidecar.joints if j.name.endswith("IVDjnt")}
    above["thoracic1"] = "head_neck"
    for b in (b for b in male.bodies if VERTEBRA.match(b)):
        v = scene.object(f"spine/vertebrae/{b}")
        a, c = origin[b], origin[above[b]]
        np.testing.assert_allclose(v.transform[:3, 3], (a + c) / 2, atol=1e-12)
        np.testing.assert_allclose(abs(v.transform[:3, 1] @ (c - a)), np.linalg.norm(c - a))
    # a disc sits at the superior vertebra's origin (the joint centre)
    for j in (j for j in male.sidecar.joints if j.name.endswith("IVDjnt")):
        d = scene.object(f"spine/discs/{j.name}")
        np.testing.assert_allclose(d.transform[:3, 3], origin[j.child], atol=1e-12)
    # limbs run between joint centres
    for bone, a, b in (
        ("femur_r", "femur_r", "tibia_r"),
        ("tibia_r", "tibia_r", "talus_r"),
        ("humerus_r", "humerus_r", "ulna_r"),
        ("radius_r", "radius_r", "hand_r"),
    ):
        o = scene.object(f"skeleton/bones/{bone}")
        ends = sorted(
            [axis_end(o, -1), axis_end(o, 1)], key=lambda p: np.linalg.norm(p - origin[a])
        )
        np.testing.assert_allclose(ends[0], origin[a], atol=1e-12)
        np.testing.assert_allclose(ends[1], origin[b], atol=1e-12)
    # each rib starts at its costovertebral joint
    for rib in (b for b in male.bodies if RIB.match(b)):
        first = scene.object(f"skeleton/ribs/{rib}/0")
        np.testing.assert_allclose(axis_end(first, -1), origin[rib], atol=1e-12)
    # the skull touches the vertex marker
    skull = scene.object("skeleton/head/skull")
    vertex = male.marker_positions(q)["vertex"]
    assert np.linalg.norm(vertex - skull.transform[:3, 3]) == pytest.approx(skull.size[0])


def test_activation_colours(male, standing):
    q, result = standing
    n = len(result.activations)
    low = build_scene(male, q, dataclasses.replace(result, activations=np.full(n, 0.1)))
    high = build_scene(male, q, dataclasses.replace(result, activations=np.full(n, 0.9)))
    for name in ("muscles/rect_abd_r", "muscles/glut_max1_l"):
        a, b = np.array(low.object(name).color), np.array(high.object(name).color)
        assert np.abs(a - b).max() > 0.3
        assert b[0] > a[0] and b[2] < a[2]  # redder, less blue when more active
        assert low.object(name).value == pytest.approx(0.1)
    # the real solution: the most and the least active muscle differ in colour
    scene = build_scene(male, q, result)
    hi, lo = np.argmax(result.activations), np.argmin(result.activations)
    assert result.activations[hi] - result.activations[lo] > 0.1
    c_hi = scene.object(f"muscles/{result.muscle_names[hi]}").color
    c_lo = scene.object(f"muscles/{result.muscle_names[lo]}").color
    assert np.abs(np.subtract(c_hi, c_lo)).max() > 0.05
    # without a solution every muscle has the same colour
    plain = build_scene(male, q)
    assert len({o.color for o in plain.under("muscles")}) == 1


def test_arrows_and_disc_compression(male, standing):
    q, result = standing
    scene = build_scene(male, q, result)
    placements = male.body_placements(q)
    bw = result.body_weight_N
    supports = scene.under("supports")
    assert [o.name for o in supports] == [f"supports/{a.name}" for a in result.point_actuators]
    for o, act, f in zip(
        supports, result.point_actuators, result.point_actuator_forces_N, strict=True
    ):
        t = placements[act.body]
        point = t[:3, :3] @ np.array(act.point_m) + t[:3, 3]
        head = o.transform[:3, 3] + o.transform[:3, 1] * o.size[0]
        np.testing.assert_allclose(head, point, atol=1e-12)  # the head touches the point
        np.testing.assert_allclose(o.transform[:3, 1], f / np.linalg.norm(f), atol=1e-12)
        assert o.size[0] == pytest.approx(np.linalg.norm(f) / bw)  # 1 m per body weight
    (load,) = scene.under("loads")
    weight = 5.0 * np.linalg.norm(male.sidecar.gravity_m_per_s2)
    assert load.size[0] == pytest.approx(weight / bw)
    np.testing.assert_allclose(load.transform[:3, 1], [0.0, -1.0, 0.0], atol=1e-12)
    discs = {o.name.split("/")[-1]: o for o in scene.under("spine/discs")}
    rows = result.spinal_loads.levels
    for row in rows:
        assert discs[row.level].value == pytest.approx(row.compression_N)
    most = max(rows, key=lambda r: r.compression_N)
    least = min(rows, key=lambda r: r.compression_N)
    assert most.compression_N - least.compression_N > 0.3 * bw
    assert discs[most.level].color != discs[least.level].color
    titles = [item.title for item in scene.legend]
    assert "muscle activation" in titles and any("disc" in t for t in titles)


def test_other_models():
    gait = Model.shipped("gait2354_simbody")
    scene = build_scene(gait, gait.pose())
    assert not scene.under("spine") and not scene.under("skeleton/ribs")
    assert len(scene.under("muscles")) == len(gait.sidecar.muscles) == 54
    scene.object("skeleton/bones/torso")  # a lumped torso to twice its centre of mass
    lumbar = Model.shipped("Christophy2012_lumbar_skeleton")
    scene = build_scene(lumbar, lumbar.pose())
    assert len(scene.under("spine/vertebrae")) == 5 and len(scene.under("spine/discs")) == 5
    assert not scene.under("muscles")


def test_bad_configuration_is_refused(male):
    from pedspine import InvalidValueError

    with pytest.raises(InvalidValueError, match="shape"):
        build_scene(male, np.zeros(3))
