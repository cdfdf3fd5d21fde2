"""A measured motion in the viewer: a coordinates file (OpenSim's IK output, ``.mot``/``.sto``)
turned into the frames of a viewer animation (``pedspine view --motion``).

The file's columns are matched to the model's independent coordinates by name (OpenSim's
``/jointset/.../value`` labels too); a coordinate the file does not have keeps its default, as
OpenSim does; rotations in degrees when the header says ``inDegrees=yes``. Every frame's scene
is drawn whole, so at most ``max_frames`` rows are shown, evenly spread over the file (the first
and the last included), played at the file's own pace.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..exceptions import InvalidValueError
from ..model import Model

#: rows drawn by default: a 151-frame walk in 30 steps (each frame's scene is drawn whole)
DEFAULT_MAX_FRAMES = 30


@dataclass(frozen=True)
class MotionFrames:
    """The rows of a coordinates file chosen for the viewer.

    Attributes:
        path: the file read.
        time_s: (n,) the chosen rows' times.
        rows: (n,) their row indices in the file.
        configurations: the model's Pinocchio configurations at those rows.
        matched: the model's coordinates the file gives (the others keep their defaults).
        fps: frames per second that play the chosen rows at the file's pace.
    """

    path: Path
    time_s: np.ndarray
    rows: np.ndarray
    configurations: tuple[np.ndarray, ...]
    matched: tuple[str, ...]
    fps: float


def check_max_frames(max_frames: int) -> None:
    """InvalidValueError unless ``max_frames`` is a whole number >= 1."""
    if isinstance(max_frames, bool) or not isinstance(max_frames, int) or max_frames < 1:
        raise InvalidValueError("--frames", max_frames, "a whole number of frames >= 1")


def chosen_rows(n_rows: int, max_frames: int) -> np.ndarray:
    """At most ``max_frames`` row indices evenly spread over ``n_rows`` (first and last kept)."""
    check_max_frames(max_frames)
    if n_rows <= max_frames:
        return np.arange(n_rows)
    return np.unique(np.round(np.linspace(0, n_rows - 1, max_frames)).astype(int))


def motion_frames(
    model: Model, path: str | Path, max_frames: int = DEFAULT_MAX_FRAMES
) -> MotionFrames:
    """The frames of a coordinates file on ``model`` (MotionFileError for a file that cannot be
    read; InvalidValueError when none of its columns is a coordinate of the model)."""
    from ..motion.coordinates import coordinate_table, pin_configuration
    from ..motion.storage import coordinate_name, read_storage

    check_max_frames(max_frames)  # before the file is read
    storage = read_storage(path)
    names = {coordinate_name(label) for label in storage.labels}
    matched = tuple(c for c in model.independent_coordinates if c in names)
    if not matched:
        raise InvalidValueError(
            "motion file",
            str(path),
            f"columns named after {model.name}'s coordinates "
            f"(e.g. {', '.join(model.independent_coordinates[:3])})",
        )
    values = coordinate_table(model, storage)
    rows = chosen_rows(len(storage.time_s), max_frames)
    time_s = np.asarray(storage.time_s, dtype=float)[rows]
    duration_s = float(time_s[-1] - time_s[0])
    fps = (len(rows) - 1) / duration_s if len(rows) > 1 and duration_s > 0 else 1.0
    return MotionFrames(
        path=Path(path),
        time_s=time_s,
        rows=rows,
        configurations=tuple(pin_configuration(model, values[k]) for k in rows),
        matched=matched,
        fps=fps,
    )
