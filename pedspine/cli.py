"""The ``pedspine`` command line (also ``python -m pedspine``)."""

from __future__ import annotations

import argparse
import sys

from . import __version__
from .exceptions import OutputPathError, PedspineError

DESCRIPTION = (
    "pedspine: musculoskeletal models of children and adolescents with an articulated "
    "thoracolumbar spine (Pinocchio + ProxQP)."
)
#: The command-line option behind each kind of output OutputPathError reports.
OUTPUT_OPTIONS = {"output folder": "--out", "output name": "--name", "output file": "--out/--name"}


def _import_osim(args: argparse.Namespace) -> int:
    from .osim import import_osim

    result = import_osim(args.model, args.out, name=args.name, approximation=args.approximation)
    print(result.text, end="")
    print(f"wrote {result.urdf_path}, {result.sidecar_path} and the report beside them")
    return 0


def _tasks(args: argparse.Namespace) -> int:
    from .tasks import load_task, task_names

    tasks = [load_task(n) for n in task_names()]
    tasks = [t for t in tasks if args.study is None or t.study == args.study]
    width = max((len(t.name) for t in tasks), default=4)
    for t in tasks:
        print(f"{t.name:<{width}}  {t.study:<8}  {t.title}")
    print(f"{len(tasks)} tasks in {tasks[0].path.parent if tasks else 'tables/tasks'}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="pedspine", description=DESCRIPTION)
    parser.add_argument("--version", action="version", version=f"pedspine {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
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
    p = sub.add_parser(
        "tasks",
        help="list the simulation tasks (tables/tasks/*.toml)",
        description="List the task library: name, study and title of every tables/tasks/*.toml "
        "(add a task by adding a file; schema in tables/tasks/schema.json).",
    )
    p.add_argument(
        "--study", default=None, choices=["baseline", "MTMS", "LDC", "IDP"], help="only this study"
    )
    p.set_defaults(func=_tasks)
    return parser


def error_line(exc: PedspineError) -> str:
    """The one line printed for an error: ``pedspine: error: ...``."""
    text = " ".join(str(exc).split())
    if isinstance(exc, OutputPathError) and exc.what in OUTPUT_OPTIONS:
        text = f"argument {OUTPUT_OPTIONS[exc.what]}: {text}"
    return f"pedspine: error: {text}"


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except PedspineError as exc:
        print(error_line(exc), file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
