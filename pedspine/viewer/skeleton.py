"""A skeleton drawn from the model itself: vertebrae, discs, ribs, sternum, pelvis, limbs, head.

Nothing here is anatomy data: sizes follow the model's own geometry (joint centres, vertebral
spacing, muscle attachment points, markers, centres of mass) through the drawing proportions
below. Body origins are the joint centres of the models pedspine ships (OpenSim child frames at
the body origin), so "joint centre" below means a body's origin in the ground frame.

* Vertebra (a spinal body other than the sacrum): a cylinder on the chord from its origin to its
  superior neighbour's (the child farthest along its y axis), ``VERTEBRA_HEIGHT`` x spacing
  high, ``VERTEBRA_RADIUS`` x spacing in radius.
* Disc (an intervertebral joint): a thinner cylinder at the superior vertebra's origin.
* Rib (``ribN_R`` / ``ribN_L``): capsules from its costovertebral joint through its muscle
  attachment points (and child origins, e.g. the sternum) ordered around the thorax, averaged
  in ``RIB_BINS`` angular bins.
* Sternum: a box spanning its attachment points; pelvis: capsules hip-ASIS-PSIS from the
  markers (when the model has them) and bones to the hips.
* Other bodies: a capsule from each body's origin to each child's origin (limbs); a body with
  no drawn child reaches to twice its centre of mass (hands, toes, a lumped torso).
* Head: a sphere touching the ``vertex`` marker and a neck to it from the head's joint.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np

from ..model import Model
from ..statics.spinal_loads import SPINAL_SEGMENT, intervertebral_joints, vertebra_label
from . import colors
from .objects import SceneObject

VERTEBRA_HEIGHT = 0.7  # x vertebral spacing
VERTEBRA_RADIUS = 0.55  # x vertebral spacing
DISC_HEIGHT = 0.25  # x vertebral spacing
BONE_RADIUS = 0.035  # x bone length
BONE_RADIUS_RANGE_M = (0.004, 0.02)
RIB_RADIUS_M = 0.004
HEAD_RADIUS = 0.35  # x distance from the head's joint to the vertex marker
RIB_BINS = 7
MIN_BONE_M = 0.005  # shorter parent-child distances draw no bone
RIB = re.compile(r"^rib\d+_?[RL]$", re.IGNORECASE)
#: Bodies that carry no bone: the virtual abdominal bodies of the thoracolumbar models.
VIRTUAL = re.compile(r"^Abd", re.IGNORECASE)
PELVIS_MARKERS = ("rasi", "rpsi", "lpsi", "lasi")


@dataclass(frozen=True)
class Posed:
    """A model at one pose: body placements and marker positions (ground, m)."""

    model: Model
    placements: dict[str, np.ndarray]
    markers: dict[str, np.ndarray]

    def origin(self, body: str) -> np.ndarray:
        return self.placements[body][:3, 3]

    def to_ground(self, body: str, points_m: np.ndarray) -> np.ndarray:
        t = self.placements[body]
        return np.asarray(points_m, dtype=float) @ t[:3, :3].T + t[:3, 3]


def placement_along(origin, direction, x_hint=(1.0, 0.0, 0.0)) -> np.ndarray:
    """4x4 placement at ``origin`` whose y axis is ``direction`` and x axis is the component of
    ``x_hint`` normal to it (another axis when they are parallel)."""
    y = np.asarray(direction, dtype=float)
    y = y / np.linalg.norm(y)
    for hint in (x_hint, (0.0, 0.0, 1.0), (0.0, 1.0, 0.0)):
        x = np.asarray(hint, dtype=float) - np.dot(hint, y) * y
        if np.linalg.norm(x) > 1e-6:
            break
    x = x / np.linalg.norm(x)
    t = np.eye(4)
    t[:3, 0], t[:3, 1], t[:3, 2], t[:3, 3] = x, y, np.cross(x, y), origin
    return t


def capsule(name: str, a, b, radius_m: float, color, body: str = "") -> SceneObject:
    """A capsule from point a to point b (ground, m)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    t = placement_along((a + b) / 2, b - a)
    return SceneObject(
        name, "capsule", (float(np.linalg.norm(b - a)), radius_m), t, color, body=body
    )


def bone_radius(length_m: float) -> float:
    lo, hi = BONE_RADIUS_RANGE_M
    return float(np.clip(BONE_RADIUS * length_m, lo, hi))


def children_of(model: Model) -> dict[str, list[str]]:
    out: dict[str, list[str]] = {}
    for j in model.sidecar.joints:
        out.setdefault(j.parent, []).append(j.child)
    return out


def is_vertebra(body: str) -> bool:
    return bool(SPINAL_SEGMENT.match(body)) and vertebra_label(body) != "S1"


