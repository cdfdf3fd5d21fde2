"""Benchmark: the cost of muscle wrapping in the hot path (issue 19's speed targets).

* muscle geometry (lengths and moment arms, ``MuscleGeometry.at``) of the cyclist model (520
  muscles, 66 of them wrapping over 60 cylinders and 9 ellipsoids) with wrapping, target at
  most 2x "today's" geometry, read two ways:

  - against the same code with every wrap ignored (``MuscleGeometry(model, wrapping=False)``:
    the straight lines pedspine used before), at the same poses, the two interleaved in one
    process: what the wraps themselves cost;
  - with ``--baseline``, against the geometry of a checkout from before wrapping (e.g. commit
    5661f57, where every muscle is straight), run in a subprocess with its own ``PYTHONPATH``,
    once with the machine's BLAS threads and once with one (that checkout did not limit them;
    the faster of the two is the comparison): what a user's geometry call costs now against
    then;

* static optimisation + spinal loads (``StaticOptimization.solve`` and the result's
  ``spinal_loads``) of a pediatric model with this checkout against the ``--baseline``
  checkout; target: at most 1.5x.

Medians over the poses and repeats; the sides are measured in alternating rounds, so that a
machine shared with other work loads both alike. Nothing else runs between the timed calls
(the wrapped muscles are counted beforehand: reading ``wrapped_paths`` builds Python objects).
Prints every figure and each target with "met" or "NOT met".

    python scripts/bench_wrapping.py [--repeat N] [--pediatric female_10] [--baseline PATH]
"""

from __future__ import annotations

import argparse
import contextlib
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


def _cyclist_frames():
    from pedspine.frame import Frame
    from pedspine.model import Model

    model = Model.shipped("cyclistFullBodyMuscle")
    data = model.pin_model.createData()
    return model, [Frame(model, q, data=data) for q in poses(model)]


def _times_ms(sides: dict, frames, repeat: int) -> dict:
    """Per side, the ``at`` call's time (ms) at every frame, ``repeat`` times, the sides
    interleaved frame by frame."""
    times = {k: [] for k in sides}
    for _ in range(repeat):
        for frame in frames:
            for key, geometry in sides.items():
                t0 = time.perf_counter()
                geometry.at(frame)
                times[key].append(1e3 * (time.perf_counter() - t0))
    return times


def geometry_timer():
    """A function ``n -> times``: ``MuscleGeometry(model).at`` of the cyclist at the bench's
    poses, ``n`` rounds, each call's time (ms); the geometry and the frames made (and warmed
    up) once, with whatever geometry the checkout that runs it has."""
    from pedspine.muscles.geometry import MuscleGeometry

    model, frames = _cyclist_frames()
    geometry = MuscleGeometry(model)
    for frame in frames:
        geometry.at(frame)
    return lambda n: _times_ms({0: geometry}, frames, n)[0]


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


#: a subprocess's first lines: this script importable, and pedspine the checkout's (run from
#: the checkout's folder, whose place on ``sys.path`` comes before ``PYTHONPATH``'s)
PRELUDE = """
import json, pathlib, sys
sys.path.insert(0, {scripts!r})
import bench_wrapping, pedspine
if pathlib.Path(pedspine.__file__).resolve().parents[1] != pathlib.Path({checkout!r}).resolve():
    sys.exit(f"pedspine came from {{pedspine.__file__}}, not from {checkout!r}")
"""


def _subprocess_code(checkout: Path, body: str) -> str:
    return PRELUDE.format(scripts=str(REPO / "scripts"), checkout=str(checkout)) + body


def _checkout_env(checkout: Path, env: dict | None) -> dict:
    return {**os.environ, **(env or {}), "PYTHONPATH": str(checkout)}


def in_checkout(checkout: Path, call: str, env: dict | None = None):
    """``call`` (a function of this script, e.g. ``"statics_times_ms('female_10', 5)"``) run
    by the checkout's pedspine in a subprocess; its JSON result."""
    code = _subprocess_code(checkout, f"print(json.dumps(bench_wrapping.{call}))")
    run = subprocess.run(
        [sys.executable, "-c", code], env=_checkout_env(checkout, env), cwd=checkout,
        capture_output=True, text=True, check=True,
    )  # fmt: skip
    return json.loads(run.stdout.strip().splitlines()[-1])


