"""Marker trajectories synthesised from a model moving through given coordinates: to try a
marker protocol, or to test a pipeline against a known answer (the model's own motion).

The markers are the model's (``model.sidecar.markers``), placed by forward kinematics at each
frame; noise, if asked for, is independent Gaussian noise on every coordinate of every marker
(standard deviation ``noise_m``), from a seeded generator so that a trial is reproducible.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..exceptions import InvalidValueError, UnknownNameError
from ..model import Model
from .trc import MarkerTrajectories


def marker_trajectories(
    model: Model,
    time_s: np.ndarray,
    values: np.ndarray,
    *,
    markers: Sequence[str] | None = None,
    noise_m: float = 0.0,
    seed: int = 0,
    data_rate_hz: float | None = None,
) -> MarkerTrajectories:
    """The model's markers at (n_frames, n) values of its independent coordinates (SI, model
    order), in the ground frame (m), with Gaussian noise of ``noise_m`` (m) per coordinate.

    Args:
        markers: the markers to write (default: every marker of the model).
        data_rate_hz: the header's rate (default: from the first two times).

    Raises:
        InvalidValueError: values of the wrong shape, times not increasing, negative noise.
        UnknownNameError: a marker the model does not have.
    """
    time_s, values = np.asarray(time_s, dtype=float), np.atleast_2d(values)
    n = len(model.independent_coordinates)
    if values.shape != (len(time_s), n):
        raise InvalidValueError("values", values.shape, f"(n_frames = {len(time_s)}, {n})")
    if len(time_s) > 1 and not np.all(np.diff(time_s) > 0):
        raise InvalidValueError("time_s", "not increasing", "increasing times (s)")
    if not noise_m >= 0:
        raise InvalidValueError("noise_m", noise_m, "a standard deviation >= 0 (m)")
    known = [m.name for m in model.sidecar.markers]
    names = list(known if markers is None else markers)
    for name in names:
        if name not in known:
            raise UnknownNameError("marker", name, known)
    coords = model.independent_coordinates
    positions = np.array(
        [
            [p[name] for name in names]
            for p in (
                model.marker_positions(model.configuration(dict(zip(coords, v, strict=True))))
                for v in values
            )
        ]
    ).reshape(len(time_s), len(names), 3)
    if noise_m > 0:
        positions = positions + np.random.default_rng(seed).normal(0.0, noise_m, positions.shape)
    if data_rate_hz is None:
        data_rate_hz = 1.0 / float(time_s[1] - time_s[0]) if len(time_s) > 1 else 0.0
    return MarkerTrajectories(tuple(names), time_s, positions, data_rate_hz, "m")
