"""Sweep specs (a TOML file or a Python dict) and their expansion into cases.

A spec::

    sexes = ["male", "female"]
    ages_years = [6, 7.5, 12]        # fractional ages allowed
    height_m = 1.25                  # optional subject height(s); a number or a list
    mass_kg = [24.0, 30.0]           # optional subject mass(es)
    allow_unusual_size = false       # optional: true builds sizes outside the plausible range
    symmetric = false                # optional: true builds left-right symmetric models
    tasks = ["standing"]

    [parameters]                     # knobs of tables/sweep_knobs.csv
    load_scale = [0.5, 1.0, 2.0]     # a number or a list: crossed with everything (grid)
    "csa_scale.ES" = 1.2
    mms_N_per_cm2 = { distribution = "normal", mean = 100, sd = 20, low = 40, high = 160 }

    [sampling]                       # required when a parameter has a distribution
    method = "monte_carlo"           # or "latin_hypercube"
    samples = 50
    seed = 1

The cases are the Cartesian product sexes x ages x heights x masses x tasks x grid values x
samples, in that order; the same ``samples`` draws (common random numbers) go with every grid
point. Every key is checked, knob names against the registry (:mod:`.knobs`), and all values
against the knob's range when the spec is parsed: nothing runs from a spec that is refused.
Ages must be the models' (6-18 years, :data:`pedspine.models.recipe.AGE_MIN_YEARS` ...), and
every subject (sex x age x height x mass) plausible for its age and sex, as
:func:`pedspine.load_model` requires (:mod:`pedspine.models.plausible`: WHO 2007 growth
reference; a size not given is the tables'), unless ``allow_unusual_size = true``.
A case's id is a hash of its inputs only (not of its position, the seed or the spec), so equal
inputs give equal ids in any spec.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

from ..exceptions import ImplausibleSizeError, SweepSpecError, close_names
from ..models.plausible import check_subject_size
from ..models.recipe import AGE_MAX_YEARS, AGE_MIN_YEARS
from . import knobs as knob_registry
from .sampling import METHODS, Distribution, draw, parse_distribution

SEXES = ("male", "female")
TOP_KEYS = (
    "name",
    "sexes",
    "ages_years",
    "height_m",
    "mass_kg",
    "allow_unusual_size",
    "symmetric",
    "tasks",
    "parameters",
    "sampling",
)
REQUIRED = ("sexes", "ages_years", "tasks")
SAMPLING_KEYS = ("method", "samples", "seed")


@dataclass(frozen=True)
class Case:
    """One simulation of a sweep: a subject, a task and a value of every swept knob."""

    sex: str
    age_years: float
    height_m: float | None
    mass_kg: float | None
    task: str
    parameters: tuple[tuple[str, float], ...] = ()  # sorted by knob name
    #: build a subject size outside the plausible range (not an input: not in the id)
    allow_unusual_size: bool = field(default=False, compare=False)
    #: build the model left-right symmetric (``load_model(..., symmetric=True)``): an input,
    #: in the id when set
    symmetric: bool = False

    def __post_init__(self) -> None:
        # numbers as floats and parameters sorted, so that equal inputs hash equally
        for name in ("age_years", "height_m", "mass_kg"):
            value = getattr(self, name)
            if value is not None:
                object.__setattr__(self, name, float(value))
        params = tuple(sorted((str(n), float(v)) for n, v in dict(self.parameters).items()))
        object.__setattr__(self, "parameters", params)

    def inputs(self) -> dict[str, object]:
        """The inputs as a flat dict (parameter names as keys), in a fixed key order."""
        base = {
            "sex": self.sex,
            "age_years": self.age_years,
            "height_m": self.height_m,
            "mass_kg": self.mass_kg,
            "task": self.task,
        }
        if self.symmetric:  # only when set: the ids of other cases stay as they were
            base["symmetric"] = True
        return {**base, **dict(self.parameters)}

    @cached_property
    def case_id(self) -> str:
        """16 hex digits of the SHA-256 of the canonical JSON of the inputs."""
        text = json.dumps(self.inputs(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    def knob_values(self, kind: str) -> dict[str, float]:
        """The swept knobs of one kind (``model_strength``, ``model_geometry``, ``task``)."""
        registry = knob_registry.knobs()
        return {n: v for n, v in self.parameters if registry[n].kind == kind}

    def parameter(self, name: str) -> float:
        """A knob's value in this case, or its registered default when not swept."""
        return dict(self.parameters).get(name, knob_registry.knob(name).default)

    @property
    def model_key(self) -> tuple:
        """What decides the model to build or load (subject and geometry knobs): the key of the
        per-process model cache."""
        geometry = tuple(sorted(self.knob_values("model_geometry").items()))
        return (self.sex, self.age_years, self.height_m, self.mass_kg, geometry, self.symmetric)


