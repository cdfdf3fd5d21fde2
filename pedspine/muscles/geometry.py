"""Batched muscle geometry: path lengths and moment arms of every muscle at a frame.

Moment arms are geometric, ``r = -dL/dq`` (m for rotational, dimensionless for translational
coordinates), for every muscle and independent coordinate, read from the frame's spatial
Jacobian (:class:`pedspine.frame.Frame`). A path point k at ground position ``p_k`` moves with
``J_k = Jv - [p_k]x Jw`` on the joint columns that move its body (``Jv``, ``Jw``: linear and
angular parts of Pinocchio's world-frame joint Jacobian), and ``dL/dq = sum_k c_k . J_k`` with
``c_k = u_in - u_out`` the unit vectors of the segments that end and start at k. Grouping the
points of a muscle by body gives one spatial force per (muscle, body) pair about the ground
origin, ``w = [sum c_k; sum p_k x c_k]``, and ``dL/dq = sum_b w_b . J[:, columns moving b]``,
evaluated only on the pattern's entries (each a short sum over the muscle's pairs whose body
the coordinate moves, precomputed as flat index arrays). Moving points add
``c_k . R_b dloc/dq`` on their own coordinate; mimic columns fold into their coordinate.

The matrix is returned as ``scipy.sparse.csr_matrix`` (muscles x coordinates) whose pattern
follows the skeleton: a muscle has entries only on the coordinates between the bodies it
attaches to (those that move some but not all of its points), plus the coordinates that drive
its moving points. The same pass gives the force each path point receives per newton of its
muscle's tension (``-c_k``), which the spinal loads read.

Muscles with wraps in the sidecar take their wrapped path instead (:mod:`.wrapped_geometry`,
OpenSim 4.6's): its length, and OpenSim's pulls per newton of tension grouped into the same
(muscle, body) spatial forces, a wrap surface's body being one of the muscle's pairs (it
receives the pulls at the tangent points); the moment arms and spinal loads then follow from
those pairs as above. ``MuscleGeometry(model, wrapping=False)`` ignores every wrap.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from ..frame import Frame
from ..model import Model
from ..sparse_pattern import pattern_template, with_data
from ..spatial import wrenches
from ..threads import single_threaded
from .wrapped_geometry import (
    CompiledWraps,
    WrappedPaths,
    split_compiled,
    wrapped_forces,
    wrapping_muscles,
)
from .wrapping.path import WrappedPath


@dataclass(frozen=True)
class MuscleGeometryState:
    """Muscle geometry at one frame.

    Attributes:
        lengths_m: (n_muscles,) path lengths.
        moment_arms: sparse (n_muscles, n_coordinates) ``-dL/dq``, columns in
            ``model.independent_coordinates`` order (m or m/m); empty when not asked for.
        points_in_ground_m: (n_points, 3) all path points (inactive ones included).
        active: (n_points,) which points are part of the paths at this pose.
        point_force_per_tension: (n_points, 3) force (N, ground axes) each path point receives
            per newton of its muscle's tension (zero for inactive points).
        pair_wrench_per_tension: (n_pairs, 6) ``[force_N, moment_Nm]`` (ground axes, moment
            about the ground origin) the path points of each (muscle, body) pair apply to
            the body per newton of tension (pairs: :attr:`MuscleGeometry.pair_muscle_index`;
            a wrapping muscle's include its wrap surfaces' bodies, which receive the pulls at
            the tangent points).
        wrapped_paths: the wrapped path of every muscle with wraps, by muscle index (its
            tangent points, arcs and the forces they receive: :mod:`.wrapped_geometry`); such a
            muscle's ``point_force_per_tension`` rows hold its path points' share only.
    """

    lengths_m: np.ndarray
    moment_arms: sp.csr_matrix
    points_in_ground_m: np.ndarray
    active: np.ndarray
    point_force_per_tension: np.ndarray
    pair_wrench_per_tension: np.ndarray | None = None
    wrapped_paths: Mapping[int, WrappedPath] | None = None

    def lengthening_speeds_m_s(self, velocity: np.ndarray) -> np.ndarray:
        """(n_muscles,) each path's lengthening speed (m/s) at coordinate speeds ``velocity``
        (``model.independent_coordinates`` order, rad/s or m/s): dL/dt = -moment_arms @ qdot."""
        return -(self.moment_arms @ np.asarray(velocity, dtype=float))


@dataclass(frozen=True)
class _PathLayout:
    """Flat arrays of every path point (muscles in sidecar order, points in path order)."""

    muscle_of: np.ndarray
    body_of: np.ndarray  # index into the frame's body arrays (Model.kinematic_layout)
    location_m: np.ndarray  # in the body frame (moving points: filled per frame)
    conditional: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]  # point, coord, lo, hi
    moving: tuple[tuple[int, object], ...]


def _path_layout(model: Model) -> _PathLayout:
    body_index = model.kinematic_layout.body_index
    names = [c.name for c in model.sidecar.coordinates]
    muscle_of, body_of, loc = [], [], []
    cond: list[tuple[int, int, float, float]] = []
    moving: list[tuple[int, object]] = []
    for mi, m in enumerate(model.sidecar.muscles):
        for p in m.path:
            k = len(muscle_of)
            muscle_of.append(mi)
            body_of.append(body_index[p.link])
            loc.append(p.location_m if p.location_m is not None else np.zeros(3))
            if p.kind == "conditional":
                lo, hi = p.active_range_si
                cond.append((k, names.index(p.coordinate), lo, hi))
            elif p.kind == "moving":
                moving.append((k, p))
    cond_arrays = tuple(np.array([c[i] for c in cond], dtype=float) for i in range(4))
    return _PathLayout(
        np.array(muscle_of, dtype=int),
        np.array(body_of, dtype=int),
        np.array(loc, dtype=float).reshape(-1, 3),
        (cond_arrays[0].astype(int), cond_arrays[1].astype(int), cond_arrays[2], cond_arrays[3]),
        tuple(moving),
    )


class MuscleGeometry:
    """Precomputed path-point layout and moment-arm pattern of a model; :meth:`at` evaluates
    a frame."""

    def __init__(self, model: Model, *, wrapping: bool = True, compiled: bool = True):
        """``wrapping`` False: every muscle as straight segments between its path points, its
        wraps ignored (how pedspine computed every muscle before wrapping; for comparisons).
        ``compiled`` False: every wrapping muscle by the muscle-by-muscle reference path
        (:mod:`.wrapped_geometry`; the same numbers, slower: for comparisons)."""
        self._compile = compiled
        self.model = model
        layout = model.kinematic_layout
        self.n_muscles = len(model.sidecar.muscles)
        self.coordinates = model.independent_coordinates
        self.n_coordinates = len(self.coordinates)
        self._col = {c: i for i, c in enumerate(self.coordinates)}
        self._paths = _path_layout(model)
        self._wrapping = wrapping_muscles(model, self._paths.muscle_of) if wrapping else ()
        self._wrapping_by_muscle = {w.muscle: w for w in self._wrapping}  # (read, never changed)
        # the coordinate column each extended Jacobian column drives
        fold = layout.column_to_coordinate
        self._ext_col = np.argmax(fold != 0, axis=1)
        self._ext_scale = fold[np.arange(fold.shape[0]), self._ext_col]
        self._set_pairs()
        self._set_compiled()
        self._set_pattern()
        self._set_sums()
        self._set_moving()

    # -- layout (once per model) ------------------------------------------------------------
    def _set_pairs(self) -> None:
        """(muscle, body) pairs: one spatial force each."""
        paths = self._paths
        keys = list(zip(paths.muscle_of.tolist(), paths.body_of.tolist(), strict=True))
        surfaces = [(w.muscle, b) for w in self._wrapping for b in w.surface_bodies.tolist()]
        self._pairs = sorted(set(keys) | set(surfaces))
        index = {p: i for i, p in enumerate(self._pairs)}
        # per wrapping muscle: the pair row of each body (-1: not one of its bodies), and its
        # own rows
        n_bodies = len(self.model.kinematic_layout.body_index)
        self._wrap_pair_rows = []
        for w in self._wrapping:
            rows = np.full(n_bodies, -1, dtype=int)
            for (m, b), i in index.items():
                if m == w.muscle:
                    rows[b] = i
            self._wrap_pair_rows.append((rows, rows[rows >= 0]))
        n_points = len(keys)
        self._point_to_pair = sp.csr_matrix(
            (np.ones(n_points), ([index[k] for k in keys], np.arange(n_points))),
            shape=(len(self._pairs), n_points),
        )

    def _set_compiled(self) -> None:
        """The wrapping muscles split into the compiled ones (one call per frame) and those
        that take the muscle-by-muscle path."""
        compiled, by_muscle = split_compiled(self._wrapping)
        if not self._compile:
            compiled, by_muscle = [], list(range(len(self._wrapping)))
        self._compiled = None
        if compiled:
            self._compiled = CompiledWraps(
                [self._wrapping[k] for k in compiled],
                [self._wrap_pair_rows[k][0] for k in compiled],
                self.model.kinematic_layout.body_index,
            )
        self._by_muscle = [(self._wrapping[k], self._wrap_pair_rows[k]) for k in by_muscle]

    def _coordinates_moving(self) -> np.ndarray:
        """(n_bodies, n_coordinates) bool: the coordinates whose extended Jacobian columns move
        each body."""
        moves = self.model.kinematic_layout.moves_body  # (n_bodies, n_extended_columns)
        out = np.zeros((moves.shape[0], self.n_coordinates), dtype=bool)
        body, ext = np.nonzero(moves)
        out[body, self._ext_col[ext]] = True
        return out

    def _set_pattern(self) -> None:
        """The skeleton's pattern: coordinates that move some but not all of a muscle's bodies
        (its wrap surfaces' included), plus the independent coordinates of its moving points.
        A muscle with several wraps has entries on every coordinate that moves any of its
        bodies: OpenSim directs its pulls between cached tangent points that a later pass may
        have moved (docs/wrapping.md), so they can leave a net couple on the whole muscle,
        and the coordinates above it get (small) moment arms, in OpenSim as here."""
        paths = self._paths
        moving = self._coordinates_moving()
        # the points are in muscle order: muscle mi's are paths.body_of[start[mi]:start[mi + 1]]
        start = np.searchsorted(paths.muscle_of, np.arange(self.n_muscles + 1))
        surface_bodies = {w.muscle: w.surface_bodies for w in self._wrapping}
        rows, cols = [], []
        for mi, m in enumerate(self.model.sidecar.muscles):
            on = paths.body_of[start[mi] : start[mi + 1]]
            bodies = moving[np.concatenate([on, surface_bodies.get(mi, on[:0])])]
            some = bodies.any(axis=0)
            several_wraps = len(m.wraps) > 1 and mi in surface_bodies
            crossed = set(np.flatnonzero(some if several_wraps else some & ~bodies.all(axis=0)))
            for p in m.path:
                if p.kind == "moving":
                    for c in p.coordinates:
                        ind = self._independent_of(c)
                        crossed |= {self._col[ind]} if ind in self._col else set()
            for c in sorted(crossed):
                rows.append(mi)
                cols.append(c)
        self._pattern_rows = np.array(rows, dtype=int)
        pattern = sp.csr_matrix(
            (np.arange(len(rows), dtype=float), (rows, cols)),
            shape=(self.n_muscles, self.n_coordinates),
        )
        self._csr_indptr = pattern.indptr
        self._csr_indices = pattern.indices
        self._arms_template = pattern_template(pattern)  # every frame's moment arms' pattern
        # (muscle, coordinate) -> position of the entry in the CSR arrays
        position = np.empty(len(rows), dtype=int)
        position[pattern.data.astype(int)] = np.arange(len(rows))
        self._pattern_entry = {
            (r, c): int(position[e]) for e, (r, c) in enumerate(zip(rows, cols, strict=True))
        }

    def _set_sums(self) -> None:
        """Each pattern entry (muscle, coordinate) sums ``w_pair . J[:, e]`` over the muscle's
        pairs and the extended columns e of that coordinate that move the pair's body."""
        # every (pair, extended column moving the pair's body), pairs in order, columns
        # ascending, then those whose (muscle, coordinate) is a pattern entry
        pairs = np.array(self._pairs, dtype=int).reshape(-1, 2)
        pair_all, ext_all = np.nonzero(self.model.kinematic_layout.moves_body[pairs[:, 1]])
        entry_of = np.full((self.n_muscles, self.n_coordinates), -1, dtype=int)
        for (r, c), k in self._pattern_entry.items():
            entry_of[r, c] = k
        entry_all = entry_of[pairs[pair_all, 0], self._ext_col[ext_all]]
        keep = entry_all >= 0
        self._sum_entry = entry_all[keep]
        ext = ext_all[keep]
        # only the pairs and columns some term uses enter the product W J (about 2/3 of it)
        self._used_pairs, pair_pos = np.unique(pair_all[keep], return_inverse=True)
        self._used_ext, ext_pos = np.unique(ext, return_inverse=True)
        # position of (pair, extended column) in the flat (used columns, used pairs) product
        self._sum_flat = ext_pos * len(self._used_pairs) + pair_pos
        self._sum_scale = self._ext_scale[ext]

    def _set_moving(self) -> None:
        """Per moving point: (point, spec, value index of its x, y, z coordinates). Per term
        of their moment arms (one per point and coordinate driving it, locked coordinates
        left out): the moving point's position in that list, the point, the pattern entry of
        the independent coordinate, the chain factor, the axes it drives and the rotation
        of the point's own frame into its body's."""
        index = {c: i for i, c in enumerate(self.model.coordinates)}
        moving, terms = [], []
        for j, (k, p) in enumerate(self._paths.moving):
            m = int(self._paths.muscle_of[k])
            moving.append((k, p, tuple(index[c] for c in p.coordinates)))
            rotation = p.frame_rotation if p.frame_rotation is not None else np.eye(3)
            for cn in dict.fromkeys(p.coordinates):
                ind, scale = self._moving_derivative(cn)
                if ind in self._col:
                    axes = np.array([c == cn for c in p.coordinates], dtype=float)
                    entry = self._pattern_entry[(m, self._col[ind])]
                    terms.append((j, k, entry, scale, axes, rotation))
        self._moving = tuple(moving)
        cols = list(zip(*terms, strict=True)) if terms else [()] * 6
        self._moving_terms = (
            *(np.array(col, dtype=int) for col in cols[:3]),
            np.array(cols[3], dtype=float),
            np.array(cols[4], dtype=float).reshape(-1, 3),
            np.array(cols[5], dtype=float).reshape(-1, 3, 3),
        )

    def _independent_of(self, coordinate: str) -> str | None:
        c = self.model.coordinates[coordinate]
        if c.coupling is not None:
            return c.coupling[0]
        return None if c.locked else coordinate

    def _moving_derivative(self, coordinate: str) -> tuple[str, float]:
        """(independent coordinate, d coordinate / d independent) of a moving point's input."""
        c = self.model.coordinates[coordinate]
        if c.coupling is not None:
            return c.coupling[0], c.coupling[1]
        return coordinate, 1.0

    # -- public layout ----------------------------------------------------------------------
    @property
    def point_muscle_index(self) -> np.ndarray:
        """(n_points,) index of the muscle each path point belongs to (points in path order)."""
        return self._paths.muscle_of

    @property
    def moment_arm_pattern(self) -> sp.csr_matrix:
        """(n_muscles, n_coordinates) CSR pattern of every frame's moment arms (ones): their
        ``data`` arrays follow its ``indices`` and ``indptr``."""
        return sp.csr_matrix(
            (np.ones(len(self._csr_indices)), self._csr_indices, self._csr_indptr),
            shape=(self.n_muscles, self.n_coordinates),
        )

    @property
    def pair_muscle_index(self) -> np.ndarray:
        """(n_pairs,) muscle of each (muscle, body) pair of path points."""
        return np.array([m for m, _ in self._pairs], dtype=int)

    @property
    def pair_body_index(self) -> np.ndarray:
        """(n_pairs,) body of each pair, in the frame's body arrays."""
        return np.array([b for _, b in self._pairs], dtype=int)

    @property
    def bodies(self) -> tuple[str, ...]:
        """Body names in the order of :attr:`point_body_index` (the ground link last)."""
        return tuple(self.model.kinematic_layout.body_index)

    @property
    def point_body_index(self) -> np.ndarray:
        """(n_points,) index of the body each path point is fixed to, in the frame's body
        arrays (``model.kinematic_layout.body_index``)."""
        return self._paths.body_of

    # -- one frame --------------------------------------------------------------------------
    def at(self, frame: Frame | np.ndarray, *, with_moment_arms: bool = True):
        """Lengths, point forces per tension (and moment arms) at a frame, or at a
        configuration q (a new :class:`~pedspine.frame.Frame` of it).

        BLAS runs single-threaded inside (:func:`pedspine.threads.single_threaded`): its small
        products cost more in waking a thread pool than in arithmetic."""
        with single_threaded():
            return self._at(frame, with_moment_arms)

    def _at(self, frame: Frame | np.ndarray, with_moment_arms: bool):
        if not isinstance(frame, Frame):
            frame = Frame(self.model, frame)
        if frame.model is not self.model:
            from ..exceptions import ModelMismatchError

            raise ModelMismatchError("the frame is of another model than this muscle geometry")
        paths = self._paths
        loc, dloc = self._locations(frame.coordinate_values_si)
        b = paths.body_of
        points = frame.points_in_ground(b, loc)
        active = self._active(frame.coordinate_values_si, len(points))
        lengths, c = self._segments(points, active)
        # spatial force of each (muscle, body) pair about the ground origin (-: on the body)
        w = self._point_to_pair @ wrenches(points, c)
        wrapped = (
            self._apply_wraps(frame, points, active, lengths, c, w) if self._wrapping else None
        )
        if with_moment_arms:
            arms = self._moment_arms(frame, w, c, active, dloc)
        else:
            arms = sp.csr_matrix((self.n_muscles, self.n_coordinates))
        return MuscleGeometryState(lengths, arms, points, active, -c, -w, wrapped)

    def _apply_wraps(self, frame: Frame, points, active, lengths, c, w) -> WrappedPaths:
        """Replace the wrapping muscles' straight-line lengths, point terms ``c`` and pair
        spatial forces ``w`` (in place) by their wrapped paths' (:mod:`.wrapped_geometry`)."""
        body_of = self._paths.body_of
        if self._compiled is not None:
            self._compiled.apply(frame, points, active, body_of, lengths, c, w)
        built = {}
        for wm, (rows, own) in self._by_muscle:
            s = wm.points
            f = wrapped_forces(frame, wm, points[s], active[s], body_of[s])
            lengths[wm.muscle] = f.path.length_m
            c[s] = -f.path_point_forces
            w[own] = 0.0
            w[rows[f.bodies]] = -f.body_wrenches
            built[wm.muscle] = f.path
        return WrappedPaths(frame, self._wrapping_by_muscle, points, active, built)

    def _segments(self, points: np.ndarray, active: np.ndarray):
        """Path lengths and ``c = u_in - u_out`` at every point (zero when inactive), from
        the consecutive active points: pairs of two muscles' points are masked out."""
        muscle_of = self._paths.muscle_of
        every = bool(active.all())  # no gather nor scatter then (the same numbers)
        idx = np.arange(len(points)) if every else np.flatnonzero(active)
        first = muscle_of[idx[:-1]]
        same = first == muscle_of[idx[1:]]
        on_path = points if every else points[idx]
        d = on_path[1:] - on_path[:-1]
        seg_len = segment_lengths(d)
        same_f = same.astype(float)  # 1 or 0: the products of the bool mask, cast once
        lengths = np.bincount(first, weights=seg_len * same_f, minlength=self.n_muscles)
        u = d / np.where(same, seg_len, 1.0)[:, None]
        u *= same_f[:, None]  # zero between two muscles
        c_on_path = np.zeros_like(on_path)
        c_on_path[1:] += u
        c_on_path[:-1] -= u
        if every:
            return lengths, c_on_path
        c = np.zeros_like(points)
        c[idx] = c_on_path
        return lengths, c

    def _locations(self, values: np.ndarray):
        """Point locations in their body frames (moving points evaluated) and the slopes of
        the moving points' functions, (n_moving, 3) (None without moving points)."""
        loc = self._paths.location_m
        if not self._moving:
            return loc, None
        loc = loc.copy()
        vals = values.tolist()
        slopes = []
        for k, p, index in self._moving:
            loc[k], slope = _moving_location(p, [vals[i] for i in index])
            slopes.append(slope)
        return loc, np.array(slopes)

    def _active(self, values: np.ndarray, n_points: int) -> np.ndarray:
        point, coord, lo, hi = self._paths.conditional
        active = np.ones(n_points, dtype=bool)
        cv = values[coord]
        active[point] = (lo <= cv) & (cv <= hi)
        return active

    def _moment_arms(self, frame: Frame, w, c, active, dloc) -> sp.csr_matrix:
        # every pair's w . J[:, e] at once (a small dense product: J' W', its long rows the
        # faster way round for BLAS), then the pattern's terms
        jac_t = np.ascontiguousarray(frame.jacobian_extended[:, self._used_ext].T)
        product = jac_t @ np.ascontiguousarray(np.take(w, self._used_pairs, axis=0).T)
        terms = np.take(product.ravel(), self._sum_flat)
        terms *= self._sum_scale
        dl = np.bincount(self._sum_entry, weights=terms, minlength=len(self._pattern_rows))
        if dloc is not None and len(self._moving_terms[0]):
            dl += self._moving_point_terms(frame, c, active, dloc)
        return with_data(self._arms_template, -dl)

    def _moving_point_terms(self, frame: Frame, c, active, slopes) -> np.ndarray:
        """dL/dq entries of the moving points' own motion, ``c_k . R_b dloc/dq`` (zero for
        inactive points), summed per pattern entry."""
        j, k, entry, scale, axes, rotation = self._moving_terms
        dloc = np.einsum("gij,gj->gi", rotation, slopes[j] * axes)  # in the body frame
        rot = frame.body_rotations[self._paths.body_of[k]]
        terms = scale * np.einsum("gi,gi->g", c[k], np.einsum("gij,gj->gi", rot, dloc))
        return np.bincount(entry, terms * active[k], minlength=len(self._pattern_rows))


def segment_lengths(d: np.ndarray) -> np.ndarray:
    """(n,) lengths of (n, 3) vectors: ``np.linalg.norm(d, axis=1)`` bit for bit (its
    ``sqrt((d0 d0 + d1 d1) + d2 d2)``, the same products summed in the same order) without its
    temporaries."""
    d0, d1, d2 = d[:, 0], d[:, 1], d[:, 2]
    return np.sqrt(d0 * d0 + d1 * d1 + d2 * d2)


def _moving_location(p, values: list[float]) -> tuple[np.ndarray, np.ndarray]:
    """Location in the link frame of a moving point, and the slope of each axis' function
    (in the point's own frame), at the values of its x, y, z coordinates."""
    xyz = np.array([float(f.value(x)) for f, x in zip(p.functions, values, strict=True)])
    slopes = np.array([float(f.derivative(x)) for f, x in zip(p.functions, values, strict=True)])
    if p.frame_rotation is not None:
        xyz = p.frame_rotation @ xyz + p.frame_translation_m
    return xyz, slopes
