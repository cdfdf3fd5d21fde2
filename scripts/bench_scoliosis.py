"""Benchmark: the scoliosis study of ``pedspine validate`` and building a scoliotic model
(issue 21's speed targets).

Times, on this machine (shared machines give noisy figures):

* the study's jobs (the 12- and 15-year-old girls: each curve's model built and its two tasks
  run, and the two tasks on each straight model) through validate's own worker
  (:func:`pedspine.studies.validate.run_job`) in ``--workers`` processes, as validate runs
  them: the wall time (target: under 10 s) and each job's time;
* ``load_model`` of a girl with a 40 deg thoracic curve and from the 3-D reconstruction
  ``docs/spine_reconstruction.csv`` (built in memory; target under 2 s each): the first call in
  this process and the median of ``--repeat`` calls.

    python scripts/bench_scoliosis.py [--workers N] [--repeat N]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time

STUDY_TARGET_S = 10.0
BUILD_TARGET_S = 2.0


def _verdict(seconds: float, target: float) -> str:
    return f"target {target:g} s: {'met' if seconds < target else 'NOT met'}"


def study_jobs():
    """validate's plan for the study's girls, each job with the study's tasks only."""
    from pedspine.studies import scoliosis
    from pedspine.studies.validate import Job, plan

    cases = [("female", age) for age in scoliosis.AGES]
    return [Job(j.sex, j.age_years, scoliosis.TASKS, j.spine) for j in plan(cases)]


def time_study(workers: int) -> float:
    from pedspine.studies.validate import _results

    jobs = study_jobs()
    t0 = time.perf_counter()
    for name, rows, seconds in _results(jobs, workers):
        solved = {r["status"] for r in rows if r["kind"] == "summary"}
        print(f"  {name:34s} {seconds:6.2f} s  {', '.join(sorted(solved))}")
    wall = time.perf_counter() - t0
    print(f"scoliosis study, {len(jobs)} jobs, {workers} workers: {wall:.2f} s wall "
          f"({_verdict(wall, STUDY_TARGET_S)})")  # fmt: skip
    return wall


def time_build(repeat: int) -> float:
    from pedspine import load_model
    from pedspine.models.scoliosis import Curve

    times = []
    for k in range(repeat + 1):
        curve = Curve("T5", "T12", "T8", 40.0 + k * 1e-3, "right", 15.0)  # never cached
        t0 = time.perf_counter()
        load_model("female", 12, spine=[curve])
        times.append(time.perf_counter() - t0)
    median = statistics.median(times[1:]) if repeat else times[0]
    print(f"load_model female 12, R40T5-T12: first {times[0]:.2f} s, median of {repeat} "
          f"{median:.2f} s ({_verdict(median, BUILD_TARGET_S)})")  # fmt: skip
    return median


def time_reconstruction(repeat: int) -> float:
    from pathlib import Path

    from pedspine import load_model

    example = Path(__file__).resolve().parents[1] / "docs" / "spine_reconstruction.csv"
    times = []
    for _ in range(repeat + 1):
        t0 = time.perf_counter()
        load_model("female", 12, spine=example)
        times.append(time.perf_counter() - t0)
    median = statistics.median(times[1:]) if repeat else times[0]
    print(f"load_model female 12 from {example.name}: first {times[0]:.2f} s, median of "
          f"{repeat} {median:.2f} s ({_verdict(median, BUILD_TARGET_S)})")  # fmt: skip
    return median


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--workers", type=int, default=2, help="processes (default 2)")
    p.add_argument("--repeat", type=int, default=3, help="timed builds after the first")
    p.add_argument("--skip-study", action="store_true", help="time the build only")
    args = p.parse_args(argv)
    if not args.skip_study:
        time_study(args.workers)
    time_build(args.repeat)
    time_reconstruction(args.repeat)
    return 0


if __name__ == "__main__":
    sys.exit(main())
