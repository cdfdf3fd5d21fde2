"""A spine rhythm for inverse kinematics: every thoracolumbar level's rotation a fixed share of
its group's total, per direction.

Skin markers cannot resolve 17 levels x 3 rotations; tracked through a rhythm, the spine has
three degrees of freedom (``regions="whole"``: L5/S1-T1/T2 flexion-extension FE, lateral
bending LB and axial rotation AR) or six (``"lumbar+thoracic"``: the lumbar L5/S1-L1/L2 and
thoracic T12/L1-T1/T2 regions apart, for a marker set that sees the thoracolumbar junction).
The shares are the reference paper's own: in its Polga extension, lateral bending and twisting
simulations (Schmid et al. 2020, Tables A6-A8) it spread the trunk's rotation over the levels;
a level's share is its angle there over the sum of its group's angles in the same direction.
``tables/spine_rhythm.csv`` names each region's levels and the paper's row of each direction
(the angles themselves are in ``tables/paper_a6..a8_*.csv``).

Each group has a driver, its level of the largest share (the first in the table's order on a
tie); every other level of the group follows it by a linear coupling,
``level = share_level / share_driver x driver``, so that a driver coordinate holds its own
level's angle. The couplings are OpenSim ``CoordinateCouplerConstraint`` s (written into the
``.osim``, so OpenSim's IK runs the very same model) and URDF mimic joints (pedspine's).

Where the issue was silent (pedspine's choice): the rhythm is a kinematic assumption of the
marker fit only; inverse dynamics, static optimisation and the intervertebral loads take the
fitted level angles on the model without couplings (:func:`uncoupled_values`), so that each
level is held by its own muscles (no constraint torque hides in a level's reaction).
"""

from __future__ import annotations

import copy
from dataclasses import dataclass
from functools import cache

import numpy as np

from .. import functions as fn
from ..data import load_table
from ..exceptions import InvalidValueError, UnknownNameError
from ..model import Model
from ..models.paper_tables import validation_posture_deg
from ..osim.reader import Coupler, OsimModel

TABLE = "spine_rhythm"
DIRECTIONS = ("FE", "LB", "AR")


#: ``regions`` of :func:`spine_rhythm`: the table's two regions, or one over all 17 levels
REGIONS = ("whole", "lumbar+thoracic")


@dataclass(frozen=True)
class RhythmGroup:
    """Levels that turn together in one direction.

    Attributes:
        region: ``lumbar``, ``thoracic`` or ``thoracolumbar`` (both, one group).
        direction: ``FE``, ``LB`` or ``AR``.
        coordinates: the levels' coordinates (``L5_S1_FE`` ...), caudal to cranial.
        angles_deg: (same order) the reference paper's angles the shares come from.
        source: the reference paper's row of those angles.
    """

    region: str
    direction: str
    coordinates: tuple[str, ...]
    angles_deg: tuple[float, ...]
    source: str

    @property
    def shares(self) -> tuple[float, ...]:
        """Each level's share of the group's total rotation (sum 1)."""
        total = sum(self.angles_deg)
        return tuple(a / total for a in self.angles_deg)

    @property
    def driver(self) -> str:
        """The coordinate of the largest share (the first on a tie): the group's free one."""
        return self.coordinates[self.angles_deg.index(max(self.angles_deg))]

    def multipliers(self) -> dict[str, float]:
        """Every other level's coordinate -> its multiplier of the driver."""
        top = max(self.angles_deg)
        return {
            c: a / top
            for c, a in zip(self.coordinates, self.angles_deg, strict=True)
            if c != self.driver
        }


@dataclass(frozen=True)
class SpineRhythm:
    """The groups of a rhythm: ``lumbar+thoracic`` (six: each region in each direction) or
    ``whole`` (three: the 17 levels in each direction)."""

    regions: str
    groups: tuple[RhythmGroup, ...]

    @property
    def drivers(self) -> tuple[str, ...]:
        return tuple(g.driver for g in self.groups)

    def couplings(self) -> dict[str, tuple[str, float]]:
        """Dependent coordinate -> (its driver, multiplier)."""
        return {c: (g.driver, k) for g in self.groups for c, k in g.multipliers().items()}

    def level_values(self, driver_values: dict[str, float]) -> dict[str, float]:
        """Every level's value (rad) from the drivers' values (rad; a driver not given: 0)."""
        out = {d: float(driver_values.get(d, 0.0)) for d in self.drivers}
        out.update({c: k * out[d] for c, (d, k) in self.couplings().items()})
        return out


