"""The least reserve any activation pattern needs (:mod:`pedspine.statics.least_reserve`).

By invariants: the programme's solution balances (the static-optimisation problem's own
equilibrium), it never needs more than static optimisation's own solution (which is one of the
patterns it minimises over); and a load far beyond a child's strength is not held. The
scoliosis study's use of it: tests/test_scoliosis_study.py.
"""

from __future__ import annotations

from functools import cache

import pytest

from pedspine import load_model
from pedspine.statics.least_reserve import least_reserve
from pedspine.studies.scoliosis import curve
from pedspine.tasks import load_task
from pedspine.tasks.run import task_static_optimization

#: the programme's equilibrium residual (N·m, N), as the QP's check() tolerance
RESIDUAL_TOL = 1e-6
#: LP and QP shares compared to this (the LP's own optimality tolerance)
SHARE_TOL = 1e-7


@cache
def case(cobb_deg: float, task_name: str, load_scale: float = 1.0):
    model = load_model("female", 12, spine=[curve("T5", "T12", "T8", "right", cobb_deg)])
    task = load_task(task_name)
    so, q, _, _ = task_static_optimization(model, task, age_years=12)
    loads = [s.to_load(model, load_scale) for s in task.loads]
    return model, least_reserve(so, q, loads)


@pytest.mark.parametrize(
    ("cobb", "task"), [(40, "scoliosis_standing_relaxed"), (40, "scoliosis_backpack_8kg")]
)
def test_the_programme_balances_and_never_needs_more_than_static_optimisation(cobb, task):
    model, lr = case(cobb, task)
    where = f"{model.name} {task}"
    assert lr.status == "solved", where
    assert lr.residual_norm < RESIDUAL_TOL, f"{where}: residual {lr.residual_norm}"
    assert lr.share_of_limit <= lr.qp_share_of_limit + SHARE_TOL, (where, lr)


def test_a_flag_the_cost_chose_is_told_from_one_the_muscles_cannot_avoid():
    """The 40 deg curve with the backpack: static optimisation leaves T8/T9's axial rotation
    above its threshold (share > 1), yet an activation pattern keeps every reserve well
    within (share < 1)."""
    model, lr = case(40, "scoliosis_backpack_8kg")
    assert lr.qp_share_of_limit > 1.0, f"{model.name}: static optimisation's share {lr}"
    assert lr.muscles_can_hold and lr.share_of_limit < 0.5, f"{model.name}: {lr}"


def test_a_load_no_child_carries_is_not_held():
    """The backpack 20 times heavier (160 kg on a 12-year-old's shoulders): no activation
    pattern keeps the reserves within their thresholds."""
    model, lr = case(40, "scoliosis_backpack_8kg", 20.0)
    assert lr.status == "solved" and not lr.muscles_can_hold, f"{model.name} x20: {lr}"
