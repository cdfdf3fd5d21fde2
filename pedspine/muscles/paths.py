"""Muscle path geometry: path points in the ground frame and path lengths (m).

A path is the ordered list of its *active* points: fixed points always, conditional points
while their coordinate lies in their range (bounds included, as OpenSim), moving points at
the location their functions give for the current coordinate values. The length is the sum of
the straight segments between consecutive active points: the path of a muscle without wraps
(muscles with wraps: :mod:`pedspine.muscles.wrapping`, which the batched geometry uses).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pinocchio as pin

from ..model import Model
from ..sidecar import MuscleSpec, PathPointSpec


def is_active(point: PathPointSpec, coordinate_values_si: Mapping[str, float]) -> bool:
    """Whether a path point is part of the path at these coordinate values."""
    if point.kind != "conditional":
        return True
    lo, hi = point.active_range_si  # type: ignore[misc]
    return lo <= coordinate_values_si[point.coordinate] <= hi  # type: ignore[index]


def location_in_link(point: PathPointSpec, coordinate_values_si: Mapping[str, float]) -> np.ndarray:
    """Location (m) of a path point in its link frame at these coordinate values."""
    if point.kind != "moving":
        return point.location_m  # type: ignore[return-value]
    xyz = np.array(
        [
            float(f.value(coordinate_values_si[c]))
            for f, c in zip(point.functions, point.coordinates, strict=True)
        ]
    )  # type: ignore[arg-type]
    if point.frame_rotation is not None:
        xyz = point.frame_rotation @ xyz + point.frame_translation_m
    return xyz


def path_points_in_ground(
    model: Model, data, muscle: MuscleSpec, coordinate_values_si: Mapping[str, float]
) -> np.ndarray:
    """(k, 3) active path points in the ground frame; ``data`` must hold frame placements."""
    pts = []
    for p in muscle.path:
        if not is_active(p, coordinate_values_si):
            continue
        placement = data.oMf[model.body_frame_id(p.link)]
        pts.append(
            placement.rotation @ location_in_link(p, coordinate_values_si) + placement.translation
        )
    return np.array(pts)


def path_length_m(points_in_ground: np.ndarray) -> float:
    """Length (m) of the polyline through the points."""
    return float(np.linalg.norm(np.diff(points_in_ground, axis=0), axis=1).sum())


def path_lengths_m(model: Model, q: np.ndarray) -> dict[str, float]:
    """Every muscle's path length (m) at Pinocchio configuration q."""
    data = model.new_data()
    pin.framesForwardKinematics(model.pin_model, data, model.check_configuration(q))
    values = model.coordinate_values(q)
    return {
        m.name: path_length_m(path_points_in_ground(model, data, m, values))
        for m in model.sidecar.muscles
    }
