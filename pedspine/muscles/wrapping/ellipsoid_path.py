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

from .triples import add, along, array, sub, triple
from .triples import unit as unit3
from .vectors import acos, cross, dot, unit

RESIDUAL_SQ = 1e-8
MAX_STEPS = 50
MAX_DAMPING_STEPS = 1000
#: a chord this short (m, unscaled) is taken as the path on the surface
SHORT_CHORD_M = 0.001
MAX_PIECES = 499


def tangent_point(
    excess: float,
    start: np.ndarray,
    end_point: np.ndarray,
    centre: np.ndarray,
    abc: np.ndarray,
    normal: np.ndarray,
    offset: float,
) -> np.ndarray:
    """The tangent point of ``end_point`` in the plane, iterated from ``start``.

    ``excess``: ``sum((end_point - centre)^2 / abc^2) - 1``; an end point on the ellipsoid
    (|excess| < 1e-4) is its own tangent point. The residuals run on plain floats
    (:mod:`.triples`), the 4 x 4 linear algebra in numpy, as before.
    """
    if abs(excess) < 1e-4:
        return end_point.copy()
    inv_a2 = 1.0 / (abc * abc)
    d = -dot(2.0 * (start - centre) * inv_a2, start)
    fixed = (triple(end_point), triple(centre), triple(abc), triple(normal), offset)
    ia2 = triple(inv_a2)
    r = triple(start)
    ssq = _residual_sq(r, d, *fixed)
    ssq_old = ssq
    damping = 0.01
    for _ in range(MAX_STEPS):
        if not ssq > RESIDUAL_SQ:
            break
        jac_t = _jacobian_t(r, fixed[0], fixed[1], ia2, fixed[3])
        scale = _step_scale(fixed[0], r, fixed[1])
        grad = -jac_t @ np.array(_residuals(r, d, *fixed))
        normal_eq = jac_t @ jac_t.T
        diagonal = normal_eq.ravel()[::5]  # a view of its diagonal
        diag = diagonal.copy()
        # damp until a trial improves on the trial before it (steps accumulate, as OpenSim's)
        for _ in range(MAX_DAMPING_STEPS):
            if not ssq >= ssq_old:
                break
            diagonal[:] = diag * (1.0 + damping)
            step = (scale * (np.linalg.inv(normal_eq) @ grad) / 16.0).tolist()
            r, d = add(r, step[:3]), d + step[3]
            ssq_old, ssq = ssq, _residual_sq(r, d, *fixed)
            damping *= 4.0
        damping /= 8.0
        # then keep stepping, doubling, while it improves; undo the last
        factor = 0.5
        for _ in range(MAX_DAMPING_STEPS):
            if not ssq <= ssq_old:
                break
            factor *= 2.0
            r, d = along(r, factor, step), d + step[3] * factor
            ssq_old, ssq = ssq, _residual_sq(r, d, *fixed)
        r, d = along(r, -factor, step), d - step[3] * factor
        ssq = _residual_sq(r, d, *fixed)
        ssq_old = ssq
    return array(r)


def _jacobian_t(r, end_point, centre, inv_a2, normal) -> np.ndarray:
    """(4, 4) transposed Jacobian of the residuals; rows: the unknowns (r, d), columns: the
    four residuals."""
    (r0, r1, r2), (e0, e1, e2), (c0, c1, c2), (i0, i1, i2) = r, end_point, centre, inv_a2
    return np.array(
        [
            [normal[0], 2.0 * (r0 - c0) * i0, 2.0 * (2.0 * r0 - c0) * i0, 2.0 * e0 * i0],
            [normal[1], 2.0 * (r1 - c1) * i1, 2.0 * (2.0 * r1 - c1) * i1, 2.0 * e1 * i1],
            [normal[2], 2.0 * (r2 - c2) * i2, 2.0 * (2.0 * r2 - c2) * i2, 2.0 * e2 * i2],
            [0.0, 0.0, 1.0, 1.0],
        ]
    )


def _step_scale(end_point, r, centre) -> float:
    """OpenSim's step scale: ``1 - cos^100`` of the angle at the end point between the
    directions to r and to the centre, when that cosine exceeds 0.1."""
    to_r, _ = unit3(sub(end_point, r))
    to_centre, _ = unit3(sub(end_point, centre))
    c = dot(to_r, to_centre)
    return 1.0 - c**100 if c > 0.1 else 1.0


def _residuals(r, d, end_point, centre, abc, normal, offset) -> tuple[float, ...]:
    """(in the plane, on the ellipsoid, tangent plane n.x + d through r, ... through the end),
    written out on floats (numpy's operations, in its order)."""
    x, y, z = r[0] - centre[0], r[1] - centre[1], r[2] - centre[2]
    a, b, c = abc
    n0, n1, n2 = 2.0 * x / (a * a), 2.0 * y / (b * b), 2.0 * z / (c * c)
    qx, qy, qz = x / a, y / b, z / c
    return (
        normal[0] * r[0] + normal[1] * r[1] + normal[2] * r[2] + offset,
        -1.0 + (qx * qx + qy * qy + qz * qz),
        n0 * r[0] + n1 * r[1] + n2 * r[2] + d,
        n0 * end_point[0] + n1 * end_point[1] + n2 * end_point[2] + d,
    )


def _residual_sq(r, d, end_point, centre, abc, normal, offset) -> float:
    e0, e1, e2, e3 = _residuals(r, d, end_point, centre, abc, normal, offset)
    return e0**2 + e1**2 + e2**2 + e3**2


def surface_path(
    r1: np.ndarray,
    r2: np.ndarray,
    centre: np.ndarray,
    abc: np.ndarray,
    normal: np.ndarray,
    offset: float,
    far_side: bool,
    scale: float,
) -> tuple[np.ndarray, float]:
    """((k, 3) points r1 ... r2, polyline length), scaled coordinates; ``scale`` is the
    coordinates' scale factor (to count the pieces in metres); ``far_side``: the long way
    round the cut."""
    chord = float(np.linalg.norm(r1 - r2)) / scale
    if chord < SHORT_CHORD_M:
        return np.array([r1, r2]), chord * scale
    n = min(int(chord / SHORT_CHORD_M), MAX_PIECES)
    axis = int(np.argmax(np.abs(normal)))  # first of the largest
    e = np.zeros(3)
    e[axis] = 1.0
    hub = centre + ((-dot(normal, centre) - offset) / dot(normal, e)) * e
    u1, _ = unit(r1 - hub)
    u2, _ = unit(r2 - hub)
    angle = acos(dot(u1, u2))
    step = -(2.0 * math.pi - angle) / n if far_side else angle / n
    z, _ = unit(cross(u1, u2))
    y = cross(z, u1)
    phi = step * np.arange(1, n)
    rays = np.cos(phi)[:, None] * u1 + np.sin(phi)[:, None] * y
    f1 = rays / abc
    f2 = (hub - centre) / abc
    qa = np.sum(f1 * f1, axis=1)
    qb = 2.0 * (f1 @ f2)
    qc = float(f2 @ f2) - 1.0
    with np.errstate(invalid="ignore"):
        reach = (-qb + np.sqrt(qb * qb - 4.0 * qa * qc)) / (2.0 * qa)
    pts = np.vstack([r1, hub + reach[:, None] * rays, r2])
    return pts, float(np.linalg.norm(np.diff(pts, axis=0), axis=1).sum())
