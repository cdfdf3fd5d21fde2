"""Relaxed standing on the floor: the supports, the solve and its summary.

The floor is the reference paper's residual point actuators under each foot (Schmid et al.
2020, §2.3): a heel and a toe point on each calcaneus, three ground-axis components of at most
10 kN each. The pose is the model's neutral one (every coordinate at its default: upright, feet
on the ground plane for the shipped base models), without external loads; static optimisation
(:class:`~pedspine.statics.static_optimization.StaticOptimization`) finds the muscle forces and
the loads on every intervertebral joint.

    standing = relaxed_standing(Model.shipped("adult_male"))
    assert standing.problems == []
    standing.result.spinal_loads.level("L5/S1").compression_N
"""

from __future__ import annotations

from dataclasses import dataclass

from ..exceptions import InvalidValueError
from ..model import Model
from .reserves import PointActuator
from .result import StaticOptimizationResult
from .spinal_loads import intervertebral_joints
from .static_optimization import StaticOptimization

#: Support points on each calcaneus (m, calcaneus frame: x anterior, y superior): the heel
#: under the calcaneus origin and the toe 18 cm in front of it, both 2 cm below.
FOOT_POINTS_M = {"heel": (0.0, -0.02, 0.0), "toe": (0.18, -0.02, 0.0)}
FOOT_BODIES = {"r": "calcn_r", "l": "calcn_l"}


@dataclass(frozen=True)
class Standing:
    """One relaxed-standing solve and what it was solved with.

    Attributes:
        model_name: the model solved.
        body_mass_kg: the model's total mass; ``body_weight_N`` its weight under its gravity.
        supports: the floor's point actuators (:data:`FOOT_POINTS_M` on each calcaneus).
        result: the static-optimisation result (activations, reserves, spinal loads).
        problems: ``result.check()``: empty when it solved, balances, keeps activations in
            [0, 1] and no reserve does the muscles' or the floor's work.
    """

    model_name: str
    body_mass_kg: float
    body_weight_N: float
    supports: tuple[PointActuator, ...]
    result: StaticOptimizationResult
    problems: tuple[str, ...]

    @property
    def floor_force_N(self) -> float:
        """Total upward (ground y) force of the supports."""
        return float(self.result.point_actuator_forces_N[:, 1].sum())

    def largest_reserve(self, *, on_ground: bool) -> tuple[str, float]:
        """(coordinate, reserve N·m or N) of the largest reserve in magnitude: among the
        joint to ground's coordinates (``on_ground``, which the floor should hold) or among
        the muscle-actuated others (which the muscles should hold)."""
        r = self.result
        names = [
            (abs(t), c)
            for c, t, actuated in zip(
                r.coordinate_names, r.reserve_torques, r.muscle_actuated, strict=True
            )
            if (c in r.ground_coordinates) == on_ground and (on_ground or actuated)
        ]
        if not names:
            return "", 0.0
        _, name = max(names)
        return name, r.reserve(name)


def floor_supports(model: Model) -> tuple[PointActuator, ...]:
    """Heel and toe point actuators under each foot (10 kN per ground axis).

    Raises:
        InvalidValueError: the model has no ``calcn_r`` and ``calcn_l`` bodies to stand on.
    """
    missing = [b for b in FOOT_BODIES.values() if b not in model.bodies]
    if missing:
        raise InvalidValueError(
            "model",
            model.name,
            f"a full-body model with feet (bodies calcn_r and calcn_l; it has no "
            f"{' and no '.join(missing)}), e.g. adult_male",
        )
    return tuple(
        PointActuator(f"{where}_{side}", body, point)
        for side, body in FOOT_BODIES.items()
        for where, point in FOOT_POINTS_M.items()
    )


def relaxed_standing(model: Model) -> Standing:
    """Static optimisation of the neutral pose on the floor (:func:`floor_supports`), no load.

    Args:
        model: a full-body model with feet and an articulated spine (e.g.
            ``Model.shipped("adult_male")``).

    Returns:
        The solve, its supports and ``result.check()``'s problems (empty when all is well).

    Raises:
        InvalidValueError: the model has no feet or no intervertebral joint.
    """
    supports = floor_supports(model)
    if not intervertebral_joints(model):
        raise InvalidValueError(
            "model",
            model.name,
            "a model with intervertebral joints (an articulated spine), e.g. adult_male",
        )
    solver = StaticOptimization(model, point_actuators=supports)
    result = solver.solve(model.pose())
    return Standing(
        model_name=model.name,
        body_mass_kg=model.total_mass_kg(),
        body_weight_N=result.body_weight_N,
        supports=supports,
        result=result,
        problems=tuple(result.check()),
    )
