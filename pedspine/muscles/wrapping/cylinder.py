"""A straight segment wrapped over a cylinder, as OpenSim 4.6's WrapCylinder does it.

Surface frame: the cylinder's axis is z, through the origin; points in m. The solution is
analytical up to one approximation OpenSim makes and that is kept here so that lengths agree:

1. In the view along the axis, each end point has two tangent lines to the circle; the pair of
   tangent points is chosen by the quadrant (or, for "all", the pair closest in angle).
2. The axial position of the two tangent points is not solved exactly (the exact path unrolls to
   a straight line): each is slid along the cylinder's surface line to where that line meets the
   plane through p1, p2 and an "apex" point of the cylinder between them.
3. The path on the surface is the helix from r1 to r2, of length ``sqrt((R theta)^2 + dz^2)``.
4. Only when the muscle has more than one wrap (OpenSim's ``singleWrap`` false), r1 and r2 are
   then slid along the axis, up to 100 times, until the straight segments meet the helix within
   0.1 degree of tangency (each step 1.5 times the correction a linearisation asks for).

The segment does not wrap when an end point lies inside the (infinite) cylinder, when it misses
the cylinder and the quadrant is "all", when the quadrant's rules say so (see
:func:`_constrained_status`), or when both tangent points lie beyond the cylinder's length.
"""

from __future__ import annotations

import math

import numpy as np

from ...compiled import jitable, kernel
from .surface import ALL_SIDES, INSIDE, NO_WRAP, STATUS_CODES, Quadrant, SurfaceWrap, WrapStatus
from .triples import (
    NAN3,
    Triple,
    add,
    along,
    array,
    closest_point_on_line,
    closest_point_on_z_line,
    closest_points_of_lines,
    cross,
    distance_sq_point_to_line,
    dot,
    norm,
    rotate_about_z,
    scale,
    segment_plane_intersection,
    sub,
    triple,
    unit,
    unit_or_nan,
)
from .vectors import EPS, ROUNDOFF, acos, sign, sqrt

AXIS_POINT = (0.0, 0.0, -1.0)
AXIS = (0.0, 0.0, 1.0)
#: tangency wanted at the end points when the tangent points are refined (rad)
TANGENCY_TOLERANCE_RAD = 0.1 * math.pi / 180.0
MAX_REFINEMENTS = 100
#: added to the tolerance before a difference of cosines alone decides tangency (far above
#: the arc cosine's rounding, ~1e-15 rad; see :func:`_off_tangent`)
COSINE_MARGIN = 1e-12
#: the helix is cut into pieces of about this length (m) to test tangency
SPIRAL_STEP_M = 0.002
_NO_WRAP, _INSIDE, _WRAPPED, _MANDATORY = STATUS_CODES


def wrap_cylinder(
    p1: np.ndarray,
    p2: np.ndarray,
    radius_m: float,
    length_m: float,
    quadrant: Quadrant = ALL_SIDES,
    *,
    refine_tangency: bool = False,
) -> SurfaceWrap:
    """Wrap the segment p1 -> p2 (surface frame, m) over the cylinder.

    ``refine_tangency``: OpenSim's iterative tangency refinement, which it applies when the
    muscle's path has more than one wrap (step 4 of the module docstring). The computation
    runs compiled on plain floats (:func:`cylinder_kernel`); the result holds numpy arrays.
    """
    status, r1, r2, length, arc, converged = cylinder_kernel(
        triple(p1),
        triple(p2),
        float(radius_m),
        float(length_m),
        int(quadrant.axis),
        int(quadrant.sign),
        bool(refine_tangency),
    )
    if status == _INSIDE:
        return INSIDE
    if status == _NO_WRAP:
        return NO_WRAP
    return SurfaceWrap(WrapStatus(status), array(r1), array(r2), length, arc, converged)


@kernel
def cylinder_kernel(p1, p2, radius_m, length_m, quadrant_axis, quadrant_sign, refine_tangency):
    """The cylinder's wrap of p1 -> p2 (tuples of floats, surface frame, m; the quadrant as
    its axis and sign) as (status, r1, r2, arc length, (k, 3) arc points, converged): the
    tangent points NaN and no arc points where it does not wrap."""
    status, r1, r2, length, converged, theta, dz, n_steps, long_wrap = cylinder_solution(
        p1, p2, radius_m, length_m, quadrant_axis, quadrant_sign, refine_tangency
    )
    pts = np.empty((n_steps + 1 if status >= _WRAPPED else 0, 3))
    for i in range(pts.shape[0]):
        x, y, z = _helix_point(r1, theta, dz, long_wrap, i / n_steps)
        pts[i, 0], pts[i, 1], pts[i, 2] = x, y, z
    return status, r1, r2, length, pts, converged


