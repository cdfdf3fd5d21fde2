"""Wrap surfaces and path wraps in pedspine's .osim writer, against OpenSim 4.6.

A model with wraps (the small single-wrap models of wrap_cases.py, and the cyclist model) is read
by pedspine and written back (``approximation=None``: joint functions as read); OpenSim loads the
source and the written file. At seeded poses (every unlocked coordinate uniform in its range, the
same values in both) every wrapping muscle's length and its moment arm about every coordinate of
the joints between its bodies agree within 1e-9 m; every wrap object's properties as OpenSim holds
them (placement in its body, dimensions, quadrant, active) and every PathWrapSet (order, object,
method, range) are the same.
"""

from __future__ import annotations

import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pytest
from conftest import requires_opensim, source_model

from pedspine.osim import read_osim
from pedspine.osim.writer import write_osim

LENGTH_TOL_M = 1e-9
ARM_TOL_M = 1e-9
#: placements and dimensions: written to 12 significant digits (pedspine.number_text)
PROPERTY_TOL = 1e-11
SEED = 23
N_POSES = 20
#: poses of the written cyclist's check (a writer's error shows at any pose; 20 took 19 s)
WRITTEN_CYCLIST_POSES = 8
CASES = ("cylinder", "sphere", "ellipsoid", "torus", "special")
#: OpenSim 4.6's spellings of a quadrant (WrapObject::extendFinalizeFromProperties); others: all
QUADRANT_MEANING = {
    **{q: "-x" for q in ("-x", "-X")},
    **{q: "+x" for q in ("x", "+x", "X", "+X")},
    **{q: "-y" for q in ("-y", "-Y")},
    **{q: "+y" for q in ("y", "+y", "Y", "+Y")},
    **{q: "-z" for q in ("-z", "-Z")},
    **{q: "+z" for q in ("z", "+z", "Z", "+Z")},
}

pytestmark = [requires_opensim, pytest.mark.opensim]


def _case_source(name: str) -> Path:
    from wrap_cases import load_case

    return load_case(name).osim_path


def _written(source: Path) -> Path:
    path = Path(tempfile.mkdtemp(prefix="pedspine-wrap-export-")) / source.name
    path.write_text(write_osim(read_osim(source), approximation=None), encoding="utf-8")
    return path


def _opensim(path: Path):
    from pedspine.osim.peer import OpenSimPeer

    return OpenSimPeer(path)


def _crossed_coordinates(model) -> dict[str, list[str]]:
    """muscle -> coordinates of the joints on the tree paths between its path points' and wrap
    objects' bodies (read from the source with pedspine's reader: the topology only)."""
    parent = {j.child_body: (j.parent_body, j) for j in model.joints}
    wrap_body = {w.name: w.body for w in model.wrap_objects}

    def chain(body: str) -> list:
        out = []
        while body in parent:
            body, joint = parent[body]
            out.append(joint)
        return out

    crossed = {}
    for m in model.muscles:
        bodies = {p.body for p in m.path} | {wrap_body[w.wrap_object] for w in m.path_wraps}
        chains = [chain(b) for b in bodies]
        common = set.intersection(*(set(id(j) for j in c) for c in chains))
        joints = {id(j): j for c in chains for j in c if id(j) not in common}
        crossed[m.name] = sorted({c for j in joints.values() for c in j.coordinates})
    return crossed


def _poses(peer, n: int) -> list[dict[str, float]]:
    rng = np.random.default_rng(SEED)
    free = {k: c for k, c in peer.coordinates.items() if not c.getLocked(peer.state)}
    return [
        {k: float(rng.uniform(c.getRangeMin(), c.getRangeMax())) for k, c in free.items()}
        for _ in range(n)
    ]


def _geometry_differences(source: Path, n_poses: int) -> Comparison:
    """The source and its written copy in OpenSim."""
    peers = _opensim(source), _opensim(_written(source))
    return geometry_differences(read_osim(source), *peers, n_poses, source.name)


@dataclass
class Comparison:
    """Two OpenSim models' wrapping muscles compared at seeded poses."""

    failures: list[str] = field(default_factory=list)
    compared: int = 0  # muscle-poses
    wrapped: int = 0  # muscle-poses where some wrap wrapped
    worst_length_m: float = 0.0
    worst_arm_m: float = 0.0


