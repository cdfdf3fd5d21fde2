"""Inverse kinematics of marker trajectories, as OpenSim's InverseKinematicsTool poses it:
per frame, the weighted least squares of marker errors plus coordinate tasks,

    min_q  sum_i w_i |p_i(q) - x_i|^2 + sum_j w_j (q_j - r_j)^2,

with the markers that have an applied IKMarkerTask (and are in the model and the file), the
coordinate tasks of the set-up (default, manual or from-file values), the frames from the one
nearest the start time to the one nearest the end time (OpenSim's
``getNearestRowIndexForTime``). Joint limits: as OpenSim's assembler, a coordinate's range
bounds it when the coordinate is *clamped*; ``limits="all"`` bounds every coordinate.

Warm starts: as OpenSim's, every frame starts from its predecessor's solution (moved on at
its velocity, or as it is after a jump; the first frame from the model's default pose); the
frames are solved in chains of consecutive frames side by side, the work vectorised over the
chains (:mod:`pedspine.motion.frame_solver`, which also checks each chain's first frame
against a warm start from its predecessor). The tests compare every frame with OpenSim's.

Solved on Pinocchio by a bounded Levenberg-Marquardt on the free coordinates (those at a bound
that the gradient pushes outward held there): Gauss-Newton steps while a frame is far from its
minimum, then, once a step is shorter than
:data:`~pedspine.motion.frame_solver.NEWTON_RADIUS`, Newton steps (the
Gauss-Newton Hessian plus the marker residuals' curvature,
:mod:`pedspine.motion.marker_kinematics`), which converge quadratically where Gauss-Newton's
converge linearly (the residuals are centimetres, and along the poorly seen coordinates, the
lumbar rotation of Gait2354, each step removed only about 88 % of the error); a Newton step
that raises the cost ends Newton's method for that frame. A frame stops at a step below
``tolerance`` (rad or m; the set-up's ``accuracy`` unless given), taken without evaluating the
markers at its end (the frame's result is read once, with the others, after the solve).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..exceptions import InvalidValueError, MotionFileError, UnknownNameError, close_names
from ..model import Model
from .coordinates import motion_storage
from .frame_solver import FrameData, residuals, solve_trial
from .marker_kinematics import MarkerKinematics, MarkerProblem, batch_kinematics
from .setup import InverseKinematicsSetup, read_ik_setup
from .storage import Storage, read_storage, write_storage
from .trc import MarkerTrajectories, read_trc
from .written import write_rows

LIMITS = ("clamped", "all")
GAPS = ("error", "skip")


@dataclass(frozen=True)
class InverseKinematicsResult:
    """Coordinates of a trial, frame by frame, and how well the markers are met.

    Attributes:
        time_s: (n_frames,) times.
        coordinates: the model's independent coordinates.
        values: (n_frames, n_coordinates) coordinate values (rad, m).
        markers: the tracked markers.
        marker_errors_m: (n_frames, n_markers) distance model marker - measured (NaN where the
            marker is missing).
        iterations: (n_frames,) solver iterations.
        objective: (n_frames,) the weighted sum minimised (m^2 for markers; coordinate tasks
            in rad^2 or m^2 times their weights).
        motions: each coordinate's ``"rotational"`` (rad) or ``"translational"`` (m).
    """

    time_s: np.ndarray
    coordinates: tuple[str, ...]
    values: np.ndarray
    markers: tuple[str, ...]
    marker_errors_m: np.ndarray
    iterations: np.ndarray
    objective: np.ndarray
    motions: tuple[str, ...]

    @property
    def marker_rms_m(self) -> np.ndarray:
        """(n_frames,) root mean square marker error of each frame (markers present)."""
        return np.sqrt(np.nanmean(self.marker_errors_m**2, axis=1))

    @property
    def marker_max_m(self) -> np.ndarray:
        """(n_frames,) largest marker error of each frame."""
        return np.nanmax(self.marker_errors_m, axis=1)

    def storage(self, model: Model) -> Storage:
        """The result as OpenSim's ``_ik.mot`` (degrees)."""
        return motion_storage(model, self.time_s, self.values)

    def write_mot(self, model: Model, path: str | Path) -> Path:
        """Write the ``_ik.mot`` as OpenSim writes it."""
        return write_storage(self.storage(model), path)

    def rows(self, trial: str = ""):
        """Tidy rows (trial, time_s, quantity, name, value, unit): each frame's coordinates
        (``coordinate``, rad or m by the coordinate's motion) and marker errors
        (``marker_error``, m)."""
        units = ["rad" if m == "rotational" else "m" for m in self.motions]
        for k, t in enumerate(self.time_s):
            ts = f"{t:.8f}"
            for c, v, u in zip(self.coordinates, self.values[k], units, strict=True):
                yield [trial, ts, "coordinate", c, repr(float(v)), u]
            for m, e in zip(self.markers, self.marker_errors_m[k], strict=True):
                yield [trial, ts, "marker_error", m, repr(float(e)), "m"]

    def write_csv(self, path: str | Path, trial: str = "") -> Path:
        """Tidy CSV of :meth:`rows`, whole or not at all."""
        return write_rows(Path(path), self.rows(trial))


