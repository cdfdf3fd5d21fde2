"""Writing a set of files all at once: every file or none, the folder otherwise untouched."""

from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path


def write_all_or_nothing(out_dir: Path, files: dict[str, str]) -> None:
    """Write every file or, on any failure, leave ``out_dir`` exactly as it was."""
    created = not out_dir.exists()
    out_dir.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=".pedspine-write-", dir=out_dir))
    moved: list[str] = []
    try:
        for fname, text in files.items():
            (tmp / fname).write_text(text, encoding="utf-8")
        backup = tmp / "previous"
        backup.mkdir()
        for fname in files:
            if (out_dir / fname).exists():
                os.replace(out_dir / fname, backup / fname)
            moved.append(fname)
            os.replace(tmp / fname, out_dir / fname)
    except BaseException:
        for fname in reversed(moved):  # roll back: drop new files, restore previous ones
            (out_dir / fname).unlink(missing_ok=True)
            if (tmp / "previous" / fname).exists():
                os.replace(tmp / "previous" / fname, out_dir / fname)
        shutil.rmtree(tmp, ignore_errors=True)
        if created:
            shutil.rmtree(out_dir, ignore_errors=True)
        raise
    shutil.rmtree(tmp, ignore_errors=True)
