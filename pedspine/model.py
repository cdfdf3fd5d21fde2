"""A pedspine model: URDF + sidecar loaded into Pinocchio, addressed by coordinate names.

Pinocchio's configuration ``q`` holds one entry per independent, unlocked coordinate (its
"pinocchio" joint in the sidecar, ``q_pin = multiplier * q_SI + offset``); every other joint
that moves with a coordinate is a URDF mimic joint. This module maps between coordinate values
(SI inside; degrees only where a user passes them) and ``q``, and gives body placements in the
ground frame.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import sidecar as sc
from .exceptions import InvalidValueError, ModelMismatchError, UnknownNameError


def _import_pinocchio():
    try:
        import pinocchio as pin
    except ImportError as exc:  # pragma: no cover - pin is a hard dependency
        raise ImportError("pedspine needs Pinocchio: pip install pin") from exc
    return pin


@dataclass
class Model:
    """Pinocchio model + sidecar of one musculoskeletal model.

    Attributes:
        pin_model: the Pinocchio model (mimic joints on, gravity from the sidecar).
        sidecar: the typed sidecar records.
        urdf_path, sidecar_path: the files it was loaded from.
    """

    pin_model: object
    sidecar: sc.Sidecar
    urdf_path: Path
    sidecar_path: Path
    coordinates: dict[str, sc.CoordinateSpec] = field(init=False)
    _q_index: dict[str, int] = field(init=False, repr=False)
    _body_frame: dict[str, int] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        pin = _import_pinocchio()
        m = self.pin_model
        self.coordinates = {c.name: c for c in self.sidecar.coordinates}
        self._q_index = {}
        for c in self.sidecar.coordinates:
            if c.pinocchio is None:
                continue
            if not m.existJointName(c.pinocchio.name):
                raise ModelMismatchError(
                    f"{self.sidecar_path}: coordinate {c.name!r} is held by joint "
                    f"{c.pinocchio.name!r}, which {self.urdf_path} does not have"
                )
            joint = m.joints[m.getJointId(c.pinocchio.name)]
            if joint.nq != 1 or joint.idx_q < 0:
                raise ModelMismatchError(
                    f"joint {c.pinocchio.name!r} of coordinate {c.name!r} is not an independent "
                    f"one-dof joint in Pinocchio (nq={joint.nq}); was the URDF loaded with "
                    "mimic=True and in Pinocchio's parse order?"
                )
            self._q_index[c.name] = joint.idx_q
        if len(set(self._q_index.values())) != len(self._q_index) or len(self._q_index) != m.nq:
            raise ModelMismatchError(
                f"the sidecar's {len(self._q_index)} independent coordinates do not match "
                f"Pinocchio's nq={m.nq}"
            )
        names = [c.name for c in self.sidecar.coordinates]
        ind = [i for i, c in enumerate(self.sidecar.coordinates) if c.name in self._q_index]
        dep = [i for i, c in enumerate(self.sidecar.coordinates) if c.coupling is not None]
        specs = self.sidecar.coordinates
        self._vec_default = np.array([c.default_si for c in specs])
        self._vec_ind = np.array(ind, dtype=int)
        self._vec_q = np.array([self._q_index[specs[i].name] for i in ind], dtype=int)
        self._vec_mult = np.array([specs[i].pinocchio.multiplier for i in ind])
        self._vec_offset = np.array([specs[i].pinocchio.offset for i in ind])
        self._vec_dep = np.array(dep, dtype=int)
        self._vec_dep_ind = np.array([names.index(specs[i].coupling[0]) for i in dep], dtype=int)
        self._vec_dep_a = np.array([specs[i].coupling[1] for i in dep])
        self._vec_dep_b = np.array([specs[i].coupling[2] for i in dep])
        self._body_frame = {}
        for b in (self.sidecar.ground_link, *self.sidecar.bodies):
            if not m.existFrame(b, pin.FrameType.BODY):
                raise ModelMismatchError(f"body {b!r} of the sidecar is not a link of the URDF")
            self._body_frame[b] = m.getFrameId(b, pin.FrameType.BODY)

    # -- loading ----------------------------------------------------------------------------
    @classmethod
    def load(cls, sidecar_path: str | Path, urdf_path: str | Path | None = None) -> Model:
        """Load a model from its sidecar (the URDF named in it is read from beside it)."""
        pin = _import_pinocchio()
        sidecar_path = Path(sidecar_path)
        side = sc.load(sidecar_path)
        urdf_path = Path(urdf_path) if urdf_path is not None else sidecar_path.with_name(side.urdf)
        if not urdf_path.is_file():
            raise ModelMismatchError(f"URDF {urdf_path} named by {sidecar_path} does not exist")
        pin_model = pin.buildModelFromUrdf(str(urdf_path), mimic=True)
        pin_model.gravity.linear = np.asarray(side.gravity_m_per_s2, dtype=float)
        return cls(pin_model, side, urdf_path, sidecar_path)

    @classmethod
    def shipped(cls, name: str) -> Model:
        """Load a model shipped in pedspine's ``urdf/`` folder by name."""
        from .data import model_files

        urdf, side = model_files(name)
        return cls.load(side, urdf)

    # -- names ------------------------------------------------------------------------------
    @property
    def independent_coordinates(self) -> list[str]:
        """Coordinates that Pinocchio's q holds, in q order."""
        return sorted(self._q_index, key=self._q_index.__getitem__)

    @property
    def bodies(self) -> tuple[str, ...]:
        return self.sidecar.bodies

    def coordinate(self, name: str) -> sc.CoordinateSpec:
        try:
            return self.coordinates[name]
        except KeyError:
            raise UnknownNameError("coordinate", name, self.coordinates) from None

    def body_frame_id(self, body: str) -> int:
        try:
            return self._body_frame[body]
        except KeyError:
            raise UnknownNameError("body", body, self._body_frame) from None

    # -- configurations ---------------------------------------------------------------------
    def configuration(
        self, values_si: Mapping[str, float] | None = None, *, clamp: bool = False
    ) -> np.ndarray:
        """Pinocchio q from coordinate values in SI (rad, m); others take their defaults.

        Raises:
            UnknownNameError: a name that is not a coordinate.
            InvalidValueError: a value that is not finite, set on a locked or dependent
                coordinate, or outside the coordinate's range (unless ``clamp``).
        """
        values_si = dict(values_si or {})
        q = np.zeros(self.pin_model.nq)
        for name, value in values_si.items():
            c = self.coordinate(name)
            if not math.isfinite(value):
                raise InvalidValueError(f"coordinate {name!r}", value, "a finite number (SI)")
            if c.pinocchio is None:
                why = (
                    "locked"
                    if c.locked
                    else "coupled to " + repr(c.coupling[0] if c.coupling else "?")
                )
                raise InvalidValueError(
                    f"coordinate {name!r}",
                    value,
                    f"no value: it is {why}; set its independent coordinate",
                )
            lo, hi = c.range_si
            if not lo - 1e-12 <= value <= hi + 1e-12:
                if not clamp:
                    raise InvalidValueError(
                        f"coordinate {name!r}", value, f"a value within its range [{lo}, {hi}] (SI)"
                    )
                values_si[name] = min(max(value, lo), hi)
        for name, i in self._q_index.items():
            c = self.coordinates[name]
            v = values_si.get(name, c.default_si)
            q[i] = c.pinocchio.multiplier * v + c.pinocchio.offset  # type: ignore[union-attr]
        return q

    def pose(
        self, values: Mapping[str, float] | None = None, /, *, clamp: bool = False, **by_name: float
    ) -> np.ndarray:
        """Pinocchio q from coordinate values in the sidecar's units (deg for rotations, m for
        translations), e.g. ``model.pose(pelvis_tilt=-30, hip_flexion_r=30)``.

        Unspecified coordinates take their defaults. Raises like :meth:`configuration`;
        ``clamp=True`` clamps values outside a coordinate's range instead of raising.
        """
        merged = {**(values or {}), **by_name}
        si = {}
        for name, value in merged.items():
            c = self.coordinate(name)
            try:
                v = float(value)
            except (TypeError, ValueError):
                raise InvalidValueError(
                    f"coordinate {name!r}", value, f"a number in {c.unit}"
                ) from None
            if not math.isfinite(v):
                raise InvalidValueError(
                    f"coordinate {name!r}", value, f"a finite number in {c.unit}"
                )
            if c.pinocchio is None:
                why = "locked" if c.locked else f"coupled to {c.coupling[0]!r}"  # type: ignore
                raise InvalidValueError(
                    f"coordinate {name!r}",
                    value,
                    f"no value: it is {why}; set its independent coordinate",
                )
            lo, hi = (b / c.to_si for b in c.range_si)
            if not clamp and not lo - 1e-9 <= v <= hi + 1e-9:
                raise InvalidValueError(
                    f"coordinate {name!r}", value, f"a value within [{lo:g}, {hi:g}] {c.unit}"
                )
            si[name] = v * c.to_si
        return self.configuration(si, clamp=clamp)

    def coordinate_vector(self, q: np.ndarray) -> np.ndarray:
        """Every coordinate's value (SI) at q, in sidecar order (the array form of
        :meth:`coordinate_values`)."""
        q = np.asarray(q, dtype=float)
        out = self._vec_default.copy()
        out[self._vec_ind] = (q[self._vec_q] - self._vec_offset) / self._vec_mult
        out[self._vec_dep] = self._vec_dep_a * out[self._vec_dep_ind] + self._vec_dep_b
        return out

    def coordinate_values(self, q: np.ndarray) -> dict[str, float]:
        """Every coordinate's value (SI) at configuration q: independent, coupled and locked."""
        q = np.asarray(q, dtype=float)
        if q.shape != (self.pin_model.nq,):
            raise InvalidValueError("q", q.shape, f"shape ({self.pin_model.nq},)")
        out: dict[str, float] = {}
        for name, i in self._q_index.items():
            p = self.coordinates[name].pinocchio
            out[name] = (q[i] - p.offset) / p.multiplier  # type: ignore[union-attr]
        for c in self.sidecar.coordinates:
            if c.name in out:
                continue
            if c.coupling is not None:
                ind, a, b = c.coupling
                base = out.get(ind, self.coordinates[ind].default_si)
                out[c.name] = a * base + b
            else:
                out[c.name] = c.default_si
        return out

    def coordinate_forces(self, tau_pin: np.ndarray) -> dict[str, float]:
        """Generalised forces per independent coordinate (N·m or N) from Pinocchio's tau.

        With q_pin = multiplier * q, the force conjugate to q is multiplier * tau_pin.
        """
        return {
            n: float(self.coordinates[n].pinocchio.multiplier * tau_pin[i])  # type: ignore
            for n, i in self._q_index.items()
        }

    # -- kinematics -------------------------------------------------------------------------
    def body_placements(self, q: np.ndarray, data=None) -> dict[str, np.ndarray]:
        """4x4 placement of every body frame in the ground frame (transform ground <- body)."""
        pin = _import_pinocchio()
        data = data if data is not None else self.pin_model.createData()
        pin.framesForwardKinematics(self.pin_model, data, np.asarray(q, dtype=float))
        return {b: data.oMf[f].homogeneous.copy() for b, f in self._body_frame.items()}

    def marker_positions(self, q: np.ndarray, data=None) -> dict[str, np.ndarray]:
        """Every marker's position (m) in the ground frame at configuration q."""
        placements = self.body_placements(q, data)
        return {
            m.name: placements[m.link][:3, :3] @ m.location_m + placements[m.link][:3, 3]
            for m in self.sidecar.markers
        }

    def total_mass_kg(self) -> float:
        return float(sum(i.mass for i in self.pin_model.inertias))