def nearest_index(time_s: np.ndarray, t: float) -> int:
    """Row nearest to ``t`` (ties to the earlier row)."""
    return int(np.argmin(np.abs(np.asarray(time_s) - t)))


def rhythm_expansion(model: Model, rhythm) -> tuple[tuple[str, ...], np.ndarray]:
    """(the coordinates a spine rhythm leaves free, the (n_coordinates, n_free) matrix that
    gives every independent coordinate from them: a dependent level its share of its driver)."""
    coords = model.independent_coordinates
    couplings = rhythm.couplings()
    for c in (*couplings, *rhythm.drivers):
        if c not in coords:
            raise UnknownNameError(
                f"independent coordinate of {model.name!r} for the spine rhythm", c, coords
            )
    free = tuple(c for c in coords if c not in couplings)
    expand = np.zeros((len(coords), len(free)))
    for i, c in enumerate(coords):
        driver, k = couplings.get(c, (c, 1.0))
        expand[i, free.index(driver)] = k
    return free, expand


def marker_problem(
    model: Model, names: list[str], weights: list[float], tasks, limits: str, rhythm=None
) -> MarkerProblem:
    """Constants of the fit: marker bodies and locations, weights, coordinate tasks, bounds
    (``rhythm``: a :class:`~pedspine.motion.spine_rhythm.SpineRhythm` the levels follow)."""
    by_name = {m.name: m for m in model.sidecar.markers}
    frame_ids = np.array([model.body_frame_id(by_name[n].link) for n in names], dtype=int)
    loc = np.array([by_name[n].location_m for n in names]).reshape(-1, 3)
    coords, expand = model.independent_coordinates, None
    if rhythm is not None:
        coords, expand = rhythm_expansion(model, rhythm)
    for t in tasks:
        if t[0] not in coords:
            raise InvalidValueError(
                f"coordinate task {t[0]!r}", "a level the spine rhythm couples",
                "a task on a free coordinate (a rhythm's driver, not its other levels)",
            )  # fmt: skip
    lo, hi = [], []
    for c in coords:
        spec = model.coordinate(c)
        bounded = limits == "all" or spec.clamped
        lo.append(spec.range_si[0] if bounded else -np.inf)
        hi.append(spec.range_si[1] if bounded else np.inf)
    t_index = np.array([coords.index(t[0]) for t in tasks], dtype=int)
    t_weights = np.array([t[1] for t in tasks], dtype=float)
    return MarkerProblem(
        frame_ids, loc, np.asarray(weights, float), t_index, t_weights, np.array(lo),
        np.array(hi), expand, len(set(t_index.tolist())) == len(t_index),
    )  # fmt: skip


def weighted_objective(problem: MarkerProblem, values, pos, measured, weights, refs):
    """(F,) the weighted objective of F frames from their marker positions (F, n, 3)."""
    markers = np.einsum("fk,fk->f", weights, ((pos - measured) ** 2).sum(axis=2))
    tasks = ((values[:, problem.task_index] - refs) ** 2) @ problem.task_weights
    return markers + tasks