def _group(row: dict[str, object]) -> RhythmGroup:
    direction, study, task = str(row["direction"]), str(row["paper_study"]), str(row["paper_task"])
    if direction not in DIRECTIONS:
        raise InvalidValueError(f"direction of {TABLE}.csv row {row}", direction, DIRECTIONS)
    angles = validation_posture_deg(study, task)
    coords = tuple(f"{level}_{direction}" for level in str(row["levels"]).split())
    missing = [c for c in coords if c not in angles]
    if missing:
        raise UnknownNameError(f"coordinate of {study} {task!r}", missing[0], list(angles))
    values = tuple(angles[c] for c in coords)
    if sum(values) <= 0 or min(values) < 0:
        raise InvalidValueError(
            f"{study} {task!r} angles of {coords}", values, "non-negative with a positive sum"
        )
    source = f"Schmid et al. 2020, Tables A6-A8, {study}: {task}"
    return RhythmGroup(str(row["region"]), direction, coords, values, source)


def _merged(groups: list[RhythmGroup]) -> tuple[RhythmGroup, ...]:
    """One group per direction over all the regions (same paper row, so the same scale)."""
    out = []
    for d in DIRECTIONS:
        parts = [g for g in groups if g.direction == d]
        if len({g.source for g in parts}) != 1:
            raise InvalidValueError(
                f"{TABLE}.csv rows of {d}", [g.source for g in parts], "one paper row"
            )
        coords = tuple(c for g in parts for c in g.coordinates)
        angles = tuple(a for g in parts for a in g.angles_deg)
        out.append(RhythmGroup("thoracolumbar", d, coords, angles, parts[0].source))
    return tuple(out)


@cache
def spine_rhythm(regions: str = "whole") -> SpineRhythm:
    """The rhythm of ``tables/spine_rhythm.csv`` (shares from the reference paper's tables):
    ``regions="whole"`` one group per direction over L5/S1-T1/T2 (3 free coordinates: what a
    marker set with no markers between the sacrum and C7, such as the models' own, can
    resolve), ``"lumbar+thoracic"`` the lumbar and thoracic regions apart (6)."""
    if regions not in REGIONS:
        raise InvalidValueError("regions of the spine rhythm", regions, REGIONS)
    groups = [_group(r) for r in load_table(TABLE)]
    return SpineRhythm(regions, tuple(groups) if regions != "whole" else _merged(groups))


def with_spine_rhythm(model: OsimModel, rhythm: SpineRhythm | None = None) -> OsimModel:
    """A copy of ``model`` whose thoracolumbar levels follow ``rhythm`` (default
    :func:`spine_rhythm`): one linear ``CoordinateCouplerConstraint`` per dependent level
    (named ``DEPENDENT_rhythm``), the drivers left free.

    Raises:
        UnknownNameError: the model lacks a level coordinate of the rhythm.
        InvalidValueError: a level is already coupled, or a dependent level is locked.
    """
    rhythm = rhythm or spine_rhythm()
    coupled = {c.dependent for c in model.couplers}
    for coordinate in (c for g in rhythm.groups for c in g.coordinates):
        if coordinate not in model.coordinates:
            raise UnknownNameError("spine-rhythm coordinate", coordinate, list(model.coordinates))
        if coordinate in coupled:
            raise InvalidValueError(
                f"coordinate {coordinate!r} of {model.name!r}", "coupled", "a free level"
            )
    out = copy.deepcopy(model)
    for dependent, (driver, k) in rhythm.couplings().items():
        if out.coordinates[dependent].locked:
            raise InvalidValueError(
                f"coordinate {dependent!r} of {model.name!r}", "locked", "an unlocked level"
            )
        out.couplers.append(Coupler(f"{dependent}_rhythm", dependent, driver, fn.Linear(k, 0.0)))
    out.name = f"{model.name}_rhythm"
    return out


def uncoupled_values(rhythm_model: Model, values: np.ndarray, model: Model) -> np.ndarray:
    """(n_frames, n) the values of ``model``'s independent coordinates (the model without the
    rhythm) from (n_frames, m) values of ``rhythm_model``'s (e.g. its IK result): every level
    at its share of its driver, every other coordinate as it was."""
    values = np.atleast_2d(values)
    out = np.empty((len(values), len(model.independent_coordinates)))
    for k, v in enumerate(values):
        every = rhythm_model.coordinate_values(
            rhythm_model.configuration(
                dict(zip(rhythm_model.independent_coordinates, v, strict=True))
            )
        )
        missing = [c for c in model.independent_coordinates if c not in every]
        if missing:
            raise UnknownNameError(
                f"coordinate of {model.name!r} in {rhythm_model.name!r}", missing[0], list(every)
            )
        out[k] = [every[c] for c in model.independent_coordinates]
    return out
