"""``pedspine view``: the viewer from the command line.

``pedspine view --model adult_male --pose L3_L4_FE=-10 --solve --html out.html`` writes a
static page; without ``--html`` it opens the live meshcat viewer and waits (Ctrl-C). Models
are shipped names (``--model``) or pediatric models (``--sex``, ``--age``, through
:func:`pedspine.load_model`). ``--task`` runs a task of :mod:`pedspine.tasks` and shows its
solution. Arguments are checked (model, coordinates, ranges, the ``--html`` file: a folder, or
an existing file that is not a page pedspine wrote, is refused) before anything is drawn;
errors are pedspine errors, which the CLI prints as one line with exit status 2.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import signal
from pathlib import Path
from typing import TYPE_CHECKING

from ..exceptions import InvalidValueError
from ..outputs import check_output_file
from .errors import NotAvailableError

if TYPE_CHECKING:  # imported where used: pedspine --help does not import Pinocchio
    from ..model import Model


def add_arguments(p: argparse.ArgumentParser) -> None:
    which = p.add_argument_group("model (one of)")
    which.add_argument(
        "--model",
        help="a shipped model, e.g. adult_male, adult_female, "
        "cyclistFullBodyMuscle, gait2354_simbody",
    )
    which.add_argument("--sex", choices=["female", "male"], help="pediatric model: sex")
    which.add_argument("--age", type=float, help="pediatric model: age (years)")
    which.add_argument(
        "--spine",
        metavar="FILE",
        help="pediatric model: the child's own spine (a TOML file of [[curve]] and [sagittal] "
        "tables, or a 3-D reconstruction .csv; docs/spine_alignment.md)",
    )
    p.add_argument(
        "--pose",
        nargs="*",
        default=[],
        metavar="COORD=VALUE",
        help="coordinate values in degrees (m for translations), e.g. "
        "L3_L4_FE=-10 hip_flexion_r=30",
    )
    p.add_argument("--task", help="run a task (pedspine.tasks) and show its solution")
    p.add_argument(
        "--solve",
        action="store_true",
        help="solve relaxed standing on heel and toe point actuators and colour muscles by "
        "activation (with --task: the task's own solution is shown)",
    )
    p.add_argument(
        "--html", help="write a self-contained static page here instead of opening the live viewer"
    )
    p.add_argument(
        "--wrap-surfaces",
        action="store_true",
        help="draw the model's wrap surfaces (cylinders, spheres, ellipsoids, tori) too",
    )
    p.add_argument(
        "--view",
        default="oblique",
        choices=["oblique", "front", "back", "right", "left", "top"],
        help="camera: oblique (default, front right), front (AP), back (PA, as scoliosis "
        "radiographs are read), right or left (lateral), top",
    )
    p.add_argument(
        "--motion",
        metavar="FILE",
        help="play a coordinates file (.mot/.sto, e.g. OpenSim's IK output) on the model",
    )
    p.add_argument(
        "--frames",
        type=int,
        default=30,
        help="with --motion: at most this many of its rows, evenly spread (default 30)",
    )
    p.add_argument(
        "--no-browser",
        action="store_true",
        help="live viewer: print its URL without opening a browser",
    )


def optional(module: str, names: tuple[str, ...], feature: str):
    """Attributes ``names`` of a pedspine module that may not exist yet, or
    NotAvailableError naming the feature."""
    needs = f"it needs {module}." + ", ".join(names)
    try:
        mod = importlib.import_module(module)
    except ModuleNotFoundError as exc:
        if exc.name != module:  # the module exists but something it imports is missing
            raise
        raise NotAvailableError(feature, "are not available yet in this pedspine", needs) from None
    missing = [n for n in names if not hasattr(mod, n)]
    if missing:
        raise NotAvailableError(
            feature, f"are not available yet ({module} lacks {', '.join(missing)})", needs
        )
    return tuple(getattr(mod, n) for n in names)


def load(args: argparse.Namespace) -> Model:
    if args.model and (args.sex or args.age is not None or args.spine):
        raise InvalidValueError(
            "model", args.model, "either --model or --sex/--age (and --spine), not both"
        )
    from ..model import Model

    if args.model:
        return Model.shipped(args.model)
    if args.sex is None or args.age is None:
        raise InvalidValueError("model", None, "--model NAME, or --sex and --age")
    (load_model,) = optional("pedspine.models", ("load_model",), "pediatric models (--sex/--age)")
    return load_model(args.sex, args.age, spine=args.spine)


def parse_pose(items: list[str]) -> dict[str, float]:
    """``["coord=deg", ...]`` -> {coordinate: value}; bad items raise InvalidValueError."""
    out = {}
    for item in items:
        name, sep, value = item.partition("=")
        try:
            if not sep or not name:
                raise ValueError
            out[name] = float(value)
        except ValueError:
            raise InvalidValueError(
                "--pose item", item, "COORDINATE=NUMBER (degrees or m)"
            ) from None
    return out


def stand(model: Model, q, loads=()):
    """Standing at q (with external ``loads``): static optimisation on the heel and toe point
    actuators of :func:`pedspine.statics.standing.floor_supports`."""
    from ..statics.standing import floor_supports
    from ..statics.static_optimization import StaticOptimization

    floor = floor_supports(model)
    return StaticOptimization(model, point_actuators=floor).solve(q, list(loads))


def task_solution(model: Model, name: str):
    """(q, result) of a task run by :mod:`pedspine.tasks` (HOOK: waits for the task runner:
    ``load_task(name)`` and ``run_task(model, task) -> TaskRecord`` with ``.result`` and/or
    ``.q``)."""
    load_task, run_task = optional("pedspine.tasks", ("load_task", "run_task"), "tasks (--task)")
    record = run_task(model, load_task(name))
    result = getattr(record, "result", None)
    q = getattr(record, "q", None)
    if q is None and result is not None:
        q = result.q
    return q, result


def run(args: argparse.Namespace) -> int:
    from . import meshcat_view

    meshcat_view.meshcat_modules()  # the install hint before any work
    if args.html:
        check_output_file(Path(args.html), "page file", meshcat_view.is_pedspine_page, "view.html")
    if args.motion and (args.task or args.solve or args.pose):
        raise InvalidValueError(
            "--motion", args.motion, "a motion alone: not with --task, --solve or --pose"
        )
    model = load(args)
    if args.motion:
        return show_motion(args, model)
    q = model.pose(parse_pose(args.pose))
    result = None
    if args.task:
        q_task, result = task_solution(model, args.task)
        q = q if q_task is None else q_task
    elif args.solve:
        result = stand(model, q)
    if args.html:
        path = meshcat_view.write_html(
            Path(args.html), model, q, result, show_wrap_surfaces=args.wrap_surfaces, view=args.view
        )
        print(f"wrote {path}")
        return 0
    return serve_live(
        lambda: meshcat_view.show(
            model,
            q,
            result,
            open_browser=not args.no_browser,
            show_wrap_surfaces=args.wrap_surfaces,
            view=args.view,
        )
    )


def serve_live(draw) -> int:
    """Run ``draw()`` (it returns a live Visualizer) and keep the viewer until Ctrl-C, SIGTERM
    or SIGHUP; the meshcat server it started is stopped in every case."""
    from . import meshcat_view

    with stopped_by_signals():
        vis = None
        try:
            vis = draw()
            meshcat_view.wait_forever(vis)
        except KeyboardInterrupt:  # also while the server starts or the scene is drawn
            pass
        finally:
            if vis is not None:
                meshcat_view.stop_server(vis)
    return 0


def show_motion(args: argparse.Namespace, model: Model) -> int:
    """``--motion``: the file's rows as an animation, in a page (``--html``) or live."""
    from . import meshcat_view
    from .motion import motion_frames

    motion = motion_frames(model, args.motion, args.frames)
    frames = [(q,) for q in motion.configurations]
    print(
        f"motion {motion.path.name}: {len(frames)} frames of {motion.time_s[0]:g}-"
        f"{motion.time_s[-1]:g} s at {motion.fps:.3g} frames/s, "
        f"{len(motion.matched)} of {model.name}'s {model.n_coordinates} coordinates from the file"
    )
    options = {
        "frames": frames,
        "fps": motion.fps,
        "show_wrap_surfaces": args.wrap_surfaces,
        "view": args.view,
    }
    if args.html:
        print(f"wrote {meshcat_view.write_html(Path(args.html), model, **options)}")
        return 0
    return serve_live(
        lambda: meshcat_view.animate(model, open_browser=not args.no_browser, **options)
    )


@contextlib.contextmanager
def stopped_by_signals():
    """SIGTERM (and SIGHUP: the terminal closed) stop the live viewer as Ctrl-C does, so that
    the meshcat server it started is stopped too (by default they would end pedspine at once
    and leave the server running)."""

    def stop(signum, frame):
        raise KeyboardInterrupt(signal.Signals(signum).name)

    names = [n for n in ("SIGTERM", "SIGHUP") if hasattr(signal, n)]
    previous = {n: signal.signal(getattr(signal, n), stop) for n in names}
    try:
        yield
    finally:
        for n, handler in previous.items():
            signal.signal(getattr(signal, n), handler)