def attachment_points(model: Model) -> dict[str, np.ndarray]:
    """Each body's fixed and conditional muscle path points and markers (body frame, m)."""
    pts: dict[str, list[np.ndarray]] = {}
    for m in model.sidecar.muscles:
        for p in m.path:
            if p.location_m is not None:
                pts.setdefault(p.link, []).append(p.location_m)
    for mk in model.sidecar.markers:
        pts.setdefault(mk.link, []).append(mk.location_m)
    return {b: np.array(v, dtype=float).reshape(-1, 3) for b, v in pts.items()}


def centres_of_mass(model: Model) -> dict[str, np.ndarray]:
    """Each body's centre of mass in its frame (m; :attr:`Model.body_mass_properties`, which
    reads the URDF of a model made in memory too)."""
    return {body: com for body, (_, com) in model.body_mass_properties.items()}


def superior_neighbour(posed: Posed, vertebra: str, children: list[str]) -> str | None:
    """The child of a vertebra farthest along its y axis (its superior neighbour), if any."""
    t = posed.placements[vertebra]
    best, best_h = None, MIN_BONE_M
    for c in children:
        if RIB.match(c) or VIRTUAL.match(c):
            continue
        h = float(t[:3, 1] @ (posed.origin(c) - t[:3, 3]))
        if h > best_h:
            best, best_h = c, h
    return best


