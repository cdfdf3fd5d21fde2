"""Benchmark: the cost of muscle wrapping in the hot path (issue 19's speed targets).

* muscle geometry (lengths and moment arms, ``MuscleGeometry.at``) of the cyclist model (520
  muscles, 66 of them wrapping over 60 cylinders and 9 ellipsoids) with wrapping against the
  same geometry with every wrap ignored (``MuscleGeometry(model, wrapping=False)``: the
  straight lines pedspine used before), at the same poses; target: at most 2x;
* static optimisation + spinal loads (``StaticOptimization.solve`` and the result's
  ``spinal_loads``) of a pediatric model (no wraps in the pediatric models yet) with this
  checkout against a baseline checkout (``--baseline``, e.g. the main branch's worktree, run in
  a subprocess with its own ``PYTHONPATH``); target: at most 1.5x.

Medians over the poses and repeats; the two sides of each ratio are measured interleaved, so
that a machine shared with other work loads both alike. Prints every figure and each target
with "met" or "NOT met".

    python scripts/bench_wrapping.py [--repeat N] [--pediatric female_10] [--baseline PATH]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
POSES_DEG = [
    {},
    {"hip_flexion_r": 60, "knee_angle_r": 70, "ankle_angle_r": 10, "hip_flexion_l": 30},
    {"hip_flexion_r": 90, "knee_angle_r": 100, "knee_angle_l": 20, "L3_L4_FE": -10},
    {"hip_flexion_l": 20, "knee_angle_l": 40, "shoulder_elv_r": 40, "elbow_flex_r": 60},
]
GEOMETRY_TARGET = 2.0
STATICS_TARGET = 1.5


def verdict(met: bool) -> str:
    return "met" if met else "NOT met"


def poses(model):
    """The benchmark's poses, each value clamped to the model's range (the pediatric knees
    flex the other way from the cyclist's)."""
    return [
        model.pose({k: v for k, v in p.items() if k in model.coordinates}, clamp=True)
        for p in POSES_DEG
    ]


def geometry_ms(repeat: int) -> tuple[float, float, int]:
    """(median ms with wrapping, without, wrapped muscle-poses) on the cyclist model."""
    from pedspine.frame import Frame
    from pedspine.model import Model
    from pedspine.muscles.geometry import MuscleGeometry

    model = Model.shipped("cyclistFullBodyMuscle")
    data = model.pin_model.createData()
    frames = [Frame(model, q, data=data) for q in poses(model)]
    sides = {True: MuscleGeometry(model), False: MuscleGeometry(model, wrapping=False)}
    times: dict[bool, list[float]] = {True: [], False: []}
    wrapped = 0
    for _ in range(repeat):
        for frame in frames:
            for wrapping, geometry in sides.items():
                t0 = time.perf_counter()
                state = geometry.at(frame)
                times[wrapping].append(time.perf_counter() - t0)
                if wrapping:
                    paths = state.wrapped_paths.values()
                    wrapped += sum(any(w is not None for w in p.wraps) for p in paths)
    med = {k: 1e3 * statistics.median(v) for k, v in times.items()}
    return med[True], med[False], wrapped // repeat


def statics_times_ms(name: str, repeat: int) -> list[float]:
    """Per solve: static optimisation + spinal loads of a shipped model (ms), every pose,
    ``repeat`` times (the first solve of each pose left out: warm-up)."""
    from pedspine.model import Model
    from pedspine.statics.standing import floor_supports
    from pedspine.statics.static_optimization import StaticOptimization

    model = Model.shipped(name)
    so = StaticOptimization(model, point_actuators=floor_supports(model))
    out = []
    for r in range(repeat + 1):
        for q in poses(model):
            t0 = time.perf_counter()
            result = so.solve(q)
            _ = result.spinal_loads.levels
            if r:
                out.append(1e3 * (time.perf_counter() - t0))
    return out


def baseline_statics(baseline: Path, name: str, repeat: int) -> list[float]:
    """:func:`statics_times_ms` run by the baseline checkout's pedspine (a subprocess)."""
    env = {**os.environ, "PYTHONPATH": str(baseline)}
    code = (
        f"import sys, json; sys.path.insert(0, {str(REPO / 'scripts')!r}); "
        "from bench_wrapping import statics_times_ms; "
        f"print(json.dumps(statics_times_ms({name!r}, {repeat})))"
    )
    run = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True
    )
    return json.loads(run.stdout.strip().splitlines()[-1])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--pediatric", default="female_10", help="a shipped pediatric model")
    parser.add_argument(
        "--baseline", type=Path, default=None, help="checkout whose statics are 'today's'"
    )
    args = parser.parse_args(argv)

    with_ms, without_ms, wrapped = geometry_ms(args.repeat)
    ratio = with_ms / without_ms
    print(
        f"cyclist muscle geometry: {with_ms:.2f} ms with wrapping ({wrapped} of "
        f"{66 * len(POSES_DEG)} wrapping muscle-poses wrap), {without_ms:.2f} ms without; "
        f"{ratio:.1f}x; target <= {GEOMETRY_TARGET}x: {verdict(ratio <= GEOMETRY_TARGET)}"
    )
    if args.baseline is None:
        print("pediatric statics: no --baseline checkout given, ratio not measured")
        return 0
    ours, theirs = [], []
    for _ in range(3):  # interleaved: this checkout, then the baseline, three times
        ours += statics_times_ms(args.pediatric, args.repeat)
        theirs += baseline_statics(args.baseline, args.pediatric, args.repeat)
    ours_ms, theirs_ms = statistics.median(ours), statistics.median(theirs)
    ratio = ours_ms / theirs_ms
    print(
        f"{args.pediatric} static optimisation + spinal loads: {ours_ms:.2f} ms here, "
        f"{theirs_ms:.2f} ms at {args.baseline}; {ratio:.2f}x; target <= {STATICS_TARGET}x: "
        f"{verdict(ratio <= STATICS_TARGET)}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
