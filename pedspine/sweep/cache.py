"""The per-worker model cache: each worker builds or loads each model once and reuses it.

Keyed by the model inputs (:attr:`pedspine.sweep.spec.Case.model_key`, plus whatever the case
runner adds), held per thread (a process-pool or Dask worker process runs one case at a time
per thread; Pinocchio data are not shared between threads), least recently used entries dropped
beyond :data:`MAX_MODELS` (cases are sent to workers grouped by model, so a model is normally
built once per worker even so).
"""

from __future__ import annotations

import threading
from collections import OrderedDict
from collections.abc import Callable, Hashable
from typing import TypeVar

T = TypeVar("T")
#: models (with their solvers) kept per thread
MAX_MODELS = 8

_local = threading.local()


def _store() -> OrderedDict:
    if not hasattr(_local, "store"):
        _local.store = OrderedDict()
        _local.builds = 0
    return _local.store


def cached(key: Hashable, build: Callable[[], T]) -> T:
    """The object cached under ``key`` in this thread, built by ``build()`` on first use."""
    store = _store()
    if key in store:
        store.move_to_end(key)
        return store[key]
    value = build()
    _local.builds += 1
    store[key] = value
    while len(store) > MAX_MODELS:
        store.popitem(last=False)
    return value


def builds() -> int:
    """How many objects this thread's cache has built so far."""
    _store()
    return _local.builds


def clear() -> None:
    """Empty this thread's cache (and reset its build count)."""
    _store().clear()
    _local.builds = 0
