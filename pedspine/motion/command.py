"""``pedspine scale|ik|id SETUP.xml``: a user's OpenSim set-up run unchanged (paths relative to
the set-up file, as OpenSim), OpenSim's output files written (scaled model ``.osim``, scale set
``.xml``, static pose ``.mot``, ``_ik.mot``, ``inverse_dynamics.sto``) plus a tidy CSV beside
them (trial, time_s, quantity, name, value, unit), with ``--parquet`` also as Parquet.

Everything is computed and checked before anything is written; each file is written whole or
not at all (:func:`pedspine.outputs.write_file_atomically`). ``--out FOLDER`` writes the files
there instead of where the set-up names them. The model is the set-up's ``model_file`` (an
``.osim``, converted as ``pedspine import-osim`` does) unless ``--model FILE.osim`` is given.
"""

from __future__ import annotations

import argparse
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from ..exceptions import MotionFileError
from ..outputs import check_writable_folder
from .written import require_parquet, write_tables, write_text


def read_model_file(setup_path: Path, model_file: Path | None, override: str | None):
    """The read ``.osim`` of a set-up (or of ``--model``)."""
    from ..osim import read_osim

    path = Path(override) if override else model_file
    if path is None or not path.is_file():
        what = "--model" if override else "model_file"
        raise MotionFileError(setup_path, f"{what} {str(path)!r}", "an existing .osim file")
    return read_osim(path)


def output_path(path: Path, out: str | None) -> Path:
    """Where an output named by the set-up goes (``--out`` moves it, keeping its name)."""
    target = Path(out) / path.name if out else path
    check_writable_folder(target.parent, "output folder", target.parent, "a folder you may write")
    return target


def scale_set_text(scales) -> str:
    """A ScaleSet ``.xml`` as OpenSim's ScaleTool writes ``output_scale_file``."""
    root = ET.Element("OpenSimDocument", Version="40000")
    objects = ET.SubElement(ET.SubElement(root, "ScaleSet", name="ScaleSet"), "objects")
    for body, s in scales.items():
        el = ET.SubElement(objects, "Scale")
        ET.SubElement(el, "scales").text = " " + " ".join(f"{float(v):.12g}" for v in s)
        ET.SubElement(el, "segment").text = body
        ET.SubElement(el, "apply").text = "true"
    ET.indent(root, "\t")
    return '<?xml version="1.0" encoding="UTF-8" ?>\n' + ET.tostring(root, "unicode") + "\n"


def run_scale(args: argparse.Namespace) -> int:
    """``pedspine scale``."""
    from ..osim.writer import write_osim
    from .scale_tool import scale_tool
    from .setup import read_scale_setup

    setup = read_scale_setup(args.setup)
    if args.parquet:
        require_parquet()
    result = scale_tool(setup, read_model_file(setup.path, setup.model_file, args.model))
    outputs: dict[Path, str] = {}
    if setup.scale_file is not None:
        outputs[output_path(setup.scale_file, args.out)] = scale_set_text(result.scales)
    if setup.scaler_apply and setup.scaled_model_file is not None:
        outputs[output_path(setup.scaled_model_file, args.out)] = write_osim(result.scaled_only)
    placed = setup.placed_model_file
    if setup.placer_apply and placed is not None:
        outputs[output_path(placed, args.out)] = write_osim(result.osim)
    if result.placement is not None and setup.placer_motion_file is not None:
        from .storage import storage_text

        pose = result.placement.static_pose
        outputs[output_path(setup.placer_motion_file, args.out)] = storage_text(
            pose.storage(result.model)
        )
    csv_path = output_path(setup.path.with_name(f"{setup.name or 'scale'}_scale.csv"), args.out)
    rows = [
        [setup.name, "", "scale_factor", b, repr(float(s[0])), "1"]
        for b, s in result.scales.items()
    ]
    if result.placement is not None:
        rows += [
            [setup.name, "", "marker_moved", m, repr(d), "m"]
            for m, d in result.placement.moved_m.items()
        ]
    for path, text in outputs.items():
        write_text(path, text)
    tables = write_tables(csv_path, rows, args.parquet)
    print(f"pedspine scale: {setup.name}: total mass {result.model.total_mass_kg():.3f} kg")
    for name, f in result.measurement_factors.items():
        print(f"  measurement {name:16s} {f:.6f}")
    if result.placement is not None:
        rms = float(result.placement.static_pose.marker_rms_m[0])
        moved = len(result.placement.moved_m)
        print(f"  static pose marker RMS {rms * 1e3:.1f} mm; markers moved: {moved}")
    print("wrote " + ", ".join(str(p) for p in [*outputs, *tables]))
    return 0


def run_ik(args: argparse.Namespace) -> int:
    """``pedspine ik``."""
    from .inverse_kinematics import run_ik_setup
    from .scale_tool import loaded_model
    from .setup import read_ik_setup

    setup = read_ik_setup(args.setup)
    if args.parquet:
        require_parquet()
    model = loaded_model(read_model_file(setup.path, setup.model_file, args.model))
    mot = output_path(setup.path.parent / setup.output_motion_file, args.out)
    csv_path = mot.with_suffix(".csv")
    result = run_ik_setup(setup.path, model, spine_rhythm=args.spine_rhythm)
    result.write_mot(model, mot)
    tables = write_tables(csv_path, result.rows(setup.name), args.parquet)
    print(
        f"pedspine ik: {setup.name}: {len(result.time_s)} frames, marker RMS mean "
        f"{result.marker_rms_m.mean() * 1e3:.2f} mm, max {result.marker_max_m.max() * 1e3:.2f} mm"
    )
    print("wrote " + ", ".join(str(p) for p in [mot, *tables]))
    return 0


