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


def single_threaded():
    """Context manager: BLAS and OpenMP pools limited to one thread inside."""
    controller = _thread_controller()
    if controller is None:
        return contextlib.nullcontext()
    return controller.limit(limits=1)
