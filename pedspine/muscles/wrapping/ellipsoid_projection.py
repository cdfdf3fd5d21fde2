"""Closest point on an ellipsoid (or ellipse) to a point: Eberly's Newton iteration on the
Lagrange parameter, as OpenSim 4.6's WrapEllipsoid uses it (Graphics Gems IV).

The ellipsoid is ``(x/a)^2 + (y/b)^2 + (z/c)^2 = 1`` in its own frame; any consistent length
unit. A point on (or within 2e-13 of) a coordinate plane is projected in that plane's ellipse
(the general iteration is unstable there); if it is near several, in the one of smallest
semi-axes sum. The iteration stops when the secular polynomial is below 1e-9 in absolute value
(OpenSim's test, meant for lengths near 1: the wrapping scales its coordinates so), within 64
steps; a point whose iteration does not stop gives ``(False, NaN)`` (OpenSim then leaves its
output as it was, which each caller states). Plain floats (3-vectors as tuples), compiled where
compiled code calls them (:mod:`pedspine.compiled`).
"""

from __future__ import annotations

import math

from ...compiled import jitable
from .triples import NAN3
from .vectors import ROUNDOFF

MAX_STEPS = 64
TOLERANCE = 1e-9


@jitable
def closest_point(abc, p, plane_axis=-1, squares_first=False):
    """(found, point): the closest point on the ellipsoid of semi-axes ``abc`` to ``p``
    (3-vectors); ``plane_axis`` 0, 1, 2 forces the ellipse in the plane where that coordinate
    is p's (OpenSim's ``specialCaseAxis``); -1 chooses it when p lies on a coordinate plane.
    ``found`` False (the point NaN) when the iteration does not stop. ``squares_first``:
    ``a^2 (u^2)`` rather than ``(a^2 u) u`` (the rounding of the ellipsoid's fan)."""
    a, b, c = abc[0], abc[1], abc[2]
    u, v, w = p[0], p[1], p[2]
    if plane_axis < 0:
        plane_axis = _near_plane(abc, p)
    if plane_axis == 0:
        y, z = closest_point_on_ellipse(b, c, v, w)
        return True, (u, y, z)
    if plane_axis == 1:
        z, x = closest_point_on_ellipse(c, a, w, u)
        return True, (x, v, z)
    if plane_axis == 2:
        x, y = closest_point_on_ellipse(a, b, u, v)
        return True, (x, y, w)
    t = _start(p, abc)
    a2, b2, c2 = a * a, b * b, c * c
    if squares_first:
        a2u2, b2v2, c2w2 = a2 * (u * u), b2 * (v * v), c2 * (w * w)
    else:
        a2u2, b2v2, c2w2 = a2 * u * u, b2 * v * v, c2 * w * w
    for _ in range(MAX_STEPS):
        pp, qq, rr = t + a2, t + b2, t + c2
        f = _secular(pp, qq, rr, a2u2, b2v2, c2w2)
        if abs(f) < TOLERANCE:
            return True, (a2 * u / pp, b2 * v / qq, c2 * w / rr)
        t -= f / _secular_slope(pp, qq, rr, a2u2, b2v2, c2w2)
    return False, NAN3


@jitable
def _near_plane(abc, uvw) -> int:
    """The coordinate plane p lies on (within 2e-13), that of the narrowest ellipse if
    several; -1 if none."""
    best, best_sum = -1, math.inf
    for i in range(3):
        if abs(0.0 - uvw[i]) <= ROUNDOFF:
            radii = 0.0
            for j in range(3):
                if j != i:
                    radii += abc[j]
            if best_sum > radii:
                best, best_sum = i, radii
    return best


@jitable
def _start(p, abc) -> float:
    """Newton's start: 0 inside the ellipsoid, max semi-axis x |p| outside."""
    x, y, z = p[0] / abc[0], p[1] / abc[1], p[2] / abc[2]
    if x * x + y * y + z * z < 1.0:
        return 0.0
    return max(abc[0], max(abc[1], abc[2])) * math.sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2])


@jitable
def _secular(pp, qq, rr, a2u2, b2v2, c2w2):
    """P^2 Q^2 R^2 - a^2u^2 Q^2 R^2 - b^2v^2 P^2 R^2 - c^2w^2 P^2 Q^2 (P = t + a^2, ...)."""
    p2, q2, r2 = pp * pp, qq * qq, rr * rr
    return p2 * q2 * r2 - a2u2 * q2 * r2 - b2v2 * p2 * r2 - c2w2 * p2 * q2


@jitable
def _secular_slope(pp, qq, rr, a2u2, b2v2, c2w2):
    """d/dt of :func:`_secular`."""
    pq, pr, qr = pp * qq, pp * rr, qq * rr
    pqr = pp * qq * rr
    return 2.0 * (
        pqr * (qr + pr + pq) - a2u2 * qr * (qq + rr) - b2v2 * pr * (pp + rr) - c2w2 * pq * (pp + qq)
    )


@jitable
def closest_point_on_ellipse(a: float, b: float, u: float, v: float) -> tuple[float, float]:
    """Closest point (x, y) on the ellipse ``(x/a)^2 + (y/b)^2 = 1`` to (u, v), with OpenSim's
    handling of points on the axes."""
    near_x0 = abs(u) <= ROUNDOFF
    near_y0 = abs(v) <= ROUNDOFF
    a2, b2 = a * a, b * b
    if near_x0 and near_y0:
        if a < b:
            return (-a if u < 0.0 else a), v
        return u, (-b if v < 0.0 else b)
    if near_x0:
        if a >= b or abs(v) >= b - a2 / b:
            return u, (b if v >= 0 else -b)
        y = b2 * v / (b2 - a2)
        return a * math.sqrt(abs(1.0 - (y / b) * (y / b))), y
    if near_y0:
        if b >= a or abs(u) >= a - b2 / a:
            return (a if u >= 0 else -a), v
        x = a2 * u / (a2 - b2)
        return x, b * math.sqrt(abs(1.0 - (x / a) * (x / a)))
    a2u2, b2v2 = a2 * u * u, b2 * v * v
    t = 0.0 if (u / a) * (u / a) + (v / b) * (v / b) < 1.0 else max(a, b) * math.sqrt(u * u + v * v)
    pp, qq = t + a2, t + b2
    for _ in range(MAX_STEPS):
        pp, qq = t + a2, t + b2
        p2, q2 = pp * pp, qq * qq
        f = p2 * q2 - a2u2 * q2 - b2v2 * p2
        if abs(f) < TOLERANCE:
            break
        t -= f / (2.0 * (pp * qq * (pp + qq) - a2u2 * qq - b2v2 * pp))
    return a2 * u / pp, b2 * v / qq
