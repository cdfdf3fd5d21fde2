"""OpenSim MarkerSet files (.xml): a lab's marker protocol placed on a model.

Both OpenSim's formats are read: ``<body>`` (version 3) and ``<socket_parent_frame>`` naming a
body (``/bodyset/torso``, version 4). Placing a set on a model replaces the model's markers of
the same name and adds the others, as OpenSim's ``Model::updateMarkerSet``.
"""

from __future__ import annotations

import copy
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..exceptions import MotionFileError, close_names
from ..osim.reader import OsimModel


@dataclass(frozen=True)
class MarkerSpec:
    """A marker of a MarkerSet: its body, its location in the body's frame (m) and whether the
    MarkerPlacer keeps it where it is (``fixed``)."""

    name: str
    body: str
    location_m: np.ndarray
    fixed: bool


def _body_of(path: Path, el: ET.Element) -> str:
    text = (el.findtext("socket_parent_frame") or el.findtext("body") or "").strip()
    if not text:
        raise MotionFileError(
            path, f"marker {el.get('name')!r}", "a <body> or <socket_parent_frame>"
        )
    return text.rstrip("/").split("/")[-1]


def read_marker_set(path: str | Path) -> tuple[MarkerSpec, ...]:
    """The markers of a MarkerSet file (or of an .osim's MarkerSet)."""
    path = Path(path)
    try:
        root = ET.parse(path).getroot()
    except (ET.ParseError, OSError) as exc:
        raise MotionFileError(path, "XML", f"a readable MarkerSet file ({exc})") from None
    mset = root if root.tag == "MarkerSet" else root.find(".//MarkerSet")
    if mset is None:
        raise MotionFileError(path, "root", "a <MarkerSet> element")
    out = []
    for el in mset.iter("Marker"):
        text = (el.findtext("location") or "0 0 0").split()
        try:
            location = np.array([float(v) for v in text])
        except ValueError:
            location = np.array([])
        if location.shape != (3,):
            raise MotionFileError(path, f"<location> of marker {el.get('name')!r}", "3 numbers")
        fixed = (el.findtext("fixed") or "false").strip().lower() == "true"
        out.append(MarkerSpec(el.get("name", ""), _body_of(path, el), location, fixed))
    return tuple(out)


def place_marker_set(model: OsimModel, markers, source: str | Path = "<markers>") -> OsimModel:
    """A copy of ``model`` with ``markers`` (MarkerSpec) replacing those of the same name and
    the others added (MotionFileError for a marker on a body the model does not have)."""
    out = copy.deepcopy(model)
    bodies = list(out.bodies)
    placed = {n: (n, b, loc) for n, b, loc in out.markers}
    for m in markers:
        if m.body not in out.bodies:
            raise MotionFileError(
                source, f"body {m.body!r} of marker {m.name!r}",
                f"a body of model {model.name!r}", close_names(m.body, bodies),
            )  # fmt: skip
        placed[m.name] = (m.name, m.body, np.array(m.location_m, dtype=float))
    out.markers = list(placed.values())
    return out


def with_markers(model, markers) -> object:
    """A copy of a pedspine :class:`~pedspine.model.Model` whose markers are ``markers``
    ((name, body, location in the body's frame, m) tuples)."""
    import dataclasses

    from ..sidecar import MarkerSpec as SidecarMarker

    specs = tuple(SidecarMarker(n, b, np.array(loc, dtype=float)) for n, b, loc in markers)
    sidecar = dataclasses.replace(model.sidecar, markers=specs)
    return dataclasses.replace(model, sidecar=sidecar)


def place_marker_set_on_model(model, markers, source: str | Path = "<markers>"):
    """A copy of a pedspine model with a MarkerSet's markers (MarkerSpec) replacing those of
    the same name and the others added (MotionFileError for a body the model lacks)."""
    bodies = list(model.bodies)
    placed = {m.name: (m.name, m.link, m.location_m) for m in model.sidecar.markers}
    for m in markers:
        if m.body not in bodies:
            raise MotionFileError(
                source, f"body {m.body!r} of marker {m.name!r}",
                f"a body of model {model.name!r}", close_names(m.body, bodies),
            )  # fmt: skip
        placed[m.name] = (m.name, m.body, np.array(m.location_m, dtype=float))
    return with_markers(model, list(placed.values()))