@jitable
def cylinder_solution(p1, p2, radius_m, length_m, quadrant_axis, quadrant_sign, refine_tangency):
    """:func:`cylinder_kernel`'s solution without its arc points: (status, r1, r2, arc
    length, converged, and the helix's angle, rise, pieces and sense to draw it with)."""
    r_sq = radius_m * radius_m
    if (
        distance_sq_point_to_line(p1, AXIS_POINT, AXIS) < r_sq
        or distance_sq_point_to_line(p2, AXIS_POINT, AXIS) < r_sq
    ):
        return _no_wrap(_INSIDE)
    half = 0.5 * length_m
    near_line, t_line, near_axis, _ = closest_points_of_lines(
        p1, p2, (0.0, 0.0, -half), (0.0, 0.0, half)
    )
    crosses = _sq(sub(near_line, near_axis)) < r_sq and 0.0 < t_line < 1.0
    status = _MANDATORY if crosses else _WRAPPED
    if quadrant_sign == 0 and not crosses:
        return _no_wrap(_NO_WRAP)
    if quadrant_sign != 0:
        status = _constrained_status(p1, p2, near_line, crosses, quadrant_axis, quadrant_sign)
        if status < 0:
            return _no_wrap(_NO_WRAP)
    c1, c2 = _tangent_candidates(p1, radius_m), _tangent_candidates(p2, radius_m)
    if quadrant_sign != 0:
        r1, r2, far_side = _constrained_pair(c1, c2, quadrant_axis, quadrant_sign)
        long_wrap = dot(add(sub(r1, c1[2]), sub(r2, c2[2])), add(sub(r1, p1), sub(r2, p2))) < 0.0
    else:
        r1, r2 = _unconstrained_pair(c1, c2)
        far_side = long_wrap = False
    apex = _apex(p1, p2, c1, c2, radius_m, far_side)
    r1, r2 = _slide_to_plane(p1, p2, apex, r1, r2, c1[2], c2[2])
    if (r1[2] < -half or r1[2] > half) and (r2[2] < -half or r2[2] > half):
        return _no_wrap(_NO_WRAP)
    return _spiral(p1, p2, r1, r2, radius_m, long_wrap, refine_tangency, status)


@jitable
def _no_wrap(status):
    return status, NAN3, NAN3, 0.0, True, 0.0, 0.0, 1, False


@jitable
def _sq(v: Triple) -> float:
    return dot(v, v)


@jitable
def _constrained_status(p1, p2, near_line, crosses, ax, s):
    """Status of a quadrant-restricted wrap (``ax``, ``s``: the quadrant's axis and sign), -1
    for no wrap.

    When either end point is on the allowed side, the segment must cross the cylinder
    (mandatory), or else its ends be on opposite sides and its closest point to the axis off
    the allowed side (a wrap); otherwise it does not wrap. With both ends off the allowed side
    it wraps (round the allowed side)."""
    if sign(p1[ax]) == s or sign(p2[ax]) == s:
        if crosses:
            return _MANDATORY
        if sign(p1[ax]) != sign(p2[ax]) and sign(near_line[ax]) != s:
            return _WRAPPED
        return -1
    return _WRAPPED


@jitable
def _tangent_candidates(p: Triple, radius_m: float):
    """(a, b, on_axis, distance): the two tangent points (a, b) of the lines from an end point
    to the circle in the plane perpendicular to the axis through it, the end point's foot on
    the axis and its distance from the axis."""
    on_axis = closest_point_on_z_line(p, AXIS_POINT)
    out, dist = unit(sub(p, on_axis))
    to_foot = radius_m * (radius_m / dist)  # R sin(theta): from the axis to the chord's foot
    foot = along(on_axis, to_foot, out)
    half_chord = sqrt(radius_m * radius_m - to_foot * to_foot)
    side = scale(half_chord, cross(AXIS, out))
    return add(foot, side), sub(foot, side), on_axis, dist


@jitable
def _angle(u: Triple, v: Triple) -> float:
    return acos(dot(u, v) / (norm(u) * norm(v)))


