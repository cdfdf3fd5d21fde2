"""A left-right symmetric base model: the right half of a base model and its mirror image.

The adult base models inherit their sources' asymmetries (the left arm's muscle points and
wrap surfaces lie up to a few cm from the mirror image of the right arm's, paired fascicles'
strengths differ by up to 0.08 %, the sources' ``LTpT_T12_l`` runs on the right), so a left
scoliosis does not load the spine exactly as the mirror image of a right one.
:func:`symmetrised` replaces the left half by the mirror image of the right half
(:mod:`.mirror`, twins by :mod:`.twins`) and makes the midline symmetric; its report says how
far the left half moved.

The mirror is ground's sagittal plane at the model's default pose (x anterior, y up, z to the
right; ``M = diag(1, 1, -1)``): every left body's frame becomes the mirror image of its right
twin's at every pose. A left coordinate keeps its source's sign convention (its sign in
:class:`.twins.Twins`): with both twins at values ``q_r`` and ``sign * q_r`` the left half is
the mirror image of the right half. Midline bodies' mass properties and markers are made
symmetric; midline joints and the default pose must already be (they are in the base models),
and a midline body hanging from a side body (the sternum, from rib 1 right) must be rigid with
the midline.
"""

from __future__ import annotations

import copy
from collections.abc import Mapping

import numpy as np

from ...exceptions import SymmetryError
from ...osim.reader import OsimModel
from . import mirror as mr
from .twins import MIRROR_4, Twins, axis_image, twins

#: a midline joint frame or axis counts as symmetric to this (m, or unit-vector components)
MIDLINE_TOL = 1e-12
#: a midline body's default placement counts as symmetric to this (m, rotation entries)
PLACEMENT_TOL = 1e-9


def asymmetry(t: np.ndarray) -> float:
    """How far a 4x4 frame is from symmetric: half the largest entry of ``M T M - T`` (its
    origin's distance from the sagittal plane, m, or half a rotation entry's change)."""
    return 0.5 * float(np.abs(MIRROR_4 @ t @ MIRROR_4 - t).max())


def _joint_asymmetry(j) -> float:
    """How far a midline joint's frames (:func:`asymmetry`) and axes (half their change; an
    axis may map onto itself or its opposite) are from symmetric."""
    frames = (j.transform_parent_body_to_parent_frame, j.transform_child_body_to_child_frame)
    off = max(asymmetry(t) for t in frames)
    for t in j.translations + j.rotations:
        change = min(float(np.abs(axis_image(t) - s * t.axis).max()) for s in (1, -1))
        off = max(off, 0.5 * change)
    return off


def _hangs_from_a_side(model: OsimModel, body: str, midline: set[str]) -> bool:
    parent = {j.child_body: j.parent_body for j in model.joints}
    while body != "ground":
        body = parent[body]
        if body not in midline:
            return True
    return False


def _check_rigid(model: OsimModel, joint, by_child, midline: set[str]) -> None:
    """Every coordinate from a midline body hanging from a side body up to the midline locked."""
    body = joint.child_body
    while body not in midline or body == joint.child_body:
        j = by_child[body]
        free = [c for c in j.coordinates if not model.coordinates[c].locked]
        if free:
            raise SymmetryError(
                model.name,
                f"midline body {joint.child_body!r}",
                f"hangs from a side body by the free coordinates {free}",
                "every coordinate between it and the midline locked",
            )
        body = j.parent_body


def check_midline(model: OsimModel, pairs: Twins, placements) -> None:
    """Midline joints and the midline's default placements must be symmetric already, and a
    midline body hanging from a side body rigid with the midline, so that its mirror map holds
    at every pose.

    Raises:
        SymmetryError: naming the joint or body."""
    midline = set(pairs.midline_bodies) | {"ground"}
    by_child = {j.child_body: j for j in model.joints}
    for j in model.joints:
        if j.child_body not in midline:
            continue
        if j.parent_body not in midline:
            _check_rigid(model, j, by_child, midline)
            continue
        off = _joint_asymmetry(j)
        if off > MIDLINE_TOL:
            raise SymmetryError(
                model.name,
                f"midline joint {j.name!r}",
                f"its frames or axes are up to {off:.3g} (m, or unit-vector components) "
                "from symmetric",
                f"symmetric to {MIDLINE_TOL:g}",
            )
    for b in pairs.midline_bodies:
        off = asymmetry(placements[b])
        if off > PLACEMENT_TOL and not _hangs_from_a_side(model, b, midline):
            raise SymmetryError(
                model.name,
                f"midline body {b!r}",
                f"lies {off:.3g} (m, or rotation entries) from symmetric at the default pose",
                "a symmetric default pose (lateral coordinates at 0)",
            )


