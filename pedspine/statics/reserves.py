"""Reserve actuators of static optimisation: coordinate reserves and point actuators.

Coordinate reserves are torque (or force) actuators on every independent coordinate, weak by
default (optimal torque 1 N·m, so each N·m costs as much as one fully active muscle) and always
reported. Point actuators apply a bounded force (three ground-axis components) at a point of a
body: the reference paper's 10 kN "residual point actuators" standing in for floor, plate or
table (Schmid et al. 2020, §2.3.1).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from ..exceptions import InvalidValueError
from .loads import vector3

DEFAULT_OPTIMAL_TORQUE = 1.0  # N·m (rotational) or N (translational)
PAPER_POINT_ACTUATOR_MAX_FORCE_N = 10_000.0  # Schmid et al. 2020, §2.3.1
AXES = ("x", "y", "z")


@dataclass(frozen=True)
class CoordinateReserves:
    """A reserve actuator on every independent coordinate.

    Attributes:
        optimal_torque: default optimal torque (N·m or N); cost (tau / optimal)^2.
        per_coordinate: optimal torques by coordinate name, overriding the default.
        max_normalised: |tau / optimal| bound; ``math.inf`` for unbounded reserves.
        bound_per_coordinate: |tau / optimal| bounds by coordinate name, overriding
            ``max_normalised``; 0 removes a coordinate's reserve (muscles and supports must
            hold it, as in a strength test's feasibility definition).
    """

    optimal_torque: float = DEFAULT_OPTIMAL_TORQUE
    per_coordinate: Mapping[str, float] = field(default_factory=dict)
    max_normalised: float = math.inf
    bound_per_coordinate: Mapping[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        for name, value in {"default": self.optimal_torque, **self.per_coordinate}.items():
            if not (math.isfinite(value) and value > 0):
                raise InvalidValueError(
                    f"optimal torque of reserve {name!r}", value, "a finite value > 0 (N·m or N)"
                )
        if not self.max_normalised > 0:
            raise InvalidValueError("max_normalised", self.max_normalised, "a value > 0")
        for name, value in self.bound_per_coordinate.items():
            if not value >= 0:
                raise InvalidValueError(
                    f"reserve bound of {name!r}", value, "a value >= 0 (0 removes the reserve)"
                )

    def bounds(self, coordinates) -> np.ndarray:
        """|tau / optimal| bound of each of ``coordinates`` (``inf`` for unbounded)."""
        return np.array(
            [self.bound_per_coordinate.get(c, self.max_normalised) for c in coordinates],
            dtype=float,
        )


@dataclass(frozen=True)
class PointActuator:
    """A force actuator at a body point: components along the ground axes, each bounded by
    ``max_force_N``; cost (f / max_force_N)^2 per component.

    ``axis_bounds_N`` optionally narrows a component's range: ``{"y": (0.0, 10000.0)}`` lets a
    floor only push up (ground axes x, y, z; within +-``max_force_N``).
    """

    name: str
    body: str
    point_m: tuple[float, float, float]
    max_force_N: float = PAPER_POINT_ACTUATOR_MAX_FORCE_N
    axis_bounds_N: Mapping[str, tuple[float, float]] = field(default_factory=dict)

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "point_m", vector3(f"point of actuator {self.name!r}", self.point_m)
        )
        if not (math.isfinite(self.max_force_N) and self.max_force_N > 0):
            raise InvalidValueError(
                f"max force of actuator {self.name!r}", self.max_force_N, "a finite force > 0 N"
            )
        for axis, pair in self.axis_bounds_N.items():
            what = f"axis bounds of actuator {self.name!r} along {axis!r}"
            if axis not in AXES:
                raise InvalidValueError(what, axis, f"one of the ground axes {AXES}")
            lo, hi = (float(v) for v in pair)
            if not -self.max_force_N <= lo <= hi <= self.max_force_N:
                raise InvalidValueError(
                    what,
                    pair,
                    f"(low, high) N with -{self.max_force_N:g} <= low <= high <= "
                    f"{self.max_force_N:g}",
                )

    def normalised_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """(lower, upper) of the three components as fractions of ``max_force_N``."""
        lo, hi = -np.ones(3), np.ones(3)
        for axis, (a, b) in self.axis_bounds_N.items():
            k = AXES.index(axis)
            lo[k], hi[k] = a / self.max_force_N, b / self.max_force_N
        return lo, hi
