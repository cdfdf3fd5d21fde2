"""Scalar functions of one coordinate, with OpenSim's semantics.

OpenSim describes joint axes, coupled coordinates and moving path points with functions of a
coordinate (``Constant``, ``LinearFunction``, ``SimmSpline``, ``PiecewiseLinearFunction``,
``PolynomialFunction``, ``MultiplierFunction``). This module evaluates them exactly as
OpenSim 4.6 does (proven in ``tests/test_functions.py`` against the ``opensim`` wheel),
including linear extrapolation outside the spline knots, and stores them in the sidecar as
plain dictionaries.

Input and output are in the coordinate's SI unit (rad or m) and in the target's SI unit.
"""

from __future__ import annotations

import bisect
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .exceptions import InvalidValueError

ArrayLike = float | np.ndarray


class Function:
    """A scalar function f(x) of one coordinate value x (SI)."""

    kind: str = ""

    def value(self, x: ArrayLike) -> ArrayLike:
        raise NotImplementedError

    def derivative(self, x: ArrayLike) -> ArrayLike:
        raise NotImplementedError

    def linear_coefficients(self) -> tuple[float, float] | None:
        """(slope, intercept) when the function is exactly linear (or constant), else None."""
        return None

    def to_dict(self) -> dict[str, Any]:
        raise NotImplementedError


@dataclass(frozen=True)
class Constant(Function):
    constant: float
    kind = "Constant"

    def value(self, x: ArrayLike) -> ArrayLike:
        return np.zeros_like(np.asarray(x, dtype=float)) + self.constant

    def derivative(self, x: ArrayLike) -> ArrayLike:
        return np.zeros_like(np.asarray(x, dtype=float))

    def linear_coefficients(self) -> tuple[float, float]:
        return 0.0, self.constant

    def to_dict(self) -> dict[str, Any]:
        return {"type": self.kind, "value": self.constant}


@dataclass(frozen=True)
class Linear(Function):
    slope: float
    intercept: float
    kind = "LinearFunction"

    def value(self, x: ArrayLike) -> ArrayLike:
        return self.slope * np.asarray(x, dtype=float) + self.intercept

    def derivative(self, x: ArrayLike) -> ArrayLike:
        return np.zeros_like(np.asarray(x, dtype=float)) + self.slope

    def linear_coefficients(self) -> tuple[float, float]:
        return self.slope, self.intercept

    def to_dict(self) -> dict[str, Any]:
        return {"type": self.kind, "coefficients": [self.slope, self.intercept]}


@dataclass(frozen=True)
class Polynomial(Function):
    """p(x) = c[0] x^(n-1) + ... + c[n-1]: coefficients from the highest power, as OpenSim."""

    coefficients: tuple[float, ...]
    kind = "PolynomialFunction"

    def value(self, x: ArrayLike) -> ArrayLike:
        return np.polyval(np.asarray(self.coefficients), np.asarray(x, dtype=float))

    def derivative(self, x: ArrayLike) -> ArrayLike:
        c = np.asarray(self.coefficients)
        if len(c) < 2:
            return np.zeros_like(np.asarray(x, dtype=float))
        return np.polyval(np.polyder(c), np.asarray(x, dtype=float))

    def linear_coefficients(self) -> tuple[float, float] | None:
        c = list(self.coefficients)
        while len(c) > 2 and c[0] == 0.0:
            c.pop(0)
        if len(c) == 1:
            return 0.0, c[0]
        if len(c) == 2:
            return c[0], c[1]
        return None

    def to_dict(self) -> dict[str, Any]:
        return {"type": self.kind, "coefficients": list(self.coefficients)}


@dataclass(frozen=True)
class Multiplier(Function):
    """scale * inner(x)."""

    scale: float
    inner: Function
    kind = "MultiplierFunction"

    def value(self, x: ArrayLike) -> ArrayLike:
        return self.scale * self.inner.value(x)

    def derivative(self, x: ArrayLike) -> ArrayLike:
        return self.scale * self.inner.derivative(x)

    def linear_coefficients(self) -> tuple[float, float] | None:
        ab = self.inner.linear_coefficients()
        return None if ab is None else (self.scale * ab[0], self.scale * ab[1])

    def to_dict(self) -> dict[str, Any]:
        return {"type": self.kind, "scale": self.scale, "function": self.inner.to_dict()}


