"""OpenSim's ScaleTool on a read ``.osim`` (:class:`~pedspine.osim.reader.OsimModel`), with its
semantics (opensim-core ``ScaleTool``, ``ModelScaler``, ``MarkerPlacer``):

1. the set-up's MarkerSet replaces the model's markers of the same name and adds the others;
2. **measurements**: per measurement, the mean over its marker pairs of (experimental distance,
   averaged over the frames of the time range, as ``MarkerData::findFrameRange``) / (model
   distance in the default pose); it sets the named axes of the named bodies; **manual scales**
   set a body's three factors; in the set-up's ``scaling_order``;
3. the bodies scaled (:func:`pedspine.osim.scale.scale_bodies`), the masses set so that the
   total is the set-up's mass: with ``preserve_mass_distribution`` each body's mass times one
   factor, without it first times the product of its three factors (as ``Model::scale``);
   inertia ``I * m_new / m_old * s**2`` (a body scaled differently on its axes: OpenSim's
   cylinder rule, :func:`pedspine.osim.scale.length2_inertia`); muscles' optimal fibre and
   tendon slack lengths times their path length ratio in the default pose;
4. **marker placement**: one IK frame of the static trial averaged over the placer's time
   range (rows within the range, as ``TimeSeriesTable::averageRow``), weighted by the placer's
   IKTaskSet (markers of the model and the file without a task: weight 1, OpenSim's default),
   then every marker not ``fixed`` moved to the averaged experimental position (averaged as
   ``MarkerData::averageFrames``, missing samples skipped) in its body's frame.

A measurement's BodyScale naming a body the model lacks is ignored, as OpenSim does (set-ups
often name patellae). pedspine's choices: a measurement's marker missing from the model or the
file, or with a gap in the frames averaged, is an error (OpenSim warns and skips the
measurement).
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..exceptions import MotionFileError, close_names
from ..model import Model
from ..osim.reader import OsimModel
from ..osim.scale import scale_bodies, scale_muscle_lengths
from .coordinates import pin_maps
from .inverse_kinematics import InverseKinematicsResult, inverse_kinematics
from .marker_set import place_marker_set, read_marker_set
from .setup import InverseKinematicsSetup, ScaleSetup
from .trc import MarkerTrajectories, read_trc

#: IK accuracy of the static pose fit (rad, m): tighter than OpenSim's assembler default
PLACER_TOLERANCE = 1e-9
#: three factors of a body this close (relative) are taken as one
UNIFORM_REL_TOL = 1e-12


def loaded_model(model: OsimModel) -> Model:
    """The read model converted and loaded in Pinocchio (in memory)."""
    from ..osim.convert import convert

    conv = convert(model, f"{model.name}.urdf")
    return Model.from_documents(conv.urdf, conv.sidecar, check_schema=False)


def frame_range(time_s: np.ndarray, start_s: float, end_s: float) -> slice:
    """OpenSim's ``MarkerData::findFrameRange``: from the last frame at or before the start
    (else the first) to the first frame from there at or after the end (else the last)."""
    at_or_before = np.flatnonzero(time_s <= start_s)
    i0 = int(at_or_before[-1]) if len(at_or_before) else 0
    after = np.flatnonzero(time_s[i0:] >= end_s)
    i1 = i0 + int(after[0]) if len(after) else len(time_s) - 1
    return slice(i0, i1 + 1)


def experimental_distance_m(
    trc: MarkerTrajectories, a: str, b: str, time_range_s, setup_path
) -> float:
    """Mean distance of two markers over the frames of the time range."""
    frames = frame_range(trc.time_s, *time_range_s)
    d = np.linalg.norm(
        trc.positions_m[frames, trc.index(a)] - trc.positions_m[frames, trc.index(b)], axis=1
    )
    if np.isnan(d).any():
        raise MotionFileError(
            trc.path or setup_path, f"marker pair {a!r}-{b!r}",
            f"both markers in every frame of {time_range_s[0]:g}-{time_range_s[1]:g} s",
        )  # fmt: skip
    return float(d.mean())


def measurement_factors(
    model: Model, setup: ScaleSetup, trc: MarkerTrajectories
) -> dict[str, float]:
    """Measurement -> scale factor (mean experimental / model distance of its pairs), the model
    in its default pose."""
    positions = model.marker_positions(model.pose())
    out = {}
    for m in setup.measurements:
        ratios = []
        for a, b in m.marker_pairs:
            for name in (a, b):
                if name not in positions:
                    raise MotionFileError(
                        setup.path, f"marker {name!r} of measurement {m.name!r}",
                        f"a marker of model {model.name!r} (or of the set-up's MarkerSet)",
                        close_names(name, list(positions)),
                    )  # fmt: skip
            exp = experimental_distance_m(trc, a, b, setup.scale_time_range_s, setup.path)
            ratios.append(exp / float(np.linalg.norm(positions[a] - positions[b])))
        if ratios:
            out[m.name] = float(np.mean(ratios))
    return out


def body_scale_factors(
    osim: OsimModel, setup: ScaleSetup, factors: dict[str, float]
) -> dict[str, np.ndarray]:
    """Body -> (sx, sy, sz): ones, then measurements and manual scales in the set-up's order."""
    scales = {name: np.ones(3) for name in ("ground", *osim.bodies)}
    for step in setup.scaling_order:
        if step == "measurements":
            for m in setup.measurements:
                for body, axes in m.body_axes:
                    # a BodyScale of a body the model lacks is ignored, as OpenSim's
                    # Measurement::applyScaleFactor (set-ups name e.g. patellae)
                    if m.name in factors and body in scales:
                        scales[body][list(axes)] = factors[m.name]
        else:
            for body, s in setup.manual_scales.items():
                _check_body(setup, osim, body, "segment of a manual Scale")
                scales[body] = np.array(s, dtype=float)
    return scales


