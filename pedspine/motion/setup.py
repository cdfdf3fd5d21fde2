"""OpenSim tool set-up files: InverseDynamicsTool, InverseKinematicsTool and ScaleTool (.xml).

Paths in a set-up are relative to the set-up file's folder, as OpenSim resolves them (it changes
into that folder while it runs a tool). Empty fields are ``None``.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

from ..exceptions import MotionFileError


def _root(path: Path, tag: str) -> ET.Element:
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise MotionFileError(path, "XML", f"a well-formed {tag} set-up ({exc})") from None
    el = root if root.tag == tag else root.find(tag)
    if el is None:
        raise MotionFileError(path, "root", f"an <{tag}> element")
    return el


def _text(el: ET.Element, tag: str) -> str:
    found = el.find(tag)
    return (found.text or "").strip() if found is not None else ""


def _file(path: Path, el: ET.Element, tag: str) -> Path | None:
    text = _text(el, tag)
    return (path.parent / text) if text and text != "Unassigned" else None


def _time_range(path: Path, el: ET.Element) -> tuple[float, float]:
    text = _text(el, "time_range")
    if not text:
        return (-math.inf, math.inf)
    try:
        start, end = (float(v) for v in text.split())
    except ValueError:
        raise MotionFileError(path, f"time_range {text!r}", "two times in s") from None
    return start, end


@dataclass(frozen=True)
class InverseDynamicsSetup:
    """An InverseDynamicsTool set-up (paths resolved against its folder).

    Attributes:
        lowpass_cutoff_hz: the coordinates' low-pass cut-off; negative: no filtering.
    """

    name: str
    model_file: Path | None
    coordinates_file: Path | None
    external_loads_file: Path | None
    time_range_s: tuple[float, float]
    lowpass_cutoff_hz: float
    results_directory: Path
    output_gen_force_file: str
    forces_to_exclude: tuple[str, ...]
    path: Path


def read_id_setup(path: str | Path) -> InverseDynamicsSetup:
    """Read an InverseDynamicsTool set-up."""
    path = Path(path)
    el = _root(path, "InverseDynamicsTool")
    cutoff = _text(el, "lowpass_cutoff_frequency_for_coordinates") or "-1"
    return InverseDynamicsSetup(
        el.get("name", ""),
        _file(path, el, "model_file"),
        _file(path, el, "coordinates_file"),
        _file(path, el, "external_loads_file"),
        _time_range(path, el),
        float(cutoff),
        path.parent / (_text(el, "results_directory") or "."),
        _text(el, "output_gen_force_file") or "inverse_dynamics.sto",
        tuple(_text(el, "forces_to_exclude").split()),
        path,
    )


@dataclass(frozen=True)
class CoordinateTask:
    """An IKCoordinateTask: hold a coordinate at ``value`` (the setup's unit: degrees for
    rotations) with ``weight``; ``value_type`` ``default_value`` (the model's default),
    ``manual_value`` or ``from_file``."""

    name: str
    weight: float
    value_type: str
    value: float


@dataclass(frozen=True)
class InverseKinematicsSetup:
    """An InverseKinematicsTool set-up (paths resolved against its folder).

    Attributes:
        marker_weights: marker -> weight of the applied IKMarkerTasks.
        coordinate_tasks: the applied IKCoordinateTasks.
    """

    name: str
    model_file: Path | None
    marker_file: Path | None
    coordinate_file: Path | None
    time_range_s: tuple[float, float]
    marker_weights: dict[str, float]
    coordinate_tasks: tuple[CoordinateTask, ...]
    accuracy: float
    constraint_weight: float
    output_motion_file: str
    path: Path


def _applies(el: ET.Element) -> bool:
    return (_text(el, "apply") or "true").lower() == "true"


def _float(path: Path, el: ET.Element, tag: str, default: float) -> float:
    text = _text(el, tag)
    if not text:
        return default
    try:
        return float(text)
    except ValueError:
        raise MotionFileError(path, f"<{tag}> {text!r} of {el.get('name')!r}", "a number") from None


def read_ik_setup(path: str | Path) -> InverseKinematicsSetup:
    """Read an InverseKinematicsTool set-up (tasks with ``apply`` false left out)."""
    path = Path(path)
    el = _root(path, "InverseKinematicsTool")
    markers, coords = {}, []
    for t in el.iter("IKMarkerTask"):
        if _applies(t):
            markers[t.get("name", "")] = _float(path, t, "weight", 1.0)
    for t in el.iter("IKCoordinateTask"):
        if _applies(t):
            kind = _text(t, "value_type") or "default_value"
            coords.append(
                CoordinateTask(
                    t.get("name", ""),
                    _float(path, t, "weight", 1.0),
                    kind,
                    _float(path, t, "value", 0.0),
                )
            )
    return InverseKinematicsSetup(
        el.get("name", ""),
        _file(path, el, "model_file"),
        _file(path, el, "marker_file"),
        _file(path, el, "coordinate_file"),
        _time_range(path, el),
        markers,
        tuple(coords),
        _float(path, el, "accuracy", 1e-5),
        _float(path, el, "constraint_weight", math.inf),
        _text(el, "output_motion_file") or "ik.mot",
        path,
    )


@dataclass(frozen=True)
class Measurement:
    """A ModelScaler measurement: the mean ratio of experimental to model distances of its
    marker pairs scales the named bodies along the named axes (0, 1, 2 for X, Y, Z)."""

    name: str
    marker_pairs: tuple[tuple[str, str], ...]
    body_axes: tuple[tuple[str, tuple[int, ...]], ...]


@dataclass(frozen=True)
class ScaleSetup:
    """A ScaleTool set-up (paths resolved against its folder; ``None``: not given).

    Attributes:
        mass_kg: the subject's mass (the scaled model's total mass; <= 0: not imposed).
        scaling_order: ``"measurements"`` / ``"manualScale"`` in the order applied.
        manual_scales: body -> (sx, sy, sz) of the applied manual Scales.
        scale_time_range_s / placer_time_range_s: the ModelScaler's and MarkerPlacer's ranges.
        placer_marker_weights / placer_coordinate_tasks: the MarkerPlacer's IKTaskSet.
    """

    name: str
    mass_kg: float
    model_file: Path | None
    marker_set_file: Path | None
    scaler_apply: bool
    scaling_order: tuple[str, ...]
    measurements: tuple[Measurement, ...]
    manual_scales: dict[str, tuple[float, float, float]]
    scale_marker_file: Path | None
    scale_time_range_s: tuple[float, float]
    preserve_mass_distribution: bool
    scaled_model_file: Path | None
    scale_file: Path | None
    placer_apply: bool
    placer_marker_weights: dict[str, float]
    placer_coordinate_tasks: tuple[CoordinateTask, ...]
    placer_marker_file: Path | None
    placer_coordinate_file: Path | None
    placer_time_range_s: tuple[float, float]
    placer_motion_file: Path | None
    placed_model_file: Path | None
    path: Path


AXES = {"X": 0, "Y": 1, "Z": 2}


def _measurement(path: Path, el: ET.Element) -> Measurement:
    pairs = []
    for p in el.iter("MarkerPair"):
        names = _text(p, "markers").split()
        if len(names) != 2:
            raise MotionFileError(
                path, f"MarkerPair of measurement {el.get('name')!r}", "two marker names"
            )
        pairs.append((names[0], names[1]))
    bodies = []
    for b in el.iter("BodyScale"):
        axes = _text(b, "axes").split()
        if not axes or any(a not in AXES for a in axes):
            raise MotionFileError(
                path, f"<axes> of BodyScale {b.get('name')!r}", "axes among X Y Z"
            )
        bodies.append((b.get("name", ""), tuple(AXES[a] for a in axes)))
    return Measurement(el.get("name", ""), tuple(pairs), tuple(bodies))


def _manual_scales(path: Path, el: ET.Element | None) -> dict[str, tuple[float, float, float]]:
    out: dict[str, tuple[float, float, float]] = {}
    for s in el.iter("Scale") if el is not None else []:
        if not _applies(s):
            continue
        try:
            sx, sy, sz = (float(v) for v in _text(s, "scales").split())
        except ValueError:
            raise MotionFileError(
                path, f"<scales> of segment {_text(s, 'segment')!r}", "three numbers"
            ) from None
        out[_text(s, "segment")] = (sx, sy, sz)
    return out


def _task_set(path: Path, el: ET.Element | None):
    markers, coords = {}, []
    for t in el.iter("IKMarkerTask") if el is not None else []:
        if _applies(t):
            markers[t.get("name", "")] = _float(path, t, "weight", 1.0)
    for t in el.iter("IKCoordinateTask") if el is not None else []:
        if _applies(t):
            kind = _text(t, "value_type") or "default_value"
            weight, value = _float(path, t, "weight", 1.0), _float(path, t, "value", 0.0)
            coords.append(CoordinateTask(t.get("name", ""), weight, kind, value))
    return markers, tuple(coords)


def read_scale_setup(path: str | Path) -> ScaleSetup:
    """Read a ScaleTool set-up (GenericModelMaker, ModelScaler, MarkerPlacer); measurements,
    manual scales and tasks with ``apply`` false are left out."""
    path = Path(path)
    el = _root(path, "ScaleTool")
    maker = el.find("GenericModelMaker")
    scaler = el.find("ModelScaler")
    placer = el.find("MarkerPlacer")
    empty = ET.Element("none")
    maker = empty if maker is None else maker
    scaler = empty if scaler is None else scaler
    placer = empty if placer is None else placer
    order = tuple(_text(scaler, "scaling_order").split())
    for step in order:
        if step not in ("measurements", "manualScale"):
            raise MotionFileError(
                path, f"scaling_order {step!r}", "'measurements' and/or 'manualScale'"
            )
    measurements = tuple(_measurement(path, m) for m in scaler.iter("Measurement") if _applies(m))
    weights, tasks = _task_set(path, placer.find("IKTaskSet"))
    return ScaleSetup(
        name=el.get("name", ""),
        mass_kg=_float(path, el, "mass", -1.0),
        model_file=_file(path, maker, "model_file"),
        marker_set_file=_file(path, maker, "marker_set_file"),
        scaler_apply=scaler is not empty and _applies(scaler),
        scaling_order=order,
        measurements=measurements,
        manual_scales=_manual_scales(path, scaler.find("ScaleSet")),
        scale_marker_file=_file(path, scaler, "marker_file"),
        scale_time_range_s=_time_range(path, scaler),
        preserve_mass_distribution=(_text(scaler, "preserve_mass_distribution") or "false").lower()
        == "true",
        scaled_model_file=_file(path, scaler, "output_model_file"),
        scale_file=_file(path, scaler, "output_scale_file"),
        placer_apply=placer is not empty and _applies(placer),
        placer_marker_weights=weights,
        placer_coordinate_tasks=tasks,
        placer_marker_file=_file(path, placer, "marker_file"),
        placer_coordinate_file=_file(path, placer, "coordinate_file"),
        placer_time_range_s=_time_range(path, placer),
        placer_motion_file=_file(path, placer, "output_motion_file"),
        placed_model_file=_file(path, placer, "output_model_file"),
        path=path,
    )