@dataclass(frozen=True)
class _Knots(Function):
    """Functions defined on knots x[0] < ... < x[n-1] with cubic pieces and linear extrapolation.

    On [x[i], x[i+1]): f = y[i] + b[i] dx + c[i] dx^2 + d[i] dx^3 with dx = x - x[i]; outside
    the knots f continues along the tangent at the end knot (OpenSim's behaviour).
    """

    x: tuple[float, ...]
    y: tuple[float, ...]
    _b: np.ndarray = field(init=False, repr=False, compare=False)
    _c: np.ndarray = field(init=False, repr=False, compare=False)
    _d: np.ndarray = field(init=False, repr=False, compare=False)
    #: b, c, d as lists of Python floats: a scalar evaluation's arithmetic on floats is the
    #: same IEEE arithmetic as on numpy scalars (the same numbers), without their overhead
    _bcd: tuple[list[float], list[float], list[float]] = field(
        init=False, repr=False, compare=False
    )

    def __post_init__(self) -> None:
        x = np.asarray(self.x, dtype=float)
        y = np.asarray(self.y, dtype=float)
        if x.ndim != 1 or x.shape != y.shape or len(x) < 2:
            raise InvalidValueError(
                f"{self.kind} knots", (len(self.x), len(self.y)), "x and y of equal length >= 2"
            )
        if not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))):
            raise InvalidValueError(f"{self.kind} knots", "non-finite", "finite x and y")
        if np.any(np.diff(x) <= 0):
            raise InvalidValueError(f"{self.kind} x", self.x, "strictly increasing abscissae")
        b, c, d = self._coefficients(x, y)
        object.__setattr__(self, "_b", b)
        object.__setattr__(self, "_c", c)
        object.__setattr__(self, "_d", d)
        object.__setattr__(self, "_bcd", (b.tolist(), c.tolist(), d.tolist()))

    def _coefficients(self, x: np.ndarray, y: np.ndarray):
        raise NotImplementedError

    def _locate(self, xv: np.ndarray) -> np.ndarray:
        x = np.asarray(self.x)
        return np.clip(np.searchsorted(x, xv, side="right") - 1, 0, len(x) - 2)

    def _scalar(self, x: float, derivative: bool) -> float:
        xs = self.x
        bs, cs, ds = self._bcd
        if x < xs[0]:
            return bs[0] if derivative else float(self.y[0] + (x - xs[0]) * bs[0])
        if x > xs[-1]:
            return bs[-1] if derivative else float(self.y[-1] + (x - xs[-1]) * bs[-1])
        i = min(max(bisect.bisect_right(xs, x) - 1, 0), len(xs) - 2)
        dx = x - xs[i]
        b, c, d = bs[i], cs[i], ds[i]
        if derivative:
            return float(b + dx * (2.0 * c + 3.0 * dx * d))
        return float(self.y[i] + dx * (b + dx * (c + dx * d)))

    def value(self, x: ArrayLike) -> ArrayLike:
        if isinstance(x, float | int):
            return self._scalar(float(x), False)
        xv = np.asarray(x, dtype=float)
        xs = np.asarray(self.x)
        ys = np.asarray(self.y)
        i = self._locate(xv)
        dx = xv - xs[i]
        inside = ys[i] + dx * (self._b[i] + dx * (self._c[i] + dx * self._d[i]))
        below = ys[0] + (xv - xs[0]) * self._b[0]
        above = ys[-1] + (xv - xs[-1]) * self._b[-1]
        out = np.where(xv < xs[0], below, np.where(xv > xs[-1], above, inside))
        return out if out.ndim else float(out)

    def derivative(self, x: ArrayLike) -> ArrayLike:
        if isinstance(x, float | int):
            return self._scalar(float(x), True)
        xv = np.asarray(x, dtype=float)
        xs = np.asarray(self.x)
        i = self._locate(xv)
        dx = xv - xs[i]
        inside = self._b[i] + dx * (2.0 * self._c[i] + 3.0 * dx * self._d[i])
        out = np.where(xv < xs[0], self._b[0], np.where(xv > xs[-1], self._b[-1], inside))
        return out if out.ndim else float(out)

    def linear_coefficients(self) -> tuple[float, float] | None:
        if np.allclose(self._c, 0.0, rtol=0, atol=0) and np.allclose(self._d, 0, rtol=0, atol=0):
            if np.allclose(self._b, self._b[0], rtol=0, atol=1e-15):
                return float(self._b[0]), float(self.y[0] - self._b[0] * self.x[0])
        return None

    def to_dict(self) -> dict[str, Any]:
        return {"type": self.kind, "x": list(self.x), "y": list(self.y)}


