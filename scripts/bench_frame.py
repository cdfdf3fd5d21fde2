"""Benchmark: static optimisation + spinal loads per pose on the frame state, old -> new.

On ``adult_male`` and the cyclist model (shipped), the floor point actuators and the poses of
``bench_statics`` (as the old figures were measured), warm-started along the sequence. Prints
the median per pose of static optimisation + spinal loads and of the spinal loads alone, for:

* single-threaded BLAS (``OMP_NUM_THREADS=OPENBLAS_NUM_THREADS=1`` in a child process) and the
  default threads, each with the other core idle and with it busy (a spinning process);
* beside the figures measured before the frame state (commit e29e716, this machine, the same
  poses: ``intervertebral_loads`` recomputing kinematics and one ``np.cross`` per path point).

Targets (issue 8): SO + spinal loads <= 3 ms median, spinal loads <= 0.5 ms, default threads no
slower than single-threaded within 20%.

    python scripts/bench_frame.py [--repeat N]
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
MODELS = ("adult_male", "cyclistFullBodyMuscle")
#: Measured at commit e29e716 on this machine (median ms per pose: SO, spinal loads).
OLD_MS = {"adult_male": (4.19, 46.6), "cyclistFullBodyMuscle": (5.82, 67.7)}
TARGET_TOTAL_MS, TARGET_SPINAL_MS, THREAD_SLACK = 3.0, 0.5, 1.2


STAGES = ("geometry", "inverse_dynamics", "build_qp", "qp", "spinal_loads")


def measure(repeat: int, stages: dict | None = None) -> dict:
    """Median ms per pose, in this process: {model: (total, spinal loads, QP)}. When
    ``stages`` is given it receives {model: {stage: median ms}} (``last_timings_s``:
    "geometry" includes capacities and support Jacobians; the rest of the total is the
    frame's kinematics and the call's own overhead)."""
    sys.path.insert(0, str(REPO / "scripts"))
    from bench_statics import bench_poses, floor_actuators

    from pedspine import Model, StaticOptimization

    out = {}
    for name in MODELS:
        model = Model.shipped(name)
        so = StaticOptimization(model, point_actuators=floor_actuators())
        poses = bench_poses(model)
        total, per_stage = [], {k: [] for k in STAGES}
        for _ in range(repeat):
            for q in poses:
                t0 = time.perf_counter()
                so.solve(q)
                total.append(time.perf_counter() - t0)
                for k in STAGES:
                    per_stage[k].append(so.last_timings_s[k])
        median = {k: 1e3 * statistics.median(v) for k, v in per_stage.items()}
        out[name] = (1e3 * statistics.median(total), median["spinal_loads"], median["qp"])
        if stages is not None:
            stages[name] = median
    return out


def _spin(stop) -> None:
    while not stop.is_set():
        pass


def run_child(single_thread: bool, busy: bool, repeat: int) -> dict:
    env = dict(os.environ)
    for key in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        env.pop(key, None)
        if single_thread:
            env[key] = "1"
    stop = multiprocessing.Event()
    spinner = multiprocessing.Process(target=_spin, args=(stop,)) if busy else None
    if spinner:
        spinner.start()
    try:
        cmd = [sys.executable, __file__, "--child", "--repeat", str(repeat)]
        done = subprocess.run(cmd, env=env, capture_output=True, text=True, check=True)
    finally:
        if spinner:
            stop.set()
            spinner.join()
    return json.loads(done.stdout.strip().splitlines()[-1])  # {"figures": ..., "stages": ...}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=20)
    parser.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.child:
        stages: dict = {}
        figures = measure(args.repeat, stages)
        print(json.dumps({"figures": figures, "stages": stages}))
        return 0
    children = {
        (single, busy): run_child(single, busy, args.repeat)
        for busy in (False, True)
        for single in (True, False)
    }
    runs = {key: child["figures"] for key, child in children.items()}
    for name in MODELS:
        old_so, old_spinal = OLD_MS[name]
        print(f"{name} (old at e29e716: SO {old_so:.2f} + spinal loads {old_spinal:.1f} ms)")
        for busy in (False, True):
            one = runs[(True, busy)][name]
            default = runs[(False, busy)][name]
            other = "busy" if busy else "idle"
            for label, (total, spinal, qp) in (("1 thread", one), ("default threads", default)):
                print(
                    f"  other core {other}, {label}: SO + spinal loads {total:.2f} ms "
                    f"(old {old_so + old_spinal:.1f}, {(old_so + old_spinal) / total:.0f}x), "
                    f"spinal loads {spinal:.3f} ms (old {old_spinal:.1f}), QP {qp:.2f} ms"
                )
            ratio = default[0] / one[0]
            print(
                f"  other core {other}: default / single thread = {ratio:.2f} "
                f"(target <= {THREAD_SLACK}: {'met' if ratio <= THREAD_SLACK else 'NOT met'})"
            )
        best = runs[(True, False)][name]
        stage_ms = children[(True, False)]["stages"][name]
        stages = ", ".join(f"{k} {v:.2f}" for k, v in stage_ms.items())
        rest = best[0] - sum(stage_ms.values())
        print(f"  stages (ms, 1 thread, other core idle): {stages}, rest {rest:.2f}")
        print(
            f"  targets: SO + spinal <= {TARGET_TOTAL_MS} ms "
            f"{'met' if best[0] <= TARGET_TOTAL_MS else 'NOT met'}, spinal <= "
            f"{TARGET_SPINAL_MS} ms {'met' if best[1] <= TARGET_SPINAL_MS else 'NOT met'}"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