@jitable
def _constrained_pair(c1, c2, ax, s):
    """(r1, r2, far_side): OpenSim's choice of tangent points on the allowed side; the pair
    is (a1, b2) or (b1, a2), picked by which candidates lie on the allowed side, and
    ``far_side`` tells which apex to use (candidates as :func:`_tangent_candidates`)."""
    a1, b1, axis1, _ = c1
    a2, b2, axis2, _ = c2
    alpha = _angle(sub(a1, axis1), sub(b2, axis2))
    beta = _angle(sub(b1, axis1), sub(a2, axis2))
    a_wider = alpha > beta
    on_a1, on_b1 = sign(a1[ax]) == s, sign(b1[ax]) == s
    on_a2, on_b2 = sign(a2[ax]) == s, sign(b2[ax]) == s
    # r1 = a1, r2 = b2 (far side: a_wider), or r1 = b1, r2 = a2 (far side: not a_wider)
    if on_a1 and on_b1:
        return (b1, a2, not a_wider) if on_a2 else (a1, b2, a_wider)
    if on_a1:
        return a1, b2, a_wider
    if on_b1 or on_a2:
        return b1, a2, not a_wider
    if on_b2:
        return a1, b2, a_wider
    # none of the four on the allowed side: the wider pair, far side
    return (a1, b2, True) if a_wider else (b1, a2, True)


@jitable
def _unconstrained_pair(c1, c2):
    """The candidate pair closest in angle about the axis (first of the largest dots)."""
    a1, b1, axis1, _ = c1
    a2, b2, axis2, _ = c2
    u1a, _ = unit(sub(a1, axis1))
    u1b, _ = unit(sub(b1, axis1))
    u2a, _ = unit(sub(a2, axis2))
    u2b, _ = unit(sub(b2, axis2))
    d1, d2, d3, d4 = dot(u1a, u2a), dot(u1a, u2b), dot(u1b, u2a), dot(u1b, u2b)
    if d1 > d2 and d1 > d3 and d1 > d4:
        return a1, a2
    if d2 > d3 and d2 > d4:
        return a1, b2
    if d3 > d4:
        return b1, a2
    return b1, b2


@jitable
def _apex(p1, p2, c1, c2, radius_m: float, far_side: bool):
    """The point of the cylinder between the end points that the path's plane goes through:
    on the surface line facing (or, far side, opposite) the point of the segment that divides
    it in the ratio of the end points' distances from the axis."""
    t = c1[3] / (c1[3] + c2[3])
    mid = along(p1, t, sub(p2, p1))
    axis_pt = closest_point_on_z_line(mid, AXIS_POINT)
    l1, _ = unit(sub(p1, axis_pt))
    l2, _ = unit(sub(p2, axis_pt))
    normal, _ = unit(unit_or_nan(cross(l1, l2)))
    v1, _ = unit(cross(AXIS, normal))
    v2, _ = unit(cross(normal, AXIS))
    apex1 = along(axis_pt, radius_m, v1)
    apex2 = along(axis_pt, radius_m, v2)
    nearer_1 = _sq(sub(mid, apex1)) < _sq(sub(mid, apex2))
    if far_side:
        return apex2 if nearer_1 else apex1
    return apex1 if nearer_1 else apex2


@jitable
def _slide_to_plane(p1, p2, apex, r1, r2, axis1, axis2):
    """Slide r1 and r2 along their surface lines to the plane through p1, p2 and the apex
    (each only if the crossing lies within 10 m and, seen along the axis, is not beyond
    the other end's foot; OpenSim's test, kept as it is)."""
    u, _ = unit(sub(p1, apex))
    v, _ = unit(sub(p2, apex))
    normal = unit_or_nan(cross(u, v))
    d = -dot(p1, normal)
    ten = (0.0, 0.0, 10.0)  # 10 m along the axis
    hit1, r1p = segment_plane_intersection(sub(r1, ten), add(r1, ten), normal, d)
    hit2, r2p = segment_plane_intersection(sub(r2, ten), add(r2, ten), normal, d)
    new1, new2 = r1, r2
    if hit1:
        # OpenSim projects onto the line through axis1 *along the vector axis2* (a point,
        # used as a direction): parallel to the axis unless axis2 is the origin
        foot, _ = closest_point_on_line(r1p, axis1, axis2)
        if _sq(sub(foot, axis2)) < _sq(sub(axis1, axis2)):
            new1 = r1p
    if hit2:
        foot, _ = closest_point_on_line(r2p, axis2, axis1)
        if _sq(sub(foot, axis1)) < _sq(sub(axis2, axis1)):
            new2 = r2p
    return new1, new2


