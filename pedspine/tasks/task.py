"""Tasks as data: one TOML file per simulation under ``tables/tasks/``, checked against
``tables/tasks/schema.json`` and typed here.

A task names its posture by Tables A6-A8 rows (:func:`pedspine.models.paper_tables.
validation_posture_deg`, so no angle is retyped), its external loads and supports by a named
point (``tables/task_points.csv``), a marker or a body point, its reserve policy and the outputs
that matter. ``load_task(name)`` reads a shipped task (or one of user task folders:
``load_task(name, folders)``); ``load_task_file(path)`` any file.
"""

from __future__ import annotations

import math
import os
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..data import tables_dir
from ..exceptions import InvalidValueError, PedspineError, TaskFileError, UnknownNameError
from ..models.paper_tables import IdpTask, idp_tasks, validation_posture_deg
from ..statics.loads import HeldMass, PointForce
from ..statics.reserves import PAPER_POINT_ACTUATOR_MAX_FORCE_N, PointActuator
from .points import task_point, task_point_specs
from .schema import validate_task_data

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

#: Unit vectors of the named directions, ground (or body) axes: x anterior, y up, z right.
DIRECTIONS = {
    "anterior": (1.0, 0.0, 0.0),
    "posterior": (-1.0, 0.0, 0.0),
    "superior": (0.0, 1.0, 0.0),
    "inferior": (0.0, -1.0, 0.0),
    "right": (0.0, 0.0, 1.0),
    "left": (0.0, 0.0, -1.0),
}
#: Tables A6-A8 print the elbow coordinate as ``elbow_flexion_?``; the base models' arms (the
#: cyclist model's, after Saul et al. 2015) call it ``elbow_flex_?``.
PRINTED_COORDINATES = {"elbow_flexion_r": "elbow_flex_r", "elbow_flexion_l": "elbow_flex_l"}
RESERVE_MODES = ("all", "feasibility")
_SEPARATORS = ("/", os.sep, os.altsep)


def tasks_dir() -> Path:
    return tables_dir() / "tasks"