def geometry_differences(model, a, b, n_poses: int, label: str) -> Comparison:
    """The wrapping muscles' lengths and moment arms in two OpenSim peers of ``model``
    (pedspine's reading: which muscles wrap, which coordinates they cross)."""
    crossed = _crossed_coordinates(model)
    wrapping = [m.name for m in model.muscles if m.path_wraps]
    ma, mb = a.model.getMuscles(), b.model.getMuscles()
    out = Comparison()
    for k, pose in enumerate(_poses(a, n_poses)):
        a.set_pose(pose)
        b.set_pose(pose)
        for name in wrapping:
            pa, pb = ma.get(name), mb.get(name)
            la, lb = pa.getLength(a.state), pb.getLength(b.state)
            out.compared += 1
            out.wrapped += _wraps_at(pa, a.state)
            out.worst_length_m = max(out.worst_length_m, abs(la - lb))
            if abs(la - lb) > LENGTH_TOL_M:
                out.failures.append(f"{label} pose {k} {name}: length {la!r} vs {lb!r} m")
            for c in crossed[name]:
                ra = pa.computeMomentArm(a.state, a.coordinates[c])
                rb = pb.computeMomentArm(b.state, b.coordinates[c])
                out.worst_arm_m = max(out.worst_arm_m, abs(ra - rb))
                if abs(ra - rb) > ARM_TOL_M:
                    out.failures.append(f"{label} pose {k} {name} {c}: arm {ra!r} vs {rb!r} m")
    return out


def _wraps_at(muscle, state) -> bool:
    """Whether some wrap of the muscle's path wraps at the state (OpenSim's current path has
    more points than the active path points)."""
    path = muscle.getGeometryPath()
    return path.getCurrentPath(state).getSize() > _active_points(path, state)


def _active_points(path, state) -> int:
    points = path.getPathPointSet()
    return sum(points.get(i).isActive(state) for i in range(points.getSize()))


@pytest.mark.parametrize("case", CASES)
def test_written_wraps_give_opensims_lengths_and_moment_arms(case):
    c = _geometry_differences(_case_source(case), N_POSES)
    assert c.compared >= 20 * N_POSES and c.wrapped > c.compared // 10, (case, c)
    assert not c.failures, f"{len(c.failures)} differences: " + "; ".join(c.failures[:5])


@pytest.mark.slow
def test_written_cyclist_wraps_give_opensims_lengths_and_moment_arms():
    """The cyclist model's 66 wrapping muscles (60 cylinders, 9 ellipsoids), written and read
    back by OpenSim, against the source in OpenSim at :data:`WRITTEN_CYCLIST_POSES` seeded
    poses (the writer's check: measured 1.8e-12 m; the wrapping itself against OpenSim at 20
    poses is tests/test_wrapping_vs_opensim.py)."""
    n_poses = WRITTEN_CYCLIST_POSES
    c = _geometry_differences(source_model("cyclistFullBodyMuscle"), n_poses)
    assert c.compared == 66 * n_poses and c.wrapped > c.compared // 4, (c.compared, c.wrapped)
    assert not c.failures, f"{len(c.failures)} differences: " + "; ".join(c.failures[:5])


def _vec3(v) -> np.ndarray:
    return np.array([v.get(k) for k in range(3)])


def _dimensions(opensim, w) -> dict[str, np.ndarray]:
    """The wrap object's dimensions through its class's getters (a property's toString rounds
    to 6 digits)."""
    kind = w.getConcreteClassName()
    typed = getattr(opensim, kind).safeDownCast(w)
    if kind == "WrapEllipsoid":
        return {"dimensions": _vec3(typed.get_dimensions())}
    tags = {
        "WrapCylinder": ("radius", "length"),
        "WrapSphere": ("radius",),
        "WrapTorus": ("inner_radius", "outer_radius"),
    }[kind]
    return {tag: np.array([getattr(typed, f"get_{tag}")()]) for tag in tags}


def wrap_objects(peer) -> dict[str, dict[str, object]]:
    """name -> properties of every wrap object, as OpenSim holds them, placement in its body."""
    import opensim

    out = {}
    frames = [peer.model.getGround()] + [
        peer.model.getBodySet().get(i) for i in range(peer.model.getBodySet().getSize())
    ]
    offsets = peer.model.getComponentsList()
    for f in offsets:
        frame = opensim.PhysicalOffsetFrame.safeDownCast(f)
        if frame is not None:
            frames.append(frame)
    for frame in frames:
        base = frame.findBaseFrame()
        t_base = frame.findTransformInBaseFrame()
        wset = frame.getWrapObjectSet()
        for i in range(wset.getSize()):
            w = wset.get(i)
            rot = opensim.Rotation()
            rot.setRotationToBodyFixedXYZ(w.get_xyz_body_rotation())
            t = opensim.Transform(rot, w.get_translation())
            placed = t_base.compose(t)
            r, p = placed.R(), placed.p()
            props = {
                "type": w.getConcreteClassName(),
                "body": base.getName(),
                "rotation": np.array([[r.get(a, b) for b in range(3)] for a in range(3)]),
                "translation": np.array([p.get(k) for k in range(3)]),
                "active": w.get_active(),
                "quadrant": QUADRANT_MEANING.get(w.get_quadrant(), "all"),
                **_dimensions(opensim, w),
            }
            out[w.getName()] = props
    return out


def _path_wraps(peer) -> dict[str, list[tuple[str, str, int, int]]]:
    muscles = peer.model.getMuscles()
    out = {}
    for i in range(muscles.getSize()):
        wset = muscles.get(i).getGeometryPath().getWrapSet()
        out[muscles.get(i).getName()] = [
            (
                wset.get(k).getWrapObjectName(),
                wset.get(k).getMethodName(),
                wset.get(k).getStartPoint(),
                wset.get(k).getEndPoint(),
            )
            for k in range(wset.getSize())
        ]
    return out


