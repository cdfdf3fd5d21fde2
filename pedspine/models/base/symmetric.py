"""A left-right symmetric base model: the right half of a base model and its mirror image.

The adult base models inherit their sources' small asymmetries (the left arm's muscle points
and wrap surfaces lie up to a few cm from the mirror image of the right arm's, the left
shoulder's axes are not the mirror of the right's, paired fascicles' strengths differ by up to
0.08 %), so a left scoliosis does not load the spine exactly as the mirror image of a right
one. :func:`symmetrised` replaces the left half by the mirror image of the right half and
keeps the midline; its report says how far each left element moved.

The mirror is ground's sagittal plane at the model's default pose: OpenSim's axes (x anterior,
y up, z to the right), ``x -> M x`` with ``M = diag(1, 1, -1)``. Every left body's frame
becomes the mirror image of its right twin's (``X_left = M X_right M`` in ground, at every
pose), so a left coordinate means the mirror of its right twin's motion and takes its
default, range and lock; positions fixed in a body map by ``p -> M p`` between twins (and by
``X^-1 M X`` on a midline body whose frame is not itself symmetric, the sternum hanging from
rib 1 right). Midline bodies' mass properties and markers are made symmetric (their mean with
their mirror image); midline joints must already be (they are in the base models).

Twins: bodies, muscles and markers by ``tables/side_names.csv`` (``pedspine.anatomy``), joints
by their child bodies, coordinates by their place in their joints, wrap surfaces by geometry
(the nearest surface of the same kind and size on the twin body), coordinate actuators by
their coordinates.
"""

from __future__ import annotations

import copy
from collections.abc import Mapping
from dataclasses import dataclass, replace

import numpy as np

from ... import functions as fn
from ... import spatial
from ...anatomy import body_side, muscle_taxon, twin_names
from ...exceptions import SymmetryError
from ...osim.reader import Body, Coordinate, Joint, Muscle, OsimModel, PathPoint, TransformAxis
from ...osim.wrap_objects import WrapObject

#: the mirror in ground (and between twin bodies' frames)
MIRROR = np.diag([1.0, 1.0, -1.0])
MIRROR_4 = np.diag([1.0, 1.0, -1.0, 1.0])
#: a half turn about z: maps a standard joint's x and y axes onto their mirror images
HALF_TURN_Z_4 = np.diag([-1.0, -1.0, 1.0, 1.0])
#: a midline joint frame or axis counts as symmetric to this (m, or unit vector components)
MIDLINE_TOL = 1e-12
QUADRANT_MIRROR = {"+z": "-z", "-z": "+z"}


@dataclass(frozen=True)
class Twins:
    """Right name -> left name for each kind of element (:func:`twins`); ``midline_bodies``
    are the bodies of neither side."""

    bodies: dict[str, str]
    joints: dict[str, str]
    coordinates: dict[str, str]
    muscles: dict[str, str]
    wrap_objects: dict[str, str]
    markers: dict[str, str]
    actuators: dict[str, str]
    midline_bodies: tuple[str, ...]


def _fail(model: OsimModel, what: str, value: object) -> SymmetryError:
    return SymmetryError(model.name, what, f"no left-right twin: {value}", "every element paired")


def _body_twins(model: OsimModel) -> tuple[dict[str, str], tuple[str, ...]]:
    sides = {b: body_side(b) for b in model.bodies}
    right = [b for b, s in sides.items() if s == "r"]
    left = [b for b, s in sides.items() if s == "l"]
    out = twin_names("body", right, left)
    unpaired = sorted(set(right) - set(out)) + sorted(set(left) - set(out.values()))
    if unpaired:
        raise _fail(model, "bodies", unpaired)
    return out, tuple(b for b, s in sides.items() if s == "")