def _check_body(setup: ScaleSetup, osim: OsimModel, body: str, what: str) -> None:
    if body not in osim.bodies and body != "ground":
        raise MotionFileError(
            setup.path, f"{what} {body!r}", f"a body of model {osim.name!r}",
            close_names(body, list(osim.bodies)),
        )  # fmt: skip


def body_factors(scales: dict[str, np.ndarray]) -> dict[str, float | np.ndarray]:
    """Body -> its one factor, or its three where they differ (OpenSim's non-uniform ScaleSet
    entry: pedspine.osim.scale scales such a body per axis, as OpenSim's Model.scale)."""
    out: dict[str, float | np.ndarray] = {}
    for body, s in scales.items():
        if body != "ground":
            uniform = np.allclose(s, s[0], rtol=UNIFORM_REL_TOL, atol=0.0)
            out[body] = float(s[0]) if uniform else np.array(s, dtype=float)
    return out


def scaled_masses_kg(osim: OsimModel, factors: dict, mass_kg: float, preserve: bool) -> dict:
    """Body masses after scaling, as ``Model::scale``: times s**3 (sx sy sz per axis) unless
    the distribution is preserved, then all times one factor so that the total is ``mass_kg``
    (if > 0)."""
    volume = {n: float(abs(np.prod(np.broadcast_to(factors[n], 3)))) for n in osim.bodies}
    masses = {n: b.mass_kg * (1.0 if preserve else volume[n]) for n, b in osim.bodies.items()}
    total = sum(masses.values())
    if mass_kg > 0 and total > 0:
        masses = {n: m * mass_kg / total for n, m in masses.items()}
    return masses


def scale_osim(osim: OsimModel, factors: dict, masses_kg: dict[str, float]):
    """Bodies, masses and muscle lengths scaled (muscle lengths by their path length ratio in
    the default pose, as OpenSim's ``postScale``). Returns (scaled OsimModel, its Model)."""
    from ..muscles.geometry import MuscleGeometry

    before = loaded_model(osim)
    positive = {n: m for n, m in masses_kg.items() if m > 0}
    scaled = scale_bodies(osim, factors, positive, inertia_rule="mass_length2")
    for name, m in masses_kg.items():
        scaled.bodies[name].mass_kg = m  # massless bodies stay massless
    after = loaded_model(scaled)
    if not osim.muscles:
        return scaled, after

    def lengths(model):
        return MuscleGeometry(model).at(model.pose(), with_moment_arms=False).lengths_m

    ratios = lengths(after) / lengths(before)
    names = [m.name for m in after.sidecar.muscles]
    scaled = scale_muscle_lengths(scaled, dict(zip(names, ratios, strict=True)))
    return scaled, loaded_model(scaled)


@dataclass(frozen=True)
class MarkerPlacement:
    """The static pose fit and the markers moved.

    Attributes:
        static_pose: the IK of the averaged static frame (one frame).
        moved_m: marker -> distance it moved (m).
    """

    static_pose: InverseKinematicsResult
    moved_m: dict[str, float]


