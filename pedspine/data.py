"""Where pedspine's data files live: ``urdf/`` (with the source models in ``urdf/sources/``)
and ``tables/``.

In a source checkout they are the repository's top-level folders; in an installed wheel they
ship as ``pedspine/_data/urdf`` and ``pedspine/_data/tables``. Everything that reads them
goes through this module.
"""

from __future__ import annotations

from pathlib import Path

from .exceptions import UnknownNameError

_PACKAGE = Path(__file__).resolve().parent


def _root(kind: str) -> Path:
    installed = _PACKAGE / "_data" / kind
    if installed.is_dir():
        return installed
    return _PACKAGE.parent / kind


def urdf_dir() -> Path:
    """Folder of the shipped models (URDF + sidecar)."""
    return _root("urdf")


def sources_dir() -> Path:
    """Folder of the source OpenSim models (``urdf/sources/``: .osim files, their licences and
    provenance in its README)."""
    return urdf_dir() / "sources"


def source_model(name: str) -> Path:
    """Path of a source OpenSim model, e.g. ``source_model("gait2354_simbody")``."""
    path = sources_dir() / f"{name}.osim"
    if not path.is_file():
        known = sorted(p.stem for p in sources_dir().glob("*.osim"))
        raise UnknownNameError("source model", name, known)
    return path


def tables_dir() -> Path:
    """Folder of the shipped tables (CSV with sources beside them)."""
    return _root("tables")


def load_table(name: str) -> list[dict[str, object]]:
    """Rows of ``tables/NAME.csv``; numeric cells become floats (sources in SOURCES.md)."""
    import csv

    path = tables_dir() / f"{name}.csv"
    if not path.is_file():
        known = sorted(p.stem for p in tables_dir().glob("*.csv"))
        raise UnknownNameError("table", name, known)
    rows = []
    with path.open(newline="", encoding="utf-8") as fh:
        for row in csv.DictReader(fh):
            out: dict[str, object] = {}
            for key, value in row.items():
                try:
                    out[key] = float(value)
                except (TypeError, ValueError):
                    out[key] = value
            rows.append(out)
    return rows


def constant(name: str) -> float:
    """A named constant of ``tables/constants.csv``."""
    rows = {r["name"]: r for r in load_table("constants")}
    if name not in rows:
        raise UnknownNameError("constant", name, rows)
    return float(rows[name]["value"])  # type: ignore[arg-type]


def shipped_models() -> dict[str, tuple[Path, Path]]:
    """Shipped models by name: (URDF path, sidecar path)."""
    out = {}
    for sidecar in sorted(urdf_dir().rglob("*.sidecar.json")):
        name = sidecar.name[: -len(".sidecar.json")]
        out[name] = (sidecar.with_name(f"{name}.urdf"), sidecar)
    return out


def model_files(name: str) -> tuple[Path, Path]:
    """(URDF, sidecar) of a shipped model, e.g. ``model_files("gait2354_simbody")``."""
    models = shipped_models()
    if name not in models:
        raise UnknownNameError("shipped model", name, models)
    return models[name]
