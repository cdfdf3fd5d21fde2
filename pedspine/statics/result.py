"""The result of one static-optimisation frame; it can check itself."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Default tolerance of :meth:`StaticOptimizationResult.check` on the equilibrium residual
#: (N·m or N) and on the bounds.
RESIDUAL_TOL = 1e-6
BOUND_TOL = 1e-7


@dataclass(frozen=True)
class StaticOptimizationResult:
    """Activations, forces and reserves that hold one pose.

    Attributes:
        muscle_names, coordinate_names, point_actuator_names: labels of the arrays below.
        activations: (n_muscles,) in [0, 1].
        muscle_forces_N: (n_muscles,) activation x capacity.
        capacity_N: (n_muscles,) the force each muscle could apply at full activation.
        reserve_torques: (n_coordinates,) reserve actuation (N·m or N).
        point_actuator_forces_N: (n_point_actuators, 3) ground-axis components.
        tau_required: (n_coordinates,) what inverse dynamics asked for.
        status: ProxQP's status ("solved" when it converged).
        cost: sum a^2 + sum (tau_r / tau_opt)^2 + sum (f / f_max)^2.
        residual_norm: ||muscles + reserves + point actuators - tau_required|| (N·m or N).
        iterations, solve_time_s, backend: solver figures.
        q: the Pinocchio configuration solved.
    """

    muscle_names: tuple[str, ...]
    coordinate_names: tuple[str, ...]
    point_actuator_names: tuple[str, ...]
    activations: np.ndarray
    muscle_forces_N: np.ndarray
    capacity_N: np.ndarray
    reserve_torques: np.ndarray
    point_actuator_forces_N: np.ndarray
    tau_required: np.ndarray
    status: str
    cost: float
    residual_norm: float
    iterations: int
    solve_time_s: float
    backend: str
    q: np.ndarray

    @property
    def solved(self) -> bool:
        return self.status == "solved"

    def check(self, residual_tol: float = RESIDUAL_TOL, bound_tol: float = BOUND_TOL) -> list[str]:
        """Problems with this result (empty when it solved, balances and keeps a in [0, 1])."""
        problems = []
        if not self.solved:
            problems.append(f"status {self.status}")
        if self.residual_norm > residual_tol:
            problems.append(f"equilibrium residual {self.residual_norm:.3g} > {residual_tol}")
        a = self.activations
        if np.any(a < -bound_tol) or np.any(a > 1 + bound_tol):
            problems.append(f"activations outside [0, 1]: min {a.min():.3g}, max {a.max():.3g}")
        return problems

    def reserve(self, coordinate: str) -> float:
        return float(self.reserve_torques[self.coordinate_names.index(coordinate)])

    def activation(self, muscle: str) -> float:
        return float(self.activations[self.muscle_names.index(muscle)])

    def to_dataframe(self):
        """Tidy table: one row per actuator (kind, name, activation or normalised value,
        force or torque, unit)."""
        try:
            import pandas as pd
        except ImportError as exc:
            raise ImportError("to_dataframe needs pandas: pip install pandas") from exc
        rows = [
            {"kind": "muscle", "name": n, "activation": float(a), "value": float(f), "unit": "N"}
            for n, a, f in zip(
                self.muscle_names, self.activations, self.muscle_forces_N, strict=True
            )
        ]
        rows += [
            {
                "kind": "reserve",
                "name": n,
                "activation": np.nan,
                "value": float(t),
                "unit": "N·m or N",
            }
            for n, t in zip(self.coordinate_names, self.reserve_torques, strict=True)
        ]
        for n, f in zip(self.point_actuator_names, self.point_actuator_forces_N, strict=True):
            rows += [
                {
                    "kind": "point_actuator",
                    "name": f"{n}.{axis}",
                    "activation": np.nan,
                    "value": float(v),
                    "unit": "N",
                }
                for axis, v in zip("xyz", f, strict=True)
            ]
        df = pd.DataFrame(rows)
        df.attrs.update(
            status=self.status,
            cost=self.cost,
            residual_norm=self.residual_norm,
            iterations=self.iterations,
            solve_time_s=self.solve_time_s,
        )
        return df