def _joint_twins(model: OsimModel, bodies: Mapping[str, str]) -> tuple[dict, dict]:
    by_child = {j.child_body: j for j in model.joints}
    joints, coordinates = {}, {}
    for r, lf in bodies.items():
        jr, jl = by_child[r], by_child[lf]
        motions = [[model.coordinates[c].motion for c in j.coordinates] for j in (jr, jl)]
        if jr.type != jl.type or motions[0] != motions[1]:
            raise _fail(model, f"joint {jr.name!r}", f"{jl.name!r} differs in type or coordinates")
        joints[jr.name] = jl.name
        coordinates.update(zip(jr.coordinates, jl.coordinates, strict=True))
    return joints, coordinates


def _muscle_twins(model: OsimModel) -> dict[str, str]:
    """Right -> left fascicle, sides from ``tables/muscle_taxonomy.csv`` (not from geometry: the
    sources' ``LTpT_T12_l`` runs on the right, a copy of ``LTpT_T12_r``)."""
    sides = {m.name: muscle_taxon(m.name).side for m in model.muscles}
    right = [n for n, s in sides.items() if s == "r"]
    left = [n for n, s in sides.items() if s == "l"]
    out = twin_names("muscle", right, left)
    unpaired = sorted(set(sides) - set(out) - set(out.values()))
    if unpaired or len(set(out.values())) != len(out):
        raise _fail(model, "muscles", unpaired or sorted(out.values()))
    return out


def _origin_m(placements, w: WrapObject) -> np.ndarray:
    """A wrap surface's origin in ground (m, default pose)."""
    return (placements[w.body] @ w.transform_body_to_surface)[:3, 3]


def _wrap_twins(model, bodies: Mapping[str, str], placements) -> dict[str, str]:
    """Right -> left wrap surface: on the twin body, the same kind and size, the nearest to
    the mirror image of the right one's origin."""
    out: dict[str, str] = {}
    for w in model.wrap_objects:
        if w.body not in bodies:
            continue
        image = MIRROR @ _origin_m(placements, w)
        candidates = [
            (float(np.linalg.norm(_origin_m(placements, o) - image)), o.name)
            for o in model.wrap_objects
            if o.body == bodies[w.body] and o.kind == w.kind and o.dimensions_m == w.dimensions_m
        ]
        if not candidates:
            raise _fail(model, f"wrap surface {w.name!r}", "no surface of its kind on the twin")
        out[w.name] = min(candidates)[1]
    unpaired = {o.name for o in model.wrap_objects if o.body not in bodies} - set(out.values())
    if len(set(out.values())) != len(out) or unpaired:
        raise _fail(model, "wrap surfaces", sorted(unpaired) or sorted(out.values()))
    return out


def _marker_twins(model: OsimModel, bodies: Mapping[str, str]) -> dict[str, str]:
    names = [n for n, _, _ in model.markers]
    body_of = {n: b for n, b, _ in model.markers}
    out = twin_names("marker", names, names)
    for r, lf in out.items():
        if bodies.get(body_of[r], body_of[r]) != body_of[lf]:
            raise _fail(model, f"marker {r!r}", f"{lf!r} is on {body_of[lf]!r}")
    return out


def twins(model: OsimModel, placements: Mapping[str, np.ndarray]) -> Twins:
    """Every element's left twin (module docstring); ``placements``: body -> 4x4 placement in
    ground at the default pose.

    Raises:
        SymmetryError: an element without its twin (named)."""
    bodies, midline = _body_twins(model)
    joints, coordinates = _joint_twins(model, bodies)
    actuator_of = {a.coordinate: a.name for a in model.coordinate_actuators}
    actuators = {
        actuator_of[r]: actuator_of[lf]
        for r, lf in coordinates.items()
        if r in actuator_of and lf in actuator_of
    }
    return Twins(
        bodies=bodies,
        joints=joints,
        coordinates=coordinates,
        muscles=_muscle_twins(model),
        wrap_objects=_wrap_twins(model, bodies, placements),
        markers=_marker_twins(model, bodies),
        actuators=actuators,
        midline_bodies=midline,
    )


