"""The mirror image of one element of a base model, on its left twin (:mod:`.twins`).

Positions fixed in a body map to its twin's frame by the body's mirror map
(:func:`mirror_maps`): ``M`` between twin bodies (a left body's frame is made the mirror image
of its right twin's), ``X^-1 M X`` on a midline body placed at ``X`` (its own mirror image;
``M`` for a symmetric frame, not for the sternum, which hangs from rib 1 right). A left
coordinate of sign -1 (:class:`.twins.Twins`) drives the mirrored motion with its value
negated: its joint functions and moving points take ``f(-q)``, its range, default, conditional
ranges and actuator bounds change sign.
"""

from __future__ import annotations

import copy
from collections.abc import Mapping
from dataclasses import replace

import numpy as np

from ... import functions as fn
from ... import spatial
from ...exceptions import SymmetryError
from ...osim.reader import Body, Coordinate, CoordinateActuator, Joint, Muscle, PathPoint
from ...osim.wrap_objects import WrapObject
from .twins import MIRROR, MIRROR_4, Twins, axis_image

#: the frame turns (identity, half turns about x, y, z) that may keep a standard joint's own
#: axes on their signed mirror images
HALF_TURNS_4 = (
    np.eye(4),
    np.diag([1.0, -1.0, -1.0, 1.0]),
    np.diag([-1.0, 1.0, -1.0, 1.0]),
    np.diag([-1.0, -1.0, 1.0, 1.0]),
)
#: a standard joint's axis and its signed mirror image agree to this
AXIS_TOL = 1e-12
QUADRANT_MIRROR = {"+z": "-z", "-z": "+z"}


