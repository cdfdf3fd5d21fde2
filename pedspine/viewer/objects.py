"""The scene description of the viewer: named primitives with a size, a placement and a colour.

No meshcat here: a :class:`Scene` is plain data, built by :func:`pedspine.viewer.scene.build_scene`
and drawn by :mod:`pedspine.viewer.meshcat_view` (or tested without a browser).

Frames and units: every transform is the 4x4 placement object -> ground in the model's ground
frame (OpenSim's: Y up, X anterior, Z to the right), lengths in m. Primitive conventions:

* ``cylinder`` and ``capsule``: axis along the object's y, centred on its origin; size
  ``(length_m, radius_m)`` (a capsule is the cylinder plus a sphere of the same radius at each
  end, its length excludes the end caps).
* ``sphere``: size ``(radius_m,)``; ``box``: size ``(x_m, y_m, z_m)``, centred;
  ``ellipsoid``: size ``(a_m, b_m, c_m)``, semi-axes along the object's x, y, z, centred.
* ``arrow``: along the object's y from its origin (tail) to ``length_m`` (head); size
  ``(length_m, shaft_radius_m)``.
* ``polyline``: ``points_m`` (k, 3) in the object frame (the identity for muscles: ground);
  size ``(line_width_px,)``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..exceptions import InvalidValueError, UnknownNameError
from .colors import RGB

KINDS = ("cylinder", "capsule", "sphere", "box", "ellipsoid", "polyline", "arrow")


@dataclass(frozen=True)
class SceneObject:
    """One drawn primitive.

    Attributes:
        name: slash-separated path, e.g. ``"skeleton/vertebrae/lumbar3"`` (meshcat's tree).
        kind: one of :data:`KINDS`.
        size: see the module docstring (m, except a polyline's width in pixels).
        transform: (4, 4) placement object -> ground.
        color: RGB in [0, 1].
        points_m: (k, 3) polyline points in the object frame; None for solids.
        body: the body it is drawn on ("" for overlays that belong to none).
        value: the quantity its colour or size shows (activation, compression N, force N).
        opacity: 1 opaque ... 0 invisible (wrap surfaces are drawn half transparent).
    """

    name: str
    kind: str
    size: tuple[float, ...]
    transform: np.ndarray
    color: RGB
    points_m: np.ndarray | None = None
    body: str = ""
    value: float | None = None
    opacity: float = 1.0

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise InvalidValueError(
                f"kind of scene object {self.name!r}", self.kind, f"one of {KINDS}"
            )


@dataclass(frozen=True)
class LegendItem:
    """One entry of the legend: a colour ramp (``stops``: value label and colour) or a note.

    Attributes:
        title: e.g. ``"muscle activation"``.
        stops: (label, colour) pairs, lowest first; empty for a plain note.
        note: text shown under the title.
    """

    title: str
    stops: tuple[tuple[str, RGB], ...] = ()
    note: str = ""


@dataclass(frozen=True)
class Scene:
    """Everything the viewer draws for one pose.

    Attributes:
        model_name: the model drawn.
        objects: the primitives, skeleton first, then discs, muscles and arrows.
        legend: what the colours and arrow lengths mean.
        title: one line describing the pose (and the solution, if any).
    """

    model_name: str
    objects: tuple[SceneObject, ...]
    legend: tuple[LegendItem, ...] = ()
    title: str = ""
    _by_name: dict = field(default=None, init=False, repr=False, compare=False)  # type: ignore

    def __post_init__(self) -> None:
        by_name = {o.name: o for o in self.objects}
        if len(by_name) != len(self.objects):
            names = [o.name for o in self.objects]
            twice = sorted({n for n in names if names.count(n) > 1})
            raise InvalidValueError("scene object names", twice, "unique names")
        object.__setattr__(self, "_by_name", by_name)

    def object(self, name: str) -> SceneObject:
        try:
            return self._by_name[name]
        except KeyError:
            raise UnknownNameError("scene object", name, self._by_name) from None

    def under(self, prefix: str) -> tuple[SceneObject, ...]:
        """Objects whose name starts with ``prefix + "/"``, in scene order."""
        return tuple(o for o in self.objects if o.name.startswith(prefix.rstrip("/") + "/"))

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(o.name for o in self.objects)

    def bounds_m(self) -> tuple[np.ndarray, np.ndarray]:
        """(lowest, highest) corner of the objects' axis ends, sphere extents and polyline
        points (ground, m)."""
        pts = [p for o in self.objects for p in extent_points(o)]
        arr = np.array(pts).reshape(-1, 3)
        return arr.min(axis=0), arr.max(axis=0)


def extent_points(o: SceneObject) -> list[np.ndarray]:
    """Points that bound an object roughly (ground, m): its origin, the ends of its axis, a
    sphere's top and bottom, a polyline's points."""
    origin, y = o.transform[:3, 3], o.transform[:3, 1]
    if o.kind in ("cylinder", "capsule"):
        return [origin - y * o.size[0] / 2, origin + y * o.size[0] / 2]
    if o.kind == "arrow":
        return [origin, origin + y * o.size[0]]
    if o.kind == "sphere":
        up = np.array([0.0, o.size[0], 0.0])
        return [origin - up, origin + up]
    if o.kind == "ellipsoid":
        axes = o.transform[:3, :3] * np.asarray(o.size)
        return [origin + s * axes[:, k] for k in range(3) for s in (-1.0, 1.0)]
    if o.kind == "polyline" and o.points_m is not None and len(o.points_m):
        return list(o.points_m @ o.transform[:3, :3].T + origin)
    return [origin]