@jitable
def _spiral(p1, p2, r1, r2, radius_m, long_wrap, refine, status):
    """The helix from r1 to r2 (the long way round when ``long_wrap``), with OpenSim's
    tangency refinement when ``refine``; :func:`cylinder_solution`'s result."""
    refinements = 0
    while True:
        theta, dz, length = _helix(r1, r2, radius_m, long_wrap)
        n_steps = max(int(length / SPIRAL_STEP_M), 1) if length == length else 1  # (NaN: 1)
        if refine and n_steps >= 2 and refinements < MAX_REFINEMENTS:
            t = 1.0 / n_steps
            moved1, new1 = _refine_tangent(p1, r1, _helix_point(r1, theta, dz, long_wrap, t))
            # (r1 may have moved: OpenSim's second test uses the moved r1 and the old helix)
            if moved1:
                r1 = new1
            w = _helix_point(r1, theta, dz, long_wrap, 1.0 - t)
            moved2, new2 = _refine_tangent(p2, r2, w)
            if moved2:
                r2 = new2
            if moved1 or moved2:
                refinements += 1
                continue
        break
    converged = not (refine and refinements >= MAX_REFINEMENTS)
    return status, r1, r2, length, converged, theta, dz, n_steps, long_wrap


@jitable
def _helix(r1, r2, radius_m, long_wrap):
    """(angle about the axis, axial rise, length) of the helix from r1 to r2; the long way
    the angle is 2 pi - theta (OpenSim's, also when theta < 0). OpenSim takes the two points'
    feet on the axis through normalised vectors; here they are exact, (0, 0, z): the angle
    from the points' x and y, the rise their z difference (the same up to rounding; the
    refinement's hot path)."""
    u0, u1, v0, v1 = r1[0], r1[1], r2[0], r2[1]
    theta = math.atan2(u0 * v1 - u1 * v0, u0 * v0 + u1 * v1)
    if long_wrap:
        theta = 2.0 * math.pi - theta
    dz = r2[2] - r1[2]
    x = radius_m * theta
    return theta, dz, math.sqrt(x * x + dz * dz)


@jitable
def _helix_point(r1, theta, dz, long_wrap, t):
    sense = -1.0 if long_wrap else 1.0
    x, y, z = rotate_about_z(sense * t * theta, r1)
    rise = t * dz
    return (x + 0.0 * rise, y + 0.0 * rise, z + rise)  # numpy's + AXIS * rise, term by term


@jitable
def _refine_tangent(p: Triple, r: Triple, w: Triple):
    """(moved, r'): tangent point r slid along the axis when the line p -> r and the helix's
    first piece r -> w meet the axis at angles more than the tolerance apart: to 1.5 times the
    way towards where the line p -> w comes closest to r's surface line (``moved`` False: r
    kept). OpenSim finds that point with its general closest points of two lines; r's surface
    line is parallel to the axis, so here it is solved in the plane across the axis (the same
    up to rounding; NaN where the line p -> w is parallel to the axis, as OpenSim's)."""
    if not _off_tangent(_axial_cosine(p, r), _axial_cosine(r, w)):
        return False, r
    d0, d1, d2 = w[0] - p[0], w[1] - p[1], w[2] - p[2]
    across = d0 * d0 + d1 * d1
    if across <= ROUNDOFF * (across + d2 * d2) or abs(d2) < EPS:
        return True, NAN3
    s = ((r[0] - p[0]) * d0 + (r[1] - p[1]) * d1) / across
    return True, (r[0], r[1], r[2] + 1.5 * ((p[2] + s * d2) - r[2]))


@jitable
def _off_tangent(cos_a: float, cos_b: float) -> bool:
    """``|acos(cos_a) - acos(cos_b)| > TANGENCY_TOLERANCE_RAD``, the arc cosines skipped where
    the cosines alone decide it: for cosines within [-1, 1], |acos a - acos b| >= |a - b|
    (the arc cosine's slope is at least 1 in magnitude), so a difference of cosines beyond
    the tolerance (plus a margin far above acos's rounding) is beyond it in angle too. The
    same answer as computing both angles, at every input (NaN and |cosine| > 1 included)."""
    if -1.0 <= cos_a <= 1.0 and -1.0 <= cos_b <= 1.0:
        if abs(cos_a - cos_b) > TANGENCY_TOLERANCE_RAD + COSINE_MARGIN:
            return True
    return abs(acos(cos_a) - acos(cos_b)) > TANGENCY_TOLERANCE_RAD


@jitable
def _axial_cosine(a: Triple, b: Triple) -> float:
    """``dot(unit(b - a), AXIS)`` written out (:func:`~.triples.unit`'s operations)."""
    d0, d1, d2 = b[0] - a[0], b[1] - a[1], b[2] - a[2]
    mag = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
    if mag >= EPS:
        inv = 1.0 / mag
        return (d0 * inv) * 0.0 + (d1 * inv) * 0.0 + (d2 * inv) * 1.0
    return 0.0 * 0.0 + 0.0 * 0.0 + 0.0 * 1.0
