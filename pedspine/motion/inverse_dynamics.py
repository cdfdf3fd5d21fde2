"""Inverse dynamics of a measured motion with ground reactions, as OpenSim's
InverseDynamicsTool computes it, on Pinocchio (:func:`pedspine.statics.inverse_dynamics`).

The coordinates are filtered and differentiated as OpenSim does (:mod:`.filtering`); the
frames are those of the filtered (padded, resampled) coordinates from the last one at or before
the start time to the last one at or before the end time (``Storage::findIndex``). External
forces act as the ExternalLoads file says (:mod:`.external_loads`): force and free moment in
``force_expressed_in_body``'s axes, the centre of pressure in ``point_expressed_in_body``. The
generalised forces of the root joint's coordinates (the pelvis of a gait model) are the
residual forces and moments that no joint can supply.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..exceptions import MotionFileError, close_names
from ..frame import Frame
from ..model import Model
from ..statics.inverse_dynamics import generalized_forces
from ..statics.loads import PointForce, PureMoment
from .coordinates import coordinate_table, pin_configuration, root_coordinates
from .external_loads import AppliedForce, ExternalLoads, evaluate_loads, load_data
from .filtering import opensim_filtered, quintic_spline
from .setup import read_id_setup
from .storage import Storage, write_storage
from .written import write_rows


@dataclass(frozen=True)
class InverseDynamicsResult:
    """Generalised forces of a motion, frame by frame.

    Attributes:
        time_s: (n_frames,) times.
        coordinates: the model's independent coordinates, in its order.
        forces: (n_frames, n_coordinates) generalised forces (N·m for rotations, N for
            translations).
        motions: each coordinate's ``"rotational"`` or ``"translational"``.
        residual_coordinates: the root joint's coordinates (their forces are the residuals).
    """

    time_s: np.ndarray
    coordinates: tuple[str, ...]
    forces: np.ndarray
    motions: tuple[str, ...]
    residual_coordinates: tuple[str, ...]

    @property
    def labels(self) -> tuple[str, ...]:
        """OpenSim's column labels: ``NAME_moment`` for rotations, ``NAME_force`` otherwise."""
        return tuple(
            f"{c}_{'moment' if m == 'rotational' else 'force'}"
            for c, m in zip(self.coordinates, self.motions, strict=True)
        )

    @property
    def residuals(self) -> np.ndarray:
        """(n_frames, n_root_coordinates) forces of the root joint's coordinates (N·m, N)."""
        idx = [self.coordinates.index(c) for c in self.residual_coordinates]
        return self.forces[:, idx]

    def storage(self) -> Storage:
        """The result as OpenSim's ``inverse_dynamics.sto``."""
        return Storage("Inverse Dynamics Generalized Forces", self.labels, self.time_s, self.forces)

    def write_sto(self, path: str | Path) -> Path:
        """Write ``inverse_dynamics.sto`` as OpenSim writes it."""
        return write_storage(self.storage(), path)

    def rows(self, trial: str = ""):
        """Tidy rows (trial, time_s, quantity, name, value, unit): each frame's generalised
        forces (``generalized_force``, N·m for rotations, N for translations)."""
        units = ["N·m" if m == "rotational" else "N" for m in self.motions]
        for t, row in zip(self.time_s, self.forces, strict=True):
            for c, u, v in zip(self.coordinates, units, row, strict=True):
                yield [trial, f"{t:.8f}", "generalized_force", c, repr(float(v)), u]

    def write_csv(self, path: str | Path, trial: str = "") -> Path:
        """Tidy CSV of :meth:`rows`, whole or not at all."""
        return write_rows(Path(path), self.rows(trial))


def frame_window(time_s: np.ndarray, start_s: float, end_s: float) -> slice:
    """Rows from the last time <= start to the last time <= end (``Storage::findIndex``),
    the range first clipped to the data."""
    start = max(start_s, float(time_s[0]))
    end = min(end_s, float(time_s[-1]))
    i0 = max(int(np.searchsorted(time_s, start, side="right")) - 1, 0)
    i1 = max(int(np.searchsorted(time_s, end, side="right")) - 1, 0)
    return slice(i0, i1 + 1)


def frame_loads(frame: Frame, applied: list[AppliedForce], k: int) -> list:
    """The external forces of frame ``k`` as pedspine loads (points in the applied body)."""
    loads = []
    for a in applied:
        f = a.force
        if a.force_N is not None:
            rot_f = frame.transform_body_to_ground(f.force_expressed_in_body)[:3, :3]
            force = rot_f @ a.force_N[k]
            point_body = np.zeros(3)
            if a.point_m is not None:
                t_p = frame.transform_body_to_ground(f.point_expressed_in_body)
                point = t_p[:3, :3] @ a.point_m[k] + t_p[:3, 3]
                t_b = frame.transform_body_to_ground(f.applied_to_body)
                point_body = t_b[:3, :3].T @ (point - t_b[:3, 3])
            loads.append(PointForce(f.applied_to_body, point_body, force))
        if a.torque_Nm is not None:
            rot_f = frame.transform_body_to_ground(f.force_expressed_in_body)[:3, :3]
            loads.append(PureMoment(f.applied_to_body, rot_f @ a.torque_Nm[k]))
    return loads


def check_bodies(model: Model, loads: ExternalLoads) -> None:
    """MotionFileError naming the ExternalLoads file for a body the model does not have."""
    known = [model.sidecar.ground_link, *model.bodies]
    for f in loads.forces:
        for body in (f.applied_to_body, f.force_expressed_in_body, f.point_expressed_in_body):
            if body not in known:
                raise MotionFileError(
                    loads.path or "<external loads>",
                    f"body {body!r} of ExternalForce {f.name!r}",
                    f"a body of model {model.name!r}",
                    close_names(body, known),
                )


