"""A pedspine model: URDF + sidecar loaded into Pinocchio, addressed by coordinate names.

Pinocchio's configuration ``q`` holds one entry per independent, unlocked coordinate (its
"pinocchio" joint in the sidecar, ``q_pin = multiplier * q_SI + offset``); every other joint
that moves with a coordinate is a URDF mimic joint. This module maps between coordinate values
(SI inside; degrees only where a user passes them) and ``q``, gives body placements in the
ground frame, and holds the per-model constants every :class:`pedspine.frame.Frame` reads
(:class:`KinematicLayout`; here, not in ``frame.py``, so that the model never imports the frame).
"""

from __future__ import annotations

import functools
import math
import xml.etree.ElementTree as ET
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from . import sidecar as sc
from .exceptions import InvalidValueError, ModelMismatchError, UnknownNameError

#: Tolerance (rad or m) of the range check of a coordinate value: values this far outside the
#: range are accepted as on its bound (rounding of degrees <-> radians), farther is an error.
RANGE_TOLERANCE_SI = 1e-9


def pin_model_of(urdf_xml: str, sidecar: sc.Sidecar):
    """Pinocchio model of a URDF text (mimic joints on) with the sidecar's gravity."""
    pin_model = pin.buildModelFromXML(urdf_xml, mimic=True)
    pin_model.gravity.linear = np.asarray(sidecar.gravity_m_per_s2, dtype=float)
    return pin_model


