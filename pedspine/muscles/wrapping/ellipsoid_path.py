"""The two iterative steps of OpenSim 4.6's ellipsoid wrap, once the wrapping plane is known.

All in the ellipsoid's frame, in *scaled* coordinates (OpenSim multiplies every length by
``3 / (a + b + c)`` so that the iterations' absolute tolerances suit any ellipsoid); the
ellipsoid is centred at ``centre`` (the origin) with semi-axes ``abc``; the wrapping plane is
``normal . x + offset = 0``.

* :func:`tangent_point`: from a start on the ellipsoid, the point of the ellipsoid in the plane
  whose tangent plane contains the end point: four equations (in the plane, on the ellipsoid,
  tangent plane through the point and through the end point) in four unknowns (the point and
  the tangent plane's offset), solved by OpenSim's damped Gauss-Newton (Levenberg-Marquardt)
  iteration to a squared residual below 1e-8.
* :func:`surface_path`: the path on the ellipsoid from r1 to r2 is its cut by the plane, sampled
  by rays from the plane's crossing with one coordinate axis at equal angle steps (one step per
  1 mm of chord, at most 499); its length is the polyline's.
"""

from __future__ import annotations

import math

import numpy as np

from ...compiled import jitable
from .triples import add, along, cross, dot, norm, sub, unit
from .vectors import acos, pairwise_sum, sum_stack

RESIDUAL_SQ = 1e-8
MAX_STEPS = 50
MAX_DAMPING_STEPS = 1000
#: a chord this short (m, unscaled) is taken as the path on the surface
SHORT_CHORD_M = 0.001
MAX_PIECES = 499


@jitable
def tangent_work():
    """The work array :func:`tangent_point` needs: (4, 16) floats."""
    return np.empty((4, 16))


@jitable
def tangent_point(excess, start, end_point, centre, abc, normal, offset, work):
    """The tangent point of ``end_point`` in the plane, iterated from ``start`` (3-vectors).

    ``excess``: ``sum((end_point - centre)^2 / abc^2) - 1``; an end point on the ellipsoid
    (|excess| < 1e-4) is its own tangent point. ``work``: :func:`tangent_work` (the
    iteration allocates nothing).
    """
    if abs(excess) < 1e-4:
        return end_point
    ia2 = (1.0 / (abc[0] * abc[0]), 1.0 / (abc[1] * abc[1]), 1.0 / (abc[2] * abc[2]))
    g = sub(start, centre)
    d = -dot((2.0 * g[0] * ia2[0], 2.0 * g[1] * ia2[1], 2.0 * g[2] * ia2[2]), start)
    r = start
    ssq = _residual_sq(r, d, end_point, centre, abc, normal, offset)
    ssq_old = ssq
    damping = 0.01
    jac_t, normal_eq, m = work[:, 0:4], work[:, 4:8], work[:, 8:12]
    grad, diag, solved, step = work[:, 12], work[:, 13], work[:, 14], work[:, 15]
    for i in range(4):
        step[i] = 0.0
    for _ in range(MAX_STEPS):
        if not ssq > RESIDUAL_SQ:
            break
        _jacobian_t(r, end_point, centre, ia2, normal, jac_t)
        scale = _step_scale(end_point, r, centre)
        res = _residuals(r, d, end_point, centre, abc, normal, offset)
        for i in range(4):
            grad[i] = 0.0
            for j in range(4):
                normal_eq[i, j] = 0.0
        for i in range(4):
            for k in range(4):
                grad[i] -= jac_t[i, k] * res[k]
                for j in range(4):
                    normal_eq[i, j] += jac_t[i, k] * jac_t[j, k]
        for i in range(4):
            diag[i] = normal_eq[i, i]
        # damp until a trial improves on the trial before it (steps accumulate, as OpenSim's)
        for _ in range(MAX_DAMPING_STEPS):
            if not ssq >= ssq_old:
                break
            for i in range(4):
                normal_eq[i, i] = diag[i] * (1.0 + damping)
            _solve4(normal_eq, grad, m, solved)
            for i in range(4):
                step[i] = scale * solved[i] / 16.0
            r, d = add(r, (step[0], step[1], step[2])), d + step[3]
            ssq_old, ssq = ssq, _residual_sq(r, d, end_point, centre, abc, normal, offset)
            damping *= 4.0
        damping /= 8.0
        # then keep stepping, doubling, while it improves; undo the last
        factor = 0.5
        for _ in range(MAX_DAMPING_STEPS):
            if not ssq <= ssq_old:
                break
            factor *= 2.0
            r, d = along(r, factor, (step[0], step[1], step[2])), d + step[3] * factor
            ssq_old, ssq = ssq, _residual_sq(r, d, end_point, centre, abc, normal, offset)
        r, d = along(r, -factor, (step[0], step[1], step[2])), d - step[3] * factor
        ssq = _residual_sq(r, d, end_point, centre, abc, normal, offset)
        ssq_old = ssq
    return r


@jitable
def _solve4(a, b, m, x):
    """x with ``a x = b`` into ``x`` (4 x 4, Gaussian elimination with partial pivoting on
    ``m``, a copy of a; a, b kept)."""
    for i in range(4):
        x[i] = b[i]
        for k in range(4):
            m[i, k] = a[i, k]
    for col in range(4):
        pivot = col
        for row in range(col + 1, 4):
            if abs(m[row, col]) > abs(m[pivot, col]):
                pivot = row
        if pivot != col:
            for k in range(4):
                m[col, k], m[pivot, k] = m[pivot, k], m[col, k]
            x[col], x[pivot] = x[pivot], x[col]
        for row in range(col + 1, 4):
            f = m[row, col] / m[col, col]
            for k in range(col, 4):
                m[row, k] -= f * m[col, k]
            x[row] -= f * x[col]
    for row in range(3, -1, -1):
        for k in range(row + 1, 4):
            x[row] -= m[row, k] * x[k]
        x[row] /= m[row, row]


