"""Benchmark: static optimisation per pose, pedspine beside OpenSim 4.6's StaticOptimization.

On Gait2354 (imported with tangent knee approximations, exact at straight knees) and the
cyclist model (520 muscles, 115 degrees of freedom; max isometric force as capacity on both
sides, as measured before pedspine wrapped the 66 muscles OpenSim wraps; with muscle
physiology on, tests/test_wrapped_statics.py compares them), over the same static
poses, with the same reserves (1 N·m per coordinate) and floor point actuators (10 kN):

* the adult base models too (``--models adult_male``), pedspine only, muscle physiology on;
* pedspine per-pose time along the sequence of poses, each solve warm-started from the one
  before (and the dual method also with cold starts), split into moment arms (+ capacities),
  inverse dynamics, QP assembly and the QP (ProxQP dense and sparse, and pedspine's dual
  Newton method, all measured);
* OpenSim's StaticOptimization (AnalyzeTool on each held pose) per-pose time, and the ratio;
* activation agreement where both converge: max |a_pedspine - a_OpenSim|.

Prints the figures, each target with "met" or "NOT met", and writes them to ``--out`` (a CSV
file; default ``bench_statics.csv`` in the system's temporary folder, never in the repository).

    python scripts/bench_statics.py [--repeat N] [--opensim-poses-cyclist K] [--out PATH]
"""

from __future__ import annotations

import argparse
import csv
import statistics
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
SHARED = REPO / "urdf" / "sources"  # copies of ../shared/models
POSES_DEG = [
    {},
    {"hip_flexion_r": 20, "hip_flexion_l": 20},
    {"hip_flexion_r": 30, "hip_flexion_l": 30, "ankle_angle_r": 5, "ankle_angle_l": 5},
    {"hip_adduction_r": 5, "hip_rotation_l": -10},
    {"ankle_angle_r": 10, "ankle_angle_l": -5},
]
TARGET_MS = 5.0
TARGET_DA = 0.02
DEFAULT_OUT = Path(tempfile.gettempdir()) / "pedspine-bench" / "bench_statics.csv"


def verdict(met: bool) -> str:
    return "met" if met else "NOT met"


def floor_actuators():
    from pedspine.statics.static_optimization import PointActuator

    return [
        PointActuator("floor_r", "calcn_r", (0.05, -0.02, 0.0)),
        PointActuator("floor_l", "calcn_l", (0.05, -0.02, 0.0)),
    ]


def time_pedspine(model, poses, physiology: bool, backend: str, repeat: int, warm: bool = True):
    from pedspine.statics.static_optimization import StaticOptimization

    so = StaticOptimization(
        model, point_actuators=floor_actuators(), use_muscle_physiology=physiology, backend=backend
    )
    timings = {"geometry": [], "inverse_dynamics": [], "build_qp": [], "qp": [], "total": []}
    results = []
    for _ in range(repeat):
        results = []
        for q in poses:
            t0 = time.perf_counter()
            results.append(so.solve(q, warm_start=warm))
            timings["total"].append(time.perf_counter() - t0)
            for k, v in so.last_timings_s.items():
                timings.setdefault(k, []).append(v)
    return results, {k: 1e3 * statistics.median(v) for k, v in timings.items()}


def bench_poses(model):
    return [model.pose({k: v for k, v in p.items() if k in model.coordinates}) for p in POSES_DEG]


def time_model(label, model, physiology, repeat):
    """pedspine's timings of every backend on one model: (CSV rows, the fastest's results)."""
    poses = bench_poses(model)
    rows = []
    best = None
    for backend, warm in (("dense", True), ("sparse", True), ("dual", True), ("dual", False)):
        results, ms = time_pedspine(model, poses, physiology, backend, repeat, warm)
        if not warm:
            backend = "dual, cold starts"
        solved = sum(r.solved for r in results)
        print(
            f"{label} pedspine [{backend}]: median per pose {ms['total']:.2f} ms (moment arms "
            f"{ms['geometry']:.2f}, inverse dynamics {ms['inverse_dynamics']:.2f}, QP build "
            f"{ms['build_qp']:.2f}, QP {ms['qp']:.2f}); {solved}/{len(poses)} solved"
        )
        row = {
            "model": label,
            "backend": backend,
            **{f"{k}_ms": round(v, 4) for k, v in ms.items()},
            "solved": solved,
            "poses": len(poses),
        }
        rows.append(row)
        if best is None or ms["total"] < best[1]["total"]:
            best = (results, ms, backend)
    results, ms, backend = best
    print(
        f"{label}: faster backend {backend}; target median < {TARGET_MS} ms: "
        f"{verdict(ms['total'] < TARGET_MS)}"
    )
    return rows, best


