"""Static optimisation: the muscle activations that hold a pose against gravity and loads.

The reference paper's "inverse dynamics based static optimization with a cost function that
minimized the sum of squared muscle activation" (Schmid et al. 2020, §2.3), as OpenSim's
StaticOptimization with ``use_muscle_physiology``: per frame, moment arms and capacities
(:mod:`pedspine.muscles.geometry`, :mod:`pedspine.muscles.capacity`), inverse dynamics
(:mod:`pedspine.statics.inverse_dynamics`), then the QP of :mod:`.problem` solved by :mod:`.solver`.

    so = StaticOptimization(model, point_actuators=[PointActuator("floor", "calcn_r", (0, 0, 0))])
    result = so.solve(model.pose(hip_flexion_r=30), loads=[HeldMass("hand_r", (0, 0, 0), 8.0)])
"""

from __future__ import annotations

import time
from collections.abc import Iterable, Iterator, Sequence

import numpy as np

from ..exceptions import UnknownNameError
from ..model import Model, _import_pinocchio
from ..muscles.capacity import MuscleCapacity
from ..muscles.geometry import MuscleGeometry
from .inverse_dynamics import inverse_dynamics
from .loads import Load
from .problem import StaticOptimizationProblem, build_problem
from .reserves import CoordinateReserves, PointActuator
from .result import StaticOptimizationResult
from .solver import QPSolver

__all__ = [
    "CoordinateReserves",
    "PointActuator",
    "StaticOptimization",
    "StaticOptimizationProblem",
    "StaticOptimizationResult",
]


