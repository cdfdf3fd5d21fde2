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

Every wrap it finds is mandatory (OpenSim's).
"""

from __future__ import annotations

import math

import numpy as np

from .ellipsoid_path import surface_path, tangent_point
from .ellipsoid_projection import closest_point, closest_points
from .surface import ALL_SIDES, INSIDE, NO_WRAP, Quadrant, SurfaceWrap, WrapStatus
from .triples import Triple, along, array, sub, triple
from .triples import unit as unit3
from .vectors import cross, dot, sign, unit

#: below this |cos| of the segment to its most parallel axis the plane is 100 % the fan's
BLEND_MIN = 0.7073
#: above it 100 % the axial point's
BLEND_MAX = 0.9
FAN_SAMPLES = 300
#: the axial point fades out when it lies this close (fraction of the chord) to the chord's ends
END_BLEND = 0.3
METHODS = ("hybrid", "midpoint", "axial")


def wrap_ellipsoid(
    p1: np.ndarray,
    p2: np.ndarray,
    semi_axes_m,
    quadrant: Quadrant = ALL_SIDES,
    method: str = "hybrid",
) -> SurfaceWrap:
    """Wrap the segment p1 -> p2 (surface frame, m) over the ellipsoid of ``semi_axes_m``;
    ``method``: the PathWrap's "hybrid", "midpoint" or "axial"."""
    # the tests that reject most segments on floats (:mod:`.triples`, numpy's operations)
    dims = triple(semi_axes_m)
    scale = 3.0 / (dims[0] + dims[1] + dims[2])
    t1, t2, abc_t = _scaled(scale, p1), _scaled(scale, p2), _scaled(scale, dims)
    e1, e2 = _excess(t1, abc_t), _excess(t2, abc_t)
    if e1 < -1e-4 or e2 < -1e-4:
        return INSIDE
    if abs(dot(unit3(t1)[0], unit3(t2)[0]) - 1.0) < 1e-4:
        return NO_WRAP
    crossings = _crossings(t1, t2, abc_t)
    if crossings is None:
        return NO_WRAP
    q1, q2, abc = array(t1), array(t2), array(abc_t)
    centre = np.zeros(3)
    c1, fan_weight, t_axis = _plane_point(q1, q2, abc, *crossings, method)
    start1 = start2 = c1  # the tangent iterations start at c1 ...
    if method == "axial" and not 0.0 < t_axis < 1.0:
        start1, start2 = crossings  # ... or, axial with no crossing inside, at the crossings
    if quadrant.sign != 0 and sign(c1[quadrant.axis]) != quadrant.sign:
        c1, start1, start2 = _mirror(c1, abc, quadrant, fan_weight)
    normal, _ = unit(cross(q1 - q2, q1 - c1))
    offset = -dot(normal, c1)
    r1 = tangent_point(e1, start1, q1, centre, abc, normal, offset)
    r2 = tangent_point(e2, start2, q2, centre, abc, normal, offset)
    pts, length = surface_path(r1, r2, centre, abc, normal, offset, False, scale)
    if quadrant.sign != 0 and len(pts) > 2 and _turns_back(q1, q2, r1, r2, pts):
        pts, length = surface_path(r1, r2, centre, abc, normal, offset, True, scale)
    return SurfaceWrap(WrapStatus.MANDATORY, r1 / scale, r2 / scale, length / scale, pts / scale)


def _scaled(s: float, v) -> Triple:
    """s * v of a 3-vector (array or tuple) as floats."""
    return (float(v[0]) * s, float(v[1]) * s, float(v[2]) * s)


def _excess(q: Triple, abc: Triple) -> float:
    """``sum((q / abc)^2) - 1``: how far outside the (scaled) ellipsoid q lies."""
    x, y, z = q[0] / abc[0], q[1] / abc[1], q[2] / abc[2]
    return (x * x + y * y + z * z) - 1.0


def _crossings(q1: Triple, q2: Triple, abc: Triple):
    """(entry near p1, exit near p2) (numpy arrays) where the segment crosses the ellipsoid,
    both strictly inside the segment; None otherwise."""
    d = sub(q1, q2)
    f1 = (d[0] / abc[0], d[1] / abc[1], d[2] / abc[2])
    f2 = (q2[0] / abc[0], q2[1] / abc[1], q2[2] / abc[2])
    qa, qb, qc = dot(f1, f1), 2.0 * dot(f1, f2), dot(f2, f2) - 1.0
    disc = qb * qb - 4.0 * qa * qc
    if disc < 0.0:
        return None
    root = math.sqrt(disc)
    l1, l2 = (-qb + root) / (2.0 * qa), (-qb - root) / (2.0 * qa)
    if not (0.0 < l1 < 1.0) or not (0.0 < l2 < 1.0):
        return None
    return array(along(q2, l1, d)), array(along(q2, l2, d))


def _plane_point(q1, q2, abc, x1, x2, method: str):
    """(c1, fan weight (-inf when no fan), the axial point's chord fraction): the point of the
    ellipsoid the wrapping plane goes through."""
    chord = x2 - x1
    direction, _ = unit(q1 - q2)
    cosines = np.abs(direction)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (0.0 - x1) / chord  # chord fraction where it crosses each coordinate plane
    best = 0
    for i in (1, 2):
        if cosines[i] > cosines[best]:
            best = i
    t_best = float(t[best])
    if method == "midpoint":
        mid = x1 + 0.5 * (x2 - x1)
        return _project(abc, mid, np.full(3, math.nan)), -math.inf, t_best
    axial_sv = x1 + t_best * chord
    axial_c1 = _project(abc, axial_sv, np.full(3, math.nan), plane_axis=best)
    mu = float(cosines[best])
    if method == "hybrid" and mu > BLEND_MIN:
        fade = 1.0
        if t_best < 0.0 or t_best > 1.0:
            fade = 0.0
        elif t_best < END_BLEND:
            fade = t_best / END_BLEND
        elif t_best > 1.0 - END_BLEND:
            fade = (1.0 - t_best) / END_BLEND
        if fade < 1.0:
            mu = BLEND_MIN + fade * (mu - BLEND_MIN)
    c1 = np.full(3, math.nan)
    if method == "axial" or mu > BLEND_MIN:
        c1 = axial_c1
    if method == "hybrid" and mu < BLEND_MAX:
        return (*_with_fan(abc, x1, chord, c1, mu), t_best)
    return c1, -math.inf, t_best


def _with_fan(abc, x1, chord, axial_c1, mu):
    """(c1, fan weight): the fan's point (the mean direction from chord samples to their
    projections, from the chord's middle), blended with the axial point when mu is between
    BLEND_MIN and BLEND_MAX."""
    fractions = np.arange(1, FAN_SAMPLES - 1) / FAN_SAMPLES
    samples = x1 + fractions[:, None] * chord
    blades = _forward_fill(closest_points(abc, samples)) - samples
    lengths = np.sqrt(np.sum(blades * blades, axis=1))
    ok = lengths >= np.finfo(float).eps
    blades[ok] /= lengths[ok, None]
    blades[~ok] = 0.0
    total, _ = unit(blades.sum(axis=0))
    middle = x1 + 0.5 * chord
    fan_point = middle + total
    if mu <= BLEND_MIN:
        return _project(abc, fan_point, axial_c1), 1.0
    w = (mu - BLEND_MIN) / (BLEND_MAX - BLEND_MIN)
    fan_c1 = _project(abc, fan_point, np.full(3, math.nan))
    blend = w * axial_c1 + (1.0 - w) * fan_c1
    return _project(abc, blend, axial_c1), 1.0 - w


def _project(abc, p, previous, plane_axis: int = -1) -> np.ndarray:
    """closest_point, or ``previous`` where its iteration does not stop (OpenSim leaves its
    output variable as it was)."""
    found = closest_point(abc, p, plane_axis)
    return previous.copy() if found is None else found


def _forward_fill(points: np.ndarray) -> np.ndarray:
    """NaN rows (projections that did not converge) take the row before them (OpenSim's
    fan reuses the previous sample's output), or stay NaN at the start."""
    bad = np.flatnonzero(np.isnan(points[:, 0]))
    for k in bad:
        if k > 0:
            points[k] = points[k - 1]
    return points


def _mirror(c1, abc, quadrant: Quadrant, fan_weight: float):
    """(c1, start1, start2) for a c1 off the allowed side: mirrored across the quadrant's
    plane (the tangent iterations start there); after a fan, also pulled back towards that
    plane by the fan's weight and projected onto the ellipsoid again."""
    ax = quadrant.axis
    original = c1.copy()
    c1 = c1.copy()
    c1[ax] = -c1[ax]
    start = c1.copy()
    # (OpenSim then tests for "no fan weight yet" by comparing -inf with -inf through their
    # difference, NaN, which is never within its tolerance: without a fan nothing more happens)
    fan_weight = min(fan_weight, 1.0)
    if fan_weight > 0.0:
        middle = (original[ax] + c1[ax]) / 2.0
        c1[ax] = c1[ax] + fan_weight * (middle - c1[ax])
        c1 = _project(abc, c1, c1)
    return c1, start, start.copy()


def _turns_back(q1, q2, r1, r2, pts) -> bool:
    """The first or last piece of the surface path points back towards its end point."""
    a, _ = unit(q1 - r1)
    b, _ = unit(pts[1] - r1)
    c, _ = unit(q2 - r2)
    d, _ = unit(pts[-2] - r2)
    return dot(a, b) > 0.0 or dot(c, d) > 0.0