@dataclass
class Model:
    """Pinocchio model + sidecar of one musculoskeletal model.

    Coordinates are addressed by name. Values are SI inside (rad, m); :meth:`pose` takes the
    sidecar's user units (degrees for rotations, m for translations), :meth:`configuration` SI.
    The ground frame is OpenSim's: Y up, X anterior, Z to the right.

    Attributes:
        pin_model: the Pinocchio model (mimic joints on, gravity from the sidecar).
        sidecar: the typed sidecar records.
        urdf_path, sidecar_path: the files it was loaded from (``None`` for a model made in
            memory, :meth:`from_documents`).
        urdf_text: the URDF text of a model made in memory (``None`` when loaded from files).
        age_years: the subject's age for a pediatric model (:func:`pedspine.load_model` sets
            it; age-dependent tasks pick their posture by it), else ``None``.
        coordinates: every coordinate's record by name (independent, coupled and locked).
    """

    pin_model: object
    sidecar: sc.Sidecar
    urdf_path: Path | None
    sidecar_path: Path | None
    urdf_text: str | None = field(default=None, repr=False)
    age_years: float | None = None
    coordinates: dict[str, sc.CoordinateSpec] = field(init=False)

    def __post_init__(self) -> None:
        m = self.pin_model
        self.coordinates = {c.name: c for c in self.sidecar.coordinates}
        q_index = {}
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
            q_index[c.name] = joint.idx_q
        if len(set(q_index.values())) != len(q_index) or len(q_index) != m.nq:
            raise ModelMismatchError(
                f"the sidecar's {len(q_index)} independent coordinates do not match "
                f"Pinocchio's nq={m.nq}"
            )
        self._q_index = q_index
        self._independent = tuple(sorted(q_index, key=q_index.__getitem__))
        self._set_vector_maps()
        self._body_frame = {}
        for b in (self.sidecar.ground_link, *self.sidecar.bodies):
            if not m.existFrame(b, pin.FrameType.BODY):
                raise ModelMismatchError(f"body {b!r} of the sidecar is not a link of the URDF")
            self._body_frame[b] = m.getFrameId(b, pin.FrameType.BODY)

    def _set_vector_maps(self) -> None:
        """Index arrays of :meth:`coordinate_vector` (couplings name independent coordinates:
        the sidecar loader refuses chains)."""
        specs = self.sidecar.coordinates
        names = [c.name for c in specs]
        ind = [i for i, c in enumerate(specs) if c.name in self._q_index]
        dep = [i for i, c in enumerate(specs) if c.coupling is not None]
        self._vec_default = np.array([c.default_si for c in specs])
        self._vec_ind = np.array(ind, dtype=int)
        self._vec_q = np.array([self._q_index[specs[i].name] for i in ind], dtype=int)
        self._vec_mult = np.array([specs[i].pinocchio.multiplier for i in ind])
        self._vec_offset = np.array([specs[i].pinocchio.offset for i in ind])
        self._vec_dep = np.array(dep, dtype=int)
        self._vec_dep_ind = np.array([names.index(specs[i].coupling[0]) for i in dep], dtype=int)
        self._vec_dep_a = np.array([specs[i].coupling[1] for i in dep])
        self._vec_dep_b = np.array([specs[i].coupling[2] for i in dep])
        # Pinocchio's q/v entry and dq_pin/dq of each independent coordinate, in q order
        self._ind_q = np.array([self._q_index[n] for n in self._independent], dtype=int)
        self._ind_mult = np.array(
            [self.coordinates[n].pinocchio.multiplier for n in self._independent]
        )

    # -- loading ----------------------------------------------------------------------------
    @classmethod
    def load(
        cls,
        sidecar_path: str | Path,
        urdf_path: str | Path | None = None,
        *,
        check_schema: bool = True,
    ) -> Model:
        """Load a model from its sidecar (the URDF named in it is read from beside it).

        ``check_schema=False`` skips the sidecar's JSON Schema check (about a second on a
        full-body model), for files pedspine wrote itself.
        """
        sidecar_path = Path(sidecar_path)
        side = sc.load(sidecar_path, check_schema=check_schema)
        urdf_path = Path(urdf_path) if urdf_path is not None else sidecar_path.with_name(side.urdf)
        if not urdf_path.is_file():
            raise ModelMismatchError(f"URDF {urdf_path} named by {sidecar_path} does not exist")
        model = cls(pin_model_of(urdf_path.read_text(), side), side, urdf_path, sidecar_path)
        return model

    def __getstate__(self) -> dict:
        """Pickled as its URDF text and sidecar: Pinocchio's own serialisation of models with
        mimic joints does not survive a round trip (pin 4.1: forward kinematics crashes)."""
        state = self.__dict__.copy()
        state.pop("kinematic_layout", None)
        state.pop("body_mass_properties", None)
        state["pin_model"] = self.urdf_text or self.urdf_path.read_text()
        return state

    def __setstate__(self, state: dict) -> None:
        state = dict(state)
        state["pin_model"] = pin_model_of(state["pin_model"], state["sidecar"])
        self.__dict__.update(state)

    @classmethod
    def from_documents(cls, urdf_text: str, sidecar_doc: dict, *, check_schema: bool = True):
        """A model made in memory from a URDF text and a sidecar document (no files)."""
        side = sc.from_dict(sidecar_doc, "<in memory>", check_schema=check_schema)
        return cls(pin_model_of(urdf_text, side), side, None, None, urdf_text)

    @classmethod
    def shipped(cls, name: str) -> Model:
        """Load a model shipped in pedspine's ``urdf/`` folder by name (the shipped sidecars'
        schema is checked by the test suite, not on every load)."""
        from .data import model_files

        urdf, side = model_files(name)
        return cls.load(side, urdf, check_schema=False)

    @functools.cached_property
    def kinematic_layout(self):
        """Per-model constants of every :class:`pedspine.frame.Frame` (computed on first use)."""
        return kinematic_layout(self)

    @property
    def name(self) -> str:
        """The model's name (its sidecar file's stem; the sidecar's ``model`` made in memory)."""
        if self.sidecar_path is None:
            return self.sidecar.model
        return self.sidecar_path.name.removesuffix(".sidecar.json")

    # -- names ------------------------------------------------------------------------------
    @property
    def independent_coordinates(self) -> tuple[str, ...]:
        """Coordinates that Pinocchio's q holds, in q order: the order of every per-coordinate
        array pedspine returns (generalised forces, moment-arm columns, reserves)."""
        return self._independent

    @property
    def n_coordinates(self) -> int:
        """Number of independent coordinates (= Pinocchio's nq = nv)."""
        return len(self._independent)

    @property
    def bodies(self) -> tuple[str, ...]:
        return self.sidecar.bodies

    def coordinate(self, name: str) -> sc.CoordinateSpec:
        try:
            return self.coordinates[name]
        except KeyError:
            raise UnknownNameError("coordinate", name, self.coordinates) from None

    def q_index(self, coordinate: str) -> int:
        """Index in Pinocchio's q (and v) of an independent coordinate."""
        try:
            return self._q_index[coordinate]
        except KeyError:
            raise UnknownNameError(
                "independent coordinate", coordinate, self._independent
            ) from None

    def body_frame_id(self, body: str) -> int:
        """Pinocchio frame id of a body (the ground link included)."""
        try:
            return self._body_frame[body]
        except KeyError:
            raise UnknownNameError("body", body, self._body_frame) from None

    # -- configurations ---------------------------------------------------------------------
    def _value_si(self, name: str, value: object, to_si: float | None, clamp: bool) -> float:
        """One coordinate value checked (number, finite, settable, in range) and returned in SI.

        ``to_si`` is the factor from the user's unit (None: the coordinate's own unit, as
        :meth:`pose`; 1.0: SI, as :meth:`configuration`); errors quote the user's unit.
        """
        c = self.coordinate(name)
        factor, unit = (c.to_si, c.unit) if to_si is None else (1.0, "SI (rad or m)")
        try:
            v = float(value)  # type: ignore[arg-type]
        except (TypeError, ValueError):
            raise InvalidValueError(f"coordinate {name!r}", value, f"a number in {unit}") from None
        if not math.isfinite(v):
            raise InvalidValueError(f"coordinate {name!r}", value, f"a finite number in {unit}")
        if c.pinocchio is None:
            why = "locked" if c.locked else f"coupled to {c.coupling[0]!r}"  # type: ignore
            raise InvalidValueError(
                f"coordinate {name!r}", value, f"no value: it is {why}; set its independent one"
            )
        v_si = v * factor
        lo, hi = c.range_si
        if lo - RANGE_TOLERANCE_SI <= v_si <= hi + RANGE_TOLERANCE_SI or clamp:
            return min(max(v_si, lo), hi)
        raise InvalidValueError(
            f"coordinate {name!r}",
            value,
            f"a value within [{lo / factor:g}, {hi / factor:g}] {unit}",
        )

    def _q_of(self, values_si: Mapping[str, float]) -> np.ndarray:
        q = np.zeros(self.pin_model.nq)
        for name, i in self._q_index.items():
            c = self.coordinates[name]
            v = values_si.get(name, c.default_si)
            q[i] = c.pinocchio.multiplier * v + c.pinocchio.offset  # type: ignore[union-attr]
        return q

    def configuration(
        self, values_rad_or_m: Mapping[str, float] | None = None, *, clamp: bool = False
    ) -> np.ndarray:
        """Pinocchio q from coordinate values in SI (**radians**, m); others take their
        defaults. For degrees use :meth:`pose`.

        Raises:
            UnknownNameError: a name that is not a coordinate.
            InvalidValueError: a value that is not finite, set on a locked or dependent
                coordinate, or outside the coordinate's range (unless ``clamp``).
        """
        values = dict(values_rad_or_m or {})
        return self._q_of({n: self._value_si(n, v, 1.0, clamp) for n, v in values.items()})

    def pose(
        self,
        values_deg_or_m: Mapping[str, float] | None = None,
        /,
        *,
        clamp: bool = False,
        **by_name_deg_or_m: float,
    ) -> np.ndarray:
        """Pinocchio q from coordinate values in the user's units: **degrees** for rotations,
        m for translations, e.g. ``model.pose(pelvis_tilt=-30, hip_flexion_r=30)``; for radians
        use :meth:`configuration`.

        Unspecified coordinates take their defaults. Raises like :meth:`configuration`;
        ``clamp=True`` clamps values outside a coordinate's range instead of raising.
        """
        merged = {**(values_deg_or_m or {}), **by_name_deg_or_m}
        return self._q_of({n: self._value_si(n, v, None, clamp) for n, v in merged.items()})

    def check_configuration(self, q: object) -> np.ndarray:
        """q as a float array, checked: shape ``(nq,)`` and finite.

        Raises:
            InvalidValueError: naming the expected size (``model.pose()`` makes a q).
        """
        nq = self.pin_model.nq
        try:
            arr = np.asarray(q, dtype=float)
        except (TypeError, ValueError):
            raise InvalidValueError("configuration q", q, f"{nq} numbers") from None
        if arr.shape != (nq,):
            raise InvalidValueError(
                "configuration q",
                f"an array of shape {arr.shape}",
                f"shape ({nq},) for {self.name!r}, one value per independent coordinate "
                "(model.pose(...) or model.configuration(...) make one)",
            )
        if not np.all(np.isfinite(arr)):
            raise InvalidValueError("configuration q", "non-finite entries", "finite numbers")
        return arr

    def coordinate_array(self, what: str, values: object) -> np.ndarray:
        """Per-coordinate values (e.g. speeds rad/s, accelerations rad/s^2), checked: shape
        ``(n_coordinates,)`` in :attr:`independent_coordinates` order, finite; None is zeros."""
        n = self.n_coordinates
        if values is None:
            return np.zeros(n)
        arr = np.asarray(values, dtype=float)
        if arr.shape != (n,):
            raise InvalidValueError(
                what, f"shape {arr.shape}", f"shape ({n},), one per independent coordinate"
            )
        if not np.all(np.isfinite(arr)):
            raise InvalidValueError(what, "non-finite entries", "finite numbers")
        return arr

    def rates_to_pin(self, rates: np.ndarray) -> np.ndarray:
        """Coordinate rates (coordinate order) -> Pinocchio's velocity vector
        (``q_pin = multiplier * q + offset``, so ``v_pin = multiplier * rate``)."""
        out = np.zeros(self.pin_model.nv)
        out[self._ind_q] = self._ind_mult * np.asarray(rates, dtype=float)
        return out

    def forces_from_pin(self, tau_pin: np.ndarray) -> np.ndarray:
        """Pinocchio's tau -> generalised forces (N·m or N) per independent coordinate, in
        :attr:`independent_coordinates` order (the force conjugate to q is multiplier * tau_pin)."""
        return self._ind_mult * np.asarray(tau_pin, dtype=float)[self._ind_q]

    def columns_from_pin(self, jacobian_pin: np.ndarray) -> np.ndarray:
        """Columns of a Jacobian w.r.t. Pinocchio's v (last axis), reordered and scaled to the
        coordinates (:attr:`independent_coordinates` order)."""
        return jacobian_pin[..., self._ind_q] * self._ind_mult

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
        vector = self.coordinate_vector(self.check_configuration(q))
        return dict(zip(self.coordinates, vector.tolist(), strict=True))

    def coordinate_forces(self, tau_pin: np.ndarray) -> dict[str, float]:
        """Generalised forces per independent coordinate (N·m or N) from Pinocchio's tau."""
        return dict(zip(self._independent, self.forces_from_pin(tau_pin).tolist(), strict=True))

    # -- kinematics -------------------------------------------------------------------------
    def new_data(self) -> pin.Data:
        """A new Pinocchio Data of this model: ``pin.Data(model)``, not the binding's
        ``createData()``, which returns a copy of the Data it makes (8 ms instead of 2 ms on a
        full-body spine model, 40 times the kinematics of a frame)."""
        return pin.Data(self.pin_model)

    def body_placements(self, q: np.ndarray, data=None) -> dict[str, np.ndarray]:
        """4x4 placement of every body frame in the ground frame (transform ground <- body)."""
        data = data if data is not None else self.new_data()
        pin.framesForwardKinematics(self.pin_model, data, self.check_configuration(q))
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

    @functools.cached_property
    def body_mass_properties(self) -> dict[str, tuple[float, np.ndarray]]:
        """Body -> (mass_kg, centre of mass in the body frame (m)), from the URDF's
        ``<inertial>`` elements (a body without one: 0 kg at its origin). Pinocchio merges
        the bodies of fixed joints into one inertia; these are the bodies' own."""
        root = ET.fromstring(self.urdf_text or self.urdf_path.read_text())
        out = {b: (0.0, np.zeros(3)) for b in self.bodies}
        for link in root.iter("link"):
            name, inertial = link.get("name"), link.find("inertial")
            if name not in out or inertial is None:
                continue
            mass = inertial.find("mass")
            origin = inertial.find("origin")
            xyz = origin.get("xyz", "0 0 0") if origin is not None else "0 0 0"
            out[name] = (
                float(mass.get("value")) if mass is not None else 0.0,
                np.array([float(v) for v in xyz.split()]),
            )
        return out


