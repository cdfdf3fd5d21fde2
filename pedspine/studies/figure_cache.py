"""Figures are redrawn only when what they draw changed.

Drawing the report's figures is most of the time of a ``pedspine validate`` that reuses its
finished models (about 12 s of 20 s on 2 models). A figure is a pure function of the study tables
and of the code that draws it, so :func:`inputs_digest` hashes exactly these: the tables' CSV
text, the source of every module of :mod:`pedspine.studies` and the matplotlib version. The
digest is stored beside the PNGs (:data:`DIGEST_FILE`); when it matches and every PNG is there,
the figures are kept as they are.
"""

from __future__ import annotations

import hashlib
import json
import os
from importlib import metadata
from pathlib import Path

#: the file in the figures folder that says from what its PNGs were drawn
DIGEST_FILE = "figures.json"


def inputs_digest(tables: dict) -> str:
    """SHA-256 (hex) of the study tables (name and CSV text), the studies' source code and the
    matplotlib version: what the figures are drawn from."""
    sha = hashlib.sha256()
    for name in sorted(tables):
        sha.update(name.encode())
        sha.update(tables[name].to_csv(index=False).encode())
    for source in sorted(Path(__file__).parent.glob("*.py")):
        sha.update(source.name.encode())
        sha.update(source.read_bytes())
    sha.update(metadata.version("matplotlib").encode())
    return sha.hexdigest()


def up_to_date(fig_dir: Path, digest: str, stems) -> bool:
    """Whether ``fig_dir`` holds a PNG for every stem, drawn from inputs with ``digest``."""
    try:
        stored = json.loads((fig_dir / DIGEST_FILE).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return False
    if not isinstance(stored, dict):
        return False
    return (
        stored.get("digest") == digest
        and stored.get("figures") == list(stems)
        and all((fig_dir / f"{stem}.png").is_file() for stem in stems)
    )


def record(fig_dir: Path, digest: str, stems) -> None:
    """Store ``digest`` for the PNGs of ``stems`` just drawn (written to a temporary file and
    renamed, so an interrupted run leaves no half-written record)."""
    path = fig_dir / DIGEST_FILE
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    tmp.write_text(json.dumps({"digest": digest, "figures": list(stems)}), encoding="utf-8")
    os.replace(tmp, path)
