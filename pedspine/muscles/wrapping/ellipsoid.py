"""A straight segment wrapped over an ellipsoid, as OpenSim 4.6's WrapEllipsoid does it.

Surface frame: the ellipsoid is centred at the origin with semi-axes (a, b, c) along x, y, z;
points in m. There is no closed form; OpenSim's iterative solution, followed step by step:

1. Scale every coordinate by ``3 / (a + b + c)``.
2. The segment must cross the ellipsoid (both crossings strictly between p1 and p2), with
   neither end inside and the ends not in one direction from the centre.
3. The wrapping plane contains p1, p2 and a point c1 of the ellipsoid, found by the path's
   ``method``: "midpoint" projects the middle of the chord inside the ellipsoid onto it; "axial"
   (Frans' technique) projects the chord's crossing of the coordinate plane most perpendicular
   to the segment; "hybrid" (OpenSim's default) blends the axial point with a "fan" of 298
   projections along the chord, by how parallel the segment is to that axis.
4. With a quadrant, a c1 off the allowed side is mirrored onto it (and, after the fan, pulled
   back towards the mirror plane by the fan's weight and projected again).
5. Tangent points r1, r2 in the plane by OpenSim's damped Gauss-Newton iteration from c1
   (:func:`~pedspine.muscles.wrapping.ellipsoid_path.tangent_point`); the path on the surface
   is the plane's cut, sampled at 1 mm chords (at most 499), its length the polyline's.
6. With a quadrant, a path whose first or last piece turns back towards its end point is
   redone the long way round the cut.

Every wrap it finds is mandatory (OpenSim's). The solution runs compiled on plain floats
(:func:`ellipsoid_kernel`).
"""

from __future__ import annotations

import math

import numpy as np

from ...compiled import jitable, kernel
from .ellipsoid_path import path_buffers, surface_path, tangent_point, tangent_work
from .ellipsoid_projection import closest_point
from .surface import ALL_SIDES, INSIDE, NO_WRAP, STATUS_CODES, Quadrant, SurfaceWrap, WrapStatus
from .triples import NAN3, along, array, cross, dot, sub, triple, unit
from .vectors import sign

#: below this |cos| of the segment to its most parallel axis the plane is 100 % the fan's
BLEND_MIN = 0.7073
#: above it 100 % the axial point's
BLEND_MAX = 0.9
FAN_SAMPLES = 300
#: the axial point fades out when it lies this close (fraction of the chord) to the chord's ends
END_BLEND = 0.3
METHODS = ("hybrid", "midpoint", "axial")
_HYBRID, _MIDPOINT, _AXIAL = (METHODS.index(m) for m in ("hybrid", "midpoint", "axial"))
_NO_WRAP, _INSIDE, _, _MANDATORY = STATUS_CODES


def wrap_ellipsoid(
    p1: np.ndarray,
    p2: np.ndarray,
    semi_axes_m,
    quadrant: Quadrant = ALL_SIDES,
    method: str = "hybrid",
) -> SurfaceWrap:
    """Wrap the segment p1 -> p2 (surface frame, m) over the ellipsoid of ``semi_axes_m``;
    ``method``: the PathWrap's "hybrid", "midpoint" or "axial"."""
    status, r1, r2, length, pts, _ = ellipsoid_kernel(
        triple(p1),
        triple(p2),
        triple(semi_axes_m),
        int(quadrant.axis),
        int(quadrant.sign),
        METHODS.index(method),
        True,
    )
    if status == _INSIDE:
        return INSIDE
    if status == _NO_WRAP:
        return NO_WRAP
    return SurfaceWrap(WrapStatus(status), array(r1), array(r2), length, pts)


@kernel
def ellipsoid_kernel(p1, p2, semi_axes_m, quadrant_axis, quadrant_sign, method, with_arc):
    """The ellipsoid's wrap of p1 -> p2 (tuples of floats, surface frame, m; the quadrant as
    its axis and sign; ``method`` the index in :data:`METHODS`) as (status, r1, r2, arc
    length, (k, 3) arc points, converged), as :func:`~.cylinder.cylinder_kernel`'s."""
    buffers = ellipsoid_buffers()
    status, r1, r2, length, n_points, scale = _solution(
        p1, p2, semi_axes_m, quadrant_axis, quadrant_sign, method, buffers
    )
    pts = buffers[0][0]
    out = np.empty((n_points if with_arc else 0, 3))  # (divided by the scale: numpy's)
    for i in range(out.shape[0]):
        for k in range(3):
            out[i, k] = pts[i, k] / scale
    return status, r1, r2, length, out, True


@jitable
def ellipsoid_buffers():
    """The work arrays of an ellipsoid's solution: (:func:`~.ellipsoid_path.path_buffers`,
    :func:`~.ellipsoid_path.tangent_work`); allocated by the caller, so that the solution
    allocates nothing (the batched kernel runs without numba's reference counting)."""
    return path_buffers(), tangent_work()


