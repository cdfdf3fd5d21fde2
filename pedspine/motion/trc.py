"""OpenSim marker files (.trc, ``PathFileType 4 (X/Y/Z)``): marker trajectories in m.

The header's ``Units`` (mm, cm, m) gives the scale to metres. A marker missing in a frame
(empty fields, or fields that are not numbers) is NaN there; :attr:`MarkerTrajectories.gaps`
says which markers miss which frames, and :meth:`MarkerTrajectories.check_complete` turns a gap
in the frames a tool uses into one clear error.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..exceptions import MotionFileError, close_names

#: metres per unit of the header's ``Units``
UNITS_TO_M = {"mm": 1e-3, "cm": 1e-2, "m": 1.0}


@dataclass(frozen=True)
class MarkerTrajectories:
    """Marker positions over time.

    Attributes:
        names: marker names, in file order.
        time_s: (n_frames,) times.
        positions_m: (n_frames, n_markers, 3) positions in the lab frame (m); NaN where missing.
        data_rate_hz: the header's ``DataRate``.
        units: the file's units (``"mm"``...), before conversion to m.
        path: the file read, or ``None``.
    """

    names: tuple[str, ...]
    time_s: np.ndarray
    positions_m: np.ndarray
    data_rate_hz: float
    units: str
    path: Path | None = None

    def index(self, name: str) -> int:
        """Position of a marker (MotionFileError naming the file and close names)."""
        try:
            return self.names.index(name)
        except ValueError:
            raise MotionFileError(
                self.path or "<markers>",
                f"marker {name!r}",
                f"one of its {len(self.names)} markers",
                close_names(name, list(self.names)),
            ) from None

    @property
    def gaps(self) -> dict[str, list[int]]:
        """Marker -> frame indices (0-based) where it is missing (markers without gaps left
        out)."""
        missing = np.isnan(self.positions_m).any(axis=2)
        return {
            n: np.flatnonzero(missing[:, i]).tolist()
            for i, n in enumerate(self.names)
            if missing[:, i].any()
        }

    def gap_report(self) -> str:
        """One line per marker with gaps: its missing frames' count and first times."""
        lines = []
        for name, frames in self.gaps.items():
            times = ", ".join(f"{self.time_s[f]:.4g}" for f in frames[:5])
            more = ", ..." if len(frames) > 5 else ""
            lines.append(f"{name}: missing in {len(frames)} frames (t = {times}{more} s)")
        return "\n".join(lines) if lines else "no gaps"

    def check_complete(self, names, frames) -> None:
        """MotionFileError for the first of ``names`` missing in any of ``frames``."""
        missing = np.isnan(self.positions_m[frames]).any(axis=2)
        for name in names:
            i = self.index(name)
            bad = np.flatnonzero(missing[:, i])
            if bad.size:
                t = self.time_s[frames][bad]
                raise MotionFileError(
                    self.path or "<markers>",
                    f"marker {name!r}",
                    f"a position in every frame used; missing in {bad.size} frames "
                    f"from t = {t[0]:.4g} s (fill the gap or give it weight 0)",
                )


def _header_values(lines: list[str], path: Path) -> dict[str, str]:
    if len(lines) < 5 or not lines[0].startswith("PathFileType"):
        raise MotionFileError(path, "first line", "'PathFileType 4 (X/Y/Z) ...' (a .trc file)")
    keys = lines[1].split("\t")
    values = lines[2].split("\t")
    return {k.strip(): v.strip() for k, v in zip(keys, values, strict=False)}


def _marker_names(line: str, path: Path) -> list[str]:
    fields = [f.strip() for f in line.split("\t")]
    if len(fields) < 3 or fields[0] != "Frame#" or fields[1] != "Time":
        raise MotionFileError(path, "line 4", "'Frame#<tab>Time<tab>' and the marker names")
    return [f for f in fields[2:] if f]


