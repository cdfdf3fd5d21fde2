"""The ``pedspine`` command line (also ``python -m pedspine``)."""

from __future__ import annotations

import argparse
import errno
import sys
from pathlib import Path

from .exceptions import InvalidValueError, OutputPathError, PedspineError
from .version import __version__

DESCRIPTION = (
    "pedspine: musculoskeletal models of children and adolescents with an articulated "
    "thoracolumbar spine (Pinocchio + ProxQP)."
)
#: The command-line option behind each kind of output OutputPathError reports.
OUTPUT_OPTIONS = {
    "output folder": "--out",
    "output name": "--name",
    "output file": "--out/--name",
    "result file": "--out",
    "page file": "--html",
}
#: What would be right, by the operating system's error number, for :func:`os_error_line`.
OS_ERROR_HINTS = {
    errno.EACCES: "a path you are allowed to use (another one, or change its permissions)",
    errno.EPERM: "a path you are allowed to use (another one, or change its permissions)",
    errno.EISDIR: "a file, not a folder",
    errno.ENOTDIR: "a path whose every parent is a folder, not a file",
    errno.ENOENT: "an existing file or folder",
    errno.EEXIST: "a path that does not exist yet",
    errno.ENOSPC: "more free space on the disk, or a folder on another disk",
    errno.EROFS: "a folder on a file system that can be written",
    errno.ENAMETOOLONG: "a shorter path",
}


def _import_osim(args: argparse.Namespace) -> int:
    from .osim import import_osim

    result = import_osim(args.model, args.out, name=args.name, approximation=args.approximation)
    print(result.text, end="")
    print(f"wrote {result.urdf_path}, {result.sidecar_path} and the report beside them")
    return 0


def _stand(args: argparse.Namespace) -> int:
    from .model import Model
    from .statics.standing import relaxed_standing

    standing = relaxed_standing(Model.shipped(args.model))
    print("\n".join(standing_text(standing)))
    for problem in standing.problems:
        print(f"pedspine: check failed: {problem}", file=sys.stderr)
    return 1 if standing.problems else 0


def standing_text(standing) -> list[str]:
    """The lines ``pedspine stand`` prints: what was solved, then the spinal loads per level
    (top of the spine first)."""
    from .statics.loads_text import spinal_load_table

    r = standing.result
    ground, ground_value = standing.largest_reserve(on_ground=True)
    muscle, muscle_value = standing.largest_reserve(on_ground=False)
    max_kN = max(s.max_force_N for s in standing.supports) / 1000
    return [
        f"pedspine stand: relaxed standing of the shipped model {standing.model_name!r}",
        f"  body      {standing.body_mass_kg:.2f} kg, weight {standing.body_weight_N:.1f} N "
        "(1 BW, body weight)",
        "  pose      neutral (every coordinate at its default), no external load",
        f"  supports  heel and toe of each foot on the floor ({len(standing.supports)} point "
        f"actuators, {max_kN:g} kN",
        f"            per axis), carrying {standing.floor_force_N:.1f} N up",
        f"  solve     static optimisation of {len(r.muscle_names)} muscles (sum of squared "
        f"activations), largest {r.activations.max():.3f}",
        f"  reserves  largest {abs(muscle_value):.3g} N·m ({muscle}); on the joint to ground "
        f"{abs(ground_value):.3g} ({ground})",
        *check_lines(standing.problems, r.residual_norm),
        "",
        *spinal_load_table(r.spinal_loads.levels, r.body_weight_N),
    ]


def check_lines(problems, residual_norm: float) -> list[str]:
    """The header's ``check`` lines of :func:`standing_text`."""
    if problems:
        return [f"  check     FAILED: {len(problems)} problems (on stderr)"]
    return [
        f"  check     passed: solved, residual {residual_norm:.1e}, activations in [0, 1], "
        "no reserve",
        "            doing the work of the muscles or the floor",
    ]


def _add_stand(sub) -> None:
    p = sub.add_parser(
        "stand",
        help="relaxed standing of a shipped model: print the spinal loads per level",
        description="Solve relaxed standing (neutral pose, heel and toe of each foot on the "
        "floor, no external load) of a shipped model by static optimisation, check the result "
        "and print the load on every intervertebral joint. Exit code 1 when the check fails.",
    )
    p.add_argument("--model", default="adult_male", help="shipped model name (default: adult_male)")
    p.set_defaults(func=_stand)