@dataclass(frozen=True)
class MotionFrames:
    """A motion prepared as OpenSim's tools prepare it: the frames solved, the coordinates
    filtered and differentiated there (model order, SI), the external forces sampled there.

    Attributes:
        time_s: (n_frames,) times.
        values, speeds, accelerations: (n_frames, n_coordinates).
        applied: the external forces, sampled at ``time_s``.
    """

    time_s: np.ndarray
    values: np.ndarray
    speeds: np.ndarray
    accelerations: np.ndarray
    applied: list[AppliedForce]


def motion_frames(
    model: Model,
    coordinates: Storage,
    *,
    external_loads: ExternalLoads | None = None,
    load_data_storage: Storage | None = None,
    time_range_s: tuple[float, float] = (-np.inf, np.inf),
    lowpass_cutoff_hz: float = -1.0,
    within_load_data: bool = False,
) -> MotionFrames:
    """The frames of a motion, filtered, differentiated and loaded (see
    :func:`inverse_dynamics_of_motion`; the same checks). ``within_load_data``: frames outside
    the external loads' data are left out (the filter's resampled first frame can precede the
    force plates' first sample) instead of being an error."""
    start, end = time_range_s
    first, last = float(coordinates.time_s[0]), float(coordinates.time_s[-1])
    if start > last or end < first or start > end:
        coordinates.check_time_range(start, end)
    values = coordinate_table(model, coordinates)
    t, filtered = opensim_filtered(coordinates.time_s, values, lowpass_cutoff_hz)
    times = t[frame_window(t, start, end)]
    applied: list[AppliedForce] = []
    if external_loads is not None:
        check_bodies(model, external_loads)
        data = load_data_storage if load_data_storage is not None else load_data(external_loads)
        if within_load_data:
            times = times[(times >= data.time_s[0]) & (times <= data.time_s[-1])]
        applied = evaluate_loads(external_loads, data, times)
    spline = quintic_spline(t, filtered)
    q, qd, qdd = spline(times), spline.derivative(1)(times), spline.derivative(2)(times)
    return MotionFrames(times, q, qd, qdd, applied)


def inverse_dynamics_of_motion(
    model: Model,
    coordinates: Storage,
    *,
    external_loads: ExternalLoads | None = None,
    load_data_storage: Storage | None = None,
    time_range_s: tuple[float, float] = (-np.inf, np.inf),
    lowpass_cutoff_hz: float = -1.0,
) -> InverseDynamicsResult:
    """Generalised forces of a motion (OpenSim's InverseDynamicsTool semantics).

    Args:
        coordinates: the coordinates over time (.mot/.sto, e.g. an IK result).
        external_loads: ground reactions etc.; their data from ``load_data_storage`` or the
            file's ``datafile``.
        time_range_s: frames to solve; must overlap the coordinates' times.
        lowpass_cutoff_hz: the coordinates' low-pass cut-off; negative: unfiltered.

    Raises:
        MotionFileError: a time range outside the data, an identifier that does not select
            three columns of the load data, a body the model does not have.
    """
    m = motion_frames(
        model, coordinates, external_loads=external_loads, load_data_storage=load_data_storage,
        time_range_s=time_range_s, lowpass_cutoff_hz=lowpass_cutoff_hz,
    )  # fmt: skip
    return forces_of_frames(model, m)


def forces_of_frames(model: Model, m: MotionFrames) -> InverseDynamicsResult:
    """Generalised forces of prepared frames (:func:`motion_frames`)."""
    data_pin = model.new_data()
    forces = np.empty((len(m.time_s), model.n_coordinates))
    for k in range(len(m.time_s)):
        frame = Frame(
            model,
            pin_configuration(model, m.values[k]),
            velocity=m.speeds[k],
            acceleration=m.accelerations[k],
            data=data_pin,
        )
        forces[k] = generalized_forces(frame, frame_loads(frame, m.applied, k)).forces
    coords = model.independent_coordinates
    motions = tuple(model.coordinate(c).motion for c in coords)
    return InverseDynamicsResult(m.time_s, coords, forces, motions, root_coordinates(model))


def run_id_setup(
    setup_path: str | Path, model: Model, *, coordinates_file: str | Path | None = None
) -> InverseDynamicsResult:
    """Run an InverseDynamicsTool set-up on ``model`` (its ``model_file`` is OpenSim's; pedspine
    takes the imported model): coordinates, external loads, time range and cut-off from the
    set-up, paths relative to it. Nothing is written (see :meth:`InverseDynamicsResult.write_sto`).
    """
    from .external_loads import read_external_loads
    from .storage import read_storage

    setup = read_id_setup(setup_path)
    coords_path = Path(coordinates_file) if coordinates_file else setup.coordinates_file
    if coords_path is None or not coords_path.is_file():
        raise MotionFileError(
            setup.path, f"coordinates_file {str(coords_path)!r}", "an existing .mot/.sto file"
        )
    loads = None
    if setup.external_loads_file is not None:
        loads = read_external_loads(setup.external_loads_file)
    return inverse_dynamics_of_motion(
        model,
        read_storage(coords_path),
        external_loads=loads,
        time_range_s=setup.time_range_s,
        lowpass_cutoff_hz=setup.lowpass_cutoff_hz,
    )