def _row(fields: list[str], n: int) -> np.ndarray:
    """``n`` numbers of a row's fields, NaN for empty fields, fields that are not numbers and
    missing trailing fields."""
    out = np.full(n, np.nan)
    text = [f.strip() or "nan" for f in fields[:n]]
    try:
        out[: len(text)] = np.array(text, dtype=float)
    except ValueError:  # a field that is not a number: one at a time
        for i, f in enumerate(text):
            try:
                out[i] = float(f)
            except ValueError:
                pass
    return out


def _table(lines: list[str], path: Path, n: int) -> tuple[np.ndarray, np.ndarray]:
    """(times, (n_frames, 3 n) values) of the data rows: all at once where every row is a
    frame number, a time and 3 n numbers (the common case; a trailing tab is not a field),
    else row by row (empty fields, missing trailing fields and words are NaN)."""
    data = [line.rstrip() for line in lines[5:] if line.strip()]  # trailing tabs: none
    if data and all(line.count("\t") == 1 + 3 * n for line in data):
        try:
            table = np.array("\t".join(data).split("\t"), dtype=float).reshape(len(data), -1)
        except ValueError:  # an empty field or a word: row by row
            pass
        else:
            return table[:, 1].copy(), table[:, 2:]
    times, rows = [], []
    for k, line in enumerate(lines[5:], start=6):
        if not line.strip():
            continue
        fields = line.split("\t")
        try:
            times.append(float(fields[1]))
        except (IndexError, ValueError):
            raise MotionFileError(path, f"line {k}", "a frame number and a time") from None
        rows.append(_row(fields[2:], 3 * n))
    if not rows:
        raise MotionFileError(path, "data", "at least one frame")
    return np.array(times), np.array(rows)


def read_trc(path: str | Path) -> MarkerTrajectories:
    """Read a .trc file; positions in m (``Units`` mm, cm or m).

    Raises:
        MotionFileError: not a .trc, unknown units, a row that is not a frame number and time.
    """
    path = Path(path)
    lines = path.read_text(encoding="utf-8", errors="replace").splitlines()
    header = _header_values(lines, path)
    units = header.get("Units", "")
    if units not in UNITS_TO_M:
        raise MotionFileError(path, f"Units {units!r}", f"one of {sorted(UNITS_TO_M)}")
    names = _marker_names(lines[3], path)
    n = len(names)
    times, values = _table(lines, path, n)
    positions = values.reshape(len(times), n, 3) * UNITS_TO_M[units]
    rate = float(header.get("DataRate", "nan"))
    return MarkerTrajectories(tuple(names), times, positions, rate, units, path)


def trc_text(markers: MarkerTrajectories, units: str = "mm") -> str:
    """.trc text of the trajectories in ``units`` (missing positions as empty fields)."""
    scale = 1.0 / UNITS_TO_M[units]
    n_frames, n = len(markers.time_s), len(markers.names)
    name = markers.path.name if markers.path else "markers.trc"
    rate = markers.data_rate_hz
    lines = [
        f"PathFileType\t4\t(X/Y/Z)\t{name}",
        "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\t"
        "OrigDataStartFrame\tOrigNumFrames",
        f"{rate:.2f}\t{rate:.2f}\t{n_frames}\t{n}\t{units}\t{rate:.2f}\t1\t{n_frames}",
        "\t".join(["Frame#", "Time", *[f"{m}\t\t" for m in markers.names]]).rstrip("\t"),
        "\t\t" + "\t".join(f"X{i + 1}\tY{i + 1}\tZ{i + 1}" for i in range(n)),
        "",
    ]
    for f in range(n_frames):
        xyz = markers.positions_m[f].reshape(-1) * scale
        vals = ["" if np.isnan(v) else f"{v:.6f}" for v in xyz]
        lines.append("\t".join([str(f + 1), f"{markers.time_s[f]:.6f}", *vals]))
    return "\n".join(lines) + "\n"
