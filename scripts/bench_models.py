"""Benchmark: building the pediatric models and ``load_model`` (issue 9's speed targets).

Times, on this machine (shared machines give noisy figures; the build uses ``--workers``
processes):

* building the models (default: all 26) with
  :func:`pedspine.models.catalogue.build_models` into a temporary folder (target for all 26:
  under 60 s);
* ``load_model`` of a whole age (the shipped files; target under 0.5 s), of a fractional age
  and of a subject's size (built in memory; target under 2 s each): the first call in this
  process and the median of ``--repeat`` calls.

    python scripts/bench_models.py [--cases male:6,female:10] [--workers N] [--repeat N]
                                   [--skip-build]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

BUILD_ALL_TARGET_S = 60.0
WHOLE_AGE_TARGET_S = 0.5
IN_MEMORY_TARGET_S = 2.0
#: the calls timed: label -> (load_model arguments, target s)
LOADS: dict[str, tuple[tuple, dict, float]] = {
    "whole age male 10": (("male", 10), {}, WHOLE_AGE_TARGET_S),
    "fractional age male 10.5": (("male", 10.5), {}, IN_MEMORY_TARGET_S),
    "subject female 12, 1.5 m, 42 kg": (
        ("female", 12),
        {"height_m": 1.5, "mass_kg": 42.0},
        IN_MEMORY_TARGET_S,
    ),
}


def verdict(seconds: float, target_s: float) -> str:
    return f"target < {target_s:g} s: {'met' if seconds < target_s else 'NOT met'}"


def time_build(cases, workers: int) -> float:
    from pedspine.models.catalogue import build_models

    with tempfile.TemporaryDirectory(prefix="pedspine-bench-models-") as out:
        t0 = time.perf_counter()
        written = build_models(Path(out), cases, workers=workers)
        seconds = time.perf_counter() - t0
    if len(written) != len(cases):
        raise RuntimeError(f"built {len(written)} of {len(cases)} models")
    return seconds


def time_calls(call: Callable[[], object], repeat: int) -> tuple[float, float]:
    """(first call s, median of ``repeat`` further calls s)."""
    times = []
    for _ in range(repeat + 1):
        t0 = time.perf_counter()
        call()
        times.append(time.perf_counter() - t0)
    return times[0], statistics.median(times[1:])


def measure_loads(repeat: int) -> dict[str, tuple[float, float]]:
    """label -> (first, median) seconds of each :data:`LOADS` call."""
    from pedspine import load_model

    return {
        label: time_calls(lambda a=args, k=kwargs: load_model(*a, **k), repeat)
        for label, (args, kwargs, _) in LOADS.items()
    }


def main(argv: list[str] | None = None) -> int:
    from pedspine.models.catalogue import SHIPPED, parse_cases

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", default="", help="SEX:AGE,... to build (default: all 26)")
    parser.add_argument("--workers", type=int, default=2, help="build processes (default 2)")
    parser.add_argument("--repeat", type=int, default=3, help="timed load_model calls each")
    parser.add_argument("--skip-build", action="store_true", help="time load_model only")
    args = parser.parse_args(argv)
    cases = parse_cases(args.cases) if args.cases else list(SHIPPED)
    if not args.skip_build:
        seconds = time_build(cases, args.workers)
        line = f"build of {len(cases)} models ({args.workers} workers): {seconds:.1f} s"
        if len(cases) == len(SHIPPED):
            line += f" ({verdict(seconds, BUILD_ALL_TARGET_S)})"
        else:
            line += f", {seconds / len(cases):.1f} s per model (the target is for all 26)"
        print(line, flush=True)
    for label, (first, median) in measure_loads(args.repeat).items():
        target = LOADS[label][2]
        print(
            f"load_model {label}: first {first:.3f} s, median {median:.3f} s over "
            f"{args.repeat} calls ({verdict(median, target)})",
            flush=True,
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
