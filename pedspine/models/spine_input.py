"""A child's spine as given: scoliotic curves and a sagittal profile, from a file or objects.

``spine=`` of :func:`pedspine.load_model` is a ``.toml`` file (``[[curve]]`` tables and an
optional ``[sagittal]`` table), a ``.csv`` file (curves, one per row; or, its first column
``level``, a 3-D reconstruction, :mod:`pedspine.models.reconstruction`), a
:class:`~pedspine.models.reconstruction.Reconstruction`, a
:class:`~pedspine.models.scoliosis.Curve`, a :class:`~pedspine.models.sagittal.Sagittal`, or a
sequence of curves and at most one profile. Everything is checked before any work
(:class:`~pedspine.exceptions.SpineInputError` naming the file, row or key).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from ..exceptions import SpineInputError
from .reconstruction import Reconstruction, is_reconstruction_file, read_reconstruction
from .sagittal import Sagittal, check_sagittal
from .scoliosis import COLUMNS, Curve, check_curves, read_curves

TOML_KEYS = ("curve", "sagittal")


@dataclass(frozen=True)
class SpineSpec:
    """Curves (none: no scoliosis) and a sagittal profile (None: Table A4's), or a 3-D
    reconstruction (:mod:`pedspine.models.reconstruction`; alone)."""

    curves: tuple[Curve, ...] = ()
    sagittal: Sagittal | None = None
    reconstruction: Reconstruction | None = None

    def __bool__(self) -> bool:
        profile = bool(self.sagittal and self.sagittal.given())
        return bool(self.curves) or profile or self.reconstruction is not None


def read_spine(path: str | Path) -> SpineSpec:
    """A spine file (module docstring), checked."""
    path = Path(path)
    if path.suffix == ".csv" and path.is_file() and is_reconstruction_file(path):
        return SpineSpec(reconstruction=read_reconstruction(path))
    if path.suffix != ".toml":
        return SpineSpec(read_curves(path))
    import tomllib

    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise SpineInputError(str(path), str(exc), "a valid TOML file") from exc
    unknown = sorted(set(data) - set(TOML_KEYS))
    rows = data.get("curve", [])
    if unknown or not isinstance(rows, list):
        raise SpineInputError(f"{path} keys", unknown or ["curve"],
                              "only [[curve]] tables and one [sagittal] table")  # fmt: skip
    sagittal = (
        check_sagittal(data["sagittal"], f"{path} [sagittal]") if "sagittal" in data else None
    )
    return SpineSpec(check_curves(rows, str(path)), sagittal)


def as_spine(spine) -> SpineSpec:
    """``spine=`` of ``load_model`` (module docstring) as a checked :class:`SpineSpec`."""
    if spine is None:
        return SpineSpec()
    if isinstance(spine, SpineSpec):
        return spine
    if isinstance(spine, (str, Path)):
        return read_spine(spine)
    if isinstance(spine, Reconstruction):
        return SpineSpec(reconstruction=spine)
    items = [spine] if isinstance(spine, (Curve, Sagittal)) else list(spine)
    profiles = [s for s in items if isinstance(s, Sagittal)]
    others = [s for s in items if not isinstance(s, (Curve, Sagittal))]
    if others or len(profiles) > 1:
        raise SpineInputError("spine", others or profiles,
                              "curves (Curve) and at most one Sagittal profile")  # fmt: skip
    curves = [c for c in items if isinstance(c, Curve)]
    checked = check_curves([{k: getattr(c, k) for k in COLUMNS} for c in curves], "spine")
    sagittal = check_sagittal(profiles[0].given(), "spine Sagittal") if profiles else None
    return SpineSpec(checked, sagittal)


__all__ = ["SpineSpec", "as_spine", "read_spine"]
