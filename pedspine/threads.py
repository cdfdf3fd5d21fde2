"""Native thread pools in the hot path: one thread per process.

Static optimisation runs small dense linear algebra (tens to hundreds of rows) frame after frame.
With the BLAS library's default threads, a solve on a 2-core machine was measured 1.7-7 times
slower than single-threaded when the other core was busy, and sweeps run one process per core:
every worker would fight. :func:`single_threaded` limits BLAS and OpenMP to one thread inside
its block (threadpoolctl) and restores the caller's settings on exit, so users need not set
environment variables.
"""

from __future__ import annotations

import contextlib

_controller = None


def _thread_controller():
    """threadpoolctl's controller, made once (after numpy and scipy have loaded their BLAS)."""
    global _controller
    if _controller is None:
        try:
            from threadpoolctl import ThreadpoolController
        except ImportError:  # pragma: no cover - threadpoolctl is a dependency
            return None
        import scipy.linalg  # noqa: F401  (load scipy's BLAS before the controller looks)

        _controller = ThreadpoolController()
    return _controller


@contextlib.contextmanager
def single_threaded():
    """Context manager: BLAS and OpenMP pools limited to one thread inside, the caller's
    settings restored on exit. Talks to threadpoolctl's library controllers directly (one
    get and at most two set calls per library: threadpoolctl's ``limit`` costs ~35 us, a
    percent of a solve); pools already at one thread (nested blocks) are left alone."""
    controller = _thread_controller()
    libraries = controller.lib_controllers if controller is not None else []
    before = [lib.num_threads for lib in libraries]
    changed = [lib for lib, n in zip(libraries, before, strict=True) if n != 1]
    for lib in changed:
        lib.set_num_threads(1)
    try:
        yield
    finally:
        for lib, n in zip(libraries, before, strict=True):
            if n != 1:
                lib.set_num_threads(n)
