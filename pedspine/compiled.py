"""Compiled inner loops (numba): the decorators the scalar hot paths use.

* :func:`jitable`: a function that stays plain Python when Python calls it (no dispatch cost:
  the same function object) and is compiled inline where compiled code calls it
  (``numba.extending.register_jitable``). The scalar helpers of the wrap-surface solutions
  (3-vectors as tuples of floats) are such functions: the Python solutions keep calling them as
  before, the compiled kernels inline them.
* :func:`kernel`: a function compiled to machine code on its first call (``numba.njit``, its
  machine code cached beside the module so later processes load it), called from Python once
  per solved problem.
* :func:`allocation_free_kernel`: a :func:`kernel` that allocates nothing (its callers pass its
  work arrays in), compiled without numba's reference counting, whose atomic counts in loops
  over small helpers cost more than their arithmetic.

numba compiles with IEEE semantics (no ``fastmath``, no fused multiply-adds), so a kernel
rounds as the same code run by Python does: the tests compare the two (``NUMBA_DISABLE_JIT=1``
runs every kernel as plain Python). Nothing here uses threads.

The first call of a kernel in a new installation compiles it (20-30 s for the wrapping kernels
together); later processes load the machine code from ``__pycache__`` (or, where the package's
folder cannot be written, numba's user cache folder; ``NUMBA_CACHE_DIR`` sets another; with no
writable folder at all every process compiles anew). numba keys that cache by the kernel's own
file only, not by the helpers it compiles in from other files, so :func:`clear_stale_kernels`
(run on import) removes the package's cached kernels whenever any of their sources changed. It
cannot see a process that was started before such a change and compiles afterwards (it would
cache code of the old sources): after editing the wrapping code, restart long-running
processes, or delete ``pedspine/muscles/wrapping/__pycache__/*.nb?``.
"""

from __future__ import annotations

import hashlib
import os
from collections.abc import Callable
from pathlib import Path
from typing import TypeVar

from numba import njit
from numba.extending import register_jitable

F = TypeVar("F", bound=Callable)


def jitable(function: F) -> F:
    """Plain Python from Python, inlined into compiled callers."""
    return register_jitable(function)


def kernel(function: F) -> F:
    """Compiled on first call (cached on disk where a folder can be written; compiled in every
    process otherwise), IEEE arithmetic; a division by zero gives inf or NaN as numpy's
    (``error_model="numpy"``) rather than raising; no Python objects inside."""
    try:
        return njit(cache=True, nogil=True, error_model="numpy")(function)
    except RuntimeError:  # numba: "cannot cache function ...: no locator available"
        return njit(nogil=True, error_model="numpy")(function)


def allocation_free_kernel(function: F) -> F:
    """:func:`kernel` compiled without numba's reference counting (its ``_nrt=False``): for
    kernels that allocate nothing (their callers pass every work array in). Numba counts
    references to every array a compiled function passes to another or reads out of a tuple,
    with an atomic increment and decrement each time; in loops over small helpers those cost
    more than the arithmetic. Without them an allocation inside is a compile-time error."""
    options = {"nogil": True, "error_model": "numpy", "_nrt": False}
    try:
        return njit(cache=True, **options)(function)
    except RuntimeError:  # as :func:`kernel`
        return njit(**options)(function)


PACKAGE = Path(__file__).resolve().parent
#: the sources the cached kernels are compiled from, relative to the package
KERNEL_SOURCES = ("compiled.py", "muscles/wrapping/*.py")
#: where numba caches them (beside their modules)
KERNEL_CACHE = "muscles/wrapping/__pycache__"


def clear_stale_kernels(package: Path = PACKAGE) -> bool:
    """Remove the cached kernels (``*.nbi``, ``*.nbc``) when their sources differ from those
    they were compiled from (a digest kept beside them); True if it removed any. A folder that
    cannot be written is left as it is (numba then caches elsewhere, by its own rules)."""
    sources = sorted(p for pattern in KERNEL_SOURCES for p in package.glob(pattern))
    digest = hashlib.sha256(b"".join(p.read_bytes() for p in sources)).hexdigest()
    cache = package / KERNEL_CACHE
    stamp = cache / "kernel_sources.sha256"
    try:
        if stamp.read_text() == digest:
            return False
    except OSError:
        pass
    try:
        stale = list(cache.glob("*.nb[ic]"))
        for f in stale:
            f.unlink(missing_ok=True)
        cache.mkdir(parents=True, exist_ok=True)
        partial = cache / f"kernel_sources.{os.getpid()}.tmp"
        partial.write_text(digest)
        os.replace(partial, stamp)  # (whole or not at all, for a process reading it meanwhile)
    except OSError:
        return False
    return bool(stale)


clear_stale_kernels()