def mirror_maps(pairs: Twins, placements: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Body -> the 4x4 map (a reflection) of a position in its frame to the mirror position in
    its twin's frame (module docstring), for right and midline bodies."""
    out = {b: MIRROR_4 for b in pairs.bodies}
    for b in pairs.midline_bodies:
        out[b] = spatial.inverse(placements[b]) @ MIRROR_4 @ placements[b]
    return out


def _map(maps: Mapping[str, np.ndarray], body: str, where: str) -> np.ndarray:
    if body not in maps:
        raise SymmetryError(
            "the base model",
            where,
            f"is fixed on the left body {body!r}",
            "right elements on right or midline bodies",
        )
    return maps[body]


def _negated(f: fn.Function) -> fn.Function:
    """-f."""
    if isinstance(f, fn.Constant):
        return fn.Constant(-f.constant)
    if isinstance(f, fn.Multiplier):
        return fn.Multiplier(-f.scale, f.inner)
    return fn.Multiplier(-1.0, f)


def argument_negated(f: fn.Function) -> fn.Function:
    """``x -> f(-x)`` for the functions a sign -1 coordinate drives in the base models."""
    if isinstance(f, fn.Constant):
        return f
    if isinstance(f, fn.Linear):
        return fn.Linear(-f.slope, f.intercept)
    if isinstance(f, fn.Multiplier):
        return fn.Multiplier(f.scale, argument_negated(f.inner))
    if isinstance(f, fn.Polynomial):
        n = len(f.coefficients) - 1  # c[k] multiplies x^(n - k)
        return fn.Polynomial(tuple(c * (-1) ** (n - k) for k, c in enumerate(f.coefficients)))
    raise SymmetryError(
        "the base model",
        f"a {f.kind} of a coordinate of sign -1",
        "cannot be reflected",
        "Constant, Linear, Multiplier or Polynomial",
    )


def _signed(t, pairs: Twins, mirrored: bool):
    """A transform axis on the left joint: its axis mirrored (a CustomJoint's; a standard
    joint's stays and its frames turn), its coordinate the twin, its function ``f(-q)`` for a
    coordinate of sign -1 (a CustomJoint's; a standard joint's frames absorb the sign)."""
    left = pairs.coordinates.get(t.coordinate, t.coordinate)
    if not mirrored:
        return replace(t, coordinate=left)
    f = argument_negated(t.function) if pairs.sign(left) < 0 else t.function
    return replace(t, axis=axis_image(t), coordinate=left, function=f)


def _standard_turn(joint: Joint, pairs: Twins) -> np.ndarray:
    """The frame turn of a standard joint's mirror (CustomJoint: the identity, its axes are
    mirrored instead): the half turn that maps each own axis onto its signed mirror image."""
    if joint.type == "CustomJoint":
        return np.eye(4)
    axes = joint.translations + joint.rotations
    wanted = [pairs.sign(pairs.coordinates.get(t.coordinate, "")) * axis_image(t) for t in axes]
    for turn in HALF_TURNS_4:
        if all(
            np.allclose(turn[:3, :3] @ w, t.axis, atol=AXIS_TOL)
            for w, t in zip(wanted, axes, strict=True)
        ):
            return turn
    raise SymmetryError(
        "the base model",
        f"{joint.type} {joint.name!r}",
        "no half turn maps its axes onto their mirror images",
        "a standard joint's own axes",
    )


def mirror_joint(right: Joint, left: Joint, parent_map: np.ndarray, pairs: Twins) -> Joint:
    """``left`` rebuilt as the mirror image of ``right`` (``parent_map``: the mirror map of
    ``right``'s parent body)."""
    turn = _standard_turn(right, pairs)
    custom = right.type == "CustomJoint"
    return replace(
        left,
        type=right.type,
        parent_body=pairs.bodies.get(right.parent_body, right.parent_body),
        transform_parent_body_to_parent_frame=parent_map
        @ right.transform_parent_body_to_parent_frame
        @ MIRROR_4
        @ turn,
        transform_child_body_to_child_frame=MIRROR_4
        @ right.transform_child_body_to_child_frame
        @ MIRROR_4
        @ turn,
        coordinates=[pairs.coordinates[c] for c in right.coordinates],
        translations=[_signed(t, pairs, custom) for t in right.translations],
        rotations=[_signed(t, pairs, custom) for t in right.rotations],
    )


def _signed_range(values: tuple[float, float], sign: float) -> tuple[float, float]:
    return values if sign > 0 else (-values[1], -values[0])


def mirror_coordinate(right: Coordinate, left: Coordinate, sign: float) -> Coordinate:
    """``left`` with ``right``'s default, range and lock, signed."""
    return replace(
        right,
        name=left.name,
        joint=left.joint,
        default_si=sign * right.default_si,
        range_si=_signed_range(right.range_si, sign),
    )


def mirrored_point(p: np.ndarray, m: np.ndarray) -> np.ndarray:
    """A point's image (in its body's frame) through the 4x4 map ``m``."""
    return m[:3, :3] @ p + m[:3, 3]


def _moving(out: PathPoint, p: PathPoint, m: np.ndarray, pairs: Twins) -> PathPoint:
    frame = np.eye(4) if p.transform_body_to_frame is None else p.transform_body_to_frame
    frame = m @ frame @ MIRROR_4
    coords = tuple(pairs.coordinates.get(c, c) for c in p.moving_coordinates)
    fs = [
        argument_negated(f) if pairs.sign(c) < 0 else f
        for f, c in zip(p.moving_functions, coords, strict=True)
    ]
    return replace(
        out,
        moving_coordinates=coords,
        moving_functions=(fs[0], fs[1], _negated(fs[2])),
        transform_body_to_frame=None if np.array_equal(frame, np.eye(4)) else frame,
    )


def mirror_point(p: PathPoint, maps: Mapping[str, np.ndarray], pairs: Twins, name: str):
    """A path point's mirror image on the twin body (a moving point's z function negated in
    its frame; a conditional point's coordinate the twin, its range signed)."""
    m = _map(maps, p.body, f"path point {p.name!r}")
    body = pairs.bodies.get(p.body, p.body)
    out = replace(p, name=name, body=body, location_m=mirrored_point(p.location_m, m))
    if p.kind == "conditional":
        left = pairs.coordinates.get(p.coordinate, p.coordinate)
        out = replace(out, coordinate=left, range_si=_signed_range(p.range_si, pairs.sign(left)))
    if p.kind == "moving":
        out = _moving(out, p, m, pairs)
    return out


def _point_names(left: Muscle, n: int) -> list[str]:
    if len(left.path) == n:
        return [p.name for p in left.path]
    return [f"{left.name}-P{i + 1}" for i in range(n)]


def mirror_muscle(right: Muscle, left: Muscle, maps, pairs: Twins) -> Muscle:
    """``left`` with ``right``'s parameters and the mirror image of its path and wraps (its
    name, groups and, where the counts agree, its path points' names kept)."""
    wraps = pairs.wrap_objects
    names = _point_names(left, len(right.path))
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
    m = _map(maps, right.body, f"wrap surface {right.name!r}")
    return replace(
        right,
        name=left.name,
        body=pairs.bodies[right.body],
        transform_body_to_surface=m @ right.transform_body_to_surface @ MIRROR_4,
        quadrant=QUADRANT_MIRROR.get(right.quadrant, right.quadrant),
    )


def mirror_actuator(right: CoordinateActuator, left_name: str, pairs: Twins):
    """The left actuator: ``right``'s optimal force, on the twin coordinate, its control
    bounds signed."""
    coordinate = pairs.coordinates[right.coordinate]
    lo, hi = _signed_range((right.min_control, right.max_control), pairs.sign(coordinate))
    return replace(right, name=left_name, coordinate=coordinate, min_control=lo, max_control=hi)


def mirror_body(right: Body, left_name: str) -> Body:
    return Body(
        left_name, right.mass_kg, MIRROR @ right.com_m, MIRROR @ right.inertia_kg_m2 @ MIRROR
    )


def midline_body(body: Body, m: np.ndarray) -> Body:
    """A midline body made symmetric (``m``: its mirror map): half its mass distribution and
    half its mirror image's, so the centre of mass moves to the mean of the two and the inertia
    about it gains the parallel-axis term of the two halves."""
    lin = m[:3, :3]
    image = mirrored_point(body.com_m, m)
    d = 0.5 * (body.com_m - image)
    spread = body.mass_kg * (float(d @ d) * np.eye(3) - np.outer(d, d))
    return replace(
        body,
        com_m=0.5 * (body.com_m + image),
        inertia_kg_m2=0.5 * (body.inertia_kg_m2 + lin @ body.inertia_kg_m2 @ lin.T) + spread,
    )


def midline_point(p: np.ndarray, m: np.ndarray) -> np.ndarray:
    """A point fixed on a midline body moved to the mean of itself and its mirror image."""
    return 0.5 * (p + mirrored_point(p, m))
