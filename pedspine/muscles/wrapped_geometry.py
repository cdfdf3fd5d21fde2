"""The wrapping muscles of a batched :class:`~pedspine.muscles.geometry.MuscleGeometry`.

A muscle with wraps in the sidecar gets its path from :func:`~pedspine.muscles.wrapping.
wrapped_path` (OpenSim 4.6's ``GeometryPath``), once per muscle and frame, on the path points
the batched geometry has already placed in ground. Its length is the wrapped path's; its point
forces per newton of tension are OpenSim's (:func:`~pedspine.muscles.wrapping.
point_forces_per_tension`: along each straight segment between points of different bodies,
nothing along an arc); the two tangent points of a wrap are fixed to the surface's body, so the
surface's body receives the pulls of the two straight segments that leave the surface. Grouped
per (muscle, body) pair -- the surfaces' bodies are pairs of the muscle whether it wraps at a
pose or not -- these forces are the spatial forces the moment arms (OpenSim's definition, the
generalised force of a unit tension) and the spinal loads read, so inverse dynamics and the
intervertebral loads see the same forces.

The muscles whose wraps are all cylinders and ellipsoids take one compiled call per frame for
all of them (:mod:`.wrapping.batched`, :class:`CompiledWraps`: the same numbers as the
muscle-by-muscle path, which stays the reference and builds each
:class:`~.wrapping.path.WrappedPath` when it is first read, :class:`WrappedPaths`). The
muscles without wraps keep the vectorised straight-line path of the geometry.
"""

from __future__ import annotations

import threading
from collections.abc import Iterator, Mapping
from dataclasses import dataclass

import numpy as np

from ..frame import Frame
from ..model import Model
from ..spatial import wrenches
from .wrapping.batched import (
    compiles,
    kernel_arguments,
    kernel_buffers,
    scatter_paths_kernel,
    wrap_tables,
)
from .wrapping.muscle import muscle_wraps
from .wrapping.path import WrappedPath, point_forces_per_tension, wrapped_path
from .wrapping.segment import PathWrap, surface_placement


@dataclass(frozen=True)
class WrappingMuscle:
    """One wrapping muscle's constants in the batched geometry.

    Attributes:
        muscle: index of the muscle (sidecar order).
        points: slice of its path points in the geometry's flat point arrays.
        wraps: its wraps, PathWrapSet order.
        surface_bodies: (n_wraps,) body index of each wrap's surface (frame body arrays).
        links: the link name of each of its path points.
    """

    muscle: int
    points: slice
    wraps: tuple[PathWrap, ...]
    surface_bodies: np.ndarray
    links: tuple[str, ...]


def wrapping_muscles(model: Model, muscle_of: np.ndarray) -> tuple[WrappingMuscle, ...]:
    """The model's muscles that have wraps (``muscle_of``: the muscle of each flat path
    point, points in muscle order)."""
    body_index = model.kinematic_layout.body_index
    start = np.searchsorted(muscle_of, np.arange(len(model.sidecar.muscles) + 1))
    out = []
    for mi, m in enumerate(model.sidecar.muscles):
        wraps = muscle_wraps(model.sidecar, m)
        if not wraps:
            continue
        bodies = np.array([body_index[w.surface.body] for w in wraps], dtype=int)
        links = tuple(p.link for p in m.path)
        out.append(
            WrappingMuscle(mi, slice(int(start[mi]), int(start[mi + 1])), wraps, bodies, links)
        )
    return tuple(out)


@dataclass(frozen=True)
class WrappedForces:
    """A wrapping muscle at one frame: its path, and its point forces per newton of tension
    split into the path points' (``path_point_forces``: (n_path_points, 3), zero for inactive
    points) and the spatial force of each of the muscle's bodies (``body_wrenches``: one
    ``[force, moment about the ground origin]`` row per entry of ``bodies``)."""

    path: WrappedPath
    path_point_forces: np.ndarray
    bodies: np.ndarray
    body_wrenches: np.ndarray


def muscle_path(frame: Frame, muscle: WrappingMuscle, points_m, active) -> WrappedPath:
    """The muscle's wrapped path at the frame (the reference path, :func:`~.wrapping.path.
    wrapped_path`) from its path points in ground."""
    rot, origin = frame.body_rotations, frame.body_origins
    placements = [
        surface_placement(w.surface, rot[b], origin[b])
        for w, b in zip(muscle.wraps, muscle.surface_bodies.tolist(), strict=True)
    ]
    return wrapped_path(points_m, muscle.links, active, muscle.wraps, placements)


