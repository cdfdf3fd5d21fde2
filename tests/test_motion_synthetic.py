"""Marker trajectories synthesised from a model's motion (pedspine.motion.synthetic)."""

from __future__ import annotations

import numpy as np
import pytest

from pedspine.exceptions import InvalidValueError, UnknownNameError
from pedspine.model import Model
from pedspine.motion.synthetic import marker_trajectories

SAME_TOL_M = 1e-12


@pytest.fixture(scope="module")
def model():
    return Model.shipped("male_10")  # 34 markers


def _values(model, n_frames):
    rng = np.random.default_rng(3)
    coords = model.independent_coordinates
    return np.array(
        [[rng.uniform(*model.coordinate(c).range_si) for c in coords] for _ in range(n_frames)]
    )


def test_without_noise_the_markers_are_the_models(model):
    values = _values(model, 4)
    trc = marker_trajectories(model, np.arange(4) / 100.0, values)
    assert len(trc.names) == 34 and trc.names == tuple(m.name for m in model.sidecar.markers)
    assert trc.data_rate_hz == pytest.approx(100.0)
    for k, v in enumerate(values):
        q = model.configuration(dict(zip(model.independent_coordinates, v, strict=True)))
        for j, (name, p) in enumerate(model.marker_positions(q).items()):
            assert np.abs(trc.positions_m[k, j] - p).max() < SAME_TOL_M, (model.name, k, name)


def test_the_noise_has_the_asked_spread_and_repeats_with_its_seed(model):
    values = np.repeat(_values(model, 1), 100, axis=0)
    times = np.arange(100) / 60.0
    clean = marker_trajectories(model, times, values)
    a = marker_trajectories(model, times, values, noise_m=1e-3, seed=5)
    b = marker_trajectories(model, times, values, noise_m=1e-3, seed=5)
    noise = a.positions_m - clean.positions_m
    assert abs(noise.std() - 1e-3) < 5e-5 and abs(noise.mean()) < 5e-5, noise.std()
    assert np.array_equal(a.positions_m, b.positions_m)


def test_bad_input_is_refused_before_any_work(model):
    values = _values(model, 2)
    with pytest.raises(InvalidValueError, match="values"):
        marker_trajectories(model, [0.0, 0.1, 0.2], values)
    with pytest.raises(InvalidValueError, match="time_s"):
        marker_trajectories(model, [0.1, 0.1], values)
    with pytest.raises(InvalidValueError, match="noise_m"):
        marker_trajectories(model, [0.0, 0.1], values, noise_m=-1.0)
    with pytest.raises(UnknownNameError, match="rsai"):
        marker_trajectories(model, [0.0, 0.1], values, markers=["rsai"])
