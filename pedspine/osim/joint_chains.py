"""Decompose OpenSim joints into chains of one-degree-of-freedom URDF joints.

An OpenSim joint places its child frame M in its parent frame F as
``X_FM = Trans(sum_i t_i(q) a_i) * Rot(a_1, r_1(q)) * Rot(a_2, r_2(q)) * Rot(a_3, r_3(q))``:
translations along axes of F, then body-fixed rotations. Each axis becomes one URDF joint in
that order (prismatic or revolute), whose value is an affine function of one *independent*
coordinate: ``value = multiplier * q + offset`` (SI). Coupled coordinates are composed into
their independent coordinate here; locked coordinates and constant functions become fixed
transforms. A function that is not affine in q (a spline, for instance the knee translations
of Gait2354) cannot be a URDF joint: it is replaced by the straight line through its value at
the coordinate's default, with the least-squares slope over the range or (on request) the
function's own slope there (its tangent, exact at the default pose), and the
worst-case error of that replacement is measured and reported (never silently).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import functions as fn
from .. import spatial
from .reader import Coordinate, Coupler, Joint, TransformAxis

#: Samples of a coordinate's range used to fit and to measure an approximation.
APPROXIMATION_SAMPLES = 2001


@dataclass(frozen=True)
class Approximation:
    """A joint axis whose function of its coordinate URDF cannot express exactly."""

    joint: str
    axis: str
    kind: str  # rotation | translation
    coordinate: str  # the independent coordinate
    axis_coordinate: str  # the coordinate the OpenSim axis names (maybe coupled to the above)
    function: str  # OpenSim function type that was replaced
    range_si: tuple[float, float]
    slope: float  # value = slope * q_independent + offset
    offset: float
    axis_coordinate_line: tuple[float, float]  # the same line in terms of axis_coordinate
    max_value_error: float  # rad or m
    max_derivative_error: float  # rad/rad, m/rad or m/m


@dataclass(frozen=True)
class Step:
    """One element of a joint chain: a fixed transform or a one-dof URDF joint."""

    name: str  # URDF joint name for moving steps, axis name for fixed ones
    kind: str  # rotation | translation
    axis: np.ndarray
    coordinate: str | None  # independent coordinate for moving steps, None when fixed
    multiplier: float  # moving: value = multiplier * q + offset; fixed: value = offset
    offset: float
    direct_coordinate: str | None  # the coordinate named on the OpenSim axis (maybe dependent)


def independent_of(name: str, couplers: dict[str, Coupler]) -> tuple[str, float, float]:
    """(independent coordinate, a, b) with coordinate ``name`` = a * independent + b."""
    a, b = 1.0, 0.0
    seen = set()
    while name in couplers:
        if name in seen:
            raise ValueError(f"circular coordinate couplings through {name!r}")
        seen.add(name)
        ca, cb = couplers[name].function.linear_coefficients()  # type: ignore[misc]
        a, b = a * ca, a * cb + b
        name = couplers[name].independent
    return name, a, b


#: How a function that is not affine is replaced by a line (see :func:`fit_affine`).
APPROXIMATIONS = ("least_squares", "tangent")


def fit_affine(
    func: fn.Function,
    a: float,
    b: float,
    q_range: tuple[float, float],
    q_anchor: float,
    method: str = "least_squares",
) -> tuple[float, float, float, float]:
    """A line for g(q) = func(a q + b), through its exact value at q_anchor (the default):

    * ``least_squares``: with the least-squares slope over ``q_range`` (smallest errors over
      the whole range);
    * ``tangent``: with g's slope at q_anchor (positions and moment arms exact at the default
      pose, upright standing, where the reference paper's tasks are; errors grow away from it).

    Returns (slope, offset, max |g - line|, max |g' - slope|) over ``q_range``.
    """
    if method not in APPROXIMATIONS:
        from ..exceptions import InvalidValueError

        raise InvalidValueError("approximation", method, f"one of {APPROXIMATIONS}")
    q = np.linspace(q_range[0], q_range[1], APPROXIMATION_SAMPLES)
    g = np.asarray(func.value(a * q + b))
    dg = a * np.asarray(func.derivative(a * q + b))
    g0 = float(func.value(a * q_anchor + b))
    if method == "tangent":
        slope = a * float(func.derivative(a * q_anchor + b))
    else:
        dq = q - q_anchor
        denom = float(dq @ dq)
        slope = float(dq @ (g - g0) / denom) if denom > 0 else 0.0
    offset = g0 - slope * q_anchor
    line = slope * q + offset
    return slope, offset, float(np.max(np.abs(g - line))), float(np.max(np.abs(dg - slope)))


def axis_steps(
    joint: Joint,
    ax: TransformAxis,
    coordinates: dict[str, Coordinate],
    couplers: dict[str, Coupler],
    method: str = "least_squares",
) -> tuple[Step, Approximation | None]:
    """The chain step of one transform axis, and its approximation if one was needed."""
    name = f"{joint.name}_{ax.name}"
    fixed = Step(name, ax.kind, ax.axis, None, 0.0, 0.0, ax.coordinate)
    if ax.coordinate is None:
        return _with(fixed, offset=float(ax.function.value(0.0))), None
    ind, a, b = independent_of(ax.coordinate, couplers)
    coord = coordinates[ind]
    direct = coordinates[ax.coordinate]
    if coord.locked or direct.locked or a == 0.0:
        q_direct = direct.default_si if direct.locked else a * coord.default_si + b
        return _with(fixed, offset=float(ax.function.value(q_direct))), None
    lin = ax.function.linear_coefficients()
    approx = None
    if lin is not None:
        slope, offset = lin[0] * a, lin[0] * b + lin[1]
    else:
        slope, offset, err, derr = fit_affine(
            ax.function, a, b, coord.range_si, coord.default_si, method
        )
        approx = Approximation(
            joint.name,
            ax.name,
            ax.kind,
            ind,
            ax.coordinate,
            ax.function.kind,
            coord.range_si,
            slope,
            offset,
            (slope / a, offset - slope * b / a),
            err,
            derr,
        )
    if slope == 0.0:
        return _with(fixed, offset=offset), approx
    return Step(name, ax.kind, ax.axis, ind, slope, offset, ax.coordinate), approx


def _with(step: Step, *, offset: float) -> Step:
    return Step(step.name, step.kind, step.axis, None, 0.0, offset, step.direct_coordinate)


def joint_steps(
    joint: Joint, coordinates, couplers, method: str = "least_squares"
) -> tuple[list[Step], list[Approximation]]:
    """The chain of a joint: its translations (parent-frame axes), then its rotations."""
    steps, approximations = [], []
    for ax in joint.translations + joint.rotations:
        step, approx = axis_steps(joint, ax, coordinates, couplers, method)
        steps.append(step)
        if approx is not None:
            approximations.append(approx)
    return steps, approximations


def step_transform(step: Step, value: float) -> np.ndarray:
    """4x4 transform produced by a step at the given axis value (rad or m)."""
    if step.kind == "rotation":
        return spatial.transform(rotation=spatial.rotation_about_axis(step.axis, value))
    return spatial.transform(translation=step.axis * value)


def _batched(kind: str, axis: np.ndarray, values: np.ndarray) -> np.ndarray:
    """(n, 4, 4) transforms of one axis at n values (rad or m)."""
    t = np.broadcast_to(np.eye(4), (len(values), 4, 4)).copy()
    if kind == "rotation":
        t[:, :3, :3] = spatial.rotations_about_axis(axis, values)
    else:
        t[:, :3, 3] = np.outer(values, axis)
    return t


def measure_joint_error(
    joint: Joint, steps: list[Step], coordinates, couplers, n_samples: int = 4096, seed: int = 0
) -> tuple[float, float]:
    """Worst-case (position m, orientation rad) error of X_FM over the joint's coordinate ranges.

    Samples seeded random values of the independent coordinates the joint depends on, plus the
    corners of their ranges and the defaults, and compares OpenSim's exact motion
    ``Trans(sum t_i a_i) Rot(a_1, r_1) Rot(a_2, r_2) Rot(a_3, r_3)`` with the chain's.
    """
    axes = joint.translations + joint.rotations
    inds = sorted(
        {s.coordinate for s in steps if s.coordinate is not None}
        | {independent_of(a.coordinate, couplers)[0] for a in axes if a.coordinate is not None}
    )
    inds = [c for c in inds if not coordinates[c].locked]
    rng = np.random.default_rng(seed)
    lo = np.array([coordinates[c].range_si[0] for c in inds])
    hi = np.array([coordinates[c].range_si[1] for c in inds])
    default = np.array([coordinates[c].default_si for c in inds])
    samples = np.vstack([lo + (hi - lo) * rng.random((n_samples, len(inds))), lo, hi, default])
    qi = {c: samples[:, k] for k, c in enumerate(inds)}
    n = len(samples)
    exact = np.broadcast_to(np.eye(4), (n, 4, 4))
    for ax in axes:
        if ax.coordinate is None:
            qd = np.zeros(n)
        else:
            ind, a, b = independent_of(ax.coordinate, couplers)
            direct = coordinates[ax.coordinate]
            if direct.locked:
                qd = np.full(n, direct.default_si)
            elif coordinates[ind].locked:
                qd = np.full(n, a * coordinates[ind].default_si + b)
            else:
                qd = a * qi[ind] + b
        exact = exact @ _batched(ax.kind, ax.axis, np.asarray(ax.function.value(qd)) + 0 * qd)
    chain = np.broadcast_to(np.eye(4), (n, 4, 4))
    for s in steps:
        v = (
            np.full(n, s.offset)
            if s.coordinate is None
            else s.multiplier * qi[s.coordinate] + s.offset
        )
        chain = chain @ _batched(s.kind, s.axis, v)
    pos = float(np.max(np.linalg.norm(exact[:, :3, 3] - chain[:, :3, 3], axis=1)))
    rel = np.swapaxes(exact[:, :3, :3], 1, 2) @ chain[:, :3, :3]
    rot = max(spatial.rotation_angle_rad(r) for r in rel)
    return pos, rot