def _add_import_osim(sub) -> None:
    p = sub.add_parser(
        "import-osim",
        help="import an OpenSim 4.x model as URDF + sidecar",
        description="Import an OpenSim 4.x model (.osim) as NAME.urdf, NAME.sidecar.json and "
        "an import report (NAME.import_report.json, .txt) in the output folder. Nothing is "
        "written unless the whole import succeeds.",
    )
    p.add_argument("model", help="the .osim file")
    p.add_argument("--out", required=True, help="output folder (created if missing)")
    p.add_argument(
        "--name",
        default=None,
        help="base name of the output files, without folder (default: the model file's stem)",
    )
    p.add_argument(
        "--approximation",
        choices=["least_squares", "tangent"],
        default="least_squares",
        help="line replacing a function URDF cannot express (e.g. a knee spline): "
        "least-squares slope over the range (default) or tangent at the default pose",
    )
    p.set_defaults(func=_import_osim)


def _models(args: argparse.Namespace) -> int:
    from .data import shipped_models

    for name, (urdf, _) in shipped_models().items():
        print(f"{name:32s} {urdf.parent.parent.name}/{urdf.parent.name}")
    return 0


def _add_models(sub) -> None:
    p = sub.add_parser(
        "models",
        help="list the shipped models",
        description="List the shipped models (name and folder under urdf/): the 26 pediatric "
        "models (male_06 ... female_18), the adult base models and the imported sources.",
    )
    p.set_defaults(func=_models)


def _build_models(args: argparse.Namespace) -> int:
    import time

    from .models.catalogue import SHIPPED, build_models, parse_cases

    if args.only is not None and not args.only.strip():
        raise InvalidValueError(
            "--only",
            args.only,
            "a list of SEX:AGE, e.g. male:10,female:6 (leave out --only for all 26 models)",
        )
    cases = parse_cases(args.only) if args.only is not None else list(SHIPPED)
    start = time.perf_counter()
    for folder in build_models(args.out, cases, workers=args.workers):
        print(f"wrote {folder}")
    print(f"built {len(cases)} models in {time.perf_counter() - start:.1f} s")
    return 0


def _add_build_models(sub) -> None:
    p = sub.add_parser(
        "build-models",
        help="rebuild the pediatric models into urdf/pediatric/",
        description="Build the pediatric models (reference paper §2.2: Tables A1-A5 applied to "
        "the adult base models) as URDF + sidecar + .osim + model card, one folder per model, "
        "each written only once complete. Deterministic: over the shipped files it changes no "
        "byte.",
    )
    p.add_argument("--out", default=None, help="output folder (default: urdf/pediatric)")
    p.add_argument("--only", default=None, help="a subset, e.g. male:10,female:6")
    p.add_argument("--workers", type=int, default=None, help="processes (default: one per core)")
    p.set_defaults(func=_build_models)


def _sweep(args: argparse.Namespace) -> int:
    """``pedspine sweep``: SIGTERM and Ctrl-C stop it after writing what has finished."""
    import signal

    from .sweep.cli import run_from_args

    def stop(signum, frame):
        raise KeyboardInterrupt(signal.Signals(signum).name)

    previous = signal.signal(signal.SIGTERM, stop)
    try:
        return run_from_args(args)
    finally:
        signal.signal(signal.SIGTERM, previous)


def _add_sweep(sub) -> None:
    from .sweep.cli import add_sweep_parser

    add_sweep_parser(sub).set_defaults(func=_sweep)


def _view(args: argparse.Namespace) -> int:
    from .viewer.command import run

    return run(args)


def _add_view(sub) -> None:
    from .viewer.command import add_arguments as add_view_arguments

    p = sub.add_parser(
        "view",
        help="show a model, its muscles, loads and spinal compression (meshcat)",
        description="Show a model at a pose in the live meshcat viewer, or write a "
        "self-contained static HTML page (--html). Needs pip install 'pedspine[viewer]'.",
    )
    add_view_arguments(p)
    p.set_defaults(func=_view)


def _tasks(args: argparse.Namespace) -> int:
    from .tasks.command import list_from_args

    return list_from_args(args)


