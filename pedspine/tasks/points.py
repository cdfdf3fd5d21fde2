"""Named anatomical points of the task library, derived from each model's own geometry.

``tables/task_points.csv`` gives every point a target body, a recipe and the recipe's result on
the adult male base model (m, in the target body's frame) for reading. The recipe, not the
printed numbers, is what :func:`task_point` evaluates, on the model at hand, so a scaled model
gets its own points. A recipe combines references evaluated in the ground frame at the model's
default pose (``model.pose()``):

* ``muscle:NAME:INDEX``: path point INDEX (0-based) of muscle NAME (an origin on a spinous
  process, an insertion on the rib cage...);
* ``marker:NAME``: a marker of the model;
* ``com:BODY``: the centre of mass of a body (its URDF ``<inertial>`` origin);
* ``point:NAME``: another point of the table.

Methods: ``mean`` (the average of the references) and ``lerp`` (``A + fraction (B - A)`` for the
two references A, B; ``fraction`` may be written ``2/3``). The result is expressed in the target
body's frame. ``python scripts/make_task_points.py`` rewrites the printed numbers.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from functools import cache

import numpy as np

from ..data import load_table
from ..exceptions import InvalidValueError, UnknownNameError

TABLE = "task_points"
METHODS = ("mean", "lerp")


@dataclass(frozen=True)
class TaskPointSpec:
    """One row of ``tables/task_points.csv``."""

    name: str
    body: str
    adult_male_m: tuple[float, float, float]
    method: str
    refs: tuple[str, ...]
    fraction: float | None
    derivation: str


def _fraction(text: object) -> float | None:
    if text in ("", None):
        return None
    return float(Fraction(str(text)))


@cache
def task_point_specs() -> dict[str, TaskPointSpec]:
    """Every row of ``tables/task_points.csv`` by point name."""
    out = {}
    for r in load_table(TABLE):
        spec = TaskPointSpec(
            name=str(r["name"]),
            body=str(r["body"]),
            adult_male_m=(float(r["x_m"]), float(r["y_m"]), float(r["z_m"])),  # type: ignore[arg-type]
            method=str(r["method"]),
            refs=tuple(str(r["refs"]).split()),
            fraction=_fraction(r["fraction"]),
            derivation=str(r["derivation"]),
        )
        if spec.method not in METHODS:
            raise InvalidValueError(f"method of task point {spec.name!r}", spec.method, METHODS)
        if spec.method == "lerp" and (len(spec.refs) != 2 or spec.fraction is None):
            raise InvalidValueError(
                f"task point {spec.name!r}", spec.refs, "two references and a fraction for lerp"
            )
        out[spec.name] = spec
    return out


def task_point_names() -> tuple[str, ...]:
    return tuple(task_point_specs())


def _com_in_body(model, body: str) -> np.ndarray:
    properties = model.body_mass_properties  # from the URDF, of a model made in memory too
    if body not in properties:
        raise UnknownNameError("body", body, model.bodies)
    return properties[body][1]


def _in_ground(placements: dict, body: str, local: np.ndarray) -> np.ndarray:
    T = placements[body]
    return T[:3, :3] @ local + T[:3, 3]


def _reference(model, placements: dict, ref: str) -> np.ndarray:
    kind, _, rest = ref.partition(":")
    if kind == "muscle":
        name, _, index = rest.rpartition(":")
        muscles = {m.name: m for m in model.sidecar.muscles}
        if name not in muscles:
            raise UnknownNameError("muscle", name, muscles)
        point = muscles[name].path[int(index)]
        return _in_ground(placements, point.link, np.asarray(point.location_m, dtype=float))
    if kind == "marker":
        markers = {m.name: m for m in model.sidecar.markers}
        if rest not in markers:
            raise UnknownNameError("marker", rest, markers)
        mk = markers[rest]
        return _in_ground(placements, mk.link, np.asarray(mk.location_m, dtype=float))
    if kind == "com":
        return _in_ground(placements, rest, _com_in_body(model, rest))
    if kind == "point":
        return _point_in_ground(model, placements, rest)
    raise InvalidValueError("task point reference", ref, "muscle:NAME:INDEX, marker:NAME, ...")


def _point_in_ground(model, placements: dict, name: str) -> np.ndarray:
    specs = task_point_specs()
    if name not in specs:
        raise UnknownNameError("task point", name, specs)
    spec = specs[name]
    refs = [_reference(model, placements, r) for r in spec.refs]
    if spec.method == "mean":
        return np.mean(refs, axis=0)
    return refs[0] + spec.fraction * (refs[1] - refs[0])  # type: ignore[operator]


def task_point(model, name: str) -> tuple[str, np.ndarray]:
    """(body, point in that body's frame, m) of task point ``name`` on ``model``."""
    placements = model.body_placements(model.pose())
    ground = _point_in_ground(model, placements, name)
    spec = task_point_specs()[name]
    T = placements[spec.body]
    return spec.body, T[:3, :3].T @ (ground - T[:3, 3])