def wrapped_forces(
    frame: Frame, muscle: WrappingMuscle, points_m: np.ndarray, active: np.ndarray, body_of
) -> WrappedForces:
    """The muscle's wrapped path at the frame from its path points in ground (``points_m``,
    ``active``, ``body_of``: the muscle's slice of the geometry's arrays), with OpenSim's
    point forces grouped per body."""
    path = muscle_path(frame, muscle, points_m, active)
    forces = point_forces_per_tension(path)
    node_body = _node_bodies(path, body_of.tolist(), muscle.surface_bodies.tolist())
    on_points = np.zeros_like(points_m)
    is_point = path.point_index >= 0
    on_points[path.point_index[is_point]] = forces[is_point]
    bodies = sorted(set(node_body))
    sums = {b: [0.0] * 6 for b in bodies}
    for b, wrench in zip(node_body, wrenches(path.points_m, forces).tolist(), strict=True):
        acc = sums[b]  # node by node, in path order (np.add.at's sums)
        for k in range(6):
            acc[k] += wrench[k]
    body_wrenches = np.array([sums[b] for b in bodies], dtype=float).reshape(-1, 6)
    return WrappedForces(path, on_points, np.array(bodies, dtype=int), body_wrenches)


def _node_bodies(path: WrappedPath, body_of: list[int], surface_bodies: list[int]) -> list[int]:
    """The body (frame body arrays) of each point of the path: a path point's own, a tangent
    point its surface's."""
    return [
        body_of[k] if k >= 0 else surface_bodies[w]
        for k, w in zip(path.point_index.tolist(), path.wrap_index.tolist(), strict=True)
    ]


class CompiledWraps:
    """The compiled muscles of a batched geometry (those whose wraps all
    :func:`~.wrapping.batched.compiles`) and where their outputs go in the geometry's arrays.

    Args:
        muscles: the compiled muscles.
        pair_rows: per muscle, the pair row of each body (-1: not one of its bodies).
        body_index: the model's link name -> frame body index.
    """

    def __init__(self, muscles, pair_rows, body_index: dict[str, int]):
        self.muscles = tuple(muscles)
        self.tables = wrap_tables(self.muscles, body_index)
        rows = np.array(pair_rows, dtype=np.int64).reshape(len(self.muscles), -1)
        self._arguments = (*kernel_arguments(self.tables), self.tables.muscles, rows)
        self._per_thread = threading.local()

    def __getstate__(self) -> dict:
        state = self.__dict__.copy()
        del state["_per_thread"]  # (work arrays: made anew where unpickled)
        return state

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._per_thread = threading.local()

    def apply(self, frame: Frame, points_m, active, body_of, lengths, c, w) -> None:
        """Write the muscles' lengths, point terms ``c`` and pair spatial forces ``w`` (in
        place; the conventions of :meth:`~.geometry.MuscleGeometry.at`) at the frame."""
        scatter_paths_kernel(
            points_m, active, body_of, frame.body_rotations, frame.body_origins,
            *self._arguments, lengths, c, w, self._buffers(len(w)),
        )  # fmt: skip

    def _buffers(self, n_pair_rows: int) -> tuple:
        """The kernel's work arrays, made once per thread (the kernel starts every array it
        reads afresh, so one call's leftovers never reach the next)."""
        buffers = getattr(self._per_thread, "buffers", None)
        if buffers is None or len(buffers[-1]) != n_pair_rows:
            buffers = self._per_thread.buffers = kernel_buffers(self.tables, n_pair_rows)
        return buffers


class WrappedPaths(Mapping):
    """Every wrapping muscle's :class:`~.wrapping.path.WrappedPath` at one frame, by muscle
    index: those already built, and the others built by the reference path
    (:func:`wrapped_forces`) when first read."""

    def __init__(self, frame: Frame, muscles: Mapping, points_m, active, built: dict):
        """``muscles``: the wrapping muscles by muscle index."""
        self._frame, self._points, self._active = frame, points_m, active
        self._muscles = muscles
        self._built = built

    def __getitem__(self, muscle: int) -> WrappedPath:
        if muscle not in self._built:
            m = self._muscles[muscle]  # KeyError for a muscle without wraps, as a dict's
            s = m.points
            self._built[muscle] = muscle_path(self._frame, m, self._points[s], self._active[s])
        return self._built[muscle]

    def __iter__(self) -> Iterator[int]:
        return iter(self._muscles)

    def __len__(self) -> int:
        return len(self._muscles)


def split_compiled(muscles) -> tuple[list[int], list[int]]:
    """(indices of the compiled muscles, of the others) in ``muscles``."""
    flags = [compiles(m.wraps) for m in muscles]
    return [k for k, f in enumerate(flags) if f], [k for k, f in enumerate(flags) if not f]