def _property_differences(source: Path) -> list[str]:
    a, b = _opensim(source), _opensim(_written(source))
    ours, theirs = wrap_objects(a), wrap_objects(b)
    if list(ours) != list(theirs):
        return [f"wrap objects {list(ours)[:5]}... vs {list(theirs)[:5]}..."]
    out = []
    for name, pa in ours.items():
        for key, va in pa.items():
            vb = theirs[name][key]
            same = (
                np.allclose(va, vb, rtol=PROPERTY_TOL, atol=PROPERTY_TOL)
                if isinstance(va, np.ndarray)
                else va == vb
            )
            if not same:
                out.append(f"{source.name} {name}.{key}: {va} vs {vb}")
    wraps_a, wraps_b = _path_wraps(a), _path_wraps(b)
    out += [
        f"{source.name} {m}: path wraps {wraps_a[m]} vs {wraps_b.get(m)}"
        for m in wraps_a
        if wraps_a[m] != wraps_b.get(m)
    ]
    return out


@pytest.mark.parametrize("case", (*CASES, "cyclist"))
def test_written_wrap_objects_and_path_wraps_are_the_sources(case):
    source = source_model("cyclistFullBodyMuscle") if case == "cyclist" else _case_source(case)
    n_objects = len(wrap_objects(_opensim(source)))
    assert n_objects >= (69 if case == "cyclist" else 1), n_objects
    found = _property_differences(source)
    assert not found, f"{len(found)} differences: " + "; ".join(found[:5])


def main() -> None:
    """Print the figures docs/wrapping.md quotes (source vs written copy, in OpenSim)."""
    print("model        muscle-poses  wrapped  worst |dL| (m)  worst |dr| (m)")
    for name in (*CASES, "cyclist"):
        source = source_model("cyclistFullBodyMuscle") if name == "cyclist" else None
        c = _geometry_differences(source or _case_source(name), N_POSES)
        print(
            f"{name:12s} {c.compared:12d} {c.wrapped:8d}  {c.worst_length_m:14.2e}  "
            f"{c.worst_arm_m:14.2e}"
        )


if __name__ == "__main__":
    main()


def _frames_source() -> Path:
    """The special case with the pelvis' wrap objects moved to ground (the pelvis is welded to it
    at the identity) and the thigh's to a rotated, translated offset frame of the thigh."""
    import re

    from wrap_cases import special_case
    from wrap_osim import wrap_model_text

    text = wrap_model_text(*special_case())
    sets = dict(re.findall(r'<Body name="(\w+)">.*?(<WrapObjectSet>.*?</WrapObjectSet>)', text))
    text = text.replace(sets["pelvis"], "").replace(sets["thigh"], "")
    text = text.replace(
        '<Model name="wraps">',
        f'<Model name="wraps"><Ground name="ground">{sets["pelvis"]}</Ground>',
    )
    thigh_objects = sets["thigh"]
    text = text.replace(
        '<Body name="thigh"><mass>2</mass><mass_center>0 -0.1 0</mass_center>'
        "<inertia>0.01 0.01 0.01 0 0 0</inertia>",
        '<Body name="thigh"><mass>2</mass><mass_center>0 -0.1 0</mass_center>'
        '<inertia>0.01 0.01 0.01 0 0 0</inertia><components><PhysicalOffsetFrame name="wf">'
        "<socket_parent>/bodyset/thigh</socket_parent><translation>0.002 -0.003 0.001"
        f"</translation><orientation>0.05 -0.03 0.04</orientation>{thigh_objects}"
        "</PhysicalOffsetFrame></components>",
    )
    assert text.count("<WrapObjectSet>") == 2
    path = Path(tempfile.mkdtemp(prefix="pedspine-wrap-frames-")) / "wrap_frames.osim"
    path.write_text(text, encoding="utf-8")
    return path


def test_wraps_on_ground_and_offset_frames_are_written_in_their_bodies():
    """The writer resolves a wrap object's frame into its body (ground's objects stay on ground);
    OpenSim sees the same surfaces and the same paths (the properties in the body frame)."""
    source = _frames_source()
    text = write_osim(read_osim(source), approximation=None)
    # two sets: ground's and the thigh's (the offset frame's objects, in the thigh's frame)
    assert text.count("<WrapObjectSet") == 2 and '<Ground name="ground">' in text
    assert 'name="wf"' not in text
    c = _geometry_differences(source, N_POSES)
    assert c.compared >= 20 * N_POSES and c.wrapped > c.compared // 10, c
    assert not c.failures, f"{len(c.failures)} differences: " + "; ".join(c.failures[:5])
    found = _property_differences(source)
    assert not found, f"{len(found)} differences: " + "; ".join(found[:5])
