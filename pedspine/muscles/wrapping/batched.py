"""Every wrapping muscle of a model at one frame, in one compiled call.

The same algorithm as :func:`~pedspine.muscles.wrapping.path.wrapped_path` (OpenSim 4.6's
``GeometryPath.applyWrapObjects``: passes over the wraps, each tried on every segment of its
``range``, the first mandatory wrap or the shortest detour taken, tangent points cached where
OpenSim reads them) and :func:`~pedspine.muscles.wrapping.path.point_forces_per_tension`, on the
same floating-point operations in the same order, so the two give the same numbers
(``tests/test_compiled_wrapping.py``). The Python version stays the reference: it draws arcs,
covers every surface kind, reports unconverged refinements and builds
:class:`~pedspine.muscles.wrapping.path.WrappedPath`; this one writes what the muscle geometry
reads per frame (lengths, the point terms and the pair spatial forces:
:func:`scatter_paths_kernel`) for the muscles whose wraps are all cylinders and ellipsoids
(:data:`COMPILED_KINDS`), without a Python object per muscle. A muscle with one wrap takes a
direct path (:func:`_single_wrap`); one with several the general bookkeeping (:func:`_apply`).

Tables (:class:`WrapTables`) hold the constants: per muscle its slice of the geometry's path
points and of the wrap rows; per wrap its surface (kind, dimensions, quadrant, placement on its
body, whether active, an id shared by the wraps over one surface) and its ``range``. The kernel
allocates nothing (:func:`~pedspine.compiled.allocation_free_kernel`, compiled without numba's
reference counting): its work arrays come from :func:`kernel_buffers`, made once per thread by
the geometry.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ...compiled import allocation_free_kernel, jitable
from .cylinder import cylinder_solution
from .ellipsoid import METHODS, ellipsoid_buffers, ellipsoid_solution
from .path import COINCIDENT_M, LENGTH_CHANGE_M, MAX_PASSES, check_ranges
from .segment import PathWrap, placement_in_ground, to_ground, to_surface
from .surface import STATUS_CODES
from .triples import NAN3, distance
from .vectors import pairwise_sum, sum_stack

#: the surface kinds this module wraps over (the others take the Python path)
COMPILED_KINDS = ("cylinder", "ellipsoid")
_NO_WRAP, _INSIDE, _WRAPPED, _MANDATORY = STATUS_CODES


@dataclass(frozen=True)
class WrapTables:
    """Constants of the compiled wrapping muscles (``M`` muscles, ``W`` wraps in all).

    Attributes:
        muscles: (M,) muscle indices (sidecar order).
        points: (M, 2) each muscle's [start, stop) in the geometry's flat path points.
        wraps: (M, 2) each muscle's [start, stop) in the wrap rows (PathWrapSet order).
        nodes: (M + 1,) offsets of each muscle's nodes in the outputs (its path points and two
            tangent points per wrap at most).
        kind: (W,) index in :data:`COMPILED_KINDS`.
        dimensions_m: (W, 3) the surface's dimensions (unused ones 0).
        quadrant: (W, 2) axis and sign (0 for "all").
        method: (W,) an ellipsoid's wrapping-plane method, its index in ``METHODS``.
        range: (W, 2) OpenSim's 1-based range (< 1: the first / last point).
        active: (W,) the surface is active.
        surface: (W,) an id shared by wraps over one surface.
        body: (W,) the surface's body (frame body arrays).
        rotation: (W, 3, 3) surface axes in its body's axes.
        translation_m: (W, 3) the surface origin in its body.
    """

    muscles: np.ndarray
    points: np.ndarray
    wraps: np.ndarray
    nodes: np.ndarray
    kind: np.ndarray
    dimensions_m: np.ndarray
    quadrant: np.ndarray
    method: np.ndarray
    range: np.ndarray
    active: np.ndarray
    surface: np.ndarray
    body: np.ndarray
    rotation: np.ndarray
    translation_m: np.ndarray


def compiles(wraps: Sequence[PathWrap]) -> bool:
    """Whether a muscle with these wraps takes the compiled path."""
    return bool(wraps) and all(w.surface.kind in COMPILED_KINDS for w in wraps)


def wrap_tables(muscles: Sequence, body_index: dict[str, int]) -> WrapTables:
    """Tables of ``muscles`` (:class:`~pedspine.muscles.wrapped_geometry.WrappingMuscle`
    items whose wraps all :func:`compiles`)."""
    for m in muscles:
        check_ranges(m.wraps, m.points.stop - m.points.start)
    wraps = [w for m in muscles for w in m.wraps]
    surface_ids = {name: i for i, name in enumerate(dict.fromkeys(w.surface.name for w in wraps))}
    counts = np.array([len(m.wraps) for m in muscles], dtype=np.int64)
    n_points = np.array([m.points.stop - m.points.start for m in muscles], dtype=np.int64)
    wrap_start = np.r_[0, np.cumsum(counts)].astype(np.int64)
    dims = np.zeros((len(wraps), 3))
    for k, w in enumerate(wraps):
        dims[k, : len(w.surface.dimensions_m)] = w.surface.dimensions_m
    return WrapTables(
        muscles=np.array([m.muscle for m in muscles], dtype=np.int64),
        points=np.array([[m.points.start, m.points.stop] for m in muscles], dtype=np.int64),
        wraps=np.c_[wrap_start[:-1], wrap_start[1:]].astype(np.int64),
        nodes=np.r_[0, np.cumsum(n_points + 2 * counts)].astype(np.int64),
        kind=np.array([COMPILED_KINDS.index(w.surface.kind) for w in wraps], dtype=np.int64),
        dimensions_m=dims,
        quadrant=np.array(
            [[w.surface.quadrant.axis, w.surface.quadrant.sign] for w in wraps], dtype=np.int64
        ).reshape(-1, 2),
        method=np.array([METHODS.index(w.method) for w in wraps], dtype=np.int64),
        range=np.array([w.range for w in wraps], dtype=np.int64).reshape(-1, 2),
        active=np.array([w.surface.active for w in wraps], dtype=bool),
        surface=np.array([surface_ids[w.surface.name] for w in wraps], dtype=np.int64),
        body=np.array([body_index[w.surface.body] for w in wraps], dtype=np.int64),
        rotation=np.array([w.surface.rotation for w in wraps], dtype=float).reshape(-1, 3, 3),
        translation_m=np.array([w.surface.translation_m for w in wraps]).reshape(-1, 3),
    )


def kernel_arguments(tables: WrapTables) -> tuple:
    """The tables as the kernels take them (after the frame's five arrays)."""
    t = tables
    surfaces = (t.kind, t.dimensions_m, t.quadrant, t.method, t.range, t.active, t.surface)
    return (t.points, t.wraps, t.nodes, *surfaces, t.body, t.rotation, t.translation_m)


def kernel_buffers(tables: WrapTables, n_pair_rows: int) -> tuple:
    """The work and output arrays of :func:`scatter_paths_kernel` (which allocates nothing):
    (outputs, path, memo, wrap rows, the ellipsoid's buffers, the sum's stack, negated); the
    path's and the memo's sized for the tables' largest muscle (see :func:`_paths`). One set
    serves call after call (in one thread at a time): the kernel starts every array it reads
    afresh, and leaves ``negated`` all False."""
    n_muscles, n_nodes = len(tables.muscles), int(tables.nodes[-1])
    n_wraps = int(np.max(tables.wraps[:, 1] - tables.wraps[:, 0]))
    cap = int(np.max(tables.points[:, 1] - tables.points[:, 0])) + 2 * n_wraps
    memo = MAX_PASSES * n_wraps * cap
    i64, empty = np.int64, np.empty  # (the kernel starts every array it reads afresh)
    outputs = (
        empty(n_muscles), empty(n_muscles, i64), empty(n_nodes, i64), empty(n_nodes, i64),
        empty(n_nodes, i64), empty((n_nodes, 3)), empty((n_nodes, 3)),
    )  # fmt: skip
    path = (
        empty((cap, 2), i64), empty(1, i64), empty((n_wraps, 2, 3)), empty(n_wraps),
        empty((n_wraps, 2), np.bool_), empty((n_wraps, 2, 3)), empty(cap), empty((cap, 3)),
        empty(n_wraps, i64), empty(n_wraps, i64),
    )  # fmt: skip
    memo_arrays = (empty((memo, 7)), empty((memo, 7)), empty((memo, 2), i64), empty(1, i64))
    wrap_rows = (np.empty((n_wraps, 15)), np.empty((n_wraps, 8), i64))
    negated = np.zeros(n_pair_rows, np.bool_)
    return outputs, path, memo_arrays, wrap_rows, ellipsoid_buffers(), sum_stack(), negated


@allocation_free_kernel
def scatter_paths_kernel(
    points, active, body_of, body_rot, body_origin, m_points, m_wraps, m_nodes, kind, dims,
    quadrant, method, wrap_range, surface_active, surface, body, rotation, translation,
    muscles, pair_rows, lengths, c, w, buffers,
):  # fmt: skip
    """Every compiled muscle's path at the frame (its path points in ground ``points``,
    ``active``, ``body_of``: the geometry's flat arrays; the frame's body placements; then
    :func:`kernel_arguments`) written into the geometry's arrays in place: each muscle's length
    (``lengths[muscles[i]]``), its point terms ``c`` (``-force`` at each path point, -0.0 at
    its other points) and its pair spatial forces ``w`` (its own rows, ``pair_rows[i, body]``:
    ``-[f, p x f]`` summed over its nodes in path order, 0 where no node is), as the
    muscle-by-muscle path writes them. ``buffers``: :func:`kernel_buffers` (the kernel
    allocates nothing, so it runs without numba's reference counting, whose atomic counts cost
    more than the arithmetic here)."""
    _paths(
        points, active, body_of, body_rot, body_origin, m_points, m_wraps, m_nodes, kind, dims,
        quadrant, method, wrap_range, surface_active, surface, body, rotation, translation,
        buffers,
    )  # fmt: skip
    own, count, node_point, _, node_body, positions, forces = buffers[0]
    negated = buffers[6]
    for m in range(muscles.shape[0]):
        lengths[muscles[m]] = own[m]
        for k in range(m_points[m, 0], m_points[m, 1]):
            c[k, 0] = c[k, 1] = c[k, 2] = -0.0
        for r in pair_rows[m]:
            if r >= 0:
                for j in range(6):
                    w[r, j] = 0.0
        nodes = range(m_nodes[m], m_nodes[m] + count[m])
        for k in nodes:
            f0, f1, f2 = forces[k, 0], forces[k, 1], forces[k, 2]
            if node_point[k] >= 0:
                c[node_point[k], 0], c[node_point[k], 1], c[node_point[k], 2] = -f0, -f1, -f2
            p0, p1, p2 = positions[k, 0], positions[k, 1], positions[k, 2]
            r = pair_rows[m, node_body[k]]
            w[r, 0] += f0
            w[r, 1] += f1
            w[r, 2] += f2
            w[r, 3] += p1 * f2 - p2 * f1
            w[r, 4] += p2 * f0 - p0 * f2
            w[r, 5] += p0 * f1 - p1 * f0
        for k in nodes:  # each body's sum negated once (the reference's -sum)
            r = pair_rows[m, node_body[k]]
            if not negated[r]:
                negated[r] = True
                for j in range(6):
                    w[r, j] = -w[r, j]
        for k in nodes:
            negated[pair_rows[m, node_body[k]]] = False


@jitable
def _paths(
    points, active, body_of, body_rot, body_origin, m_points, m_wraps, m_nodes, kind, dims,
    quadrant, method, wrap_range, surface_active, surface, body, rotation, translation,
    buffers,
):  # fmt: skip
    """Every muscle's path into ``buffers[0]`` (:func:`kernel_buffers`): (lengths, node
    counts, and per node its path point, wrap row and body (-1: none), position and point
    force per newton of tension, each muscle's nodes from ``m_nodes[m]``)."""
    outputs, path, memo, (wrap_f, wrap_i), surface_buffers, stack, _ = buffers
    lengths, count, node_point, node_wrap, node_body, _, forces = outputs
    for k in range(node_point.shape[0]):  # (the buffers may hold a previous call's nodes)
        node_point[k] = node_wrap[k] = node_body[k] = -1
        forces[k, 0] = forces[k, 1] = forces[k, 2] = 0.0
    seg_len, at = path[6], path[7]
    n_muscles = m_points.shape[0]
    for m in range(n_muscles):
        p0, p1 = m_points[m, 0], m_points[m, 1]
        w0, w1 = m_wraps[m, 0], m_wraps[m, 1]
        for j in range(w1 - w0):
            g = w0 + j
            r, o = placement_in_ground(
                _matrix(body_rot, body[g]), _vector(body_origin, body[g]), _matrix(rotation, g),
                _vector(translation, g),
            )  # fmt: skip
            _set_wrap(wrap_f, wrap_i, j, dims[g], r, o, kind[g], quadrant[g], method[g])
            wrap_i[j, 4], wrap_i[j, 5] = wrap_range[g, 0], wrap_range[g, 1]
            wrap_i[j, 6], wrap_i[j, 7] = surface_active[g], surface[g]
        if w1 - w0 == 1:
            lengths[m], count[m] = _single_wrap(
                points[p0:p1], active[p0:p1], body_of[p0:p1], p0, w0, wrap_f, wrap_i, body[w0],
                surface, m_nodes[m], outputs, seg_len, at, surface_buffers, stack,
            )  # fmt: skip
            continue
        _apply(points[p0:p1], active[p0:p1], w1 - w0, path, memo, wrap_f, wrap_i,
               surface_buffers, stack)  # fmt: skip
        lengths[m] = _write(
            points[p0:p1], path, wrap_i, surface, body_of[p0:p1], body[w0:w1], p0, w0,
            m_nodes[m], outputs, stack,
        )  # fmt: skip
        count[m] = path[1][0]


@jitable
def _matrix(a, k):
    """``a[k]`` of a (n, 3, 3) array as rows of tuples (element reads: no array views)."""
    return (
        (a[k, 0, 0], a[k, 0, 1], a[k, 0, 2]),
        (a[k, 1, 0], a[k, 1, 1], a[k, 1, 2]),
        (a[k, 2, 0], a[k, 2, 1], a[k, 2, 2]),
    )


@jitable
def _vector(a, k):
    """``a[k]`` of a (n, 3) array as a tuple."""
    return (a[k, 0], a[k, 1], a[k, 2])


@jitable
def _set_wrap(wrap_f, wrap_i, j, dims, rot, origin, kind, quadrant, method):
    """Row ``j`` of the muscle's wrap rows: floats (dimensions, rotation in ground row by row,
    origin in ground) and integers (kind, quadrant axis and sign, method; the caller adds the
    range, whether active and the surface id)."""
    for k in range(3):
        wrap_f[j, k] = dims[k]
        wrap_f[j, 12 + k] = origin[k]
        for i in range(3):
            wrap_f[j, 3 + 3 * k + i] = rot[k][i]
    wrap_i[j, 0], wrap_i[j, 1], wrap_i[j, 2], wrap_i[j, 3] = kind, quadrant[0], quadrant[1], method


@jitable
def _start_path(active, n_wraps, nodes, count, has_reported, memo_count):
    """The path before wrapping: its active points; no tangent point reported, nothing
    memoised."""
    n = 0
    for i in range(active.shape[0]):
        if active[i]:
            nodes[n, 0], nodes[n, 1] = -1, i
            n += 1
    count[0] = n
    for w in range(n_wraps):
        has_reported[w, 0] = has_reported[w, 1] = False
    memo_count[0] = 0


@jitable
def _position(points, tangents, w, i):
    """Where node (w, i) is (a tangent point: where its wrap last put it)."""
    if w < 0:
        return (points[i, 0], points[i, 1], points[i, 2])
    return (tangents[w, i, 0], tangents[w, i, 1], tangents[w, i, 2])


@jitable
def _reported(points, tangents, has_reported, reported, w, i):
    """Where OpenSim's length takes the node to be (a tangent point: where it was the first
    time it was asked for at this pose)."""
    if w < 0:
        return (points[i, 0], points[i, 1], points[i, 2])
    if not has_reported[w, i]:
        for k in range(3):
            reported[w, i, k] = tangents[w, i, k]
        has_reported[w, i] = True
    return (reported[w, i, 0], reported[w, i, 1], reported[w, i, 2])


@jitable
def _remove(nodes, count, w):
    n = count[0]
    for j in range(n):
        if nodes[j, 0] == w and nodes[j, 1] == 0:
            for k in range(j, n - 2):
                nodes[k, 0], nodes[k, 1] = nodes[k + 2, 0], nodes[k + 2, 1]
            count[0] = n - 2
            return


@jitable
def _insert(nodes, count, at, w):
    n = count[0]
    for k in range(n - 1, at - 1, -1):
        nodes[k + 2, 0], nodes[k + 2, 1] = nodes[k, 0], nodes[k, 1]
    nodes[at, 0], nodes[at, 1] = w, 0
    nodes[at + 1, 0], nodes[at + 1, 1] = w, 1
    count[0] = n + 2


@jitable
def _same_surface(nodes, a, b, wrap_i):
    wa, wb = nodes[a, 0], nodes[b, 0]
    return wa >= 0 and wb >= 0 and wrap_i[wa, 7] == wrap_i[wb, 7]


@jitable
def _span(active, nodes, count, lo, hi):
    """(first, last) node positions of the first and last active path points in the range
    (OpenSim's 1-based ``lo``, ``hi``); (-1, -1) when it has none."""
    first, last = _first_last_active(active, lo, hi)
    if first < 0 or last < 0:
        return -1, -1
    a = b = -1
    for k in range(count[0]):
        if nodes[k, 0] == -1 and nodes[k, 1] == first and a < 0:
            a = k
        if nodes[k, 0] == -1 and nodes[k, 1] == last and b < 0:
            b = k
    return a, b


@jitable
def _wrap(wrap_f, wrap_i, w, pa, pb, single, surface_buffers):
    """Wrap ``w`` (the muscle's wrap rows, :func:`_set_wrap`) over the ground segment pa ->
    pb: (status, r1, r2 in ground, arc length, converged) (:func:`~.segment.wrap_segment`);
    ``surface_buffers``: the ellipsoid's work arrays (:func:`~.ellipsoid.ellipsoid_buffers`)."""
    rot = (
        (wrap_f[w, 3], wrap_f[w, 4], wrap_f[w, 5]),
        (wrap_f[w, 6], wrap_f[w, 7], wrap_f[w, 8]),
        (wrap_f[w, 9], wrap_f[w, 10], wrap_f[w, 11]),
    )
    origin = (wrap_f[w, 12], wrap_f[w, 13], wrap_f[w, 14])
    q1 = to_surface(rot, origin, pa)
    q2 = to_surface(rot, origin, pb)
    if wrap_i[w, 0] == 0:
        status, r1, r2, arc, converged, _, _, _, _ = cylinder_solution(
            q1, q2, wrap_f[w, 0], wrap_f[w, 1], wrap_i[w, 1], wrap_i[w, 2], not single
        )
    else:
        abc = (wrap_f[w, 0], wrap_f[w, 1], wrap_f[w, 2])
        status, r1, r2, arc, converged = ellipsoid_solution(
            q1, q2, abc, wrap_i[w, 1], wrap_i[w, 2], wrap_i[w, 3], surface_buffers
        )
    if status < _WRAPPED:
        return status, NAN3, NAN3, 0.0, converged
    g1, g2 = to_ground(rot, origin, r1), to_ground(rot, origin, r2)
    return status, g1, g2, arc, converged


@jitable
def _wrap_once(keys, values, flags, memo_count, wrap_f, wrap_i, w, pa, pb, surface_buffers):
    """:func:`_wrap` of a muscle with several wraps, computed once per pose for each (wrap,
    bitwise-equal ends), as :meth:`~.path._Work.wrap`."""
    for k in range(memo_count[0]):
        if (
            keys[k, 0] == w and keys[k, 1] == pa[0] and keys[k, 2] == pa[1]
            and keys[k, 3] == pa[2] and keys[k, 4] == pb[0] and keys[k, 5] == pb[1]
            and keys[k, 6] == pb[2]
        ):  # fmt: skip
            r1 = (values[k, 0], values[k, 1], values[k, 2])
            r2 = (values[k, 3], values[k, 4], values[k, 5])
            return flags[k, 0], r1, r2, values[k, 6], flags[k, 1] != 0
    status, r1, r2, arc, ok = _wrap(wrap_f, wrap_i, w, pa, pb, False, surface_buffers)
    k = memo_count[0]
    if k < keys.shape[0]:
        keys[k, 0], keys[k, 1], keys[k, 2], keys[k, 3] = w, pa[0], pa[1], pa[2]
        keys[k, 4], keys[k, 5], keys[k, 6] = pb[0], pb[1], pb[2]
        flags[k, 0], flags[k, 1] = status, ok
        values[k, 0], values[k, 1], values[k, 2] = r1[0], r1[1], r1[2]
        values[k, 3], values[k, 4], values[k, 5], values[k, 6] = r2[0], r2[1], r2[2], arc
        memo_count[0] = k + 1
    return status, r1, r2, arc, ok


@jitable
def _best_wrap(points, nodes, tangents, has_reported, reported, memo, wrap_f, wrap_i, w, a0,
               a1, surface_buffers):  # fmt: skip
    """(taken, where its tangent points go, status, r1, r2, arc length, converged) as
    :meth:`~.path._Work.best_wrap`."""
    keys, values, flags, memo_count = memo
    found, at, least = False, -1, np.inf
    best = (NAN3, NAN3, 0.0, True)
    status = _NO_WRAP
    for a in range(a0, a1):
        if _same_surface(nodes, a, a + 1, wrap_i):
            continue
        wa, ia, wb, ib = nodes[a, 0], nodes[a, 1], nodes[a + 1, 0], nodes[a + 1, 1]
        pa = _position(points, tangents, wa, ia)
        pb = _position(points, tangents, wb, ib)
        status, r1, r2, arc, converged = _wrap_once(
            keys, values, flags, memo_count, wrap_f, wrap_i, w, pa, pb, surface_buffers
        )
        if status == _MANDATORY:
            return True, a + 1, status, r1, r2, arc, converged
        if status == _WRAPPED:
            ra = _reported(points, tangents, has_reported, reported, wa, ia)
            rb = _reported(points, tangents, has_reported, reported, wb, ib)
            change = (distance(ra, r1) + arc + distance(rb, r2)) - distance(ra, rb)
            if change < least:
                found, at, least = True, a + 1, change
                best = (r1, r2, arc, converged)
    return found, at, status, best[0], best[1], best[2], best[3]


@jitable
def _apply(points, active, n, path, memo, wrap_f, wrap_i, surface_buffers, stack):
    """OpenSim's passes over the muscle's ``n`` (two or more) wraps
    (:meth:`~.path._Work.apply`; one wrap: :func:`_single_wrap`)."""
    nodes, count, tangents, arcs, has_reported, reported, seg_len, at_, order, results = path
    _start_path(active, n, nodes, count, has_reported, memo[3])
    for i in range(n):
        order[i], results[i] = i, _NO_WRAP
    last_length = np.inf
    for sweep in range(MAX_PASSES):
        for i in range(n):
            w = order[i]
            results[i] = _NO_WRAP
            _remove(nodes, count, w)
            if not wrap_i[w, 6]:
                continue
            a0, a1 = _span(active, nodes, count, wrap_i[w, 4], wrap_i[w, 5])
            if a0 < 0:
                return  # no active point in the range: OpenSim stops wrapping here
            found, at, status, r1, r2, arc, _ = _best_wrap(
                points, nodes, tangents, has_reported, reported, memo, wrap_f, wrap_i, w, a0, a1,
                surface_buffers,
            )  # fmt: skip
            results[i] = status
            if found:
                for k in range(3):
                    tangents[w, 0, k], tangents[w, 1, k] = r1[k], r2[k]
                arcs[w] = arc
                _insert(nodes, count, at, w)
        _segment_lengths(points, nodes, count[0], tangents, arcs, has_reported, reported,
                         wrap_i, seg_len, at_)  # fmt: skip
        length = pairwise_sum(seg_len, 0, count[0] - 1, stack)
        if abs(length - last_length) < LENGTH_CHANGE_M:
            break
        last_length = length
        if sweep == 0 and results[0] == _NO_WRAP and results[1] == _INSIDE:
            order[0], order[1] = 1, 0
            _remove(nodes, count, 0)


@jitable
def _segment_lengths(points, nodes, n, tangents, arcs, has_reported, reported, wrap_i, seg_len,
                     at):  # fmt: skip
    """The path's segment lengths (into ``seg_len``) as OpenSim's length reads them: every
    node's reported position asked for, in path order, first (into ``at``)."""
    for k in range(n):
        p = _reported(points, tangents, has_reported, reported, nodes[k, 0], nodes[k, 1])
        at[k, 0], at[k, 1], at[k, 2] = p[0], p[1], p[2]
    for k in range(n - 1):
        if _same_surface(nodes, k, k + 1, wrap_i):
            seg_len[k] = arcs[nodes[k + 1, 0]] if nodes[k + 1, 1] == 1 else 0.0
        else:
            seg_len[k] = distance((at[k, 0], at[k, 1], at[k, 2]),
                                  (at[k + 1, 0], at[k + 1, 1], at[k + 1, 2]))  # fmt: skip


@jitable
def _write(points, path, wrap_i, all_surfaces, point_body, wrap_body, p0, w0, start, outputs,
           stack):  # fmt: skip
    """The path's nodes into the output rows from ``start`` (global point and wrap indices),
    OpenSim's point forces per newton of tension (:func:`~.path.point_forces_per_tension`),
    and its length."""
    nodes, count, tangents, arcs, has_reported, reported, seg_len, at, _, _ = path
    _, _, node_point, node_wrap, node_body, positions, forces = outputs
    n = count[0]
    _segment_lengths(points, nodes, n, tangents, arcs, has_reported, reported, wrap_i, seg_len,
                     at)  # fmt: skip
    for k in range(n):  # (``at`` holds the reported positions: :func:`_segment_lengths`)
        w, i = nodes[k, 0], nodes[k, 1]
        p = _position(points, tangents, w, i)
        row = start + k
        positions[row, 0], positions[row, 1], positions[row, 2] = p[0], p[1], p[2]
        if w < 0:
            node_point[row], node_body[row] = p0 + i, point_body[i]
        else:
            node_wrap[row], node_body[row] = w0 + w, wrap_body[w]
    _pulls(at, node_wrap, node_body, start, n, forces, all_surfaces)
    return pairwise_sum(seg_len, 0, n - 1, stack)


@jitable
def _pulls(at, node_wrap, node_body, start, n, forces, surface):
    """OpenSim's point forces per newton of tension (:func:`~.path.point_forces_per_tension`)
    into rows ``start`` to ``start + n`` of ``forces``: along every straight segment between
    nodes of different bodies (``at``: their reported positions), nothing along an arc (two
    tangent points of one surface: ``surface`` of their wrap rows)."""
    for k in range(n - 1):
        a, b = node_wrap[start + k], node_wrap[start + k + 1]
        on_surface = a >= 0 and b >= 0 and surface[a] == surface[b]
        if on_surface or node_body[start + k] == node_body[start + k + 1]:
            continue
        d0, d1, d2 = at[k + 1, 0] - at[k, 0], at[k + 1, 1] - at[k, 1], at[k + 1, 2] - at[k, 2]
        mag = np.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
        if mag >= COINCIDENT_M:
            u0, u1, u2 = d0 / mag, d1 / mag, d2 / mag
        else:
            u0 = u1 = u2 = np.nan
        forces[start + k, 0] += u0
        forces[start + k, 1] += u1
        forces[start + k, 2] += u2
        forces[start + k + 1, 0] -= u0
        forces[start + k + 1, 1] -= u1
        forces[start + k + 1, 2] -= u2


@jitable
def _single_wrap(points, active, point_body, p0, w0, wrap_f, wrap_i, wrap_body, surface, start,
                 outputs, lengths, at, surface_buffers, stack):  # fmt: skip
    """(length, nodes) of a muscle with one wrap (row 0 of ``wrap_f``, ``wrap_i``), written as
    :func:`_write` writes the general path: the same steps as :func:`_apply` for one wrap (one
    pass; a tangent point is reported where it is, as OpenSim's cache then holds) without its
    bookkeeping. ``lengths``, ``at``: work buffers."""
    _, _, node_point, node_wrap, node_body, positions, forces = outputs
    n = 0
    for i in range(points.shape[0]):  # the active path points, in order (local indices)
        if active[i]:
            node_point[start + n] = i
            n += 1
    taken, at_k, r1, r2, arc = _single_best(
        points, active, node_point, start, n, wrap_f, wrap_i, surface_buffers
    )
    total = n + 2 if taken else n
    for k in range(n - 1, -1, -1):  # the path points, moved past the tangent points
        i = node_point[start + k]
        row = start + k + (2 if taken and k >= at_k else 0)
        node_point[row], node_wrap[row], node_body[row] = p0 + i, -1, point_body[i]
        for d in range(3):
            positions[row, d] = points[i, d]
    if taken:
        for t, r in ((0, r1), (1, r2)):
            row = start + at_k + t
            node_point[row], node_wrap[row], node_body[row] = -1, w0, wrap_body
            positions[row, 0], positions[row, 1], positions[row, 2] = r[0], r[1], r[2]
    for k in range(total):
        for d in range(3):
            at[k, d] = positions[start + k, d]
    for k in range(total - 1):
        if node_wrap[start + k] >= 0 and node_wrap[start + k + 1] >= 0:
            lengths[k] = arc
        else:
            lengths[k] = distance((at[k, 0], at[k, 1], at[k, 2]),
                                  (at[k + 1, 0], at[k + 1, 1], at[k + 1, 2]))  # fmt: skip
    _pulls(at, node_wrap, node_body, start, total, forces, surface)
    return pairwise_sum(lengths, 0, total - 1, stack), total


@jitable
def _single_best(points, active, nodes, start, n, wrap_f, wrap_i, surface_buffers):
    """(taken, where its tangent points go, r1, r2, arc length) of the one wrap over the path
    through the active points ``nodes[start:start + n]`` (local indices), as
    :func:`_best_wrap`."""
    first, last = _first_last_active(active, wrap_i[0, 4], wrap_i[0, 5])
    if not wrap_i[0, 6] or first < 0 or last < 0:
        return False, -1, NAN3, NAN3, 0.0
    a0 = a1 = -1
    for k in range(n):
        if nodes[start + k] == first and a0 < 0:
            a0 = k
        if nodes[start + k] == last and a1 < 0:
            a1 = k
    taken, at_k, r1, r2, arc, least = False, -1, NAN3, NAN3, 0.0, np.inf
    for a in range(a0, a1):
        i, j = nodes[start + a], nodes[start + a + 1]
        pa = (points[i, 0], points[i, 1], points[i, 2])
        pb = (points[j, 0], points[j, 1], points[j, 2])
        status, q1, q2, q_arc, _ = _wrap(wrap_f, wrap_i, 0, pa, pb, True, surface_buffers)
        if status == _MANDATORY:
            return True, a + 1, q1, q2, q_arc
        if status == _WRAPPED:
            change = (distance(pa, q1) + q_arc + distance(pb, q2)) - distance(pa, pb)
            if change < least:
                taken, at_k, r1, r2, arc, least = True, a + 1, q1, q2, q_arc, change
    return taken, at_k, r1, r2, arc


@jitable
def _first_last_active(active, range_lo, range_hi):
    """The first and last active path points within OpenSim's 1-based range (-1: none; a
    bound < 1: the first / last point)."""
    n_points = active.shape[0]
    lo = 0 if range_lo < 1 else range_lo - 1
    hi = n_points - 1 if range_hi < 1 else range_hi - 1
    first, last = -1, -1
    for j in range(lo, hi + 1):
        if active[j]:
            first = j
            break
    for j in range(hi, lo - 1, -1):
        if active[j]:
            last = j
            break
    return first, last
