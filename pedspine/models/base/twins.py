"""Left-right twins of a base model's elements, and what each left coordinate means.

A right element's twin is the left element that is (or, in a symmetric model, becomes) its
mirror image in ground's sagittal plane: OpenSim's axes (x anterior, y up, z to the right),
``x -> M x`` with ``M = diag(1, 1, -1)``. Bodies, fascicles and markers pair by their names
(``tables/side_names.csv`` through :func:`pedspine.anatomy.twin_names`; sides from
``tables/segments.csv`` and ``tables/muscle_taxonomy.csv``), joints by their child bodies,
coordinates by their place in their joints, wrap surfaces by geometry (the nearest surface of
the same kind and size on the twin body) and coordinate actuators by their coordinates.

A left coordinate keeps its source's sign convention: its **sign** is +1 where a positive
value moves the left body as the mirror image of its twin's positive motion (hips, knees:
OpenSim's usual left axes), -1 where it moves it the opposite way (the base models' left
shoulder elevation and rotation, whose axes are the right's own vectors), measured at the
default pose by the motion of the joint's child body (:func:`coordinate_signs`).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from ...anatomy import body_side, muscle_taxon, twin_names
from ...exceptions import SymmetryError
from ...osim.reader import OsimModel, TransformAxis
from ...osim.wrap_objects import WrapObject

#: the mirror in ground (and between twin bodies' frames)
MIRROR = np.diag([1.0, 1.0, -1.0])
MIRROR_4 = np.diag([1.0, 1.0, -1.0, 1.0])
#: a left coordinate's motion and its twin's mirrored motion must agree to this |cosine|
SIGN_MATCH = 0.9
#: the lever (m) that weighs a body's displacement against its rotation (rad) in that cosine
LEVER_M = 0.1
#: the finite step (rad or m) of a coordinate whose motion is measured
STEP = 1e-4


@dataclass(frozen=True)
class Twins:
    """Right name -> left name for each kind of element (:func:`twins`); ``midline_bodies``
    are the bodies of neither side; ``coordinate_signs``: left coordinate -> +1 or -1 (module
    docstring)."""

    bodies: dict[str, str]
    joints: dict[str, str]
    coordinates: dict[str, str]
    muscles: dict[str, str]
    wrap_objects: dict[str, str]
    markers: dict[str, str]
    actuators: dict[str, str]
    midline_bodies: tuple[str, ...]
    coordinate_signs: dict[str, float] = field(default_factory=dict)

    def sign(self, left_coordinate: str) -> float:
        """+1 or -1 (module docstring); +1 for a coordinate without a twin."""
        return self.coordinate_signs.get(left_coordinate, 1.0)


def axis_image(t: TransformAxis) -> np.ndarray:
    """A transform axis's mirror image: ``M a`` for a translation, ``-M a`` for a rotation
    (an axial vector)."""
    return MIRROR @ t.axis if t.kind == "translation" else -(MIRROR @ t.axis)


def _unpaired(model: OsimModel, what: str, names) -> SymmetryError:
    return SymmetryError(
        model.name,
        what,
        f"no left-right twin for {sorted(names)}",
        "every element of a side paired with one of the other side",
    )


def _body_twins(model: OsimModel) -> tuple[dict[str, str], tuple[str, ...]]:
    sides = {b: body_side(b) for b in model.bodies}
    right = [b for b, s in sides.items() if s == "r"]
    left = [b for b, s in sides.items() if s == "l"]
    out = twin_names("body", right, left)
    lone = set(right) - set(out) | set(left) - set(out.values())
    if lone:
        raise _unpaired(model, "bodies", lone)
    return out, tuple(b for b, s in sides.items() if s == "")


def _joint_twins(model: OsimModel, bodies: Mapping[str, str]) -> tuple[dict, dict]:
    by_child = {j.child_body: j for j in model.joints}
    joints, coordinates = {}, {}
    for r, lf in bodies.items():
        jr, jl = by_child[r], by_child[lf]
        motions = [[model.coordinates[c].motion for c in j.coordinates] for j in (jr, jl)]
        if jr.type != jl.type or motions[0] != motions[1]:
            raise SymmetryError(
                model.name,
                f"joints {jr.name!r} and {jl.name!r}",
                f"differ: {jr.type} {motions[0]} against {jl.type} {motions[1]}",
                "twin joints of one type with coordinates of the same kinds in the same order",
            )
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
    lone = set(sides) - set(out) - set(out.values())
    if lone:
        raise _unpaired(model, "muscles", lone)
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
            raise _unpaired(model, "wrap surfaces", [w.name])
        out[w.name] = min(candidates)[1]
    claimed = [n for n in out.values() if list(out.values()).count(n) > 1]
    if claimed:
        raise SymmetryError(
            model.name,
            "wrap surfaces",
            f"{sorted(set(claimed))} are the nearest twin of more than one right surface",
            "one twin each",
        )
    lone = {o.name for o in model.wrap_objects if o.body not in bodies} - set(out.values())
    if lone:
        raise _unpaired(model, "wrap surfaces (midline ones are not supported)", lone)
    return out


def _marker_twins(model: OsimModel, bodies: Mapping[str, str]) -> dict[str, str]:
    """Right -> left marker; a marker on a side body must have its twin (midline markers,
    on midline bodies without a twin, are made symmetric instead)."""
    names = [n for n, _, _ in model.markers]
    body_of = {n: b for n, b, _ in model.markers}
    out = twin_names("marker", names, names)
    for r, lf in out.items():
        if bodies.get(body_of[r], body_of[r]) != body_of[lf]:
            raise SymmetryError(
                model.name,
                f"markers {r!r} and {lf!r}",
                f"on {body_of[r]!r} and {body_of[lf]!r}",
                "twin markers on twin bodies",
            )
    side_bodies = set(bodies) | set(bodies.values())
    lone = {n for n in names if body_of[n] in side_bodies} - set(out) - set(out.values())
    if lone:
        raise _unpaired(model, "markers on side bodies", lone)
    return out


def _actuator_twins(model: OsimModel, coordinates: Mapping[str, str]) -> dict[str, str]:
    on = {a.coordinate: a.name for a in model.coordinate_actuators}
    out = {on[r]: on[lf] for r, lf in coordinates.items() if r in on and lf in on}
    lone = set(on.values()) - set(out) - set(out.values())
    if lone:
        raise _unpaired(model, "coordinate actuators", lone)
    return out


def _motion(loaded, coordinate: str, body: str) -> np.ndarray:
    """d(rotation vector, displacement / LEVER_M) of ``body`` in ground per unit of
    ``coordinate`` at the default pose (a finite step inside its range)."""
    from scipy.spatial.transform import Rotation

    spec = loaded.coordinate(coordinate)
    step = STEP if spec.default_si + STEP <= spec.range_si[1] else -STEP
    x0 = loaded.body_placements(loaded.configuration({}))[body]
    x1 = loaded.body_placements(loaded.configuration({coordinate: spec.default_si + step}))[body]
    turn = Rotation.from_matrix(x1[:3, :3] @ x0[:3, :3].T).as_rotvec()
    return np.r_[turn, (x1[:3, 3] - x0[:3, 3]) / LEVER_M] / step


def coordinate_signs(model: OsimModel, loaded, joints: Mapping[str, str], coordinates) -> dict:
    """Left coordinate -> +1 or -1 (module docstring) for every free coordinate pair
    (``loaded``: ``model`` in Pinocchio); locked ones keep +1.

    Raises:
        SymmetryError: a left coordinate whose motion is not its twin's mirrored motion, even
            with the opposite sign (|cosine| below :data:`SIGN_MATCH`)."""
    child = {j.name: j.child_body for j in model.joints}
    joint_of = {c: j.name for j in model.joints for c in j.coordinates}
    free = set(loaded.independent_coordinates)
    out = {}
    for r, lf in coordinates.items():
        if r not in free or lf not in free:
            continue
        right = _motion(loaded, r, child[joint_of[r]])
        image = np.r_[-(MIRROR @ right[:3]), MIRROR @ right[3:]]
        left = _motion(loaded, lf, child[joints[joint_of[r]]])
        cosine = float(image @ left / (np.linalg.norm(image) * np.linalg.norm(left)))
        if abs(cosine) < SIGN_MATCH:
            raise SymmetryError(
                model.name,
                f"coordinates {r!r} and {lf!r}",
                f"the left one's motion is at cosine {cosine:.3f} to the right one's mirrored",
                f"|cosine| >= {SIGN_MATCH}",
            )
        out[lf] = 1.0 if cosine > 0 else -1.0
    return out


def twins(model: OsimModel, loaded) -> Twins:
    """Every element's left twin and every left coordinate's sign (module docstring);
    ``loaded``: ``model`` in Pinocchio (:class:`pedspine.model.Model`).

    Raises:
        SymmetryError: an element without its twin, twin joints of different kinds, a left
            coordinate that moves unlike its twin (each named)."""
    placements = loaded.body_placements(loaded.configuration({}))
    bodies, midline = _body_twins(model)
    joints, coordinates = _joint_twins(model, bodies)
    return Twins(
        bodies=bodies,
        joints=joints,
        coordinates=coordinates,
        muscles=_muscle_twins(model),
        wrap_objects=_wrap_twins(model, bodies, placements),
        markers=_marker_twins(model, bodies),
        actuators=_actuator_twins(model, coordinates),
        midline_bodies=midline,
        coordinate_signs=coordinate_signs(model, loaded, joints, coordinates),
    )
