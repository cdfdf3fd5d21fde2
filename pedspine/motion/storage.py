"""OpenSim Storage files (.mot, .sto): a header ending in ``endheader``, a row of column labels
(``time`` first), then one row of numbers per time.

Reads version 1 files (``name``, ``version=1``, ``nRows``, ``nColumns``, ``inDegrees``) and the
4.x TimeSeriesTable ones (``version=1``/``OpenSimVersion=4.x``, ``DataType``, no ``nRows``); a
4.x states file's labels (``/jointset/hip_r/hip_flexion_r/value``) are kept as written, and
:func:`coordinate_name` turns them into coordinate names. Writes version 1 as OpenSim's Storage
does (tab-separated, ``%16.8f``), so the OpenSim GUI plots and animates it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..exceptions import MotionFileError, close_names
from ..outputs import write_file_atomically


@dataclass(frozen=True)
class Storage:
    """One Storage table.

    Attributes:
        name: the header's first line (e.g. ``"Coordinates"``).
        labels: the data columns' labels (``time`` excluded).
        time_s: (n_rows,) times.
        values: (n_rows, n_columns) values, in the file's units (degrees if ``in_degrees``).
        in_degrees: the header's ``inDegrees`` (rotations in degrees).
        header: every ``key=value`` line of the header.
        path: the file read, or ``None``.
    """

    name: str
    labels: tuple[str, ...]
    time_s: np.ndarray
    values: np.ndarray
    in_degrees: bool = False
    header: dict[str, str] = field(default_factory=dict)
    path: Path | None = None

    def index(self, label: str) -> int:
        """Position of a column (MotionFileError naming the file and close labels)."""
        try:
            return self.labels.index(label)
        except ValueError:
            raise MotionFileError(
                self.path or "<storage>",
                f"column {label!r}",
                f"one of its {len(self.labels)} columns",
                close_names(label, list(self.labels)),
            ) from None

    def column(self, label: str) -> np.ndarray:
        """(n_rows,) values of one column."""
        return self.values[:, self.index(label)]

    def check_time_range(self, start_s: float, end_s: float) -> None:
        """MotionFileError unless ``[start_s, end_s]`` lies within the file's times."""
        first, last = float(self.time_s[0]), float(self.time_s[-1])
        tol = 1e-6 * max(1.0, abs(last))
        if not (start_s <= end_s and start_s >= first - tol and end_s <= last + tol):
            raise MotionFileError(
                self.path or "<storage>",
                f"time range {start_s:g}-{end_s:g} s",
                f"a range within the data's {first:g}-{last:g} s",
            )


def coordinate_name(label: str) -> str:
    """The coordinate of a column label: ``/jointset/knee_r/knee_angle_r/value`` ->
    ``knee_angle_r``; a plain name is returned as it is."""
    if label.startswith("/") and label.endswith("/value"):
        return label.split("/")[-2]
    return label


def _header(lines: list[str], path: Path) -> tuple[str, dict[str, str], int]:
    name, header = "", {}
    for i, line in enumerate(lines):
        text = line.strip()
        if text.lower() == "endheader":
            return name, header, i + 1
        if "=" in text:
            key, _, value = text.partition("=")
            header[key.strip()] = value.strip()
        elif i == 0:
            name = text
    raise MotionFileError(path, "header", "a header ending in a line 'endheader'")


def _rows(lines: list[str], path: Path, n_labels: int, first_line: int) -> np.ndarray:
    rows = []
    for k, line in enumerate(lines):
        if not line.strip():
            continue
        fields = line.split()
        if len(fields) != n_labels:
            raise MotionFileError(
                path,
                f"line {first_line + k + 1}",
                f"{n_labels} numbers (one per column label), got {len(fields)}",
            )
        try:
            rows.append([float(f) for f in fields])
        except ValueError:
            raise MotionFileError(path, f"line {first_line + k + 1}", "numbers") from None
    if not rows:
        raise MotionFileError(path, "data", "at least one row of numbers after the labels")
    return np.array(rows)


def read_storage(path: str | Path) -> Storage:
    """Read a .mot/.sto file.

    Raises:
        MotionFileError: no ``endheader``, no ``time`` column first, a row whose count of
            numbers differs from the labels', times not increasing.
    """
    path = Path(path)
    lines = path.read_text(encoding="utf-8", errors="replace").splitlines()
    name, header, start = _header(lines, path)
    while start < len(lines) and not lines[start].strip():
        start += 1
    if start >= len(lines):
        raise MotionFileError(path, "column labels", "a line of labels after 'endheader'")
    sep = "\t" if "\t" in lines[start] else None
    labels = [s.strip() for s in lines[start].split(sep) if s.strip()]
    if not labels or labels[0].lower() != "time":
        raise MotionFileError(path, "first column", "'time'")
    data = _rows(lines[start + 1 :], path, len(labels), start + 1)
    time = data[:, 0]
    if np.any(np.diff(time) <= 0):
        raise MotionFileError(path, "time column", "strictly increasing times")
    degrees = header.get("inDegrees", "no").lower() in ("yes", "true")
    return Storage(name, tuple(labels[1:]), time, data[:, 1:], degrees, header, path)


def storage_text(storage: Storage) -> str:
    """Version-1 Storage text, as OpenSim's Storage::print writes it."""
    n_rows, n_cols = storage.values.shape
    head = [
        storage.name or "Storage",
        "version=1",
        f"nRows={n_rows}",
        f"nColumns={n_cols + 1}",
        f"inDegrees={'yes' if storage.in_degrees else 'no'}",
        "endheader",
        "\t".join(("time", *storage.labels)),
    ]
    table = np.column_stack([storage.time_s, storage.values])
    row_format = "\t".join(["%16.8f"] * table.shape[1])
    body = [row_format % tuple(row) for row in table.tolist()]
    return "\n".join(head + body) + "\n"


def write_storage(storage: Storage, path: str | Path) -> Path:
    """Write :func:`storage_text` to ``path``, whole or not at all
    (:func:`pedspine.outputs.write_file_atomically`)."""
    text = storage_text(storage)
    return write_file_atomically(Path(path), lambda tmp: tmp.write_text(text, encoding="utf-8"))