def averaged_rows(trc: MarkerTrajectories, start_s: float, end_s: float) -> np.ndarray:
    """(n_markers, 3) mean of the rows with start <= t <= end (NaN where a marker is missing
    in one of them), as ``TimeSeriesTable::averageRow``."""
    rows = (trc.time_s >= start_s) & (trc.time_s <= end_s)
    if not rows.any():
        raise MotionFileError(
            trc.path or "<markers>", f"time_range {start_s:g}-{end_s:g} s", "at least one frame"
        )
    return trc.positions_m[rows].mean(axis=0)


def placer_range(setup: ScaleSetup, trc: MarkerTrajectories) -> tuple[float, float]:
    """The placer's time range narrowed to the data (as OpenSim); outside it: an error."""
    start, end = setup.placer_time_range_s
    if math.isinf(start) and math.isinf(end):
        raise MotionFileError(setup.path, "MarkerPlacer time_range", "two times in s")
    if start > trc.time_s[-1] or end < trc.time_s[0]:
        raise MotionFileError(
            setup.path, f"MarkerPlacer time_range {start:g}-{end:g} s",
            f"a range overlapping {trc.path}'s {trc.time_s[0]:g}-{trc.time_s[-1]:g} s",
        )  # fmt: skip
    return max(start, float(trc.time_s[0])), min(end, float(trc.time_s[-1]))


def placer_weights(model: Model, setup: ScaleSetup, trc: MarkerTrajectories) -> dict[str, float]:
    """Marker -> weight: the placer's tasks, 1 for the model's markers in the file without one
    (MarkersReference's default weight); markers the model lacks are an error."""
    model_markers = [m.name for m in model.sidecar.markers]
    weights = {m: 1.0 for m in model_markers if m in trc.names}
    for name, w in setup.placer_marker_weights.items():
        if name not in model_markers:
            raise MotionFileError(
                setup.path, f"IKMarkerTask {name!r}", f"a marker of model {model.name!r}",
                close_names(name, model_markers),
            )  # fmt: skip
        weights[name] = w
    return weights


def static_problem(model: Model, setup: ScaleSetup, trc: MarkerTrajectories):
    """(the averaged static frame as one-frame markers, the IK set-up of the placer's tasks,
    the narrowed time range)."""
    start, end = placer_range(setup, trc)
    frame = MarkerTrajectories(
        trc.names, np.array([start]), averaged_rows(trc, start, end)[None],
        trc.data_rate_hz, trc.units, trc.path,
    )  # fmt: skip
    ik_setup = InverseKinematicsSetup(
        setup.name, None, trc.path, setup.placer_coordinate_file, (start, start),
        placer_weights(model, setup, trc), setup.placer_coordinate_tasks,
        PLACER_TOLERANCE, math.inf, "static.mot", setup.path,
    )  # fmt: skip
    return frame, ik_setup, (start, end)


def static_pose(model: Model, setup: ScaleSetup, trc: MarkerTrajectories):
    """IK of the averaged static frame with the placer's tasks. Returns (result, time range)."""
    frame, ik_setup, time_range = static_problem(model, setup, trc)
    return inverse_kinematics(model, ik_setup, frame, gaps="skip"), time_range


def moved_locations(
    markers, model: Model, values: np.ndarray, target: dict[str, np.ndarray], fixed
) -> tuple[list[tuple[str, str, np.ndarray]], dict[str, float]]:
    """``markers`` ((name, body, location in the body, m) tuples) with each marker of
    ``target`` (ground positions, m) not in ``fixed`` moved there, the model at coordinate
    values ``values`` (model order, SI); and how far each moved (m)."""
    mult, offset, index = pin_maps(model)
    q = model.configuration()
    q[index] = mult * np.asarray(values) + offset
    placements = model.body_placements(q)
    moved, out = {}, []
    for name, body, loc in markers:
        x = target.get(name)
        if name in fixed or x is None or np.isnan(x).any():
            out.append((name, body, loc))
            continue
        t = placements[body]
        new = t[:3, :3].T @ (x - t[:3, 3])
        moved[name] = float(np.linalg.norm(new - loc))
        out.append((name, body, new))
    return out, moved


def moved_markers(
    osim: OsimModel, model: Model, values: np.ndarray, target: dict[str, np.ndarray], fixed
) -> tuple[OsimModel, dict[str, float]]:
    """A copy of ``osim`` with its markers moved as :func:`moved_locations` moves them."""
    out = copy.deepcopy(osim)
    out.markers, moved = moved_locations(out.markers, model, values, target, fixed)
    return out, moved


