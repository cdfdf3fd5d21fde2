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


def write_parquet(path: Path, rows) -> Path:
    """The tidy table as Parquet (value a float column; needs pandas and pyarrow:
    ``pip install 'pedspine[sweep]'``), whole or not at all."""
    try:
        import pandas as pd
        import pyarrow  # noqa: F401
    except ImportError as exc:
        raise ImportError(
            "Parquet output needs pandas and pyarrow: pip install 'pedspine[sweep]'"
        ) from exc
    frame = pd.DataFrame(list(rows), columns=list(TIDY_COLUMNS))
    frame["value"] = frame["value"].astype(float)
    frame["time_s"] = pd.to_numeric(frame["time_s"], errors="coerce")
    return write_file_atomically(path, lambda tmp: frame.to_parquet(tmp, index=False))
