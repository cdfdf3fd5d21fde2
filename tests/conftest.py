"""Shared fixtures: the source models of urdf/sources (copies of ../shared/models), imported
once per session."""

from __future__ import annotations

import importlib.util
import os
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
SOURCES = REPO / "urdf" / "sources"  # the project's copies of the source models
SHARED_MODELS = REPO.parent / "shared" / "models"  # where they came from (not needed to run)
SOURCE_MODELS = ("gait2354_simbody", "cyclistFullBodyMuscle", "Christophy2012_lumbar_skeleton")

#: Numbers in model files carry 12 significant digits (pedspine.number_text): a number read back
#: lies within 5e-12 relative of the value computed, two such numbers within 1e-11.
WRITTEN_REL_TOL = 1e-11
HAVE_OPENSIM = importlib.util.find_spec("opensim") is not None
OPENSIM_REASON = "the opensim wheel (OpenSim 4.6) is not installed: pip install '.[opensim]'"


def source_model(name: str) -> Path:
    """The project's copy of a source model (a missing copy is a broken checkout: it fails)."""
    path = SOURCES / f"{name}.osim"
    assert path.is_file(), f"source model {path} is missing from the repository"
    return path


@pytest.fixture(scope="session")
def imported(tmp_path_factory):
    """Import a source model once per session; returns (osim path, ImportResult)."""
    from pedspine.osim import import_osim

    cache = {}

    def get(name: str):
        if name not in cache:
            osim = source_model(name)
            cache[name] = (osim, import_osim(osim, tmp_path_factory.mktemp(name)))
        return cache[name]

    return get


#: ``-n auto`` (pyproject.toml's addopts) starts at most this many workers: each holds its own
#: models and OpenSim peers (about 0.5-1 GB), and the suite's longest file bounds the gain
MAX_WORKERS = 8


def pytest_xdist_auto_num_workers(config):
    """One pytest-xdist worker per core this process may run on (not psutil's physical count,
    which is 1 on some 2-vCPU machines), at most :data:`MAX_WORKERS`."""
    usable = (
        os.sched_getaffinity(0) if hasattr(os, "sched_getaffinity") else range(os.cpu_count() or 1)
    )
    return max(1, min(len(usable), MAX_WORKERS))


requires_opensim = pytest.mark.skipif(not HAVE_OPENSIM, reason=OPENSIM_REASON)


def slow_except(values, fast, *, ids=None):
    """Parameters for ``pytest.mark.parametrize``: those not in ``fast`` marked slow, so that
    ``pytest -m "not slow"`` keeps a representative (``fast``) and the full suite runs all."""
    fast = set(fast)
    return [
        pytest.param(
            v, marks=() if v in fast else pytest.mark.slow, id=None if ids is None else ids(v)
        )
        for v in values
    ]


_PIN_DATA: dict[int, tuple] = {}


def pin_data(pin_model):
    """One Pinocchio Data per model, reused by tests that compute many poses (a new Data costs
    about 50-100 ms on the cyclist model with Pinocchio 4.1). Only for code that recomputes all
    it reads (forward kinematics, Jacobians, RNEA) before reading it."""
    if id(pin_model) not in _PIN_DATA:
        _PIN_DATA[id(pin_model)] = (pin_model, pin_model.createData())  # kept: id not reused
    return _PIN_DATA[id(pin_model)][1]


def pytest_collection_modifyitems(config, items):
    """The tests marked slow first (in their collection order), then the others: pytest-xdist
    hands the list out in order, so the long tests start at once instead of ending the run on
    one worker while the others wait (the whole suite's wall time on 2 cores)."""
    items.sort(key=lambda item: item.get_closest_marker("slow") is None)