@jitable
def ellipsoid_solution(p1, p2, semi_axes_m, quadrant_axis, quadrant_sign, method, buffers):
    """:func:`ellipsoid_kernel`'s solution without its arc points, for compiled callers:
    (status, r1, r2, arc length, converged); ``buffers``: :func:`ellipsoid_buffers`."""
    status, r1, r2, length, _, _ = _solution(
        p1, p2, semi_axes_m, quadrant_axis, quadrant_sign, method, buffers
    )
    return status, r1, r2, length, True


@jitable
def _solution(p1, p2, semi_axes_m, quadrant_axis, quadrant_sign, method, buffers):
    """(status, r1, r2, arc length, the arc's point count, the scale); the arc's points, in
    scaled coordinates, in ``buffers[0][0]``."""
    dims = semi_axes_m
    scale = 3.0 / (dims[0] + dims[1] + dims[2])
    q1, q2, abc = _scaled(scale, p1), _scaled(scale, p2), _scaled(scale, dims)
    e1, e2 = _excess(q1, abc), _excess(q2, abc)
    if e1 < -1e-4 or e2 < -1e-4:
        return _INSIDE, NAN3, NAN3, 0.0, 0, scale
    if abs(dot(unit(q1)[0], unit(q2)[0]) - 1.0) < 1e-4:
        return _NO_WRAP, NAN3, NAN3, 0.0, 0, scale
    crosses, x1, x2 = _crossings(q1, q2, abc)
    if not crosses:
        return _NO_WRAP, NAN3, NAN3, 0.0, 0, scale
    centre = (0.0, 0.0, 0.0)
    c1, fan_weight, t_axis = _plane_point(q1, q2, abc, x1, x2, method)
    start1 = start2 = c1  # the tangent iterations start at c1 ...
    if method == _AXIAL and not 0.0 < t_axis < 1.0:
        start1, start2 = x1, x2  # ... or, axial with no crossing inside, at the crossings
    if quadrant_sign != 0 and sign(c1[quadrant_axis]) != quadrant_sign:
        c1, start1 = _mirror(c1, abc, quadrant_axis, fan_weight)
        start2 = start1
    normal, _ = unit(cross(sub(q1, q2), sub(q1, c1)))
    offset = -dot(normal, c1)
    path, work = buffers
    r1 = tangent_point(e1, start1, q1, centre, abc, normal, offset, work)
    r2 = tangent_point(e2, start2, q2, centre, abc, normal, offset, work)
    n, length = surface_path(r1, r2, centre, abc, normal, offset, False, scale, path)
    if quadrant_sign != 0 and n > 2 and _turns_back(q1, q2, r1, r2, path[0], n):
        n, length = surface_path(r1, r2, centre, abc, normal, offset, True, scale, path)
    return _MANDATORY, _divided(r1, scale), _divided(r2, scale), length / scale, n, scale


@jitable
def _divided(v, s):
    return (v[0] / s, v[1] / s, v[2] / s)


@jitable
def _scaled(s: float, v):
    """s * v of a 3-vector as floats."""
    return (v[0] * s, v[1] * s, v[2] * s)


@jitable
def _excess(q, abc) -> float:
    """``sum((q / abc)^2) - 1``: how far outside the (scaled) ellipsoid q lies."""
    x, y, z = q[0] / abc[0], q[1] / abc[1], q[2] / abc[2]
    return (x * x + y * y + z * z) - 1.0


@jitable
def _crossings(q1, q2, abc):
    """(crosses, entry near p1, exit near p2) where the segment crosses the ellipsoid, both
    strictly inside the segment (``crosses`` False otherwise)."""
    d = sub(q1, q2)
    f1 = (d[0] / abc[0], d[1] / abc[1], d[2] / abc[2])
    f2 = (q2[0] / abc[0], q2[1] / abc[1], q2[2] / abc[2])
    qa, qb, qc = dot(f1, f1), 2.0 * dot(f1, f2), dot(f2, f2) - 1.0
    disc = qb * qb - 4.0 * qa * qc
    if disc < 0.0:
        return False, NAN3, NAN3
    root = math.sqrt(disc)
    l1, l2 = (-qb + root) / (2.0 * qa), (-qb - root) / (2.0 * qa)
    if not (0.0 < l1 < 1.0) or not (0.0 < l2 < 1.0):
        return False, NAN3, NAN3
    return True, along(q2, l1, d), along(q2, l2, d)


@jitable
def _ratio(a: float, b: float) -> float:
    """a / b with IEEE's infinities and NaN for b == 0 (numpy's, not Python's error)."""
    if b != 0.0:
        return a / b
    if a == 0.0 or a != a:
        return math.nan
    return math.copysign(math.inf, a) * math.copysign(1.0, b)


