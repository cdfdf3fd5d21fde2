"""``pedspine trial trial.toml``: a whole trial, from markers to spinal loads.

The TOML file (paths relative to it)::

    name = "walk1"                     # the trial's name (default: the file's stem)
    [model]                            # one of:
    osim = "subject01_simbody.osim"    #   an OpenSim model (converted as import-osim does)
    # shipped = "adult_male"           #   a shipped model
    # sex = "male"                     #   a pediatric model at the subject's size:
    # age_years = 10                   #   pedspine.load_model(sex, age_years,
    # height_m = 1.40                  #   height_m=, mass_kg=)
    # mass_kg = 32.0
    [files]
    markers = "walk1.trc"              # the trial's markers
    marker_set = "markers.xml"         # optional: a MarkerSet placed on the model first
    external_loads = "walk1_grf.xml"   # optional: ExternalLoads (ground reactions)
    scale_setup = "Setup_Scale.xml"    # optional: ScaleTool (an .osim model: scaled + markers
                                       #   placed; another model: markers placed only)
    ik_setup = "Setup_IK.xml"          # optional: marker weights and coordinate tasks
    [ik]
    time_range_s = [0.4, 1.6]          # optional (default: the set-up's, else all)
    marker_weights = { "R.ASIS" = 10 } # without ik_setup: these, 1 for every other marker
    spine_rhythm = "whole"             # optional: the thoracolumbar levels follow the spine
                                       #   rhythm ("whole" or "lumbar+thoracic"; default none)
    [filter]
    lowpass_cutoff_hz = 6.0            # the coordinates' low-pass for ID and SO (<0: none)
    [output]
    folder = "results"                 # default: "<name>_results" beside the file
    parquet = true                     # also NAME.parquet (needs pandas and pyarrow)

Steps: (scale), IK, ID (with the external loads), static optimisation of every frame with
the intervertebral loads where the model has a spine. ID and SO share one filtering of the IK
coordinates (OpenSim's: padded, resampled where the times are uneven, low-passed); their
frames are those within the IK's time range and, with external loads, within their data.
Written into the output folder, each file whole once every step has succeeded:
``NAME_ik.mot``, ``inverse_dynamics.sto``, ``NAME_StaticOptimization_activation.sto`` /
``_force.sto``, ``NAME.csv`` (tidy: trial, time_s, quantity, name, value, unit; also
``NAME.parquet`` with ``parquet = true``), the scaled
model ``NAME_scaled.osim`` when scaled, and ``NAME.html`` (marker errors, joint angles, ground
reactions, spinal compression per level).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path

import tomllib

from ..exceptions import MotionFileError, close_names
from ..model import Model

SECTIONS = {
    "name": None,
    "model": ("osim", "shipped", "sex", "age_years", "height_m", "mass_kg"),
    "files": ("markers", "marker_set", "external_loads", "scale_setup", "ik_setup"),
    "ik": ("time_range_s", "marker_weights", "spine_rhythm"),
    "filter": ("lowpass_cutoff_hz",),
    "output": ("folder", "parquet"),
}


@dataclass(frozen=True)
class TrialSpec:
    """A trial file, checked (paths resolved against its folder)."""

    name: str
    model: dict
    markers: Path
    marker_set: Path | None
    external_loads: Path | None
    scale_setup: Path | None
    ik_setup: Path | None
    time_range_s: tuple[float, float] | None
    marker_weights: dict[str, float]
    lowpass_cutoff_hz: float
    folder: Path
    path: Path
    parquet: bool = False
    spine_rhythm: str | None = None


def _check_keys(path: Path, doc: dict) -> None:
    for key, value in doc.items():
        if key not in SECTIONS:
            raise MotionFileError(
                path, f"key {key!r}", "a trial key", close_names(key, list(SECTIONS))
            )
        allowed = SECTIONS[key]
        if allowed is None:
            continue
        if not isinstance(value, dict):
            raise MotionFileError(path, f"[{key}]", "a table")
        for sub in value:
            if sub not in allowed:
                raise MotionFileError(
                    path,
                    f"[{key}] {sub!r}",
                    f"one of {', '.join(allowed)}",
                    close_names(sub, list(allowed)),
                )


def _existing(path: Path, section: dict, key: str, required: bool = False) -> Path | None:
    text = section.get(key)
    if text is None:
        if required:
            raise MotionFileError(path, f"[files] {key}", "a file name")
        return None
    found = path.parent / str(text)
    if not found.is_file():
        raise MotionFileError(
            path, f"[files] {key} = {str(text)!r}", "an existing file (relative to the trial file)"
        )
    return found


def _model_section(path: Path, model: dict) -> dict:
    kinds = [k for k in ("osim", "shipped", "sex") if k in model]
    if len(kinds) != 1:
        raise MotionFileError(
            path, "[model]", "exactly one of osim, shipped or sex (with age_years)"
        )
    if "osim" in model:
        found = path.parent / str(model["osim"])
        if not found.is_file():
            raise MotionFileError(
                path, f"[model] osim = {model['osim']!r}", "an existing .osim file"
            )
        return {"osim": found}
    if "sex" in model and "age_years" not in model:
        raise MotionFileError(path, "[model] age_years", "the subject's age (6-18) with sex")
    return dict(model)


def read_trial(path: str | Path) -> TrialSpec:
    """Read and check a trial file (MotionFileError naming the file and the key at fault)."""
    path = Path(path)
    try:
        doc = tomllib.loads(path.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise MotionFileError(path, "TOML", f"a valid TOML trial file ({exc})") from None
    _check_keys(path, doc)
    files, ik, filt = doc.get("files", {}), doc.get("ik", {}), doc.get("filter", {})
    time_range = ik.get("time_range_s")
    if time_range is not None:
        if not (
            isinstance(time_range, list) and len(time_range) == 2 and time_range[0] <= time_range[1]
        ):
            raise MotionFileError(path, f"[ik] time_range_s = {time_range!r}", "[start, end] in s")
        time_range = (float(time_range[0]), float(time_range[1]))
    rhythm = ik.get("spine_rhythm")
    if rhythm is not None:
        from .spine_rhythm import REGIONS

        if rhythm not in REGIONS:
            raise MotionFileError(path, f"[ik] spine_rhythm = {rhythm!r}", f"one of {REGIONS}")
    name = str(doc.get("name", path.stem))
    folder = path.parent / str(doc.get("output", {}).get("folder", f"{name}_results"))
    return TrialSpec(
        name=name,
        model=_model_section(path, doc.get("model", {})),
        markers=_existing(path, files, "markers", required=True),
        marker_set=_existing(path, files, "marker_set"),
        external_loads=_existing(path, files, "external_loads"),
        scale_setup=_existing(path, files, "scale_setup"),
        ik_setup=_existing(path, files, "ik_setup"),
        time_range_s=time_range,
        marker_weights={str(k): float(v) for k, v in ik.get("marker_weights", {}).items()},
        lowpass_cutoff_hz=float(filt.get("lowpass_cutoff_hz", -1.0)),
        folder=folder,
        path=path,
        parquet=bool(doc.get("output", {}).get("parquet", False)),
        spine_rhythm=rhythm,
    )


@dataclass(frozen=True)
class TrialResult:
    """Every step's result of a trial."""

    spec: TrialSpec
    model: Model
    scale: object | None  # ScaleResult or MarkerPlacement
    ik: object  # InverseKinematicsResult
    id: object  # InverseDynamicsResult
    so: object  # TrialStaticOptimization
    frames: object  # MotionFrames: filtered coordinates and the sampled external forces
    seconds: dict[str, float]


