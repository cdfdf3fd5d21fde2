"""Small rigid-transform helpers on 4x4 homogeneous matrices (numpy, SI units).

A transform ``transform_a_to_b`` maps coordinates of a point expressed in frame b into frame a
(``p_a = T_a_b @ p_b``), i.e. it is the placement of frame b in frame a.
"""

from __future__ import annotations

import math

import numpy as np


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a x b`` along the last axis of broadcastable (..., 3) arrays; the same as ``np.cross``
    without its axis handling, which costs ~10 us per call on the hot path."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def wrenches(points: np.ndarray, forces: np.ndarray) -> np.ndarray:
    """(..., 6) ``[f, p x f]``: forces applied at points as wrenches about the origin, written
    into one array (the numbers of ``np.hstack([f, cross(p, f)])`` without its copies)."""
    out = np.empty((*forces.shape[:-1], 6))
    out[..., :3] = forces
    a0, a1, a2 = points[..., 0], points[..., 1], points[..., 2]
    b0, b1, b2 = forces[..., 0], forces[..., 1], forces[..., 2]
    out[..., 3] = a1 * b2 - a2 * b1
    out[..., 4] = a2 * b0 - a0 * b2
    out[..., 5] = a0 * b1 - a1 * b0
    return out


def rotation_about_axis(axis: np.ndarray, angle_rad: float) -> np.ndarray:
    """3x3 rotation by ``angle_rad`` about the unit ``axis`` (Rodrigues)."""
    x, y, z = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    v = 1.0 - c
    return np.array(
        [
            [c + x * x * v, x * y * v - z * s, x * z * v + y * s],
            [y * x * v + z * s, c + y * y * v, y * z * v - x * s],
            [z * x * v - y * s, z * y * v + x * s, c + z * z * v],
        ]
    )


def rotations_about_axis(axis: np.ndarray, angles_rad: np.ndarray) -> np.ndarray:
    """(n, 3, 3) rotations by each of ``angles_rad`` about the unit ``axis`` (vectorised)."""
    x, y, z = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    c, s = np.cos(angles_rad), np.sin(angles_rad)
    v = 1.0 - c
    return np.stack(
        [
            np.stack([c + x * x * v, x * y * v - z * s, x * z * v + y * s], axis=-1),
            np.stack([y * x * v + z * s, c + y * y * v, y * z * v - x * s], axis=-1),
            np.stack([z * x * v - y * s, z * y * v + x * s, c + z * z * v], axis=-1),
        ],
        axis=-2,
    )


def body_fixed_xyz(angles_rad: np.ndarray) -> np.ndarray:
    """3x3 rotation of a body-fixed X-Y-Z sequence (OpenSim's frame ``orientation``)."""
    a, b, c = angles_rad
    return (
        rotation_about_axis(np.array([1.0, 0, 0]), a)
        @ rotation_about_axis(np.array([0, 1.0, 0]), b)
        @ rotation_about_axis(np.array([0, 0, 1.0]), c)
    )


def transform(
    rotation: np.ndarray | None = None, translation: np.ndarray | None = None
) -> np.ndarray:
    """4x4 homogeneous transform from a 3x3 rotation and a 3-vector translation."""
    t = np.eye(4)
    if rotation is not None:
        t[:3, :3] = rotation
    if translation is not None:
        t[:3, 3] = translation
    return t


def inverse(t: np.ndarray) -> np.ndarray:
    """Inverse of a rigid 4x4 transform."""
    r = t[:3, :3]
    out = np.eye(4)
    out[:3, :3] = r.T
    out[:3, 3] = -r.T @ t[:3, 3]
    return out


def rpy_from_rotation(r: np.ndarray) -> tuple[float, float, float]:
    """URDF roll-pitch-yaw (R = Rz(yaw) Ry(pitch) Rx(roll)) of a 3x3 rotation.

    Robust near pitch = +-pi/2, where roll and yaw are split so that the rotation is
    reproduced to rounding error.
    """
    sy = -r[2, 0]
    cy = math.hypot(r[0, 0], r[1, 0])
    pitch = math.atan2(sy, cy)
    if cy > 1e-9:
        roll = math.atan2(r[2, 1], r[2, 2])
        yaw = math.atan2(r[1, 0], r[0, 0])
    else:  # gimbal lock: only roll - yaw (or roll + yaw) is defined
        yaw = 0.0
        roll = math.atan2(-r[1, 2], r[1, 1])
    return roll, pitch, yaw


def rotation_from_rpy(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """3x3 rotation of URDF roll-pitch-yaw angles."""
    return (
        rotation_about_axis(np.array([0, 0, 1.0]), yaw)
        @ rotation_about_axis(np.array([0, 1.0, 0]), pitch)
        @ rotation_about_axis(np.array([1.0, 0, 0]), roll)
    )


def rotation_angle_rad(r: np.ndarray) -> float:
    """Angle of the rotation r (0..pi), accurate for small angles."""
    skew = np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]])
    return math.atan2(0.5 * float(np.linalg.norm(skew)), 0.5 * (float(np.trace(r)) - 1.0))