TASKS_DIR_HELP = (
    "a folder of your own task files (*.toml), searched after the library; repeatable "
    "(also $PEDSPINE_TASKS_DIR, folders separated by os.pathsep)"
)


def _add_tasks(sub) -> None:
    p = sub.add_parser(
        "tasks",
        help="list the simulation tasks (tables/tasks/*.toml and your task folders)",
        description="List the task library: name, study and title of every tables/tasks/*.toml "
        "and of every task file in your task folders (add a task by adding a file; schema in "
        "tables/tasks/schema.json). A task file that does not load is named on stderr "
        "(exit code 1) and the others are listed.",
    )
    p.add_argument(
        "--study",
        default=None,
        choices=["baseline", "MTMS", "LDC", "IDP", "SCOLIOSIS"],
        help="only this study",
    )
    p.add_argument("--tasks-dir", action="append", default=[], metavar="DIR", help=TASKS_DIR_HELP)
    p.set_defaults(func=_tasks)


def _run(args: argparse.Namespace) -> int:
    from .tasks.command import run_from_args

    return run_from_args(args)


def _add_run(sub) -> None:
    p = sub.add_parser(
        "run",
        help="run one task on one subject: print the spinal loads, write the tidy record",
        description="Run one task (a name that 'pedspine tasks' lists, or a path to a task "
        "file, .toml) on the pediatric model of a subject (sex, age, optionally height and "
        "mass), print the spinal loads per level as 'pedspine stand' does and write the task's "
        "tidy record (--out, CSV or Parquet). Exit code 1 when the static optimisation does not "
        "solve.",
    )
    p.add_argument("task", help="task name (pedspine tasks) or a task file (.toml)")
    p.add_argument("--sex", required=True, choices=["female", "male"], help="the subject's sex")
    p.add_argument("--age", required=True, type=float, help="the subject's age, years (6-18)")
    p.add_argument("--height-m", type=float, default=None, help="the subject's height, m")
    p.add_argument("--mass-kg", type=float, default=None, help="the subject's mass, kg")
    p.add_argument(
        "--out",
        default=None,
        metavar="FILE",
        help="write the tidy record here: .csv, or .parquet (needs pyarrow); an "
        "existing file is replaced only if pedspine wrote it",
    )
    p.add_argument("--tasks-dir", action="append", default=[], metavar="DIR", help=TASKS_DIR_HELP)
    p.set_defaults(func=_run)


def _validate(args: argparse.Namespace) -> int:
    """``pedspine validate``: SIGTERM and Ctrl-C stop it; finished models stay on disk."""
    import signal

    from .models.catalogue import SHIPPED, parse_cases
    from .studies.validate import validate

    def stop(signum, frame):
        raise KeyboardInterrupt(signal.Signals(signum).name)

    if args.models is not None and not args.models.strip():
        raise InvalidValueError(
            "--models",
            args.models,
            "a list of SEX:AGE, e.g. male:10,female:10 (leave out --models for all 26 models)",
        )
    cases = parse_cases(args.models) if args.models is not None else list(SHIPPED)
    previous = signal.signal(signal.SIGTERM, stop)
    try:  # KeyboardInterrupt (Ctrl-C, SIGTERM): one line in main, interrupted_line
        run = validate(cases, args.out, workers=args.workers, progress=not args.no_progress)
    finally:
        signal.signal(signal.SIGTERM, previous)
    from .studies.report import coverage_text

    print(f"computed {len(run.computed)} models: {', '.join(run.computed) or '-'}")
    print(f"reused {len(run.reused)} finished models: {', '.join(run.reused) or '-'}")
    print(f"tables and report cover {coverage_text(run)}")
    print(f"{run.failures} failed tasks; tables in {run.out_dir / 'tables'}; report {run.report}")
    warned = len(run.tables["warnings"])
    print(
        f"{warned} tasks with warnings (a reserve doing muscle work, a clamped posture): "
        f"{run.out_dir / 'tables' / 'warnings.csv'}"
    )
    print(f"total time {run.elapsed_s:.1f} s")
    return 0