def start_model(spec: TrialSpec):
    """(the start Model, its read .osim or None)."""
    from ..osim import read_osim
    from .scale_tool import loaded_model

    m = spec.model
    if "osim" in m:
        osim = read_osim(m["osim"])
        return loaded_model(osim), osim
    if "shipped" in m:
        return Model.shipped(str(m["shipped"])), None
    from ..models.load import load_model

    return (
        load_model(
            str(m["sex"]),
            float(m["age_years"]),
            height_m=m.get("height_m"),
            mass_kg=m.get("mass_kg"),
        ),
        None,
    )


def scaled_model(spec: TrialSpec, model: Model, osim):
    """(the model after the marker set and the ScaleTool, the scale step's result)."""
    from .marker_set import place_marker_set, place_marker_set_on_model, read_marker_set
    from .scale_tool import loaded_model, place_markers_on_model, scale_tool
    from .setup import read_scale_setup

    fixed: set[str] = set()
    if spec.marker_set is not None:
        specs = read_marker_set(spec.marker_set)
        fixed = {s.name for s in specs if s.fixed}
        if osim is not None:
            osim = place_marker_set(osim, specs, spec.marker_set)
            model = loaded_model(osim)
        else:
            model = place_marker_set_on_model(model, specs, spec.marker_set)
    if spec.scale_setup is None:
        return model, None
    setup = read_scale_setup(spec.scale_setup)
    if osim is not None:
        result = scale_tool(setup, osim)
        return result.model, result
    model, placement = place_markers_on_model(model, setup, fixed)
    return model, placement