class SimmSpline(_Knots):
    """OpenSim's SimmSpline: the cubic spline of Forsythe, Malcolm and Moler (1977).

    End conditions match the third derivative of the cubic through the four end knots
    (with fewer than four knots the second derivative is zero at the ends; two knots give a
    straight line).
    """

    kind = "SimmSpline"

    def _coefficients(self, x: np.ndarray, y: np.ndarray):
        n = len(x)
        b = np.zeros(n)
        c = np.zeros(n)
        d = np.zeros(n)
        if n == 2:
            b[:] = (y[1] - y[0]) / (x[1] - x[0])
            return b, c, d
        nm1 = n - 1
        d[0] = x[1] - x[0]
        c[1] = (y[1] - y[0]) / d[0]
        for i in range(1, nm1):
            d[i] = x[i + 1] - x[i]
            b[i] = 2.0 * (d[i - 1] + d[i])
            c[i + 1] = (y[i + 1] - y[i]) / d[i]
            c[i] = c[i + 1] - c[i]
        b[0] = -d[0]
        b[nm1] = -d[n - 2]
        c[0] = 0.0
        c[nm1] = 0.0
        if n > 3:
            d1 = x[3] - x[0]
            d2 = x[nm1] - x[n - 4]
            d3 = x[2] - x[0]
            d4 = x[nm1] - x[n - 3]
            c[0] = c[2] / (x[3] - x[1]) - c[1] / d3
            c[nm1] = c[n - 2] / d4 - c[n - 3] / (x[n - 2] - x[n - 4])
            c[0] = c[0] * d[0] * d[0] / d1
            c[nm1] = -c[nm1] * d[n - 2] * d[n - 2] / d2
        for i in range(1, n):
            t = d[i - 1] / b[i - 1]
            b[i] -= t * d[i - 1]
            c[i] -= t * c[i - 1]
        c[nm1] /= b[nm1]
        for i in range(nm1 - 1, -1, -1):
            c[i] = (c[i] - d[i] * c[i + 1]) / b[i]
        b[nm1] = (y[nm1] - y[n - 2]) / d[n - 2] + d[n - 2] * (c[n - 2] + 2.0 * c[nm1])
        for i in range(nm1):
            b[i] = (y[i + 1] - y[i]) / d[i] - d[i] * (c[i + 1] + 2.0 * c[i])
            d[i] = (c[i + 1] - c[i]) / d[i]
            c[i] = 3.0 * c[i]
        c[nm1] = 3.0 * c[nm1]
        d[nm1] = d[n - 2]
        return b, c, d


class PiecewiseLinear(_Knots):
    """Straight lines between the knots; beyond them the end segments continue."""

    kind = "PiecewiseLinearFunction"

    def _coefficients(self, x: np.ndarray, y: np.ndarray):
        n = len(x)
        b = np.zeros(n)
        b[:-1] = np.diff(y) / np.diff(x)
        b[-1] = b[-2]
        return b, np.zeros(n), np.zeros(n)


_KNOT_TYPES = {cls.kind: cls for cls in (SimmSpline, PiecewiseLinear)}


def function_from_dict(spec: dict[str, Any]) -> Function:
    """Rebuild a function from its sidecar form (the inverse of ``Function.to_dict``)."""
    kind = spec.get("type")
    if kind == Constant.kind:
        return Constant(float(spec["value"]))
    if kind == Linear.kind:
        a, b = spec["coefficients"]
        return Linear(float(a), float(b))
    if kind == Polynomial.kind:
        return Polynomial(tuple(float(c) for c in spec["coefficients"]))
    if kind == Multiplier.kind:
        return Multiplier(float(spec["scale"]), function_from_dict(spec["function"]))
    if kind in _KNOT_TYPES:
        return _KNOT_TYPES[kind](tuple(map(float, spec["x"])), tuple(map(float, spec["y"])))
    known = [Constant.kind, Linear.kind, Polynomial.kind, Multiplier.kind, *_KNOT_TYPES]
    raise InvalidValueError("function type", kind, f"one of {known}")


def knot_function(kind: str, x: tuple[float, ...], y: tuple[float, ...]) -> Function:
    """A knot-based function of the given OpenSim type name."""
    return _KNOT_TYPES[kind](x, y)


KNOT_FUNCTION_TYPES = tuple(_KNOT_TYPES)
