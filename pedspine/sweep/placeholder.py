"""PLACEHOLDER case runner: to be replaced by one built on ``pedspine.tasks.run_task``.

Until the task runner and the pediatric models exist, the default case runner of a sweep:

* uses ``pedspine.models.load_model(sex, age_years, height_m=, mass_kg=)`` when that function
  exists (looked up at run time, so it switches automatically), and otherwise the shipped adult
  base model of the case's sex (``Model.shipped("adult_male" / "adult_female")``), recording in
  the case's note that age, height and mass were ignored;
* knows one task, ``"standing"``: relaxed upright standing (the default pose) on four floor
  point actuators, with a mass of ``5 kg x load_scale`` carried 15 cm behind T6's origin (the
  worked example of ``docs/statics.md``, not a literature task);
* applies the strength knobs as per-fascicle max-force multipliers on the cached solver's
  capacity: ``csa_scale.<GROUP>`` on the fascicles of that group (``tables/muscle_taxonomy.csv``),
  ``mms_N_per_cm2 / default`` on every trunk fascicle;
* refuses geometry knobs (``alignment_offset_deg.*``) before any case runs: it cannot rebuild
  models;
* returns the compression and anterior-posterior shear at L4/L5 and L5/S1, the body weight and
  the largest activation; status ``warning`` (with the problems in the note) when
  ``result.check()`` is not empty, ``unsolved`` when the QP did not solve.

Each worker thread loads each model and makes its solver once (:mod:`.cache`); every case is
solved from a cold start, so that a case's result does not depend on the cases a worker solved
before it (the executors then give identical tables).
"""

from __future__ import annotations

import importlib

import numpy as np

from ..exceptions import SweepSpecError
from . import cache
from .knobs import knobs_of_kind
from .records import CaseOutputs, Output
from .spec import Case, SweepSpec
from .strength import fascicle_groups, strength_multipliers

TASKS = ("standing",)
BACK_LOAD_KG = 5.0  # docs/statics.md worked example
BACK_LOAD_BODY = "thoracic6"
BACK_LOAD_POINT_M = (-0.15, 0.0, 0.0)
LEVELS = ("L4/L5", "L5/S1")
FLOOR = (("heel", (0.0, -0.02, 0.0)), ("toe", (0.18, -0.02, 0.0)))


def _load_model_function():
    """``pedspine.models.load_model`` if it exists, else None."""
    try:
        module = importlib.import_module("pedspine.models")
    except ImportError:
        return None
    return getattr(module, "load_model", None)


def _model_source(case: Case) -> tuple[tuple, str]:
    """(cache key of the model a case runs on, note of what was ignored)."""
    if _load_model_function() is not None:
        return ("load_model", case.model_key), ""
    name = f"adult_{case.sex}"
    ignored = "age" + (", height" if case.height_m else "") + (", mass" if case.mass_kg else "")
    return ("shipped", name), f"{ignored} ignored: shipped {name} (no pedspine.models.load_model)"


def _build(key: tuple, case: Case):
    """The model of a cache key (see :func:`_model_source`)."""
    from ..model import Model

    if key[0] == "shipped":
        return Model.shipped(key[1])
    load_model = _load_model_function()
    return load_model(case.sex, case.age_years, height_m=case.height_m, mass_kg=case.mass_kg)


class _Solver:
    """A model's static optimisation with its base max forces and fascicle groups."""

    def __init__(self, model):
        from ..statics.reserves import PointActuator
        from ..statics.static_optimization import StaticOptimization

        floor = [PointActuator(f"{w}_{s}", f"calcn_{s}", p) for s in "rl" for w, p in FLOOR]
        self.so = StaticOptimization(model, point_actuators=floor)
        self.q = model.pose()
        self.base_f0_N = self.so.capacity.f0_N.copy()
        self.groups = fascicle_groups(self.so.capacity.names)

    def multipliers(self, case: Case) -> np.ndarray:
        """Per-fascicle max-force multipliers of the case's strength knobs."""
        return strength_multipliers(case.knob_values("model_strength"), self.groups)


class PlaceholderStandingRunner:
    """The default case runner (see the module docstring). Picklable, stateless: the models
    live in the worker's cache."""

    name = "pedspine.sweep.placeholder:standing-v1"

    def check_spec(self, spec: SweepSpec) -> None:
        for task in spec.tasks:
            if task not in TASKS:
                raise SweepSpecError(
                    "tasks", f"{task!r} is not a task of the placeholder runner", " | ".join(TASKS)
                )
        geometry = set(knobs_of_kind("model_geometry")) & set(spec.parameter_names())
        if geometry:
            raise SweepSpecError(
                f"parameters.{sorted(geometry)[0]}",
                "is a geometry knob, which the placeholder case runner cannot apply",
                "strength or task knobs only (until run_task and load_model exist)",
            )

    def __call__(self, case: Case) -> CaseOutputs:
        from ..statics.loads import HeldMass

        key, note = _model_source(case)
        solver = cache.cached(("placeholder", key), lambda: _Solver(_build(key, case)))
        solver.so.capacity.f0_N = solver.base_f0_N * solver.multipliers(case)
        try:
            load = HeldMass(
                BACK_LOAD_BODY, BACK_LOAD_POINT_M, BACK_LOAD_KG * case.parameter("load_scale")
            )
            result = solver.so.solve(solver.q, [load], warm_start=False)
        finally:
            solver.so.capacity.f0_N = solver.base_f0_N
        return _outputs(result, note)


def _outputs(result, note: str) -> CaseOutputs:
    problems = result.check()
    if not result.solved:
        return CaseOutputs((), "unsolved", "; ".join([note, *problems]).strip("; "))
    outputs = []
    for label in LEVELS:
        level = result.spinal_loads.level(label)
        outputs.append(Output(f"{label}.compression_N", level.compression_N, "N"))
        outputs.append(Output(f"{label}.shear_ap_N", level.shear_ap_N, "N"))
    outputs.append(Output("body_weight_N", result.body_weight_N, "N"))
    outputs.append(Output("max_activation", float(np.max(result.activations)), "1"))
    status = "warning" if problems else "ok"
    return CaseOutputs(tuple(outputs), status, "; ".join([note, *problems]).strip("; "))