@dataclass(frozen=True)
class SweepSpec:
    """A parsed, checked sweep spec; :meth:`cases` expands it (deterministically)."""

    sexes: tuple[str, ...]
    ages_years: tuple[float, ...]
    heights_m: tuple[float | None, ...]
    masses_kg: tuple[float | None, ...]
    tasks: tuple[str, ...]
    grid: tuple[tuple[str, tuple[float, ...]], ...] = ()
    distributions: tuple[tuple[str, Distribution], ...] = ()
    method: str | None = None
    samples: int = 1
    seed: int | None = None
    name: str = "sweep"
    draws: tuple[tuple[str, tuple[float, ...]], ...] = field(default=(), compare=False)
    allow_unusual_size: bool = False
    symmetric: bool = False

    def cases(self) -> list[Case]:
        """Every case, in expansion order (see the module docstring)."""
        grid_names = [n for n, _ in self.grid]
        draw_names = [n for n, _ in self.draws]
        draw_columns = [v for _, v in self.draws]
        out = []
        for sex, age, height, mass, task, *values in itertools.product(
            self.sexes,
            self.ages_years,
            self.heights_m,
            self.masses_kg,
            self.tasks,
            *(v for _, v in self.grid),
        ):
            for i in range(self.samples):
                params = dict(zip(grid_names, values, strict=True))
                params.update({n: col[i] for n, col in zip(draw_names, draw_columns, strict=True)})
                params_ = tuple(sorted(params.items()))
                case = Case(
                    sex, age, height, mass, task, params_, self.allow_unusual_size, self.symmetric
                )
                out.append(case)
        return out

    @property
    def n_cases(self) -> int:
        n = len(self.sexes) * len(self.ages_years) * len(self.heights_m) * len(self.masses_kg)
        return n * len(self.tasks) * math.prod(len(v) for _, v in self.grid) * self.samples

    def parameter_names(self) -> tuple[str, ...]:
        return tuple(sorted([n for n, _ in self.grid] + [n for n, _ in self.distributions]))

    def to_dict(self) -> dict:
        """The spec as the dict :func:`parse_spec` reads (canonical: knob names, floats, sorted
        parameters); ``parse_spec(spec.to_dict()) == spec``."""
        out: dict = {
            "name": self.name,
            "sexes": list(self.sexes),
            "ages_years": list(self.ages_years),
        }
        for key, values in (("height_m", self.heights_m), ("mass_kg", self.masses_kg)):
            if values != (None,):
                out[key] = list(values)
        if self.allow_unusual_size:  # only when set: the specs without it keep their hash
            out["allow_unusual_size"] = True
        if self.symmetric:
            out["symmetric"] = True
        out["tasks"] = list(self.tasks)
        params: dict = {n: list(v) for n, v in self.grid}
        params.update(
            {n: {"distribution": d.kind, **dict(d.params)} for n, d in self.distributions}
        )
        if params:
            out["parameters"] = dict(sorted(params.items()))
        if self.method is not None:
            out["sampling"] = {"method": self.method, "samples": self.samples, "seed": self.seed}
        return out

    def sha256(self) -> str:
        """SHA-256 (hex) of :meth:`to_dict` without ``name`` as sorted compact JSON: equal for
        specs that give the same cases, whatever their TOML layout or name."""
        spec = {k: v for k, v in self.to_dict().items() if k != "name"}
        text = json.dumps(spec, sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()


def _number(key: str, value: object, *, positive: bool = False) -> float:
    ok = not isinstance(value, bool) and isinstance(value, int | float) and math.isfinite(value)
    if not ok or (positive and value <= 0):
        expected = "a finite number > 0" if positive else "a finite number"
        raise SweepSpecError(key, f"{value!r} is not a valid value", expected)
    return float(value)


def _values(key: str, value: object, *, positive: bool = False) -> tuple[float, ...]:
    """A number or a non-empty list of distinct numbers, as floats."""
    items = value if isinstance(value, list | tuple) else [value]
    if not items:
        raise SweepSpecError(key, "is an empty list", "a number or a non-empty list of numbers")
    out = tuple(_number(f"{key}[{i}]", v, positive=positive) for i, v in enumerate(items))
    if len(set(out)) != len(out):
        raise SweepSpecError(key, f"repeats a value in {list(out)}", "distinct values")
    return out


def _ages(value: object) -> tuple[float, ...]:
    """The ages (years), each within the models' range."""
    ages = _values("ages_years", value, positive=True)
    for i, age in enumerate(ages):
        if not AGE_MIN_YEARS <= age <= AGE_MAX_YEARS:
            raise SweepSpecError(
                f"ages_years[{i}]",
                f"{age:g} years is outside the models' ages",
                f"ages from {AGE_MIN_YEARS} to {AGE_MAX_YEARS} years (fractional allowed)",
            )
    return ages


def _flag(key: str, value: object) -> bool:
    if not isinstance(value, bool):
        raise SweepSpecError(key, f"{value!r} is not true or false", "true | false")
    return value


def _check_subject(sex: str, age: float, sizes: tuple, indices: tuple[int, int]) -> None:
    """One subject's size against the plausible range (``sizes``: height, mass or None)."""
    try:
        check_subject_size(sex, age, *sizes)
    except ImplausibleSizeError as exc:
        on_mass = exc.what == "mass_kg" and sizes[1] is not None
        key = f"mass_kg[{indices[1]}]" if on_mass else f"height_m[{indices[0]}]"
        hint = f"; {exc.hint}" if exc.hint else ""
        raise SweepSpecError(
            key,
            f"{exc.what} {exc.value:g} {exc.unit} is implausible for {exc.subject}{hint}",
            f"{exc.expected}, or allow_unusual_size = true for an unusual subject",
        ) from None


def _check_subjects(sexes, ages, heights, masses) -> None:
    """Every sex x age x height x mass plausible (:mod:`pedspine.models.plausible`)."""
    if heights == (None,) and masses == (None,):
        return
    for sex, age in itertools.product(sexes, ages):
        for i, height in enumerate(heights):
            for j, mass in enumerate(masses):
                _check_subject(sex, age, (height, mass), (i, j))


def _names(key: str, value: object, allowed: tuple[str, ...] | None = None) -> tuple[str, ...]:
    items = value if isinstance(value, list | tuple) else [value]
    if not items or not all(isinstance(v, str) and v for v in items):
        raise SweepSpecError(key, f"{value!r} is not a list of names", "a non-empty list of names")
    for v in items:
        if allowed is not None and v not in allowed:
            raise SweepSpecError(
                key, f"{v!r} is not accepted", " | ".join(allowed), close_names(v, list(allowed))
            )
    if len(set(items)) != len(items):
        raise SweepSpecError(key, f"repeats a name in {list(items)}", "distinct names")
    return tuple(items)


def _check_keys(where: str, entry: Mapping, allowed: tuple[str, ...]) -> None:
    for key in entry:
        if key not in allowed:
            full = f"{where}.{key}" if where else str(key)
            raise SweepSpecError(
                full, "is not a known key", ", ".join(allowed), close_names(str(key), list(allowed))
            )


def _knob(key: str, name: str) -> knob_registry.Knob:
    registry = knob_registry.knobs()
    if name not in registry:
        raise SweepSpecError(
            key,
            f"{name!r} is not a registered knob",
            f"one of the {len(registry)} knobs of tables/sweep_knobs.csv",
            close_names(name, list(registry)),
        )
    return registry[name]


def _check_range(key: str, knob: knob_registry.Knob, values, hint: str = "") -> None:
    for v in values:
        if not knob.accepts(float(v)):
            raise SweepSpecError(
                key,
                f"value {float(v)!r} {knob.unit} is outside the knob's range",
                f"values in [{knob.low:g}, {knob.high:g}] {knob.unit}{hint}",
            )


def _parameters(entry: object) -> tuple[dict, dict]:
    """(grid: name -> values, distributions: name -> Distribution) of the parameters table."""
    if not isinstance(entry, Mapping):
        raise SweepSpecError("parameters", f"{entry!r} is not a table", "a table of knobs")
    grid, dists = {}, {}
    for name, value in entry.items():
        key = f"parameters.{name}"
        knob = _knob(key, str(name))
        if isinstance(value, Mapping):
            dists[knob.name] = parse_distribution(key, dict(value))
        else:
            grid[knob.name] = _values(key, value)
            _check_range(key, knob, grid[knob.name])
    return grid, dists


def _sampling(entry: object, has_distributions: bool) -> tuple[str | None, int, int | None]:
    if entry is None:
        if has_distributions:
            raise SweepSpecError(
                "sampling", "is missing", "a [sampling] table (method, samples, seed)"
            )
        return None, 1, None
    if not isinstance(entry, Mapping):
        raise SweepSpecError("sampling", f"{entry!r} is not a table", "method, samples, seed")
    if not has_distributions:
        raise SweepSpecError(
            "sampling",
            "is given but no parameter has a distribution",
            "a parameter given as {distribution = ...}",
        )
    _check_keys("sampling", entry, SAMPLING_KEYS)
    for key in SAMPLING_KEYS:
        if key not in entry:
            raise SweepSpecError(f"sampling.{key}", "is missing", "method, samples and seed")
    method = entry["method"]
    if method not in METHODS:
        raise SweepSpecError(
            "sampling.method",
            f"{method!r} is not a method",
            " | ".join(METHODS),
            close_names(str(method), list(METHODS)),
        )
    for key in ("samples", "seed"):
        v = entry[key]
        if isinstance(v, bool) or not isinstance(v, int) or v < (1 if key == "samples" else 0):
            raise SweepSpecError(
                f"sampling.{key}",
                f"{v!r} is not valid",
                "an integer >= 1" if key == "samples" else "an integer >= 0",
            )
    return method, entry["samples"], entry["seed"]


def _draws(dists: dict, method, samples, seed) -> tuple:
    if not dists:
        return ()
    drawn = draw(dists, method, samples, seed)
    for name, values in drawn.items():
        hint = " (truncate the distribution with low/high)"
        _check_range(f"parameters.{name}", knob_registry.knob(name), values, hint)
    return tuple((n, tuple(float(x) for x in v)) for n, v in sorted(drawn.items()))


def parse_spec(source: Mapping | str | Path | SweepSpec) -> SweepSpec:
    """A checked spec from a dict, a TOML file path, or a spec (returned as is).

    Raises:
        SweepSpecError: a malformed spec, an unknown knob, an age outside the models' or an
            implausible subject size, naming the dotted key, the value and what is accepted.
    """
    if isinstance(source, SweepSpec):
        return source
    if isinstance(source, str | Path):
        return parse_spec(read_toml(Path(source)))
    if not isinstance(source, Mapping):
        raise SweepSpecError("(spec)", f"{type(source).__name__} given", "a dict or a TOML path")
    _check_keys("", source, TOP_KEYS)
    for key in REQUIRED:
        if key not in source:
            raise SweepSpecError(key, "is missing", f"every spec has {', '.join(REQUIRED)}")
    grid, dists = _parameters(source.get("parameters", {}))
    method, samples, seed = _sampling(source.get("sampling"), bool(dists))
    optional = {
        k: _values(k, source[k], positive=True) if k in source else (None,)
        for k in ("height_m", "mass_kg")
    }
    sexes = _names("sexes", source["sexes"], SEXES)
    ages = _ages(source["ages_years"])
    unusual = _flag("allow_unusual_size", source.get("allow_unusual_size", False))
    if not unusual:
        _check_subjects(sexes, ages, optional["height_m"], optional["mass_kg"])
    return SweepSpec(
        sexes=sexes,
        ages_years=ages,
        heights_m=optional["height_m"],
        masses_kg=optional["mass_kg"],
        tasks=_names("tasks", source["tasks"]),
        grid=tuple(sorted(grid.items())),
        distributions=tuple(sorted(dists.items())),
        method=method,
        samples=samples,
        seed=seed,
        name=str(source.get("name", "sweep")),
        draws=_draws(dists, method, samples, seed),
        allow_unusual_size=unusual,
        symmetric=_flag("symmetric", source.get("symmetric", False)),
    )


def read_toml(path: Path) -> dict:
    """The TOML file as a dict (a missing or unreadable file is a SweepSpecError)."""
    try:
        import tomllib
    except ModuleNotFoundError:  # Python 3.10
        import tomli as tomllib  # type: ignore[no-redef]
    try:
        with path.open("rb") as fh:
            return tomllib.load(fh)
    except OSError as exc:
        raise SweepSpecError(
            "spec file", f"{str(path)!r} cannot be read ({exc.strerror})", "a readable TOML file"
        ) from exc
    except tomllib.TOMLDecodeError as exc:
        raise SweepSpecError(str(path), f"is not valid TOML ({exc})", "a TOML file") from exc