def tracked_markers(
    model: Model, setup_markers: dict[str, float], trc: MarkerTrajectories, setup_path
) -> tuple[list[str], list[float]]:
    """The markers with a weight > 0 in the set-up, each checked to be in the model and the
    .trc (MarkerError naming the set-up, the marker and close names otherwise)."""
    model_markers = [m.name for m in model.sidecar.markers]
    names, weights = [], []
    for name, w in setup_markers.items():
        if w <= 0:
            continue
        if name not in model_markers:
            raise MotionFileError(
                setup_path,
                f"marker {name!r}",
                f"a marker of model {model.name!r}",
                close_names(name, model_markers),
            )
        trc.index(name)
        names.append(name)
        weights.append(w)
    return names, weights


def task_references(model: Model, setup: InverseKinematicsSetup, times: np.ndarray):
    """(tasks as (coordinate, weight) pairs, (n_frames, n_tasks) reference values in SI)."""
    from .coordinates import coordinate_table
    from .filtering import quintic_spline

    coords = model.independent_coordinates
    tasks, refs = [], []
    file_values = None
    for t in setup.coordinate_tasks:
        if t.name not in coords:
            raise MotionFileError(
                setup.path, f"coordinate task {t.name!r}",
                f"an independent coordinate of {model.name!r}", close_names(t.name, list(coords)),
            )  # fmt: skip
        spec = model.coordinate(t.name)
        if t.value_type == "from_file":
            if file_values is None:
                if setup.coordinate_file is None:
                    raise MotionFileError(setup.path, "coordinate_file", "a file for from_file")
                st = read_storage(setup.coordinate_file)
                file_values = quintic_spline(st.time_s, coordinate_table(model, st))(times)
            ref = file_values[:, coords.index(t.name)]
        elif t.value_type == "manual_value":
            ref = np.full(len(times), t.value * spec.to_si)
        else:
            ref = np.full(len(times), spec.default_si)
        tasks.append((t.name, t.weight))
        refs.append(ref)
    return tasks, np.array(refs).T.reshape(len(times), len(tasks))


def inverse_kinematics(
    model: Model,
    setup: InverseKinematicsSetup,
    markers: MarkerTrajectories | None = None,
    *,
    limits: str = "clamped",
    gaps: str = "error",
    tolerance: float | None = None,
    spine_rhythm=None,
) -> InverseKinematicsResult:
    """IK of a set-up's trial on ``model`` (markers from the set-up's ``marker_file`` unless
    given).

    Args:
        limits: ``"clamped"`` (bound clamped coordinates, as OpenSim) or ``"all"``.
        gaps: ``"error"`` (a tracked marker missing in a frame used is an error) or ``"skip"``
            (left out of those frames, as OpenSim does).
        tolerance: largest change of a coordinate (rad, m) in the last step of a frame;
            ``None``: the set-up's ``accuracy`` (OpenSim's default 1e-5).
        spine_rhythm: ``None`` (every coordinate free, as OpenSim on a model without
            couplers), ``"whole"`` or ``"lumbar+thoracic"`` (or a
            :class:`~pedspine.motion.spine_rhythm.SpineRhythm`): the thoracolumbar levels
            follow the rhythm's drivers (:mod:`pedspine.motion.spine_rhythm`); the result
            holds every level's value.

    Raises:
        MotionFileError: a marker of the set-up not in the model or the .trc, a gap (with
            ``gaps="error"``), a time range outside the trial, an unknown coordinate task.
    """
    if isinstance(spine_rhythm, str):
        from .spine_rhythm import spine_rhythm as rhythm_named

        spine_rhythm = rhythm_named(spine_rhythm)
    trial = prepare(model, setup, markers, limits, gaps, spine_rhythm)
    kin, names, times = trial.kinematics, trial.markers, trial.time_s
    measured, present, refs = trial.measured_m, trial.present, trial.references
    tolerance = setup.accuracy if tolerance is None else tolerance
    defaults = [model.coordinate(c).default_si for c in model.independent_coordinates]
    x = np.array(defaults)
    if kin.problem.expand is not None:  # the drivers' defaults (the levels' are 0 as theirs)
        x = np.linalg.lstsq(kin.problem.expand, x, rcond=None)[0]
    filled = np.nan_to_num(measured)
    frame_weights = kin.problem.weights * present
    solution = solve_trial(kin, FrameData(filled, frame_weights, refs), x, tolerance)
    values, iterations = solution.values, solution.iterations
    pos = batch_kinematics(kin, values, with_jacobian=False).positions_m
    objective = weighted_objective(kin.problem, values, pos, filled, frame_weights, refs)
    errors = np.where(present, np.linalg.norm(pos - measured, axis=2), np.nan)
    coords = model.independent_coordinates
    return InverseKinematicsResult(
        times, coords, kin.problem.coordinate_values(values), tuple(names), errors, iterations,
        objective, tuple(model.coordinate(c).motion for c in coords),
    )  # fmt: skip


