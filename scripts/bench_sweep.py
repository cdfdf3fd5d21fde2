"""Sweep throughput: cases per second for 1 and 2 worker processes, and the parallel efficiency.

One task (``standing_relaxed`` of the task library) over the 26 models of the reference paper
(both sexes, ages 6 to 18) with a Monte Carlo maximal muscle stress (normal, mean 100 N/cm²,
the paper's value, sd 20 truncated to [50, 150]; the spread is illustrative), on the default
case runner (``pedspine.sweep.task_runner``: the shipped pediatric models, each loaded once per
worker).

For each number of workers it prints the end-to-end rate (all cases / wall time, pool start and
model loads included) and the steady rate (cases finished between the moment every worker has
finished its first case and the last case, over that window: the pool start and each worker's
first model load are left out, its later model loads are not), and the parallel efficiency
``rate(2) / (2 x rate(1))`` of both.

    python scripts/bench_sweep.py              # small: 26 models x 8 samples = 208 cases
    python scripts/bench_sweep.py --full       # 26 models x 385 samples = 10,010 cases
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time

from pedspine.sweep import default_case_runner, run_sweep
from pedspine.sweep.records import Output, as_case_outputs

AGES = list(range(6, 19))


class TimedRunner:
    """The default runner, plus when (wall clock) and where (pid) each case finished."""

    name = "bench_sweep:TimedRunner"

    def __init__(self):
        self.inner = default_case_runner()

    def check_spec(self, spec):
        self.inner.check_spec(spec)

    def __call__(self, case):
        out = as_case_outputs(self.inner(case))
        extra = (Output("finished_at_s", time.time(), "s"), Output("pid", os.getpid(), "1"))
        return type(out)(out.outputs + extra, out.status, out.note)


def spec(samples: int) -> dict:
    return {
        "name": f"bench-{samples}",
        "sexes": ["male", "female"],
        "ages_years": AGES,
        "tasks": ["standing_relaxed"],
        "parameters": {
            "mms_N_per_cm2": {
                "distribution": "normal",
                "mean": 100,
                "sd": 20,
                "low": 50,
                "high": 150,
            }
        },
        "sampling": {"method": "monte_carlo", "samples": samples, "seed": 2020},
    }


def steady_rate(table) -> float:
    """Cases per second between every worker's first finished case and the last one."""
    wide = table.pivot(index="case_id", columns="output", values="value")
    start = wide.groupby("pid")["finished_at_s"].min().max()
    finish = wide["finished_at_s"].max()
    n = int((wide["finished_at_s"] > start).sum())
    return n / (finish - start) if finish > start else float("nan")


def measure(samples: int, workers: int, progress: bool) -> dict:
    with tempfile.TemporaryDirectory() as out:
        t0 = time.perf_counter()
        table = run_sweep(
            spec(samples),
            out,
            executor="process",
            workers=workers,
            case_runner=TimedRunner(),
            progress=progress,
        )
        wall = time.perf_counter() - t0
    n = table["case_id"].nunique()
    statuses = table.drop_duplicates("case_id")["status"].value_counts().to_dict()
    return {
        "workers": workers,
        "cases": n,
        "wall_s": wall,
        "end_to_end": n / wall,
        "steady": steady_rate(table),
        "statuses": statuses,
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--full", action="store_true", help="the 10,010-case sweep")
    parser.add_argument("--samples", type=int, default=None, help="samples per model")
    parser.add_argument("--progress", action="store_true", help="show the progress bars")
    args = parser.parse_args(argv)
    samples = args.samples or (385 if args.full else 8)
    results = [measure(samples, w, args.progress) for w in (1, 2)]
    print(f"{2 * len(AGES)} models x {samples} samples, cpu_count={os.cpu_count()}")
    print("workers  cases  wall (s)  end-to-end (case/s)  steady (case/s)  statuses")
    for r in results:
        print(
            f"{r['workers']:>7}  {r['cases']:>5}  {r['wall_s']:>8.1f}  {r['end_to_end']:>19.1f}"
            f"  {r['steady']:>15.1f}  {r['statuses']}"
        )
    one, two = results
    print(
        f"parallel efficiency: end-to-end {two['end_to_end'] / (2 * one['end_to_end']):.0%}, "
        f"steady {two['steady'] / (2 * one['steady']):.0%}"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