ONE_THREAD = {k: "1" for k in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")}
WORKER = """
timer = bench_wrapping.geometry_timer()
print("ready", flush=True)
for line in sys.stdin:
    print(json.dumps(timer(int(line))), flush=True)
"""


@contextlib.contextmanager
def geometry_worker(checkout: Path, env: dict | None = None):
    """A subprocess running :func:`geometry_timer` with the checkout's pedspine: a function
    ``n -> times`` that asks it for ``n`` rounds (so that the sides can alternate every few
    tens of milliseconds: the machine's speed drifts within seconds)."""
    code = _subprocess_code(checkout, WORKER)
    with subprocess.Popen(
        [sys.executable, "-c", code], env=_checkout_env(checkout, env), cwd=checkout,
        stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True,
    ) as worker:  # fmt: skip
        if worker.stdout.readline().strip() != "ready":
            raise RuntimeError(f"the geometry worker at {checkout} did not start")

        def times(n: int) -> list[float]:
            worker.stdin.write(f"{n}\n")
            worker.stdin.flush()
            return json.loads(worker.stdout.readline())

        try:
            yield times
        finally:
            worker.stdin.close()


#: rounds of the poses each side runs before the next takes over: short against the machine's
#: drifts (seconds), long against each process finding its data evicted by the other's
BURST = 10


def report_geometry(repeat: int, baseline: Path | None) -> None:
    """Print the geometry figures (both readings with a baseline), the sides alternating
    every :data:`BURST` rounds of the poses (``repeat`` rounds in all)."""
    from pedspine.muscles.geometry import MuscleGeometry

    model, frames = _cyclist_frames()
    sides = {True: MuscleGeometry(model), False: MuscleGeometry(model, wrapping=False)}
    wrapped = 0
    for frame in frames:  # (also the warm-up)
        sides[False].at(frame)
        paths = sides[True].at(frame).wrapped_paths.values()
        wrapped += sum(any(w is not None for w in p.wraps) for p in paths)
    ours: dict = {True: [], False: []}
    theirs: dict[str, list[float]] = {"default threads": [], "one BLAS thread": []}
    with contextlib.ExitStack() as stack:
        workers = {}
        if baseline is not None:
            workers = {
                "default threads": stack.enter_context(geometry_worker(baseline)),
                "one BLAS thread": stack.enter_context(geometry_worker(baseline, ONE_THREAD)),
            }
        for _ in range(max(repeat // BURST, 1)):
            for key, times in _times_ms(sides, frames, BURST).items():
                ours[key] += times
            for key, worker in workers.items():
                theirs[key] += worker(BURST)
    mine, plain = statistics.median(ours[True]), statistics.median(ours[False])
    ratio = mine / plain
    print(
        f"cyclist muscle geometry: {mine:.3f} ms with wrapping ({wrapped} of "
        f"{66 * len(POSES_DEG)} wrapping muscle-poses wrap), {plain:.3f} ms without; "
        f"{ratio:.2f}x; target <= {GEOMETRY_TARGET}x: {verdict(ratio <= GEOMETRY_TARGET)}"
    )
    if baseline is None:
        print("cyclist muscle geometry against a checkout before wrapping: no --baseline given")
        return
    medians = {k: statistics.median(v) for k, v in theirs.items()}
    ratio = mine / min(medians.values())
    print(
        f"cyclist muscle geometry at {baseline}: "
        + ", ".join(f"{v:.3f} ms ({k})" for k, v in medians.items())
        + f"; here with wrapping {mine:.3f} ms: {ratio:.2f}x the faster; "
        f"target <= {GEOMETRY_TARGET}x: {verdict(ratio <= GEOMETRY_TARGET)}"
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--pediatric", default="female_10", help="a shipped pediatric model")
    parser.add_argument(
        "--baseline", type=Path, default=None, help="checkout whose statics are 'today's'"
    )
    args = parser.parse_args(argv)

    report_geometry(args.repeat, args.baseline)
    if args.baseline is None:
        print("pediatric statics: no --baseline checkout given, ratio not measured")
        return 0
    ours, theirs = [], []
    for _ in range(3):  # interleaved: this checkout, then the baseline, three times
        ours += statics_times_ms(args.pediatric, args.repeat)
        theirs += in_checkout(args.baseline, f"statics_times_ms({args.pediatric!r}, {args.repeat})")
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
