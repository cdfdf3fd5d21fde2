"""The default case runner of a sweep: one task of the library on one pediatric model.

A case (:class:`~pedspine.sweep.spec.Case`) names a sex, an age (fractional allowed), an
optional subject height and mass, a task of ``tables/tasks/`` (``pedspine tasks`` lists them)
and knob values (``tables/sweep_knobs.csv``):

- the model: :func:`pedspine.load_model` with the case's sex, age, height, mass, symmetry, the
  ``alignment_offset_deg.*`` knobs and the ``scoliosis.*`` knobs' curve (:mod:`.spine_knobs`;
  geometry knobs rebuild the model: cached per worker, built once per distinct geometry);
- strength knobs (``mms_N_per_cm2``, ``csa_scale.<GROUP>``): per-fascicle max-force
  multipliers on the worker's cached solver (:mod:`.strength`), no rebuild;
- ``load_scale``: multiplies the task's external loads;
- the solve: :func:`pedspine.tasks.run_task`, from a cold start (so that a case's result does
  not depend on the cases its worker solved before, and every executor gives the same table);
- outputs: every tidy row of the task record (spinal loads per level, muscle-group
  activations, support forces), named ``KIND.NAME.QUANTITY`` (e.g.
  ``spinal_load.L4/L5.compression_N``), the body weight (``body_weight_N``) and the largest
  muscle activation (``max_activation``); status ``warning`` with ``result.check()``'s problems
  in the note, ``unsolved`` when the QP did not solve.
"""

from __future__ import annotations

import functools

from ..exceptions import SweepSpecError
from . import cache
from .records import CaseOutputs, Output
from .spec import Case, SweepSpec
from .spine_knobs import PREFIX as SPINE_PREFIX
from .spine_knobs import curve_of
from .strength import fascicle_groups, strength_multipliers

GEOMETRY_PREFIX = "alignment_offset_deg."


@functools.cache
def _task(name: str):
    """A task of the library, parsed once per process."""
    from ..tasks import load_task

    return load_task(name)


def _model(case: Case):
    from ..models.load import load_model

    offsets = {
        k[len(GEOMETRY_PREFIX) :]: v
        for k, v in case.knob_values("model_geometry").items()
        if k.startswith(GEOMETRY_PREFIX) and v != 0
    }
    curve = curve_of(case.parameter)
    return load_model(
        case.sex,
        case.age_years,
        height_m=case.height_m,
        mass_kg=case.mass_kg,
        alignment_offset_deg=offsets or None,
        allow_unusual_size=case.allow_unusual_size,
        spine=[curve] if curve is not None else None,
        symmetric=case.symmetric,
    )


def model_cache_key(case: Case) -> tuple:
    """The per-process model cache's key: the case's model key, with the curve's apex and span
    dropped when there is no curve (every Cobb-0 case is the same model)."""
    if curve_of(case.parameter) is not None:
        return case.model_key
    sex, age, height, mass, geometry, symmetric = case.model_key
    kept = tuple((k, v) for k, v in geometry if not k.startswith(SPINE_PREFIX))
    return (sex, age, height, mass, kept, symmetric)


class _ModelSolvers:
    """A model, its shared static optimisation, and one task solver per task (built lazily)."""

    def __init__(self, model):
        from ..statics.static_optimization import StaticOptimization

        self.model = model
        self.base = StaticOptimization(model)
        self.base_f0_N = self.base.capacity.f0_N.copy()
        self.groups = fascicle_groups(self.base.capacity.names)
        self.tasks: dict[str, tuple] = {}

    def for_task(self, task) -> tuple:
        from ..tasks.run import task_static_optimization

        if task.name not in self.tasks:
            self.tasks[task.name] = task_static_optimization(self.model, task, base=self.base)
        return self.tasks[task.name]


def _outputs(record) -> CaseOutputs:
    if not record.solved:
        return CaseOutputs((), "unsolved", "; ".join(record.warnings))
    rows = [
        Output(f"{r['kind']}.{r['name']}.{r['quantity']}", float(r["value"]), str(r["unit"]))
        for r in record.rows()
        if r["kind"] != "summary"
    ]
    rows.append(Output("body_weight_N", record.body_weight_N, "N"))
    rows.append(Output("max_activation", float(record.result.activations.max()), "1"))
    outputs = tuple(rows)
    status = "warning" if record.warnings else "ok"
    return CaseOutputs(outputs, status, "; ".join(record.warnings))


class TaskCaseRunner:
    """Runs a case's task on its model (module docstring). Picklable and stateless: models and
    solvers live in the worker's cache (:mod:`.cache`)."""

    name = "pedspine.sweep.task_runner:run_task-v1"

    def check_spec(self, spec: SweepSpec) -> None:
        from ..exceptions import UnknownNameError
        from ..tasks import task_names

        known = task_names()
        for task in spec.tasks:
            if task not in known:
                hint = UnknownNameError("task", task, known)
                raise SweepSpecError("tasks", str(hint), "a task of `pedspine tasks`")
        swept = {name for name, _ in spec.grid} | {name for name, _ in spec.distributions}
        if any(name.startswith(SPINE_PREFIX) for name in swept):
            for case in spec.cases():  # every case's curve, before any case runs
                curve_of(case.parameter)

    def __call__(self, case: Case) -> CaseOutputs:
        from ..tasks.run import run_task

        solvers = cache.cached(
            ("task_runner", model_cache_key(case)), lambda: _ModelSolvers(_model(case))
        )
        task = _task(case.task)
        capacity = solvers.base.capacity
        capacity.f0_N = solvers.base_f0_N * strength_multipliers(
            case.knob_values("model_strength"), solvers.groups
        )
        try:
            record = run_task(
                solvers.model,
                task,
                load_scale=case.parameter("load_scale"),
                solver=solvers.for_task(task),
                warm_start=False,
            )
        finally:
            capacity.f0_N = solvers.base_f0_N.copy()
        return _outputs(record)