def run_id(args: argparse.Namespace) -> int:
    """``pedspine id``."""
    from .inverse_dynamics import run_id_setup
    from .scale_tool import loaded_model
    from .setup import read_id_setup

    setup = read_id_setup(args.setup)
    if args.parquet:
        require_parquet()
    model = loaded_model(read_model_file(setup.path, setup.model_file, args.model))
    sto = output_path(setup.results_directory / setup.output_gen_force_file, args.out)
    csv_path = sto.with_suffix(".csv")
    result = run_id_setup(setup.path, model)
    result.write_sto(sto)
    tables = write_tables(csv_path, result.rows(setup.name), args.parquet)
    res = abs(result.residuals).max(axis=0) if len(result.residual_coordinates) else []
    print(
        f"pedspine id: {setup.name}: {len(result.time_s)} frames; largest pelvis residuals "
        + ", ".join(f"{c} {v:.1f}" for c, v in zip(result.residual_coordinates, res, strict=True))
    )
    print("wrote " + ", ".join(str(p) for p in [sto, *tables]))
    return 0


def run_trial_command(args: argparse.Namespace) -> int:
    """``pedspine trial``."""
    from .trial import read_trial, run_trial, write_trial

    spec = read_trial(args.trial)
    if spec.parquet:
        require_parquet()
    if args.out:
        import dataclasses

        spec = dataclasses.replace(spec, folder=Path(args.out))
    check_writable_folder(spec.folder, "output folder", spec.folder, "a folder you may write")
    result = run_trial(spec)
    written = write_trial(result)
    so = result.so
    print(
        f"pedspine trial: {spec.name}: model {result.model.name!r}, {len(result.ik.time_s)} "
        f"frames; marker RMS mean {result.ik.marker_rms_m.mean() * 1e3:.1f} mm; "
        f"static optimisation warnings in {len(so.warnings)} of {len(so.results)} frames"
    )
    if so.levels:
        peak = so.spinal("compression_N").max(axis=0)
        worst = int(np.argmax(peak))
        print(f"  largest compression {peak[worst]:.0f} N at {so.levels[worst]}")
    print("  seconds: " + ", ".join(f"{k} {v:.2f}" for k, v in result.seconds.items()))
    print(f"wrote {len(written)} files in {spec.folder}")
    return 0


COMMANDS = {
    "scale": (run_scale, "ScaleTool", "the scaled model (.osim), the scale set and static pose"),
    "ik": (run_ik, "InverseKinematicsTool", "the _ik.mot"),
    "id": (run_id, "InverseDynamicsTool", "inverse_dynamics.sto"),
}


#: pedspine.motion.spine_rhythm.REGIONS, written out: that module's imports would slow every
#: command's start (tests/test_spine_rhythm.py checks they are the same)
RHYTHM_REGIONS = ("whole", "lumbar+thoracic")


def add_commands(sub) -> None:
    """Register ``scale``, ``ik`` and ``id``."""
    for name, (func, tool, writes) in COMMANDS.items():
        p = sub.add_parser(
            name,
            help=f"run an OpenSim {tool} set-up (.xml) unchanged",
            description=f"Run an OpenSim {tool} set-up file as OpenSim would (paths relative "
            f"to it) and write {writes} where it says, plus a tidy CSV. Nothing is written "
            "unless the whole run succeeds.",
        )
        p.add_argument("setup", help=f"the {tool} set-up .xml")
        p.add_argument("--model", default=None, help="an .osim to use instead of the set-up's")
        p.add_argument("--out", default=None, help="write the outputs in this folder instead")
        p.add_argument(
            "--parquet",
            action="store_true",
            help="also write the tidy table as .parquet beside the CSV (needs pandas, pyarrow)",
        )
        if name == "ik":
            p.add_argument(
                "--spine-rhythm",
                choices=RHYTHM_REGIONS,
                default=None,
                help="the thoracolumbar levels follow the spine rhythm's drivers "
                "(docs/motion.md; default: every coordinate free, as OpenSim)",
            )
        p.set_defaults(func=func)
    p = sub.add_parser(
        "trial",
        help="a whole trial from a trial.toml: scale, IK, ID, static optimisation, spinal loads",
        description="Run every step of a trial described by a TOML file (docs/motion.md): "
        "optional ScaleTool, inverse kinematics, inverse dynamics with the ground reactions, "
        "static optimisation of every frame and the intervertebral loads; write OpenSim's files, "
        "a tidy CSV and an HTML page of plots. Nothing is written unless every step succeeds.",
    )
    p.add_argument("trial", help="the trial .toml")
    p.add_argument("--out", default=None, help="output folder (default: the file's [output])")
    p.set_defaults(func=run_trial_command)