def _mirrored_elements(model: OsimModel, pairs: Twins, maps) -> dict[str, dict]:
    """Left name -> its new self, per kind of element."""
    joints = {j.name: j for j in model.joints}
    muscles = {m.name: m for m in model.muscles}
    wraps = {w.name: w for w in model.wrap_objects}
    actuators = {a.name: a for a in model.coordinate_actuators}
    return {
        "joints": {
            lf: mr.mirror_joint(joints[r], joints[lf], maps[joints[r].parent_body], pairs)
            for r, lf in pairs.joints.items()
        },
        "muscles": {
            lf: mr.mirror_muscle(muscles[r], muscles[lf], maps, pairs)
            for r, lf in pairs.muscles.items()
        },
        "wraps": {
            lf: mr.mirror_wrap(wraps[r], wraps[lf], maps, pairs)
            for r, lf in pairs.wrap_objects.items()
        },
        "actuators": {
            lf: mr.mirror_actuator(actuators[r], lf, pairs) for r, lf in pairs.actuators.items()
        },
    }


def _coordinates(model: OsimModel, pairs: Twins) -> dict:
    out = dict(model.coordinates)
    for r, lf in pairs.coordinates.items():
        out[lf] = mr.mirror_coordinate(model.coordinates[r], model.coordinates[lf], pairs.sign(lf))
    return out


def _bodies(model: OsimModel, pairs: Twins, maps) -> dict:
    out = dict(model.bodies)
    for r, lf in pairs.bodies.items():
        out[lf] = mr.mirror_body(model.bodies[r], lf)
    for b in pairs.midline_bodies:
        out[b] = mr.midline_body(model.bodies[b], maps[b])
    return out


def _markers(model: OsimModel, pairs: Twins, maps) -> list[tuple[str, str, np.ndarray]]:
    """Left markers the mirror images of their right twins, midline markers made symmetric."""
    by_name = {n: (b, p) for n, b, p in model.markers}
    rights = {lf: r for r, lf in pairs.markers.items()}
    out = []
    for name, body, p in model.markers:
        if name in rights:
            rb, rp = by_name[rights[name]]
            out.append((name, pairs.bodies.get(rb, rb), mr.mirrored_point(rp, maps[rb])))
        elif name not in pairs.markers:  # a midline marker (twins.py refuses lone side ones)
            out.append((name, body, mr.midline_point(p, maps[body])))
        else:
            out.append((name, body, p))
    return out


def symmetrised(model: OsimModel, loaded) -> tuple[OsimModel, Twins]:
    """``model`` with its left half replaced by the mirror image of its right half and its
    midline made symmetric (module docstring); ``loaded``: ``model`` in Pinocchio
    (:class:`pedspine.model.Model`). The input is left unchanged.

    Raises:
        SymmetryError: an element without its left-right twin, an asymmetric midline joint or
            default pose, a midline body not rigid with the midline (each named)."""
    pairs = twins(model, loaded)
    placements = loaded.body_placements(loaded.configuration({}))
    check_midline(model, pairs, placements)
    maps = mr.mirror_maps(pairs, placements)
    new = _mirrored_elements(model, pairs, maps)
    out = copy.copy(model)
    out.bodies = _bodies(model, pairs, maps)
    out.joints = [new["joints"].get(j.name, j) for j in model.joints]
    out.coordinates = _coordinates(model, pairs)
    out.muscles = [new["muscles"].get(m.name, m) for m in model.muscles]
    out.wrap_objects = [new["wraps"].get(w.name, w) for w in model.wrap_objects]
    out.coordinate_actuators = [new["actuators"].get(a.name, a) for a in model.coordinate_actuators]
    out.markers = _markers(model, pairs, maps)
    return out, pairs