def averaged_frames(trc: MarkerTrajectories, start_s: float, end_s: float) -> np.ndarray:
    """(n_markers, 3) ``MarkerData::averageFrames``: the frames of ``frame_range``, each
    marker's missing samples skipped (NaN if it is missing in all)."""
    block = trc.positions_m[frame_range(trc.time_s, start_s, end_s)]
    with np.errstate(invalid="ignore"):
        return np.nanmean(block, axis=0) if len(block) else block.sum(axis=0)


def static_targets(model: Model, setup: ScaleSetup, trc: MarkerTrajectories):
    """(the static pose fit, marker -> averaged measured position) of the MarkerPlacer."""
    import warnings

    pose, (start, end) = static_pose(model, setup, trc)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN markers stay where they are
        target = averaged_frames(trc, start, end)
    return pose, dict(zip(trc.names, target, strict=True))


def place_markers(
    osim: OsimModel, model: Model, setup: ScaleSetup, trc: MarkerTrajectories, fixed: set[str]
) -> tuple[OsimModel, MarkerPlacement]:
    """The static pose fit, then the markers not ``fixed`` moved onto the measured ones."""
    pose, targets = static_targets(model, setup, trc)
    out, moved = moved_markers(osim, model, pose.values[0], targets, fixed)
    return out, MarkerPlacement(pose, moved)


def place_markers_on_model(
    model: Model, setup: ScaleSetup, fixed: set[str] = frozenset()
) -> tuple[Model, MarkerPlacement]:
    """The set-up's MarkerPlacer on a pedspine model (e.g. ``pedspine.load_model(sex, age,
    height_m=, mass_kg=)``, already at the subject's size: no ModelScaler step)."""
    from .marker_set import with_markers

    trc = _marker_file(setup, setup.placer_marker_file, "MarkerPlacer")
    pose, targets = static_targets(model, setup, trc)
    markers = [(m.name, m.link, m.location_m) for m in model.sidecar.markers]
    placed, moved = moved_locations(markers, model, pose.values[0], targets, fixed)
    return with_markers(model, placed), MarkerPlacement(pose, moved)


@dataclass(frozen=True)
class ScaleResult:
    """What the ScaleTool made.

    Attributes:
        osim: the scaled (and marker-placed) model, as read models are.
        model: the same, loaded.
        measurement_factors: measurement -> factor.
        scales: body (ground first) -> (sx, sy, sz) applied.
        placement: the static pose fit and the markers moved (None if the placer is off).
    """

    osim: OsimModel
    model: Model
    measurement_factors: dict[str, float]
    scales: dict[str, np.ndarray]
    placement: MarkerPlacement | None = None
    scaled_only: OsimModel | None = field(default=None, repr=False)


def _marker_file(setup: ScaleSetup, path: Path | None, what: str) -> MarkerTrajectories:
    if path is None or not path.is_file():
        raise MotionFileError(setup.path, f"{what} marker_file {str(path)!r}", "an existing .trc")
    return read_trc(path)


def scale_tool(setup: ScaleSetup, model: OsimModel) -> ScaleResult:
    """Run a ScaleTool set-up on a read model (the set-up's GenericModelMaker model unless
    another is given: e.g. a pediatric model written as ``.osim``)."""
    fixed: set[str] = set()
    if setup.marker_set_file is not None:
        specs = read_marker_set(setup.marker_set_file)
        model = place_marker_set(model, specs, setup.marker_set_file)
        fixed = {m.name for m in specs if m.fixed}
    generic = loaded_model(model)
    factors: dict[str, float] = {}
    scales = {name: np.ones(3) for name in ("ground", *model.bodies)}
    scaled, loaded = model, generic
    if setup.scaler_apply:
        if "measurements" in setup.scaling_order and setup.measurements:
            trc = _marker_file(setup, setup.scale_marker_file, "ModelScaler")
            factors = measurement_factors(generic, setup, trc)
        scales = body_scale_factors(model, setup, factors)
        per_body = body_factors(scales)
        masses = scaled_masses_kg(model, per_body, setup.mass_kg, setup.preserve_mass_distribution)
        scaled, loaded = scale_osim(model, per_body, masses)
    scaled_only = scaled
    placement = None
    if setup.placer_apply:
        trc = _marker_file(setup, setup.placer_marker_file, "MarkerPlacer")
        scaled, placement = place_markers(scaled, loaded, setup, trc, fixed)
        loaded = loaded_model(scaled)
    return ScaleResult(scaled, loaded, factors, scales, placement, scaled_only)
