"""Writing the motion commands' text files and tidy CSV tables, each whole or not at all
(:func:`pedspine.outputs.write_file_atomically`)."""

from __future__ import annotations

import csv
from pathlib import Path

from ..outputs import write_file_atomically

#: the tidy tables' columns
TIDY_COLUMNS = ("trial", "time_s", "quantity", "name", "value", "unit")


def write_text(path: Path, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path``, whole or not at all."""
    return write_file_atomically(path, lambda tmp: tmp.write_text(text, encoding="utf-8"))


def write_rows(path: Path, rows) -> Path:
    """A tidy CSV (trial, time_s, quantity, name, value, unit), whole or not at all."""

    def write(tmp: Path) -> None:
        with tmp.open("w", newline="", encoding="utf-8") as fh:
            w = csv.writer(fh)
            w.writerow(TIDY_COLUMNS)
            w.writerows(rows)

    return write_file_atomically(path, write)


PARQUET_INSTALL = "pip install 'pedspine[sweep]' (or pip install pandas pyarrow)"


def require_parquet() -> None:
    """Raise :class:`~pedspine.exceptions.MissingDependencyError` unless pandas and pyarrow
    import (called before any work that would end in a Parquet file)."""
    from ..exceptions import MissingDependencyError

    for package in ("pandas", "pyarrow"):
        try:
            __import__(package)
        except ImportError as exc:
            raise MissingDependencyError(package, "Parquet output", PARQUET_INSTALL) from exc


def write_parquet(path: Path, rows) -> Path:
    """The tidy table as Parquet (value and time_s float columns; needs pandas and pyarrow,
    :func:`require_parquet`), whole or not at all."""
    require_parquet()
    import pandas as pd

    frame = pd.DataFrame(list(rows), columns=list(TIDY_COLUMNS))
    frame["value"] = frame["value"].astype(float)
    frame["time_s"] = pd.to_numeric(frame["time_s"], errors="coerce")
    return write_file_atomically(path, lambda tmp: frame.to_parquet(tmp, index=False))


def write_tables(csv_path: Path, rows, parquet: bool) -> list[Path]:
    """The tidy rows as ``csv_path``, and beside it as ``.parquet`` with ``parquet``."""
    rows = list(rows)
    written = [write_rows(csv_path, rows)]
    if parquet:
        written.append(write_parquet(csv_path.with_suffix(".parquet"), rows))
    return written