# -- per-model constants every frame reads (pedspine.frame) ----------------------------------
@dataclass(frozen=True)
class KinematicLayout:
    """Constants of a model that every frame uses (computed once per model).

    Attributes:
        body_index: position of each body (the ground link included, last) in the arrays.
        body_frame_ids: (n_bodies,) Pinocchio frame id of each body.
        body_joint: (n_bodies,) Pinocchio id of the joint each body hangs from.
        transform_body_to_joint: (n_bodies, 4, 4) placement of each body in its joint's frame.
        moves_body: (n_bodies, nv_extended) which of Pinocchio's extended velocity columns
            (one per joint, mimic joints included) move each body.
        column_to_coordinate: (nv_extended, n_coordinates) folds extended Jacobian columns into
            coordinate columns (``q_pin = multiplier * q + offset`` included).
    """

    body_index: dict[str, int]
    body_frame_ids: np.ndarray
    body_joint: np.ndarray
    transform_body_to_joint: np.ndarray
    moves_body: np.ndarray
    column_to_coordinate: np.ndarray

    def index(self, body: str, model: Model) -> int:
        """Position of ``body`` in the arrays (UnknownNameError with close names if unknown)."""
        i = self.body_index.get(body)
        if i is None:
            model.body_frame_id(body)  # raises with suggestions
        return i  # type: ignore[return-value]