@jitable
def _jacobian_t(r, end_point, centre, inv_a2, normal, out):
    """(4, 4) transposed Jacobian of the residuals into ``out``; rows: the unknowns (r, d),
    columns: the four residuals."""
    for i in range(3):
        out[i, 0] = normal[i]
        out[i, 1] = 2.0 * (r[i] - centre[i]) * inv_a2[i]
        out[i, 2] = 2.0 * (2.0 * r[i] - centre[i]) * inv_a2[i]
        out[i, 3] = 2.0 * end_point[i] * inv_a2[i]
    out[3, 0] = 0.0
    out[3, 1] = 0.0
    out[3, 2] = 1.0
    out[3, 3] = 1.0


@jitable
def _step_scale(end_point, r, centre) -> float:
    """OpenSim's step scale: ``1 - cos^100`` of the angle at the end point between the
    directions to r and to the centre, when that cosine exceeds 0.1."""
    to_r, _ = unit(sub(end_point, r))
    to_centre, _ = unit(sub(end_point, centre))
    c = dot(to_r, to_centre)
    return 1.0 - math.pow(c, 100.0) if c > 0.1 else 1.0


@jitable
def _residuals(r, d, end_point, centre, abc, normal, offset):
    """(in the plane, on the ellipsoid, tangent plane n.x + d through r, ... through the end)."""
    x, y, z = r[0] - centre[0], r[1] - centre[1], r[2] - centre[2]
    a, b, c = abc[0], abc[1], abc[2]
    n0, n1, n2 = 2.0 * x / (a * a), 2.0 * y / (b * b), 2.0 * z / (c * c)
    qx, qy, qz = x / a, y / b, z / c
    return (
        normal[0] * r[0] + normal[1] * r[1] + normal[2] * r[2] + offset,
        -1.0 + (qx * qx + qy * qy + qz * qz),
        n0 * r[0] + n1 * r[1] + n2 * r[2] + d,
        n0 * end_point[0] + n1 * end_point[1] + n2 * end_point[2] + d,
    )


@jitable
def _residual_sq(r, d, end_point, centre, abc, normal, offset) -> float:
    e0, e1, e2, e3 = _residuals(r, d, end_point, centre, abc, normal, offset)
    return e0 * e0 + e1 * e1 + e2 * e2 + e3 * e3


@jitable
def path_buffers():
    """The buffers :func:`surface_path` writes into: (points (MAX_PIECES + 1, 3), pieces
    (MAX_PIECES,), :func:`~.vectors.sum_stack`)."""
    return np.empty((MAX_PIECES + 1, 3)), np.empty(MAX_PIECES), sum_stack()


@jitable
def surface_path(r1, r2, centre, abc, normal, offset, far_side, scale, buffers):
    """(k, polyline length): the path's k points r1 ... r2 written into ``buffers[0]``
    (:func:`path_buffers`), scaled coordinates (3-vectors); ``scale`` is the coordinates'
    scale factor (to count the pieces in metres); ``far_side``: the long way round the cut."""
    pts, pieces, stack = buffers
    chord = norm(sub(r1, r2)) / scale
    if chord < SHORT_CHORD_M:
        for k in range(3):
            pts[0, k], pts[1, k] = r1[k], r2[k]
        return 2, chord * scale
    n = min(int(chord / SHORT_CHORD_M), MAX_PIECES) if chord == chord else 1  # (NaN: 1)
    axis = 0  # first of the largest |normal|
    for i in (1, 2):
        if abs(normal[i]) > abs(normal[axis]):
            axis = i
    reach_to = (-dot(normal, centre) - offset) / normal[axis]
    hub = (centre[0], centre[1], centre[2])
    hub = (
        hub[0] + (reach_to if axis == 0 else 0.0),
        hub[1] + (reach_to if axis == 1 else 0.0),
        hub[2] + (reach_to if axis == 2 else 0.0),
    )
    u1, _ = unit(sub(r1, hub))
    u2, _ = unit(sub(r2, hub))
    angle = acos(dot(u1, u2))
    step = -(2.0 * math.pi - angle) / n if far_side else angle / n
    z, _ = unit(cross(u1, u2))
    y = cross(z, u1)
    f2 = (
        (hub[0] - centre[0]) / abc[0],
        (hub[1] - centre[1]) / abc[1],
        (hub[2] - centre[2]) / abc[2],
    )
    qc = dot(f2, f2) - 1.0
    for k in range(3):
        pts[0, k], pts[n, k] = r1[k], r2[k]
    for i in range(1, n):
        phi = step * i
        cp, sp = math.cos(phi), math.sin(phi)
        ray = (cp * u1[0] + sp * y[0], cp * u1[1] + sp * y[1], cp * u1[2] + sp * y[2])
        f1 = (ray[0] / abc[0], ray[1] / abc[1], ray[2] / abc[2])
        qa = dot(f1, f1)
        qb = 2.0 * dot(f1, f2)
        reach = (
            (-qb + math.sqrt(qb * qb - 4.0 * qa * qc)) / (2.0 * qa)
            if qb * qb - 4.0 * qa * qc >= 0.0
            else math.nan
        )
        for k in range(3):
            pts[i, k] = hub[k] + reach * ray[k]
    for i in range(n):
        pieces[i] = norm(
            (pts[i + 1, 0] - pts[i, 0], pts[i + 1, 1] - pts[i, 1], pts[i + 1, 2] - pts[i, 2])
        )
    return n + 1, pairwise_sum(pieces, 0, n, stack)