def ik_setup_of(spec: TrialSpec, model: Model, markers):
    """The IK set-up: the trial's ``ik_setup`` (its marker file and time range replaced by the
    trial's), else every marker of both the model and the file, weight 1 unless given."""
    from .setup import InverseKinematicsSetup, read_ik_setup

    if spec.ik_setup is not None:
        setup = read_ik_setup(spec.ik_setup)
        changes = {"marker_file": spec.markers}
        if spec.time_range_s is not None:
            changes["time_range_s"] = spec.time_range_s
        return dataclasses.replace(setup, **changes)
    names = [m.name for m in model.sidecar.markers if m.name in markers.names]
    for name in spec.marker_weights:
        if name not in names:
            raise MotionFileError(
                spec.path, f"[ik] marker_weights {name!r}",
                "a marker of both the model and the .trc",
                close_names(name, names),
            )  # fmt: skip
    if not names:
        raise MotionFileError(spec.markers, "markers", f"markers of model {model.name!r}")
    weights = {n: spec.marker_weights.get(n, 1.0) for n in names}
    time_range = spec.time_range_s or (-math.inf, math.inf)
    return InverseKinematicsSetup(
        spec.name,
        None,
        spec.markers,
        None,
        time_range,
        weights,
        (),
        1e-5,
        math.inf,
        f"{spec.name}_ik.mot",
        spec.path,
    )


def run_trial(spec: TrialSpec) -> TrialResult:
    """Every step of a trial (nothing written)."""
    import time

    from ..statics.static_optimization import StaticOptimization
    from .external_loads import read_external_loads
    from .inverse_dynamics import forces_of_frames, motion_frames
    from .inverse_kinematics import inverse_kinematics
    from .static_optimization import optimize_frames
    from .trc import read_trc

    seconds = {}
    t0 = time.perf_counter()
    markers = read_trc(spec.markers)
    loads = read_external_loads(spec.external_loads) if spec.external_loads else None
    model, osim = start_model(spec)
    model, scale = scaled_model(spec, model, osim)
    t1 = time.perf_counter()
    seconds["scale"] = t1 - t0
    ik = inverse_kinematics(
        model, ik_setup_of(spec, model, markers), markers, spine_rhythm=spec.spine_rhythm
    )
    t2 = time.perf_counter()
    seconds["ik"] = t2 - t1
    # one filtering for ID and SO; frames outside the force plates' data left out
    frames = motion_frames(
        model, ik.storage(model), external_loads=loads,
        lowpass_cutoff_hz=spec.lowpass_cutoff_hz,
        time_range_s=(float(ik.time_s[0]), float(ik.time_s[-1])), within_load_data=True,
    )  # fmt: skip
    id_ = forces_of_frames(model, frames)
    t3 = time.perf_counter()
    seconds["id"] = t3 - t2
    so = optimize_frames(model, frames, StaticOptimization(model))
    seconds["so"] = time.perf_counter() - t3
    return TrialResult(spec, model, scale, ik, id_, so, frames, seconds)


def tidy_rows(result: TrialResult):
    """Every step's values as tidy rows (trial, time_s, quantity, name, value, unit)."""
    name = result.spec.name
    yield from result.ik.rows(name)
    yield from result.id.rows(name)
    yield from result.so.rows(name)


def write_trial(result: TrialResult) -> list[Path]:
    """Write a trial's files into its output folder (each whole; see the module)."""
    from ..osim.writer import write_osim
    from .trial_page import trial_page
    from .written import write_tables, write_text

    spec, folder = result.spec, result.spec.folder
    page = trial_page(result)  # made before anything is written
    written = [
        result.ik.write_mot(result.model, folder / f"{spec.name}_ik.mot"),
        result.id.write_sto(folder / "inverse_dynamics.sto"),
        *result.so.write_sto(folder, spec.name),
    ]
    scale = result.scale
    if scale is not None and hasattr(scale, "osim"):
        written.append(write_text(folder / f"{spec.name}_scaled.osim", write_osim(scale.osim)))
    written += write_tables(folder / f"{spec.name}.csv", tidy_rows(result), spec.parquet)
    written.append(write_text(folder / f"{spec.name}.html", page))
    return written