def extended_columns(pm) -> np.ndarray:
    """Pinocchio v index of each extended velocity column: a mimic joint's column (already
    scaled by its mimic factor in ``data.J``) moves its primary joint's coordinate; other
    joints' columns are their own."""
    v_of = np.arange(getattr(pm, "nvExtended", pm.nv))
    for j in range(1, pm.njoints):
        joint = pm.joints[j]
        e = getattr(joint, "idx_vExtended", joint.idx_v)
        for k in range(getattr(joint, "nvExtended", joint.nv)):
            v_of[e + k] = joint.idx_v + k
    return v_of


def kinematic_layout(model: Model) -> KinematicLayout:
    """The per-model constants of :class:`Frame` (see :attr:`Model.kinematic_layout`)."""
    pm = model.pin_model
    names = (*model.bodies, model.sidecar.ground_link)
    frame_ids = np.array([model.body_frame_id(b) for b in names], dtype=int)
    joints = np.array([pm.frames[int(f)].parentJoint for f in frame_ids], dtype=int)
    offsets = np.array([pm.frames[int(f)].placement.homogeneous for f in frame_ids])
    v_of = extended_columns(pm)
    n_ext = len(v_of)
    moves = np.zeros((len(names), n_ext), dtype=bool)
    for b, j in enumerate(joints):
        for s in pm.supports[int(j)]:
            joint = pm.joints[s]
            n = getattr(joint, "nvExtended", joint.nv)
            if s > 0 and n > 0:
                e = getattr(joint, "idx_vExtended", joint.idx_v)
                moves[b, e : e + n] = True
    fold_pin = np.zeros((n_ext, pm.nv))
    fold_pin[np.arange(n_ext), v_of] = 1.0
    fold = model.columns_from_pin(fold_pin)
    return KinematicLayout(
        {b: i for i, b in enumerate(names)}, frame_ids, joints, offsets, moves, fold
    )