class StaticOptimization:
    """Static optimisation of one model, reusable along a sequence of frames (warm-started).

    Args:
        model: the model.
        reserves: coordinate reserve actuators (weak by default, always reported).
        point_actuators: bounded force actuators at body points (floor, plate, table).
        use_muscle_physiology: capacity from the force-length curve and pennation (True), or
            plain max isometric force (False), as OpenSim's option of the same name.
        backend: "dense", "sparse" or "auto" (ProxQP; see :mod:`.solver`).
    """

    def __init__(
        self,
        model: Model,
        *,
        reserves: CoordinateReserves | None = None,
        point_actuators: Sequence[PointActuator] = (),
        use_muscle_physiology: bool = True,
        backend: str = "auto",
        max_iter: int = 1000,
    ):
        self.model = model
        self.reserves = reserves or CoordinateReserves()
        for name in self.reserves.per_coordinate:
            if name not in model.independent_coordinates:
                raise UnknownNameError(
                    "independent coordinate", name, model.independent_coordinates
                )
        self.point_actuators = tuple(point_actuators)
        for pa in self.point_actuators:
            model.body_frame_id(pa.body)  # raises UnknownNameError with suggestions
        self.geometry = MuscleGeometry(model)
        self.capacity = MuscleCapacity(
            model.sidecar.muscles, use_muscle_physiology=use_muscle_physiology
        )
        self.solver = QPSolver(backend, max_iter=max_iter)
        self._reserve_optimal = np.array(
            [
                self.reserves.per_coordinate.get(c, self.reserves.optimal_torque)
                for c in model.independent_coordinates
            ]
        )
        muscles = model.sidecar.muscles
        self._activation_bounds = (
            np.array([m.min_activation for m in muscles]),
            np.array([m.max_activation for m in muscles]),
        )
        self._names = (
            tuple(m.name for m in muscles),
            tuple(model.independent_coordinates),
            tuple(pa.name for pa in self.point_actuators),
        )
        self._point_max_force_N = np.array([pa.max_force_N for pa in self.point_actuators])
        self._previous_x: np.ndarray | None = None
        self._data = model.pin_model.createData()
        self.last_timings_s: dict[str, float] = {}

    def point_jacobians(self, q: np.ndarray) -> np.ndarray:
        """(n_point_actuators, 3, n_coordinates) Jacobians of the actuator points, ground axes."""
        pin = _import_pinocchio()
        pm, data = self.model.pin_model, self._data
        out = np.zeros((len(self.point_actuators), 3, len(self.model.independent_coordinates)))
        if not self.point_actuators:
            return out
        pin.computeJointJacobians(pm, data, q)
        lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        for k, pa in enumerate(self.point_actuators):
            f = self.model.body_frame_id(pa.body)
            placement = pin.updateFramePlacement(pm, data, f)
            jac = pin.getFrameJacobian(pm, data, f, lwa)
            r = placement.rotation @ np.asarray(pa.point_m)
            jp = jac[:3] - np.cross(r[:, None], jac[3:], axis=0)
            out[k] = self.geometry.to_coordinate_columns(jp)
        return out

    def build(
        self, q: np.ndarray, loads: Iterable[Load] = (), *, velocity=None, acceleration=None
    ) -> tuple[StaticOptimizationProblem, np.ndarray]:
        """The QP of one frame, and the muscle capacities (N) it used."""
        t0 = time.perf_counter()
        geometry = self.geometry.at(q)
        capacity = self.capacity.capacity_N(geometry.lengths_m)
        point_jac = self.point_jacobians(q)
        t1 = time.perf_counter()
        tau = inverse_dynamics(
            self.model, q, loads, velocity=velocity, acceleration=acceleration, data=self._data
        )
        t2 = time.perf_counter()
        problem = build_problem(
            geometry.moment_arms,
            capacity,
            tau,
            self._reserve_optimal,
            self.reserves.max_normalised,
            point_jac,
            self._point_max_force_N,
            self._activation_bounds,
        )
        self.last_timings_s = {
            "geometry": t1 - t0,
            "inverse_dynamics": t2 - t1,
            "build_qp": time.perf_counter() - t2,
        }
        return problem, capacity

    def solve(
        self,
        q: np.ndarray,
        loads: Iterable[Load] = (),
        *,
        velocity=None,
        acceleration=None,
        warm_start: bool = True,
    ) -> StaticOptimizationResult:
        """Solve one frame; never raises for an unsolved QP (see ``result.status``)."""
        q = np.asarray(q, dtype=float)
        loads = list(loads)
        problem, capacity = self.build(q, loads, velocity=velocity, acceleration=acceleration)
        solution = self.solver.solve(problem, self._previous_x if warm_start else None)
        self.last_timings_s["qp"] = solution.solve_time_s
        x = solution.x
        if solution.status == "solved":
            self._previous_x = x
        nm, nc = problem.n_muscles, problem.n_reserves
        a = x[:nm]
        e_p = x[nm + nc :].reshape(-1, 3)
        return StaticOptimizationResult(
            muscle_names=self._names[0],
            coordinate_names=self._names[1],
            point_actuator_names=self._names[2],
            activations=a,
            muscle_forces_N=a * capacity,
            capacity_N=capacity,
            reserve_torques=x[nm : nm + nc] * self._reserve_optimal,
            point_actuator_forces_N=e_p * self._point_max_force_N.reshape(-1, 1),
            tau_required=problem.b,
            status=solution.status,
            cost=problem.cost(x),
            residual_norm=solution.residual_norm,
            iterations=solution.iterations,
            solve_time_s=solution.solve_time_s,
            backend=solution.backend,
            q=q,
        )

    def iter_solve(self, frames: Iterable) -> Iterator[StaticOptimizationResult]:
        """Solve frames one after the other, each warm-started from the last; yields each
        result as soon as it is done (a long run keeps what it finished).

        A frame is a configuration q or a pair (q, loads).
        """
        for frame in frames:
            if isinstance(frame, tuple) and len(frame) == 2:
                yield self.solve(frame[0], frame[1])
            else:
                yield self.solve(frame)

    def solve_sequence(self, frames: Iterable) -> list[StaticOptimizationResult]:
        return list(self.iter_solve(frames))