# --- what changed -----------------------------------------------------------------------------


def _world(points, placements: Mapping[str, np.ndarray]) -> np.ndarray:
    """(n, 3) ground positions (m) of (body, point in its frame) pairs."""
    return np.array([placements[b][:3, :3] @ p + placements[b][:3, 3] for b, p in points])


def moved_m(before, after, old_placements, new_placements) -> float:
    """Largest ground displacement (m, default pose) of an element's points, old against new
    (lists of (body, point in its frame)): point by point where the counts agree, else each
    new point against the nearest old one."""
    a, b = _world(before, old_placements), _world(after, new_placements)
    if len(a) == len(b):
        return float(np.linalg.norm(a - b, axis=1).max())
    return float(np.linalg.norm(b[:, None] - a[None], axis=2).min(axis=1).max())


def new_placements(pairs: Twins, placements) -> dict[str, np.ndarray]:
    """The symmetric model's default placements: left bodies the mirror images of their twins'."""
    out = dict(placements)
    for r, lf in pairs.bodies.items():
        out[lf] = MIRROR_4 @ placements[r] @ MIRROR_4
    return out


def _largest(items) -> tuple[float, str]:
    return max(items, default=(0.0, "-"))


def symmetry_report(model: OsimModel, out: OsimModel, pairs: Twins, placements) -> str:
    """How far the left half moved and which left coordinates keep an opposite sign, in words
    (the build report's change "left-right symmetry")."""
    after = new_placements(pairs, placements)
    old, new = ({m.name: m for m in x.muscles} for x in (model, out))
    path = {
        k: {m: [(p.body, p.location_m) for p in v[m].path] for m in v}
        for k, v in (("old", old), ("new", new))
    }
    points = _largest(
        (moved_m(path["old"][lf], path["new"][lf], placements, after), lf)
        for lf in pairs.muscles.values()
    )
    force = _largest(
        (abs(new[lf].max_isometric_force_N / old[lf].max_isometric_force_N - 1), lf)
        for lf in pairs.muscles.values()
    )
    wo, wn = ({w.name: w for w in x.wrap_objects} for x in (model, out))
    wraps = _largest(
        (
            moved_m(
                [(wo[n].body, wo[n].transform_body_to_surface[:3, 3])],
                [(wn[n].body, wn[n].transform_body_to_surface[:3, 3])],
                placements,
                after,
            ),
            n,
        )
        for n in pairs.wrap_objects.values()
    )
    mo, mn = ({n: (b, p) for n, b, p in x.markers} for x in (model, out))
    markers = _largest((moved_m([mo[n]], [mn[n]], placements, after), n) for n in mo)
    coms = _largest(
        (moved_m([(b, model.bodies[b].com_m)], [(b, out.bodies[b].com_m)], placements, after), b)
        for b in model.bodies
    )
    opposite = sorted(c for c, s in pairs.coordinate_signs.items() if s < 0)
    return (
        "left half replaced by the mirror image of the right half, midline made symmetric "
        f"(pedspine.models.base.symmetric): {len(pairs.bodies)} bodies and joints, "
        f"{len(pairs.muscles)} fascicles (path points moved up to {points[0] * 1000:.1f} mm, "
        f"{points[1]}; maximum isometric forces changed up to {force[0] * 100:.3f} %, "
        f"{force[1]}), {len(pairs.wrap_objects)} wrap surfaces (up to {wraps[0] * 1000:.1f} mm, "
        f"{wraps[1]}), markers up to {markers[0] * 1000:.1f} mm ({markers[1]}), centres of "
        f"mass up to {coms[0] * 1000:.1f} mm ({coms[1]}), {len(pairs.actuators)} coordinate "
        "actuators; left coordinates keep the source's signs, "
        f"{', '.join(opposite) or 'none'} opposite to the mirror of their right twins'"
    )


__all__ = ["check_midline", "moved_m", "symmetrised", "symmetry_report"]