@dataclass(frozen=True)
class Where:
    """A point on a body: a named task point, a marker, or a body and a point in its frame."""

    point: str | None = None
    marker: str | None = None
    body: str | None = None
    point_m: tuple[float, float, float] | None = None

    def resolve(self, model) -> tuple[str, tuple[float, float, float]]:
        """(body, point in the body frame, m) on ``model``."""
        if self.point is not None:
            body, p = task_point(model, self.point)
            return body, tuple(float(v) for v in p)  # type: ignore[return-value]
        if self.marker is not None:
            markers = {m.name: m for m in model.sidecar.markers}
            if self.marker not in markers:
                raise UnknownNameError("marker", self.marker, markers)
            mk = markers[self.marker]
            return mk.link, tuple(float(v) for v in mk.location_m)  # type: ignore[return-value]
        return str(self.body), self.point_m or (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class LoadSpec:
    """An external load: a force of ``force_N`` along ``direction`` (unit, ground or body
    axes), or a held mass of ``mass_kg``; ``scaled`` loads are multiplied by ``load_scale``."""

    name: str
    where: Where
    force_N: float | None
    direction: tuple[float, float, float] | None
    frame: str
    mass_kg: float | None
    scaled: bool
    body_weight: bool = False

    def to_load(self, model, scale: float = 1.0) -> PointForce | HeldMass:
        body, point = self.where.resolve(model)
        factor = scale if self.scaled else 1.0
        if self.mass_kg is not None:
            return HeldMass(body, point, self.mass_kg * factor)
        magnitude_N = self.force_N
        if self.body_weight:  # the body's own weight, at its centre of mass
            model.body_frame_id(body)  # an unknown body: UnknownNameError with close names
            mass_kg, point = model.body_mass_properties[body]
            point = tuple(float(v) for v in point)
            magnitude_N = mass_kg * float(np.linalg.norm(model.pin_model.gravity.linear))
        force = np.asarray(self.direction) * (magnitude_N * factor)  # type: ignore[operator]
        return PointForce(body, point, tuple(force), self.frame)  # type: ignore[arg-type]


@dataclass(frozen=True)
class SupportSpec:
    """A support (point actuator), as :class:`~pedspine.statics.reserves.PointActuator`."""

    name: str
    where: Where
    max_force_N: float
    axis_bounds_N: dict[str, tuple[float, float]]

    def to_actuator(self, model) -> PointActuator:
        body, point = self.where.resolve(model)
        return PointActuator(self.name, body, point, self.max_force_N, self.axis_bounds_N)


@dataclass(frozen=True)
class PostureRow:
    study: str
    task: str
    ages: tuple[int, int] | None


@dataclass(frozen=True)
class StrengthSpec:
    """Maximal strength: ``load``'s magnitude is raised by ``step_N`` up to ``max_N``; the step
    protocol stops after ``consecutive_failures`` failures in a row."""

    load: str
    step_N: float
    max_N: float
    consecutive_failures: int


@dataclass(frozen=True)
class Task:
    """One task file, typed (see ``tables/tasks/schema.json`` for the meaning of each key)."""

    name: str
    path: Path
    title: str
    study: str
    source: str
    notes: str
    table2: tuple[str, int] | None
    posture_rows: tuple[PostureRow, ...]
    posture_extra_deg: dict[str, float]
    posture_clamp: bool
    loads: tuple[LoadSpec, ...]
    supports: tuple[SupportSpec, ...]
    reserve_mode: str
    reserve_keep: tuple[str, ...]
    reserve_keep_reason: str
    spinal_levels: tuple[str, ...]
    muscle_groups: tuple[str, ...]
    strength: StrengthSpec | None
    muscle_levels: tuple[str, ...] = ()

    def posture_row(self, age_years: int | None = None) -> PostureRow:
        """The Tables A6-A8 row for a model of ``age_years`` (None: the last row)."""
        if age_years is not None:
            for row in self.posture_rows:
                if row.ages is None or row.ages[0] <= age_years <= row.ages[1]:
                    return row
        return self.posture_rows[-1]

    def posture_deg(self, age_years: int | None = None) -> dict[str, float]:
        """Coordinate values (deg, m) by the model's coordinate names."""
        row = self.posture_row(age_years)
        printed = validation_posture_deg(row.study, row.task)
        out = {PRINTED_COORDINATES.get(k, k): v for k, v in printed.items()}
        out.update(self.posture_extra_deg)
        return out

    def table2_task(self) -> IdpTask | None:
        if self.table2 is None:
            return None
        region, number = self.table2
        return next(t for t in idp_tasks(region) if t.number == number)

    def load(self, name: str) -> LoadSpec:
        for spec in self.loads:
            if spec.name == name:
                return spec
        raise UnknownNameError(f"load of task {self.name!r}", name, [s.name for s in self.loads])


# --- reading -------------------------------------------------------------------------------


def task_files(folders: Sequence[str | Path] = ()) -> dict[str, Path]:
    """Task name -> file: the library's ``tables/tasks/*.toml``, then the ``*.toml`` of each
    user task folder in ``folders`` (a name is a file's stem). A user file whose name is taken
    (by the library or an earlier folder) is left out: :func:`task_name_clashes` lists it.

    Raises:
        InvalidValueError: a folder that does not exist.
    """
    return _scan(tuple(Path(f) for f in folders))[0]


def task_name_clashes(folders: Sequence[str | Path] = ()) -> dict[str, TaskFileError]:
    """Name -> the error of a user task file whose name another task file already has."""
    return _scan(tuple(Path(f) for f in folders))[1]


def _scan(folders: tuple[Path, ...]) -> tuple[dict[str, Path], dict[str, TaskFileError]]:
    files = {p.stem: p for p in sorted(tasks_dir().glob("*.toml"))}
    clashes: dict[str, TaskFileError] = {}
    for folder in folders:
        if not folder.is_dir():
            raise InvalidValueError(
                "task folder", str(folder), "an existing folder of *.toml files"
            )
        for path in sorted(folder.glob("*.toml")):
            if path.stem in files:
                expected = (
                    f"a name no other task has ({path.stem!r} is {files[path.stem]}): rename it"
                )
                clashes.setdefault(path.stem, TaskFileError(path, "", expected))
            else:
                files[path.stem] = path
    return files, clashes


def task_names(folders: Sequence[str | Path] = ()) -> tuple[str, ...]:
    """Names of the shipped tasks (the stems of ``tables/tasks/*.toml``) and of the tasks in the
    user task folders ``folders``, sorted."""
    return tuple(sorted(task_files(folders)))


def load_task(name: str, folders: Sequence[str | Path] = ()) -> Task:
    """The task ``name`` of the library or of the user task folders ``folders`` (see
    :func:`task_names`).

    Raises:
        UnknownNameError: no task has that name (close names suggested).
        TaskFileError: its file is malformed, or two task files have that name.
    """
    files, clashes = _scan(tuple(Path(f) for f in folders))
    if name in clashes:
        raise clashes[name]
    if name not in files:
        raise UnknownNameError("task", name, sorted(files))
    return load_task_file(files[name])


def find_task(task: str | Path, folders: Sequence[str | Path] = ()) -> Task:
    """A task by name (:func:`load_task`) or, when ``task`` ends in ``.toml`` or names a
    folder (a path separator), by its file."""
    if str(task).endswith(".toml") or any(sep and sep in str(task) for sep in _SEPARATORS):
        path = Path(task)
        if not path.is_file():
            raise TaskFileError(path, "", "an existing task file (TOML)")
        return load_task_file(path)
    return load_task(str(task), folders)


def load_task_file(path: str | Path) -> Task:
    """Read, validate and type one task file.

    Raises:
        TaskFileError: the file does not parse, does not match the schema, or names a point,
            posture row or Table 2 row that does not exist (the error names file and key).
    """
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise TaskFileError(path, "", f"valid TOML ({exc})") from None
    except UnicodeDecodeError as exc:
        raise TaskFileError(path, "", f"UTF-8 text ({exc.reason} at byte {exc.start})") from None
    validate_task_data(data, path)
    return _task(data, path)


def _where(data: dict, path: Path, key: str) -> Where:
    given = [k for k in ("point", "marker", "body") if k in data]
    if len(given) != 1:
        raise TaskFileError(path, key, "exactly one of point, marker or body", given or None)
    if "point_m" in data and "body" not in data:
        raise TaskFileError(path, f"{key}.point_m", "point_m only with body (m, body frame)")
    if "point" in data and data["point"] not in task_point_specs():
        expected = "a point of tables/task_points.csv: " + ", ".join(task_point_specs())
        raise TaskFileError(path, f"{key}.point", expected, data["point"])
    vec = data.get("point_m")
    return Where(data.get("point"), data.get("marker"), data.get("body"), vec and tuple(vec))


def _direction(data: dict, path: Path, key: str) -> tuple[float, float, float]:
    if ("direction" in data) == ("direction_vector" in data):
        raise TaskFileError(path, key, "exactly one of direction or direction_vector")
    d = np.asarray(
        DIRECTIONS[data["direction"]] if "direction" in data else data["direction_vector"]
    )
    if not np.linalg.norm(d) > 0:
        raise TaskFileError(path, f"{key}.direction_vector", "a non-zero vector", list(d))
    d = d / np.linalg.norm(d)
    if ("tilt_deg" in data) != ("tilt_toward" in data):
        raise TaskFileError(path, key, "tilt_deg and tilt_toward together")
    if "tilt_deg" in data:
        toward = np.asarray(DIRECTIONS[data["tilt_toward"]])
        if abs(toward @ d) > 1e-12:
            raise TaskFileError(
                path,
                f"{key}.tilt_toward",
                "a direction perpendicular to the force's",
                data["tilt_toward"],
            )
        t = math.radians(data["tilt_deg"])
        d = math.cos(t) * d + math.sin(t) * toward
    return tuple(float(v) for v in d)  # type: ignore[return-value]


def _magnitude(data: dict, path: Path, key: str, table2: IdpTask | None) -> dict:
    kinds = ("force_N", "force_from_table2", "mass_kg", "body_weight")
    given = [k for k in kinds if k in data]
    if len(given) != 1:
        raise TaskFileError(path, key, f"exactly one of {', '.join(kinds)}", given)
    if "mass_kg" in data:
        return {"mass_kg": float(data["mass_kg"]), "force_N": None, "direction": None}
    if "body_weight" in data:
        if "body" not in data or "point_m" in data:
            raise TaskFileError(
                path, f"{key}.body_weight", "a body and no point_m (it acts at the body's CoM)"
            )
        direction = _direction(data, path, key)
        return {"mass_kg": None, "force_N": None, "direction": direction, "body_weight": True}
    if "force_from_table2" in data:
        if table2 is None or table2.force_per_point_N is None:
            raise TaskFileError(
                path, f"{key}.force_from_table2", "a table2 row with a force (task key table2)"
            )
        force = table2.force_per_point_N
    else:
        force = float(data["force_N"])
    return {"mass_kg": None, "force_N": force, "direction": _direction(data, path, key)}


def _load(data: dict, path: Path, key: str, table2: IdpTask | None) -> LoadSpec:
    return LoadSpec(
        name=data["name"],
        where=_where(data, path, key),
        frame=data.get("frame", "ground"),
        scaled=data.get("scaled", True),
        **_magnitude(data, path, key, table2),
    )


def _support(data: dict, path: Path, key: str) -> SupportSpec:
    bounds = {a: (float(v[0]), float(v[1])) for a, v in data.get("axis_bounds_N", {}).items()}
    return SupportSpec(
        data["name"],
        _where(data, path, key),
        float(data.get("max_force_N", PAPER_POINT_ACTUATOR_MAX_FORCE_N)),
        bounds,
    )


def _posture_rows(data: dict, path: Path) -> tuple[PostureRow, ...]:
    rows = []
    for i, row in enumerate(data["table"]):
        try:
            validation_posture_deg(row["study"], row["task"])
        except PedspineError as exc:
            raise TaskFileError(
                path, f"posture.table[{i}]", f"a Tables A6-A8 row ({exc})"
            ) from None
        ages = tuple(row["ages"]) if "ages" in row else None
        rows.append(PostureRow(row["study"], row["task"], ages))  # type: ignore[arg-type]
    return tuple(rows)


def _table2(data: dict, path: Path) -> IdpTask | None:
    if "table2" not in data:
        return None
    region, number = data["table2"]["region"], data["table2"]["number"]
    found = [t for t in idp_tasks(region) if t.number == number]
    if not found:
        raise TaskFileError(path, "table2.number", f"a task number of Table 2's {region}", number)
    return found[0]


def _strength(data: dict, path: Path, loads: tuple[LoadSpec, ...]) -> StrengthSpec | None:
    if "strength" not in data:
        return None
    s = data["strength"]
    forces = [spec.name for spec in loads if spec.force_N is not None]
    if s["load"] not in forces:
        raise TaskFileError(path, "strength.load", f"the name of a force load: {forces}", s["load"])
    return StrengthSpec(
        s["load"], float(s.get("step_N", 10.0)), float(s.get("max_N", 5000.0)),
        int(s.get("consecutive_failures", 3)),
    )  # fmt: skip


def _task(data: dict, path: Path) -> Task:
    table2 = _table2(data, path)
    loads = tuple(
        _load(d, path, f"loads[{i}]", table2) for i, d in enumerate(data.get("loads", []))
    )
    supports = tuple(
        _support(d, path, f"supports[{i}]") for i, d in enumerate(data.get("supports", []))
    )
    for what, specs in (("loads", loads), ("supports", supports)):
        names = [s.name for s in specs]
        if len(set(names)) != len(names):
            raise TaskFileError(path, what, "unique names", names)
    reserves, outputs = data.get("reserves", {}), data.get("outputs", {})
    return Task(
        name=path.stem,
        path=path,
        title=data["title"],
        study=data["study"],
        source=data["source"],
        notes=data.get("notes", ""),
        table2=(table2.region, table2.number) if table2 else None,
        posture_rows=_posture_rows(data["posture"], path),
        posture_extra_deg=dict(data["posture"].get("degrees", {})),
        posture_clamp=bool(data["posture"].get("clamp", False)),
        loads=loads,
        supports=supports,
        reserve_mode=reserves.get("mode", "all"),
        reserve_keep=tuple(reserves.get("keep", ())),
        reserve_keep_reason=reserves.get("keep_reason", ""),
        spinal_levels=tuple(outputs.get("spinal_levels", ())),
        muscle_groups=tuple(outputs.get("muscle_groups", ())),
        strength=_strength(data, path, loads),
        muscle_levels=tuple(outputs.get("muscle_levels", ())),
    )