@jitable
def _plane_point(q1, q2, abc, x1, x2, method):
    """(c1, fan weight (-inf when no fan), the axial point's chord fraction): the point of the
    ellipsoid the wrapping plane goes through."""
    chord = sub(x2, x1)
    direction, _ = unit(sub(q1, q2))
    cosines = (abs(direction[0]), abs(direction[1]), abs(direction[2]))
    best = 0
    for i in (1, 2):
        if cosines[i] > cosines[best]:
            best = i
    t_best = _ratio(0.0 - x1[best], chord[best])  # where the chord crosses that plane
    if method == _MIDPOINT:
        mid = along(x1, 0.5, sub(x2, x1))
        return _project(abc, mid, NAN3, -1), -math.inf, t_best
    axial_sv = along(x1, t_best, chord)
    axial_c1 = _project(abc, axial_sv, NAN3, best)
    mu = cosines[best]
    if method == _HYBRID and mu > BLEND_MIN:
        fade = 1.0
        if t_best < 0.0 or t_best > 1.0:
            fade = 0.0
        elif t_best < END_BLEND:
            fade = t_best / END_BLEND
        elif t_best > 1.0 - END_BLEND:
            fade = (1.0 - t_best) / END_BLEND
        if fade < 1.0:
            mu = BLEND_MIN + fade * (mu - BLEND_MIN)
    c1 = NAN3
    if method == _AXIAL or mu > BLEND_MIN:
        c1 = axial_c1
    if method == _HYBRID and mu < BLEND_MAX:
        fan_c1, weight = _with_fan(abc, x1, chord, c1, mu)
        return fan_c1, weight, t_best
    return c1, -math.inf, t_best


@jitable
def _with_fan(abc, x1, chord, axial_c1, mu):
    """(c1, fan weight): the fan's point (the mean direction from chord samples to their
    projections, from the chord's middle), blended with the axial point when mu is between
    BLEND_MIN and BLEND_MAX. A projection that did not stop takes the one before it."""
    total = (0.0, 0.0, 0.0)
    eps = np.finfo(np.float64).eps
    before = NAN3
    for i in range(FAN_SAMPLES - 2):
        f = (i + 1) / FAN_SAMPLES
        sample = (x1[0] + f * chord[0], x1[1] + f * chord[1], x1[2] + f * chord[2])
        _, projected = closest_point(abc, sample, -1, True)
        if projected[0] != projected[0]:
            projected = before
        before = projected
        b0 = projected[0] - sample[0]
        b1 = projected[1] - sample[1]
        b2 = projected[2] - sample[2]
        length = math.sqrt(b0 * b0 + b1 * b1 + b2 * b2)
        if length >= eps:
            b0, b1, b2 = b0 / length, b1 / length, b2 / length
        else:  # (a NaN length too: no projection yet)
            b0 = b1 = b2 = 0.0
        total = (total[0] + b0, total[1] + b1, total[2] + b2)
    total, _ = unit(total)
    fan_point = along(along(x1, 0.5, chord), 1.0, total)
    if mu <= BLEND_MIN:
        return _project(abc, fan_point, axial_c1, -1), 1.0
    w = (mu - BLEND_MIN) / (BLEND_MAX - BLEND_MIN)
    fan_c1 = _project(abc, fan_point, NAN3, -1)
    blend = (
        w * axial_c1[0] + (1.0 - w) * fan_c1[0],
        w * axial_c1[1] + (1.0 - w) * fan_c1[1],
        w * axial_c1[2] + (1.0 - w) * fan_c1[2],
    )
    return _project(abc, blend, axial_c1, -1), 1.0 - w


@jitable
def _project(abc, p, previous, plane_axis):
    """closest_point, or ``previous`` where its iteration does not stop (OpenSim leaves its
    output variable as it was)."""
    found, q = closest_point(abc, p, plane_axis)
    return q if found else previous


@jitable
def _mirror(c1, abc, ax, fan_weight):
    """(c1, start) for a c1 off the allowed side: mirrored across the quadrant's plane (the
    tangent iterations start there); after a fan, also pulled back towards that plane by the
    fan's weight and projected onto the ellipsoid again."""
    original = c1[ax]
    mirrored = _with(c1, ax, -c1[ax])
    # (OpenSim then tests for "no fan weight yet" by comparing -inf with -inf through their
    # difference, NaN, which is never within its tolerance: without a fan nothing more happens)
    fan_weight = min(fan_weight, 1.0)
    if fan_weight > 0.0:
        middle = (original + mirrored[ax]) / 2.0
        pulled = _with(mirrored, ax, mirrored[ax] + fan_weight * (middle - mirrored[ax]))
        return _project(abc, pulled, pulled, -1), mirrored
    return mirrored, mirrored


@jitable
def _with(v, i, x):
    """v with component i set to x."""
    return (x if i == 0 else v[0], x if i == 1 else v[1], x if i == 2 else v[2])


@jitable
def _turns_back(q1, q2, r1, r2, pts, n) -> bool:
    """The first or last piece of the surface path (its ``n`` points) points back towards its
    end point."""
    k = n - 2
    a, _ = unit(sub(q1, r1))
    b, _ = unit((pts[1, 0] - r1[0], pts[1, 1] - r1[1], pts[1, 2] - r1[2]))
    c, _ = unit(sub(q2, r2))
    d, _ = unit((pts[k, 0] - r2[0], pts[k, 1] - r2[1], pts[k, 2] - r2[2]))
    return dot(a, b) > 0.0 or dot(c, d) > 0.0