# --- the mirror of one element ----------------------------------------------------------------


def mirror_maps(pairs: Twins, placements: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Body -> the 4x4 map (a reflection) of a position in its frame to the mirror position in
    its twin's frame (its own for a midline body): ``M`` between twins, ``X^-1 M X`` on a
    midline body placed at ``X``."""
    out = {b: MIRROR_4 for b in pairs.bodies}
    for b in pairs.midline_bodies:
        out[b] = spatial.inverse(placements[b]) @ MIRROR_4 @ placements[b]
    return out


def _negated(f: fn.Function) -> fn.Function:
    if isinstance(f, fn.Constant):
        return fn.Constant(-f.constant)
    if isinstance(f, fn.Multiplier):
        return fn.Multiplier(-f.scale, f.inner)
    return fn.Multiplier(-1.0, f)


def _mirror_axis(t: TransformAxis, coordinates: Mapping[str, str], flip: np.ndarray):
    """A transform axis of the left joint: a translation's axis ``M a``, a rotation's
    ``-M a`` (an axial vector), with ``flip`` (a standard joint's half turn) undoing the
    frame's change; the function and its meaning kept."""
    axis = MIRROR @ t.axis if t.kind == "translation" else -(MIRROR @ t.axis)
    axis = flip[:3, :3] @ axis
    return replace(t, axis=axis, coordinate=coordinates.get(t.coordinate, t.coordinate))


def _standard_flip(joint: Joint) -> np.ndarray:
    """The frame change that keeps a standard joint's own axes (CustomJoint: none, its axes
    are mirrored instead): the identity or a half turn about z, whichever maps each axis onto
    its mirror image."""
    if joint.type == "CustomJoint":
        return np.eye(4)
    for flip in (np.eye(4), HALF_TURN_Z_4):
        moved = [_mirror_axis(t, {}, flip).axis for t in joint.translations + joint.rotations]
        if all(
            np.allclose(m, t.axis, atol=MIDLINE_TOL)
            for m, t in zip(moved, joint.translations + joint.rotations, strict=True)
        ):
            return flip
    raise SymmetryError(
        joint.name,
        f"{joint.type} axes",
        "no half turn maps them onto their mirror images",
        "a standard joint's own axes (x, y, z)",
    )


def _twin_axes(axes, pairs: Twins, mirrored: bool) -> list[TransformAxis]:
    """The left joint's transform axes: mirrored (a CustomJoint's) or kept (a standard joint's,
    whose frames turn instead), on the twin coordinates."""
    if mirrored:
        return [_mirror_axis(t, pairs.coordinates, np.eye(4)) for t in axes]
    return [replace(t, coordinate=pairs.coordinates.get(t.coordinate, t.coordinate)) for t in axes]


def mirror_joint(right: Joint, left: Joint, parent_map: np.ndarray, pairs: Twins) -> Joint:
    """``left`` rebuilt as the mirror image of ``right`` (``parent_map``: the mirror map of
    ``right``'s parent body, :func:`mirror_maps`)."""
    flip = _standard_flip(right)
    custom = right.type == "CustomJoint"
    parent_frame = parent_map @ right.transform_parent_body_to_parent_frame @ MIRROR_4 @ flip
    child_frame = MIRROR_4 @ right.transform_child_body_to_child_frame @ MIRROR_4 @ flip
    return replace(
        left,
        type=right.type,
        parent_body=pairs.bodies.get(right.parent_body, right.parent_body),
        transform_parent_body_to_parent_frame=parent_frame,
        transform_child_body_to_child_frame=child_frame,
        coordinates=[pairs.coordinates[c] for c in right.coordinates],
        translations=_twin_axes(right.translations, pairs, custom),
        rotations=_twin_axes(right.rotations, pairs, custom),
    )


def _apply(m: np.ndarray, p: np.ndarray) -> np.ndarray:
    return m[:3, :3] @ p + m[:3, 3]


def mirror_point(p: PathPoint, maps: Mapping[str, np.ndarray], pairs: Twins, name: str):
    """A path point's mirror image on the twin body (a moving point's z function negated in
    its frame, a conditional point's coordinate its twin)."""
    m = maps[p.body]
    out = replace(
        p, name=name, body=pairs.bodies.get(p.body, p.body), location_m=_apply(m, p.location_m)
    )
    if p.coordinate is not None:
        out = replace(out, coordinate=pairs.coordinates.get(p.coordinate, p.coordinate))
    if p.kind == "moving":
        frame = np.eye(4) if p.transform_body_to_frame is None else p.transform_body_to_frame
        frame = m @ frame @ MIRROR_4
        fx, fy, fz = p.moving_functions
        out = replace(
            out,
            moving_coordinates=tuple(pairs.coordinates.get(c, c) for c in p.moving_coordinates),
            moving_functions=(fx, fy, _negated(fz)),
            transform_body_to_frame=None if np.array_equal(frame, np.eye(4)) else frame,
        )
    return out


def mirror_muscle(right: Muscle, left: Muscle, maps, pairs: Twins) -> Muscle:
    """``left`` with ``right``'s parameters and the mirror image of its path and wraps (its
    name, groups and, where the counts agree, its path points' names kept)."""
    names = (
        [p.name for p in left.path]
        if len(left.path) == len(right.path)
        else [f"{left.name}-P{i + 1}" for i in range(len(right.path))]
    )
    wraps = pairs.wrap_objects
    return replace(
        copy.deepcopy(right),
        name=left.name,
        groups=list(left.groups),
        path=[mirror_point(p, maps, pairs, n) for p, n in zip(right.path, names, strict=True)],
        wrap_objects=[wraps[w] for w in right.wrap_objects],
        path_wraps=[replace(w, wrap_object=wraps[w.wrap_object]) for w in right.path_wraps],
    )


def mirror_wrap(right: WrapObject, left: WrapObject, maps, pairs: Twins) -> WrapObject:
    """``left`` as the mirror image of ``right``: its frame ``map T M`` (local z reversed, so
    a ``+z`` quadrant becomes ``-z``)."""
    return replace(
        right,
        name=left.name,
        body=pairs.bodies[right.body],
        transform_body_to_surface=maps[right.body] @ right.transform_body_to_surface @ MIRROR_4,
        quadrant=QUADRANT_MIRROR.get(right.quadrant, right.quadrant),
    )


def mirror_body(right: Body, left_name: str) -> Body:
    return Body(
        left_name, right.mass_kg, MIRROR @ right.com_m, MIRROR @ right.inertia_kg_m2 @ MIRROR
    )


def midline_body(body: Body, m: np.ndarray) -> Body:
    """A midline body's mass properties averaged with their mirror image (``m``: its mirror
    map)."""
    lin = m[:3, :3]
    return replace(
        body,
        com_m=0.5 * (body.com_m + _apply(m, body.com_m)),
        inertia_kg_m2=0.5 * (body.inertia_kg_m2 + lin @ body.inertia_kg_m2 @ lin.T),
    )


# --- the whole model --------------------------------------------------------------------------


def _check_midline(model: OsimModel, pairs: Twins) -> None:
    """Midline joints must be symmetric already; a midline body hanging from a side body (the
    sternum on rib 1 right) must be rigid with the midline (every coordinate on the way
    locked), so that its mirror map holds at every pose."""
    midline = set(pairs.midline_bodies) | {"ground"}
    by_child = {j.child_body: j for j in model.joints}
    for j in model.joints:
        if j.child_body not in midline:
            continue
        if j.parent_body in midline:
            frames = (
                j.transform_parent_body_to_parent_frame,
                j.transform_child_body_to_child_frame,
            )
            off = max(float(np.abs(MIRROR_4 @ t @ MIRROR_4 - t).max()) for t in frames)
            for t in j.translations + j.rotations:
                image = MIRROR @ t.axis if t.kind == "translation" else -(MIRROR @ t.axis)
                off = max(off, min(float(np.abs(image - s * t.axis).max()) for s in (1, -1)))
            if off > MIDLINE_TOL:
                raise SymmetryError(
                    model.name,
                    f"midline joint {j.name!r}",
                    f"its frames or axes are {off:.3g} from their mirror images",
                    f"symmetric to {MIDLINE_TOL:g}",
                )
            continue
        body = j.child_body
        while body not in midline or body == j.child_body:
            joint = by_child[body]
            free = [c for c in joint.coordinates if not model.coordinates[c].locked]
            if free:
                raise SymmetryError(
                    model.name,
                    f"midline body {j.child_body!r}",
                    f"hangs from a side body by free coordinates {free}",
                    "every coordinate between it and the midline locked",
                )
            body = joint.parent_body


def _mirrored_parts(model: OsimModel, pairs: Twins, maps) -> dict[str, object]:
    joints = {j.name: j for j in model.joints}
    muscles = {m.name: m for m in model.muscles}
    wraps = {w.name: w for w in model.wrap_objects}
    actuators = {a.name: a for a in model.coordinate_actuators}
    new_joints = {
        lf: mirror_joint(joints[r], joints[lf], maps[joints[r].parent_body], pairs)
        for r, lf in pairs.joints.items()
    }
    new_muscles = {
        lf: mirror_muscle(muscles[r], muscles[lf], maps, pairs) for r, lf in pairs.muscles.items()
    }
    new_wraps = {
        lf: mirror_wrap(wraps[r], wraps[lf], maps, pairs) for r, lf in pairs.wrap_objects.items()
    }
    new_actuators = {
        lf: replace(actuators[r], name=lf, coordinate=pairs.coordinates[actuators[r].coordinate])
        for r, lf in pairs.actuators.items()
    }
    return {
        "joints": new_joints,
        "muscles": new_muscles,
        "wraps": new_wraps,
        "actuators": new_actuators,
    }


def _coordinates(model: OsimModel, pairs: Twins) -> dict[str, Coordinate]:
    out = dict(model.coordinates)
    for r, lf in pairs.coordinates.items():
        out[lf] = replace(model.coordinates[r], name=lf, joint=model.coordinates[lf].joint)
    return out


def _markers(model: OsimModel, pairs: Twins, maps) -> list[tuple[str, str, np.ndarray]]:
    """Left markers the mirror images of their right twins; midline markers averaged with their
    mirror image; a marker of neither kind on a side body kept."""
    by_name = {n: (b, p) for n, b, p in model.markers}
    lefts = {lf: r for r, lf in pairs.markers.items()}
    out = []
    for name, body, p in model.markers:
        if name in lefts:
            rb, rp = by_name[lefts[name]]
            out.append((name, pairs.bodies.get(rb, rb), _apply(maps[rb], rp)))
        elif name not in pairs.markers and body in pairs.midline_bodies:
            out.append((name, body, 0.5 * (p + _apply(maps[body], p))))
        else:
            out.append((name, body, p))
    return out


def symmetrised(model: OsimModel, placements: Mapping[str, np.ndarray]) -> tuple[OsimModel, Twins]:
    """``model`` with its left half replaced by the mirror image of its right half and its
    midline made symmetric (module docstring); ``placements``: body -> 4x4 placement in ground
    at ``model``'s default pose. The input is left unchanged.

    Raises:
        SymmetryError: an element without its left-right twin, an asymmetric midline joint, a
            midline body not rigid with the midline."""
    pairs = twins(model, placements)
    _check_midline(model, pairs)
    maps = mirror_maps(pairs, placements)
    parts = _mirrored_parts(model, pairs, maps)
    bodies = dict(model.bodies)
    for r, lf in pairs.bodies.items():
        bodies[lf] = mirror_body(model.bodies[r], lf)
    for b in pairs.midline_bodies:
        bodies[b] = midline_body(model.bodies[b], maps[b])
    out = copy.copy(model)
    out.bodies = bodies
    out.joints = [parts["joints"].get(j.name, j) for j in model.joints]
    out.coordinates = _coordinates(model, pairs)
    out.muscles = [parts["muscles"].get(m.name, m) for m in model.muscles]
    out.wrap_objects = [parts["wraps"].get(w.name, w) for w in model.wrap_objects]
    out.coordinate_actuators = [
        parts["actuators"].get(a.name, a) for a in model.coordinate_actuators
    ]
    out.markers = _markers(model, pairs, maps)
    return out, pairs


# --- what changed -----------------------------------------------------------------------------


def _moved_m(before, after, placements, pairs: Twins) -> float:
    """Largest ground displacement (m, default pose) of corresponding points of the old and
    the new left element: ``before``/``after`` lists of (body, point in its frame)."""
    mirrored = {lf: MIRROR_4 @ placements[r] @ MIRROR_4 for r, lf in pairs.bodies.items()}
    out = 0.0
    for (b0, p0), (b1, p1) in zip(before, after, strict=False):
        x0 = _apply(placements[b0], p0)
        x1 = _apply(mirrored.get(b1, placements[b1]), p1)
        out = max(out, float(np.linalg.norm(x1 - x0)))
    return out


def _largest(items) -> tuple[float, str]:
    return max(items, default=(0.0, "-"))


def symmetry_report(model: OsimModel, out: OsimModel, pairs: Twins, placements) -> str:
    """How far the left half moved, in words (for the build report and the card)."""
    old = {m.name: m for m in model.muscles}
    new = {m.name: m for m in out.muscles}
    points = _largest(
        (
            _moved_m(
                [(p.body, p.location_m) for p in old[lf].path],
                [(p.body, p.location_m) for p in new[lf].path],
                placements,
                pairs,
            ),
            lf,
        )
        for lf in pairs.muscles.values()
    )
    force = _largest(
        (abs(new[lf].max_isometric_force_N / old[lf].max_isometric_force_N - 1), lf)
        for lf in pairs.muscles.values()
    )
    wo, wn = ({w.name: w for w in m.wrap_objects} for m in (model, out))
    wraps = _largest(
        (
            _moved_m(
                [(wo[lf].body, wo[lf].transform_body_to_surface[:3, 3])],
                [(wn[lf].body, wn[lf].transform_body_to_surface[:3, 3])],
                placements,
                pairs,
            ),
            lf,
        )
        for lf in pairs.wrap_objects.values()
    )
    mo, mn = ({n: (b, p) for n, b, p in m.markers} for m in (model, out))
    markers = _largest((_moved_m([mo[n]], [mn[n]], placements, pairs), n) for n in mo)
    coms = _largest(
        (_moved_m([(b, model.bodies[b].com_m)], [(b, out.bodies[b].com_m)], placements, pairs), b)
        for b in model.bodies
    )
    return (
        f"left half replaced by the mirror image of the right half, midline made symmetric "
        f"(pedspine.models.base.symmetric): {len(pairs.bodies)} bodies and joints, "
        f"{len(pairs.muscles)} fascicles (path points moved up to {points[0] * 1000:.1f} mm, "
        f"{points[1]}; maximum isometric forces changed up to {force[0] * 100:.3f} %, "
        f"{force[1]}), {len(pairs.wrap_objects)} wrap surfaces (up to "
        f"{wraps[0] * 1000:.1f} mm, {wraps[1]}), markers up to {markers[0] * 1000:.1f} mm "
        f"({markers[1]}), centres of mass up to {coms[0] * 1000:.1f} mm ({coms[1]}), "
        f"{len(pairs.actuators)} coordinate actuators; left coordinates mean the mirror of "
        "their right twins' motion"
    )
