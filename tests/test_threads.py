"""pedspine.threads.single_threaded with blocks open in several threads at once (a threaded
Dask worker): BLAS pools, whose thread count is one setting per process, stay at one thread
until the last block closes; OpenMP's per-thread setting is limited in each block's thread.
Thread counts are read with threadpoolctl's own ``threadpool_info``, not through pedspine.

The scenario runs in a fresh interpreter whose main thread never sets a thread count, and the
block of thread B closes after thread A has ended: with OpenBLAS 0.3.30 and 0.3.31 (numpy 2.4's
and scipy 1.17's wheels) a count set from one thread while another thread that set one is still
alive was measured to be ignored at times (pedspine.threads), which would hide what is tested
here."""

from __future__ import annotations

import json
import os
import subprocess
import sys

#: the BLAS thread count before any block opens (set by environment variable, so that a limit
#: can be seen on a one-core machine too)
OUTSIDE_THREADS = 2
#: how long a thread waits for the other's step before the scenario fails rather than hangs
STEP_TIMEOUT_S = 30

SCENARIO = """
import json, sys, threading
import numpy, scipy.linalg  # numpy's and scipy's BLAS loaded, as in a solve
from threadpoolctl import threadpool_info
from pedspine.threads import single_threaded

TIMEOUT_S = float(sys.argv[1])

def pools(api):
    return sorted({i["num_threads"] for i in threadpool_info() if i["user_api"] == api})

a_open, b_open, a_closed = threading.Event(), threading.Event(), threading.Event()
seen = {"before": pools("blas")}

def first():
    with single_threaded():
        a_open.set()
        b_open.wait(TIMEOUT_S)
    a_closed.set()

def second():
    a_open.wait(TIMEOUT_S)
    with single_threaded():
        b_open.set()
        a_closed.wait(TIMEOUT_S)
        threads[0].join(TIMEOUT_S)  # thread A has ended (see the module docstring)
        seen["blas_in_b"], seen["openmp_in_b"] = pools("blas"), pools("openmp")

threads = [threading.Thread(target=first), threading.Thread(target=second)]
for t in threads:
    t.start()
for t in threads:
    t.join(TIMEOUT_S)
seen["after"] = pools("blas")
with single_threaded():
    with single_threaded():
        pass
    seen["outer_after_inner"] = pools("blas")
print(json.dumps(seen))
"""


def run_scenario() -> dict:
    env = {**os.environ, "OPENBLAS_NUM_THREADS": str(OUTSIDE_THREADS)}
    done = subprocess.run(
        [sys.executable, "-c", SCENARIO, str(STEP_TIMEOUT_S)],
        env=env,
        capture_output=True,
        text=True,
        timeout=4 * STEP_TIMEOUT_S,
        check=False,
    )
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout.splitlines()[-1])


def test_blas_stays_single_threaded_while_another_threads_block_is_open():
    seen = run_scenario()
    assert seen["before"] == [OUTSIDE_THREADS], seen
    # thread A opened first and closed first; B's solve must still run on one BLAS thread
    assert seen.get("blas_in_b") == [1], f"BLAS thread counts in B's block after A closed: {seen}"
    assert set(seen["openmp_in_b"]) <= {1}, f"OpenMP thread counts in B's own block: {seen}"
    # the last block to close restored what the first found; an inner block lifts nothing
    assert seen["after"] == [OUTSIDE_THREADS], seen
    assert seen["outer_after_inner"] == [1], seen
