"""Native thread pools in the hot path: one thread per process.

Static optimisation runs small dense linear algebra (tens to hundreds of rows) frame after frame.
With the BLAS library's default threads, a solve on a 2-core machine was measured 1.7-7 times
slower than single-threaded when the other core was busy, and sweeps run one process per core:
every worker would fight. :func:`single_threaded` limits BLAS and OpenMP to one thread inside
its block (threadpoolctl) and restores the caller's settings on exit, so users need not set
environment variables.

Blocks may be open in several threads at once (a threaded Dask worker, a user's thread pool),
and the two kinds of pool keep their setting differently:

- a BLAS library (OpenBLAS, MKL, BLIS) has one thread count for the whole process. The blocks
  of all threads share one limit: the first block to open sets every BLAS pool to one thread,
  the last to close restores what the first found. (When each block saved and restored on its
  own, the first thread to leave gave the BLAS pools their threads back while another thread
  was still solving; that solve ran partly multi-threaded and differed in the last bits, up to
  6e-9 relative after the QP, from the same case solved alone.)
- OpenMP's thread count (``omp_set_num_threads``) belongs to the calling thread: each block
  limits and restores its own thread's.

Measured with OpenBLAS 0.3.30 and 0.3.31 (numpy 2.4's and scipy 1.17's wheels): a thread count
set from one thread while another thread that set one is still alive is ignored at times (13 of
20 runs of tests/test_threads.py's scenario without its join; every run made when the other
thread was the main thread). Blocks open only in worker threads may then leave BLAS as they
found it, or not restore it. Results were still bit-identical to single-threaded runs there
(tests/test_sweep.py); OpenBLAS 0.3.26 and 0.3.28 obeyed every thread.
"""

from __future__ import annotations

import contextlib
import threading

_controller = None
#: guards the controller's creation and the process-wide BLAS limit below
_lock = threading.Lock()
#: how many single_threaded blocks are open in this process, in any thread
_open_blocks = 0
#: (BLAS library controller, thread count to restore), saved by the first block to open
_blas_restore: list[tuple[object, int]] = []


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


def _libraries(process_wide: bool) -> list:
    """threadpoolctl's library controllers: the BLAS ones (``process_wide``) or the others
    (OpenMP, whose setting is per thread)."""
    controller = _thread_controller()
    libraries = controller.lib_controllers if controller is not None else []
    return [lib for lib in libraries if (lib.user_api == "blas") == process_wide]


def _limit(libraries: list) -> list[tuple[object, int]]:
    """Set each library not at one thread to one; return what to restore."""
    restore = [(lib, n) for lib in libraries if (n := lib.num_threads) != 1]
    for lib, _ in restore:
        lib.set_num_threads(1)
    return restore


def _restore(saved: list[tuple[object, int]]) -> None:
    for lib, n in saved:
        lib.set_num_threads(n)


def _open_blas_block() -> None:
    """The first block open in the process limits the BLAS pools."""
    global _open_blocks, _blas_restore
    with _lock:
        if _open_blocks == 0:
            _blas_restore = _limit(_libraries(process_wide=True))
        _open_blocks += 1


def _close_blas_block() -> None:
    """The last block open in the process restores what the first one changed."""
    global _open_blocks, _blas_restore
    with _lock:
        _open_blocks -= 1
        if _open_blocks == 0:
            _restore(_blas_restore)
            _blas_restore = []


@contextlib.contextmanager
def single_threaded():
    """Context manager: BLAS and OpenMP pools limited to one thread inside. Thread-safe: the
    BLAS limit is process-wide (BLAS libraries have one setting per process) and lifted when the
    last block open in any thread exits, so while a block is open, other threads' BLAS calls are
    single-threaded too; OpenMP's per-thread setting is limited and restored per block. Talks to
    threadpoolctl's library controllers directly (a get and at most two set calls per library:
    threadpoolctl's ``limit`` costs ~35 us, a percent of a solve); pools already at one thread
    (nested blocks) are left alone."""
    _open_blas_block()
    try:
        openmp = _limit(_libraries(process_wide=False))
        try:
            yield
        finally:
            _restore(openmp)
    finally:
        _close_blas_block()
