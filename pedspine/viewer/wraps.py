"""Wrap surfaces and wrapped muscle paths in the viewer's scene.

A muscle with wraps (sidecar format 2) is drawn along its wrapped path: the straight segments and
every arc sampled on its surface (:meth:`pedspine.muscles.wrapping.path.WrappedPath.drawn_points_m`,
OpenSim's tangent points and arcs). With ``show_wrap_surfaces`` the surfaces themselves are drawn,
half transparent, under ``wrap_surfaces/<name>``: a cylinder (its axis, the surface frame's z, along
the object's y), a sphere, an ellipsoid (semi-axes along the object's x, y, z = the surface
frame's), and a torus as a wire winding over its tube (a polyline on the torus surface; meshcat
has no torus primitive). A torus' drawn arc lies on the large cylinder OpenSim wraps over in its
place (docs/wrapping.md), not on the torus.
"""

from __future__ import annotations

import numpy as np

from ..frame import Frame
from ..muscles.wrapping.muscle import muscle_wrapped_path, wrap_surface
from ..muscles.wrapping.segment import surface_placement
from ..sidecar import MuscleSpec, WrapSurfaceSpec
from . import colors
from .objects import SceneObject

WRAP_SURFACE_OPACITY = 0.4
TORUS_WIRE_PX = 1.0
#: a torus' wire: turns round the tube per turn round the ring, and points per tube turn
TORUS_TUBE_TURNS = 24
TORUS_POINTS_PER_TURN = 16
#: the object's y axis onto the surface frame's z (a cylinder's axis): a rotation about x by 90 deg
Y_TO_Z = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])


def wrapped_points_m(frame: Frame, muscle: MuscleSpec) -> np.ndarray:
    """(k, 3) ground points (m) of a muscle's drawn wrapped path: active points, tangent points
    and arc samples."""
    return muscle_wrapped_path(frame, muscle).drawn_points_m()


def surface_placement_in_ground(frame: Frame, spec: WrapSurfaceSpec) -> np.ndarray:
    """4x4 placement surface frame -> ground at the frame."""
    i = frame.layout.index(spec.link, frame.model)
    rot, origin = surface_placement(
        wrap_surface(spec), frame.body_rotations[i], frame.body_origins[i]
    )
    t = np.eye(4)
    t[:3, :3], t[:3, 3] = rot, origin
    return t


def torus_wire_m(inner_radius_m: float, outer_radius_m: float) -> np.ndarray:
    """(k, 3) points on a torus in its frame (ring of radius ``outer_radius_m`` in z = 0, tube of
    radius ``inner_radius_m``), winding round the tube ``TORUS_TUBE_TURNS`` times."""
    n = TORUS_TUBE_TURNS * TORUS_POINTS_PER_TURN + 1
    u = np.linspace(0.0, 2.0 * np.pi, n)
    v = TORUS_TUBE_TURNS * u
    ring = outer_radius_m + inner_radius_m * np.cos(v)
    return np.column_stack([ring * np.cos(u), ring * np.sin(u), inner_radius_m * np.sin(v)])


def surface_object(spec: WrapSurfaceSpec, placement: np.ndarray) -> SceneObject:
    """The scene object of one wrap surface placed (surface frame -> ground) at ``placement``."""
    name, d = f"wrap_surfaces/{spec.name}", spec.dimensions_m
    common = {"color": colors.WRAP_SURFACE, "body": spec.link, "opacity": WRAP_SURFACE_OPACITY}
    if spec.kind == "cylinder":
        t = placement.copy()
        t[:3, :3] = placement[:3, :3] @ Y_TO_Z
        return SceneObject(name, "cylinder", (d[1], d[0]), t, **common)
    if spec.kind == "sphere":
        return SceneObject(name, "sphere", (d[0],), placement, **common)
    if spec.kind == "ellipsoid":
        return SceneObject(name, "ellipsoid", tuple(d), placement, **common)
    wire = torus_wire_m(d[0], d[1])
    common["opacity"] = 1.0
    return SceneObject(name, "polyline", (TORUS_WIRE_PX,), placement, points_m=wire, **common)


def wrap_surface_objects(frame: Frame) -> list[SceneObject]:
    """Every wrap surface of the model, placed at the frame (none for a format-1 sidecar)."""
    return [
        surface_object(s, surface_placement_in_ground(frame, s))
        for s in frame.model.sidecar.wrap_surfaces
    ]