def vertebra_chords(posed: Posed) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Vertebra -> (origin, superior end) in ground: the chord its cylinder is drawn on."""
    model, children = posed.model, children_of(posed.model)
    parent = {j.child: j.parent for j in model.sidecar.joints}
    chords = {}
    for v in model.bodies:
        if not is_vertebra(v):
            continue
        o = posed.origin(v)
        up = superior_neighbour(posed, v, children.get(v, []))
        if up is not None:
            chords[v] = (o, posed.origin(up))
        else:  # the top vertebra of a model without a head: the spacing below, along its y
            below = np.linalg.norm(o - posed.origin(parent[v])) if v in parent else 0.03
            chords[v] = (o, o + posed.placements[v][:3, 1] * max(below, MIN_BONE_M))
    return chords


def vertebrae(posed: Posed, chords) -> list[SceneObject]:
    out = []
    for v, (a, b) in chords.items():
        spacing = float(np.linalg.norm(b - a))
        t = placement_along((a + b) / 2, b - a, posed.placements[v][:3, 0])
        size = (VERTEBRA_HEIGHT * spacing, VERTEBRA_RADIUS * spacing)
        out.append(
            SceneObject(f"spine/vertebrae/{v}", "cylinder", size, t, colors.VERTEBRA, body=v)
        )
    return out


def discs(
    posed: Posed,
    chords,
    colours: dict[str, tuple] | None = None,
    values: dict[str, float] | None = None,
) -> list[SceneObject]:
    """One disc per intervertebral joint, at the superior vertebra's origin; ``colours`` and
    ``values`` by joint name (default: a fixed colour, no value)."""
    out = []
    for j in intervertebral_joints(posed.model):
        sides = [chords[b] for b in (j.child, j.parent) if b in chords]
        if not sides:
            continue
        spacing = float(np.mean([np.linalg.norm(b - a) for a, b in sides]))
        a, b = sides[0]
        t = placement_along(posed.origin(j.child), b - a, posed.placements[j.child][:3, 0])
        size = (DISC_HEIGHT * spacing, VERTEBRA_RADIUS * spacing)
        color = (colours or {}).get(j.name, colors.DISC_FIXED)
        value = (values or {}).get(j.name)
        out.append(
            SceneObject(
                f"spine/discs/{j.name}", "cylinder", size, t, color, body=j.child, value=value
            )
        )
    return out


def rib_points(local: np.ndarray) -> np.ndarray:
    """A rib's polyline in its frame: the origin (costovertebral joint), then the points
    ordered by angle around the thorax (centre half-way to the rib's most anterior point),
    averaged in :data:`RIB_BINS` angular bins."""
    pts = local[np.linalg.norm(local, axis=1) > MIN_BONE_M]
    if len(pts) == 0:
        return np.zeros((1, 3))
    side = np.sign(np.mean(pts[:, 2])) or 1.0
    x_mid = 0.5 * max(float(pts[:, 0].max()), 0.0)
    angle = np.arctan2(pts[:, 0] - x_mid, side * pts[:, 2])
    edges = np.linspace(angle.min(), angle.max() + 1e-9, RIB_BINS + 1)
    bins = np.digitize(angle, edges) - 1
    means = [pts[bins == k].mean(axis=0) for k in range(RIB_BINS) if np.any(bins == k)]
    return np.vstack([np.zeros(3), *means])


def ribs(posed: Posed, attachments, children) -> list[SceneObject]:
    out = []
    for rib in (b for b in posed.model.bodies if RIB.match(b)):
        t = posed.placements[rib]
        local = [attachments.get(rib, np.zeros((0, 3)))]
        for c in children.get(rib, []):  # child frames (the sternum on rib 1)
            local.append(((posed.origin(c) - t[:3, 3]) @ t[:3, :3])[None, :])
        pts = posed.to_ground(rib, rib_points(np.vstack(local)))
        for k in range(len(pts) - 1):
            out.append(
                capsule(
                    f"skeleton/ribs/{rib}/{k}", pts[k], pts[k + 1], RIB_RADIUS_M, colors.BONE, rib
                )
            )
    return out


def sternum(posed: Posed, attachments) -> list[SceneObject]:
    """A box over the sternum's attachment points: midline at their mean z, spanning their
    height, a tenth of that thick and a third wide."""
    body = "sternum"
    if body not in posed.placements or len(attachments.get(body, ())) < 2:
        return []
    local = attachments[body]
    lo, hi = local.min(axis=0), local.max(axis=0)
    length = float(hi[1] - lo[1])
    if length < MIN_BONE_M:
        return []
    centre = np.array([local[:, 0].mean(), (lo[1] + hi[1]) / 2, local[:, 2].mean()])
    t = posed.placements[body].copy()
    t[:3, 3] = posed.to_ground(body, centre)
    size = (0.15 * length, length, 0.3 * length)
    return [SceneObject("skeleton/sternum", "box", size, t, colors.BONE, body=body)]


def pelvis_rim(posed: Posed, children) -> list[SceneObject]:
    """Capsules hip-ASIS-PSIS-PSIS-ASIS-hip through the pelvis markers (rasi, rpsi, lpsi,
    lasi, case-insensitive) when the model has all four."""
    markers = {k.lower(): v for k, v in posed.markers.items()}
    if "pelvis" not in posed.placements or not all(m in markers for m in PELVIS_MARKERS):
        return []
    hips = sorted(
        (c for c in children.get("pelvis", []) if c.lower().startswith("femur")),
        key=lambda c: -posed.origin(c)[2],  # right (+z) first
    )
    chain = [markers[m] for m in PELVIS_MARKERS]
    if len(hips) == 2:
        chain = [posed.origin(hips[0]), *chain, posed.origin(hips[1])]
    return [
        capsule(f"skeleton/pelvis/rim/{k}", chain[k], chain[k + 1], 0.006, colors.BONE, "pelvis")
        for k in range(len(chain) - 1)
    ]


def head(posed: Posed) -> list[SceneObject]:
    """A skull sphere touching the ``vertex`` marker, radius HEAD_RADIUS x its distance from the
    head's joint, and a neck from that joint to the sphere."""
    vertex = next((v for k, v in posed.markers.items() if k.lower() == "vertex"), None)
    link = next((m.link for m in posed.model.sidecar.markers if m.name.lower() == "vertex"), None)
    if vertex is None or link is None:
        return []
    base = posed.origin(link)
    d = float(np.linalg.norm(vertex - base))
    if d < MIN_BONE_M:
        return []
    r = HEAD_RADIUS * d
    centre = vertex - r * (vertex - base) / d
    t = posed.placements[link].copy()
    t[:3, 3] = centre
    return [
        SceneObject("skeleton/head/skull", "sphere", (r,), t, colors.BONE, body=link),
        capsule("skeleton/head/neck", base, centre, 0.25 * r, colors.BONE, link),
    ]


def bones(posed: Posed, children, skip: set[str]) -> list[SceneObject]:
    """Capsules from each body's origin to each child's (``skeleton/bones/<body>``, or
    ``<body>/<child>`` for a body with several), and from a body with none to twice its
    centre of mass."""
    com = centres_of_mass(posed.model)
    out = []
    for b in posed.model.bodies:
        if b in skip:
            continue
        kids = [
            c
            for c in children.get(b, [])
            if not (RIB.match(c) or VIRTUAL.match(c))
            and np.linalg.norm(posed.origin(c) - posed.origin(b)) > MIN_BONE_M
        ]
        ends = [(c, posed.origin(c)) for c in kids]
        if not ends and np.linalg.norm(com.get(b, np.zeros(3))) > 2 * MIN_BONE_M:
            ends = [("", posed.to_ground(b, 2 * com[b]))]
        for c, end in ends:
            name = f"skeleton/bones/{b}" if len(ends) == 1 else f"skeleton/bones/{b}/{c}"
            length = float(np.linalg.norm(end - posed.origin(b)))
            out.append(capsule(name, posed.origin(b), end, bone_radius(length), colors.BONE, b))
    return out


def skeleton(posed: Posed, disc_colours=None, disc_values=None) -> list[SceneObject]:
    """Every skeleton object of a posed model (see the module docstring)."""
    model = posed.model
    children = children_of(model)
    attachments = attachment_points(model)
    chords = vertebra_chords(posed)
    head_objects = head(posed)
    skip = {b for b in model.bodies if is_vertebra(b) or RIB.match(b) or VIRTUAL.match(b)}
    skip.add("sternum")
    if head_objects:
        skip.add(head_objects[0].body)
    return [
        *vertebrae(posed, chords),
        *discs(posed, chords, disc_colours, disc_values),
        *ribs(posed, attachments, children),
        *sternum(posed, attachments),
        *pelvis_rim(posed, children),
        *bones(posed, children, skip),
        *head_objects,
    ]