def _add_validate(sub) -> None:
    p = sub.add_parser(
        "validate",
        help="run the reference paper's validation studies (MTMS, LDC, IDP, TMA) and report",
        description="Run every validation study of the reference paper (2.3) on the pediatric "
        "models: maximal trunk muscle strength (all models; exact and 10 N steps), lumbar disc "
        "compression (11-year-olds), intradiscal pressure and trunk muscle activity "
        "(18-year-olds). Writes per-model records (resumable), tidy CSV tables, PNG figures "
        "and a self-contained report.html into --out, and prints the total time.",
    )
    p.add_argument(
        "--models",
        default=None,
        help="a subset, e.g. male:10,female:10 (default: all 26); a study runs on "
        "the selected models of its ages",
    )
    p.add_argument("--out", default="validation", help="output folder (default: ./validation)")
    p.add_argument("--workers", type=int, default=None, help="processes (default: one per core)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=_validate)


def _add_motion(sub) -> None:
    from .motion.command import add_commands

    add_commands(sub)


#: One function per subcommand, each adding its parser to the subparsers.
SUBCOMMANDS = (
    _add_import_osim,
    _add_stand,
    _add_models,
    _add_build_models,
    _add_sweep,
    _add_view,
    _add_tasks,
    _add_run,
    _add_validate,
    _add_motion,
)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="pedspine", description=DESCRIPTION)
    parser.add_argument("--version", action="version", version=f"pedspine {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    for add in SUBCOMMANDS:
        add(sub)
    return parser


def error_line(exc: PedspineError) -> str:
    """The one line printed for an error: ``pedspine: error: ...``."""
    text = " ".join(str(exc).split())
    if isinstance(exc, OutputPathError) and exc.what in OUTPUT_OPTIONS:
        text = f"argument {OUTPUT_OPTIONS[exc.what]}: {text}"
    return f"pedspine: error: {text}"


def os_error_line(exc: OSError) -> str:
    """The one line printed for an operating-system error: the path(s), what the system said
    and what would be right."""
    paths = [repr(str(p)) for p in (exc.filename, exc.filename2) if p is not None]
    if paths and exc.strerror:
        text = f"{' -> '.join(paths)}: {exc.strerror.lower()}"
    else:
        text = " ".join(str(exc).split()) or type(exc).__name__
    hint = OS_ERROR_HINTS.get(exc.errno) if paths else None
    return f"pedspine: error: {text}" + (f": expected {hint}" if hint else "")


#: What an interrupted command leaves, by subcommand (the others: no claim). ``run`` writes its
#: record whole at the end or not at all, ``stand`` writes nothing; ``validate`` and ``sweep``
#: keep every finished chunk and resume from them.
INTERRUPTED_LEAVES = {
    "validate": lambda a: (
        f"finished models are kept in {Path(a.out) / 'records'} (run the same command to complete)"
    ),
    "sweep": lambda a: f"finished cases are kept in {a.out} (run the same command to resume)",
    "run": lambda a: f"nothing was written to {a.out}" if a.out else "nothing was written",
    "stand": lambda a: "nothing was written",
}
#: The exit status of a command stopped by Ctrl-C: 128 + SIGINT, as shells report it.
INTERRUPTED_STATUS = 130


def interrupted_line(args: argparse.Namespace | None) -> str:
    """The one line printed when Ctrl-C (KeyboardInterrupt; SIGTERM in ``validate``, ``sweep``
    and ``view``) stops a command: ``pedspine COMMAND: interrupted; what it leaves``."""
    command = getattr(args, "command", None)
    leaves = INTERRUPTED_LEAVES.get(command)
    line = f"pedspine {command}: interrupted" if command else "pedspine: interrupted"
    return f"{line}; {leaves(args)}" if leaves else line


def main(argv: list[str] | None = None) -> int:
    """Run a subcommand. The one place errors become one line on stderr and exit status 2:
    pedspine's own (:class:`PedspineError`, bad input) and the operating system's (``OSError``:
    a folder that cannot be written, a full disk...); Ctrl-C becomes one line too
    (:func:`interrupted_line`) and exit status 130. Anything else is a bug: a traceback."""
    args = None
    try:
        args = build_parser().parse_args(argv)
        return args.func(args)
    except PedspineError as exc:
        print(error_line(exc), file=sys.stderr)
        return 2
    except OSError as exc:
        print(os_error_line(exc), file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(interrupted_line(args), file=sys.stderr)
        return INTERRUPTED_STATUS


if __name__ == "__main__":
    sys.exit(main())
