"""Distributions of sweep parameters and the draws of a Monte Carlo or Latin hypercube design.

Both designs draw points of the unit hypercube, one column per distributed parameter (in sorted
parameter order), from the spec's seed: Monte Carlo with ``numpy.random.default_rng(seed)``, the
Latin hypercube with ``scipy.stats.qmc.LatinHypercube`` on the same generator. Each column is
mapped to its distribution by the inverse CDF, truncated to ``[low, high]`` when given, so that a
seed gives the same values on every machine and the truncation needs no rejection loop.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import stats
from scipy.stats import qmc

from ..exceptions import SweepSpecError, close_names

#: distribution -> (required parameters, optional parameters)
DISTRIBUTIONS = {
    "normal": (("mean", "sd"), ("low", "high")),
    "uniform": (("low", "high"), ()),
    "lognormal": (("median", "sigma_log"), ("low", "high")),
}
METHODS = ("monte_carlo", "latin_hypercube")


@dataclass(frozen=True)
class Distribution:
    """A parameter's distribution: ``kind`` and its parameters (same unit as the knob)."""

    kind: str
    params: tuple[tuple[str, float], ...]

    def param(self, name: str, default: float | None = None) -> float | None:
        return dict(self.params).get(name, default)

    def _frozen(self):
        p = dict(self.params)
        if self.kind == "normal":
            return stats.norm(loc=p["mean"], scale=p["sd"])
        if self.kind == "lognormal":
            return stats.lognorm(s=p["sigma_log"], scale=p["median"])
        return stats.uniform(loc=p["low"], scale=p["high"] - p["low"])

    def ppf(self, u: np.ndarray) -> np.ndarray:
        """Values at unit-interval points ``u`` (inverse CDF, truncated to [low, high])."""
        frozen = self._frozen()
        if self.kind == "uniform":
            return frozen.ppf(u)
        lo = self.param("low", -math.inf)
        hi = self.param("high", math.inf)
        c_lo, c_hi = frozen.cdf(lo), frozen.cdf(hi)
        return frozen.ppf(c_lo + np.asarray(u) * (c_hi - c_lo))


def _number(key: str, value: object) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise SweepSpecError(key, f"{value!r} is not a finite number", "a finite number")
    return float(value)


def parse_distribution(key: str, entry: dict) -> Distribution:
    """A distribution from its spec table, e.g. ``{distribution = "normal", mean = 100, sd =
    20}``; every parameter is checked and named by its dotted key."""
    kind = entry.get("distribution")
    if kind not in DISTRIBUTIONS:
        raise SweepSpecError(
            f"{key}.distribution",
            f"{kind!r} is not a known distribution",
            " | ".join(DISTRIBUTIONS),
        )
    required, optional = DISTRIBUTIONS[kind]
    allowed = ("distribution", *required, *optional)

    for name in entry:
        if name not in allowed:
            raise SweepSpecError(
                f"{key}.{name}",
                f"not a parameter of a {kind} distribution",
                ", ".join(allowed),
                close_names(name, list(allowed)),
            )
    for name in required:
        if name not in entry:
            raise SweepSpecError(
                f"{key}.{name}", "is missing", f"{kind} needs {', '.join(required)}"
            )
    params = {n: _number(f"{key}.{n}", entry[n]) for n in (*required, *optional) if n in entry}
    _check_params(key, kind, params)
    return Distribution(kind, tuple(sorted(params.items())))


def _check_params(key: str, kind: str, p: dict[str, float]) -> None:
    for name in ("sd", "sigma_log", "median"):
        if name in p and p[name] <= 0:
            raise SweepSpecError(f"{key}.{name}", f"{p[name]!r} is not positive", "a value > 0")
    if "low" in p and "high" in p and not p["low"] < p["high"]:
        raise SweepSpecError(f"{key}.high", f"{p['high']!r} <= low {p['low']!r}", "high > low")


def unit_points(method: str, n_samples: int, n_dims: int, seed: int) -> np.ndarray:
    """(n_samples, n_dims) points in the unit hypercube of a design, reproducible from ``seed``."""
    rng = np.random.default_rng(seed)
    if method == "monte_carlo":
        return rng.random((n_samples, n_dims))
    try:
        sampler = qmc.LatinHypercube(d=n_dims, rng=rng)
    except TypeError:  # scipy < 1.15 names the generator 'seed'
        sampler = qmc.LatinHypercube(d=n_dims, seed=rng)
    return sampler.random(n_samples)


def draw(
    distributions: dict[str, Distribution], method: str, n_samples: int, seed: int
) -> dict[str, np.ndarray]:
    """``n_samples`` values of every distributed parameter (columns in sorted name order)."""
    names = sorted(distributions)
    u = unit_points(method, n_samples, len(names), seed)
    return {name: distributions[name].ppf(u[:, j]) for j, name in enumerate(names)}
