"""Small vector helpers of the wrap-surface solutions (3-vectors as numpy arrays, any unit).

They follow the conventions OpenSim 4.6's wrapping code relies on, so that the solutions built
on them choose the same branches: a vector shorter than machine epsilon normalises to zero; the
sign of zero is +1; an arc cosine outside [-1, 1] is NaN (every comparison with it false), as
C's ``acos``.
"""

from __future__ import annotations

import math

import numpy as np

from ...compiled import jitable

EPS = float(np.finfo(float).eps)
#: |a - b| at or below this counts as equal (OpenSim's ROUNDOFF_ERROR)
ROUNDOFF = 2e-13
#: a line and a plane this close to parallel do not intersect (OpenSim's LINE_EPSILON)
LINE_EPSILON = 1e-5


@jitable
def sign(x: float) -> int:
    """+1 for x >= 0, -1 otherwise (NaN: -1)."""
    return 1 if x >= 0.0 else -1


@jitable
def acos(x: float) -> float:
    """Arc cosine (rad); NaN outside [-1, 1] instead of an error."""
    return math.acos(x) if -1.0 <= x <= 1.0 else math.nan


@jitable
def sqrt(x: float) -> float:
    """Square root; NaN for negative x instead of an error (as C's ``sqrt``)."""
    return math.sqrt(x) if x >= 0.0 else math.nan


def norm(v: np.ndarray) -> float:
    """Euclidean length."""
    return math.sqrt(float(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]))


def dot(a: np.ndarray, b: np.ndarray) -> float:
    return float(a[0] * b[0] + a[1] * b[1] + a[2] * b[2])


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.array(
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    )


def unit(v: np.ndarray) -> tuple[np.ndarray, float]:
    """(v / |v|, |v|); the zero vector when |v| < machine epsilon."""
    mag = norm(v)
    if mag >= EPS:
        return v * (1.0 / mag), mag
    return np.zeros(3), mag


def closest_point_on_line(
    point: np.ndarray, line_point: np.ndarray, direction: np.ndarray
) -> tuple[np.ndarray, float]:
    """Closest point to ``point`` on the line through ``line_point`` along ``direction``
    (any length), and its parameter in units of ``direction``'s length."""
    v1, mag = unit(point - line_point)
    v2, mag2 = unit(direction)
    t = dot(v1, v2) * mag
    closest = line_point + t * v2
    return closest, (t / mag2 if mag2 != 0.0 else math.nan)


#: depth of :func:`pairwise_sum`'s stack (numpy's recursion halves the count each level)
SUM_STACK_DEPTH = 64


@jitable
def sum_stack():
    """The work arrays :func:`pairwise_sum` needs: (SUM_STACK_DEPTH, 3) int64 and
    (SUM_STACK_DEPTH,) float64."""
    return np.empty((SUM_STACK_DEPTH, 3), np.int64), np.empty(SUM_STACK_DEPTH)


@jitable
def pairwise_sum(a, lo, n, stack):
    """``np.sum(a[lo:lo + n])`` bit for bit: numpy's pairwise summation of float64, its
    recursion (halves rounded down to multiples of 8 above 128 terms) unrolled on ``stack``
    (:func:`sum_stack`; allocation-free, for the kernels that allocate nothing)."""
    if n <= 128:
        return _pairwise_block(a, lo, n)
    nodes, values = stack  # nodes: (start, size, phase) of each pending part
    nodes[0, 0], nodes[0, 1], nodes[0, 2], top, done = lo, n, 0, 0, 0
    while top >= 0:
        start, size = nodes[top, 0], nodes[top, 1]
        if size <= 128:
            values[done] = _pairwise_block(a, start, size)
            done += 1
            top -= 1
            continue
        half = size // 2
        half -= half % 8
        if nodes[top, 2] == 2:  # both halves summed: combine them
            values[done - 2] = values[done - 2] + values[done - 1]
            done -= 1
            top -= 1
            continue
        nodes[top, 2] += 1
        first = nodes[top, 2] == 1
        top += 1
        nodes[top, 0] = start if first else start + half
        nodes[top, 1] = half if first else size - half
        nodes[top, 2] = 0
    return values[0]


@jitable
def _pairwise_block(a, lo, n):
    """numpy's pairwise sum of at most 128 terms: 8 accumulators, then the rest in order."""
    if n < 8:
        res = 0.0
        for i in range(n):
            res += a[lo + i]
        return res
    r0, r1, r2, r3 = a[lo], a[lo + 1], a[lo + 2], a[lo + 3]
    r4, r5, r6, r7 = a[lo + 4], a[lo + 5], a[lo + 6], a[lo + 7]
    i = 8
    while i < n - n % 8:
        k = lo + i
        r0, r1, r2, r3 = r0 + a[k], r1 + a[k + 1], r2 + a[k + 2], r3 + a[k + 3]
        r4, r5, r6, r7 = r4 + a[k + 4], r5 + a[k + 5], r6 + a[k + 6], r7 + a[k + 7]
        i += 8
    res = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    for i in range(n - n % 8, n):
        res += a[lo + i]
    return res