def compare_with_opensim(label, model, osim_path, physiology, n_opensim, tmp, rows, best):
    """OpenSim's StaticOptimization on the same poses: time, ratio and agreement (rows updated)."""
    from pedspine.osim.peer import import_opensim, static_optimization

    poses = bench_poses(model)
    results, ms, _ = best
    try:
        import_opensim()
    except ImportError as exc:
        print(f"{label}: OpenSim peer not measured ({exc})")
        return rows
    k = min(n_opensim, len(poses))
    if osim_path is None:
        print(f"{label}: no OpenSim model to compare with")
        return rows
    if k == 0:
        print(f"{label}: OpenSim peer not measured (0 poses asked for)")
        return rows
    pas = [(p.name, p.body, p.point_m, p.max_force_N) for p in floor_actuators()]
    theirs, seconds = static_optimization(
        osim_path,
        [model.coordinate_values(q) for q in poses[:k]],
        Path(tmp) / label,
        point_actuators=pas,
        use_muscle_physiology=physiology,
    )
    da_all, da_plain = [], []
    wrapping = {m.name for m in model.sidecar.muscles if m.uses_wrapping}
    for ours, th in zip(results[:k], theirs, strict=True):
        if not ours.solved:
            continue
        for name, a in zip(ours.muscle_names, ours.activations, strict=True):
            d = abs(a - th[name])
            da_all.append(d)
            if name not in wrapping:
                da_plain.append(d)
    osim_ms = 1e3 * statistics.median(seconds)
    ratio = osim_ms / ms["total"]
    print(
        f"{label} OpenSim StaticOptimization: median per pose {osim_ms:.0f} ms over {k} "
        f"poses; pedspine is {ratio:.0f}x faster"
    )
    print(
        f"{label} agreement: max |da| = {max(da_all):.2g} (all muscles), "
        f"{max(da_plain):.2g} (muscles without wrapping); target < {TARGET_DA}: "
        f"{verdict(max(da_all) < TARGET_DA)} (all muscles), "
        f"{verdict(max(da_plain) < TARGET_DA)} (without wrapping)"
    )
    for row in rows:
        row.update(
            {
                "opensim_ms": round(osim_ms, 1),
                "opensim_poses": k,
                "speedup_vs_opensim": round(osim_ms / row["total_ms"], 1),
                "max_abs_da_all": max(da_all),
                "max_abs_da_no_wrapping": max(da_plain),
            }
        )
    return rows


def main(argv: list[str] | None = None) -> int:
    from pedspine.model import Model
    from pedspine.osim import import_osim

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument(
        "--opensim-poses-cyclist",
        type=int,
        default=1,
        help="poses OpenSim solves on the cyclist model (about 2 min each here)",
    )
    parser.add_argument(
        "--models",
        nargs="+",
        default=["gait2354", "cyclist", "adult_male"],
        choices=["gait2354", "cyclist", "adult_male", "adult_female"],
        help="adult_male/adult_female: the base models, pedspine only (no OpenSim model of them)",
    )
    parser.add_argument(
        "--out",
        "--csv",
        dest="out",
        type=Path,
        default=DEFAULT_OUT,
        help=f"the CSV file written (default {DEFAULT_OUT})",
    )
    parser.add_argument("--shared", type=Path, default=SHARED)
    args = parser.parse_args(argv)
    gait_osim = args.shared / "gait2354_simbody.osim"
    cyclist_osim = args.shared / "cyclistFullBodyMuscle.osim"
    if not (gait_osim.is_file() and cyclist_osim.is_file()):
        print(f"error: source models not found in {args.shared}", file=sys.stderr)
        return 2
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        # (label, model, OpenSim file, muscle physiology, poses OpenSim solves)
        jobs = []
        if "gait2354" in args.models:
            gait = Model.load(
                import_osim(gait_osim, Path(tmp) / "gait", approximation="tangent").sidecar_path
            )
            jobs.append(("gait2354", gait, gait_osim, True, len(POSES_DEG)))
        if "cyclist" in args.models:
            cyclist = Model.shipped("cyclistFullBodyMuscle")
            jobs.append(("cyclist", cyclist, cyclist_osim, False, args.opensim_poses_cyclist))
        for name in ("adult_male", "adult_female"):
            if name in args.models:
                jobs.append((name, Model.shipped(name), None, True, 0))
        # every pedspine timing first: OpenSim, once loaded and run, slows what runs after it
        # in the same process (measured here: the cyclist's moment arms 1.4 -> 3.8 ms)
        timed = [time_model(label, model, phys, args.repeat) for label, model, _, phys, _ in jobs]
        for (label, model, osim_path, phys, n_os), (job_rows, best) in zip(
            jobs, timed, strict=True
        ):
            compare_with_opensim(label, model, osim_path, phys, n_os, tmp, job_rows, best)
            rows += job_rows
    args.out.parent.mkdir(parents=True, exist_ok=True)
    with args.out.open("w", newline="") as fh:
        fields = sorted({k for r in rows for k in r}, key=lambda k: (k != "model", k))
        writer = csv.DictWriter(fh, fieldnames=fields)
        writer.writeheader()
        writer.writerows(rows)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