@dataclass(frozen=True)
class PreparedTrial:
    """A set-up's trial checked and arranged for the fit (frames, markers, tasks, bounds)."""

    kinematics: MarkerKinematics
    markers: list[str]
    time_s: np.ndarray
    measured_m: np.ndarray  # (n_frames, n_markers, 3), NaN where missing
    present: np.ndarray  # (n_frames, n_markers)
    references: np.ndarray  # (n_frames, n_tasks)


def prepare(
    model: Model, setup: InverseKinematicsSetup, markers, limits: str, gaps: str, rhythm=None
) -> PreparedTrial:
    """Check the set-up against the model and the markers, before any solving."""
    if limits not in LIMITS:
        raise InvalidValueError("limits", limits, f"one of {LIMITS}")
    if gaps not in GAPS:
        raise InvalidValueError("gaps", gaps, f"one of {GAPS}")
    trc = markers if markers is not None else read_trc(setup.marker_file)
    names, weights = tracked_markers(model, setup.marker_weights, trc, setup.path)
    start, end = setup.time_range_s
    if start > trc.time_s[-1] or end < trc.time_s[0]:
        raise MotionFileError(
            setup.path, f"time_range {start:g}-{end:g} s",
            f"a range overlapping {trc.path}'s {trc.time_s[0]:g}-{trc.time_s[-1]:g} s",
        )  # fmt: skip
    i0 = nearest_index(trc.time_s, max(start, trc.time_s[0]))
    i1 = nearest_index(trc.time_s, min(end, trc.time_s[-1]))
    frames = np.arange(i0, i1 + 1)
    if gaps == "error":
        trc.check_complete(names, frames)
    cols = [trc.index(n) for n in names]
    measured = trc.positions_m[frames][:, cols]
    present = ~np.isnan(measured).any(axis=2)
    times = trc.time_s[frames]
    tasks, refs = task_references(model, setup, times)
    problem = marker_problem(model, names, weights, tasks, limits, rhythm)
    return PreparedTrial(MarkerKinematics(model, problem), names, times, measured, present, refs)


def objective_of(
    model: Model, setup: InverseKinematicsSetup, values: np.ndarray, markers=None
) -> np.ndarray:
    """(n_frames,) the weighted objective of the set-up's frames at given coordinate values
    (model order, SI), e.g. another tool's solution (gaps skipped)."""
    trial = prepare(model, setup, markers, "clamped", "skip")
    w = trial.kinematics.problem.weights * trial.present
    filled = np.nan_to_num(trial.measured_m)
    out = np.empty(len(trial.time_s))
    for k in range(len(out)):
        r, _ = residuals(trial.kinematics, values[k], filled[k], w[k], trial.references[k])
        out[k] = r @ r
    return out


def run_ik_setup(setup_path: str | Path, model: Model, **options) -> InverseKinematicsResult:
    """Run an InverseKinematicsTool set-up on ``model`` (paths relative to the set-up)."""
    setup = read_ik_setup(setup_path)
    if setup.marker_file is None or not setup.marker_file.is_file():
        raise MotionFileError(
            setup.path, f"marker_file {str(setup.marker_file)!r}", "an existing .trc file"
        )
    return inverse_kinematics(model, setup, **options)
