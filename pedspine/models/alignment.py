"""Sagittal alignment of a full-body model in its neutral pose (reference paper §2.2.1, Table A4).

Definitions, as measured on the model (ground frame: x anterior, y up, z right; a sagittal angle
is a rotation about z, positive when the anterior axis turns upwards, i.e. towards extension):

- **segmental angle** of level "X/Y" (X the superior vertebra): the sagittal angle of X's body
  frame relative to Y's. Positive is lordotic, negative kyphotic, as Table A4 prints them
  (Table 1: lumbar lordosis = the sum L5/S1..L1/L2, thoracic kyphosis = minus the sum
  T11/T12..T1/T2). At L5/S1 the inferior reference is the **sacral endplate**.
- **sacral endplate**: the models have no bone geometry, so the endplate's orientation is not
  measurable; it is *defined* by two markers on the sacrum, ``sacral_endplate_anterior`` and
  ``sacral_endplate_posterior``, 2 cm either side of the L5/S1 joint centre (the endplate's
  centre) along a line at the recipe's sacral slope in the neutral pose. The line's length
  carries no meaning, only its direction.
- **sacral slope** SS: the angle of the sacral endplate line below the horizontal (anterior end
  lower); **pelvic tilt** PT: the angle between the vertical and the line from the mid-point of
  the hip joint centres to the endplate centre, positive with the endplate behind the hips;
  **pelvic incidence** PI = PT + SS (the paper's Table A4 obeys it exactly).

:func:`align` rotates joint frames so that a model has a recipe's angles: the pelvis about its
origin (PT), each intervertebral joint about its centre (the joint's parent-side frame turns
with it, so its axes stay fixed in the superior vertebra), and the hip, shoulder and T1-head
joints turned back so that the legs, arms and head keep their ground orientation in the
neutral pose (standing upright, arms hanging, gaze level: a choice, the paper is silent).

**Three dimensions** (issue 21; ``docs/spine_alignment.md``): a level may also be given a lateral
bending angle LB and an axial rotation angle AR. The rotation of the superior vertebra's body
frame relative to the inferior one's (at L5/S1: relative to the sacral endplate) is then the
intrinsic Cardan sequence ``Rz(FE) Rx(LB) Ry(AR)`` (FE about z, then LB about the rotated
anterior axis x, then AR about the superior vertebra's own long axis y: the order of the joint's
own coordinates ``*_FE``, ``*_LB``, ``*_AR``). In the model's frames (x anterior, y up, z right)
**LB > 0 tilts the superior vertebra's top to the right** (its y axis turns towards +z: right
lateral bending) and **AR > 0 turns its anterior axis to the left** (its x axis turns towards -z:
left axial rotation, counter-clockwise seen from above). LB and AR are 0 in every shipped model;
with both 0 a level is built by exactly the sagittal code path (byte for byte the same model).
"""

from __future__ import annotations

import copy
import math
from collections.abc import Mapping

import numpy as np

from ..exceptions import BuildError, UnknownNameError
from ..model import Model
from ..osim.reader import OsimModel
from ..statics.spinal_loads import vertebra_label

#: markers that define the sacral endplate (see the module docstring)
ENDPLATE_MARKERS = ("sacral_endplate_anterior", "sacral_endplate_posterior")
ENDPLATE_HALF_LENGTH_M = 0.02
#: joints turned back so that their child keeps its ground orientation at neutral
KEEP_ORIENTATION = ("hip_r", "hip_l", "shoulder_R", "shoulder_L", "T1_head_neck")
PELVIS_JOINT = "ground_pelvis"
SAGITTAL_TOL_DEG = 1e-6


def rotation_z(angle_rad: float) -> np.ndarray:
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rotation_x(angle_rad: float) -> np.ndarray:
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rotation_y(angle_rad: float) -> np.ndarray:
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def cardan_zxy_deg(rotation: np.ndarray) -> tuple[float, float, float]:
    """(FE, LB, AR) in deg with ``rotation = Rz(FE) Rx(LB) Ry(AR)`` (module docstring)."""
    r = np.asarray(rotation, dtype=float)
    lb = math.asin(max(-1.0, min(1.0, float(r[2, 1]))))
    ar = math.atan2(-float(r[2, 0]), float(r[2, 2]))
    fe = math.atan2(-float(r[0, 1]), float(r[1, 1]))
    return math.degrees(fe), math.degrees(lb), math.degrees(ar)


def sagittal_angle_deg(rotation: np.ndarray) -> float:
    """Rotation about ground z (deg) of a frame whose z axis is ground z."""
    return math.degrees(math.atan2(rotation[1, 0], rotation[0, 0]))


def spinal_levels(model: OsimModel) -> dict[str, str]:
    """Level label ("L5/S1") -> the joint between its two vertebrae, caudal to cranial."""
    out = {}
    for j in model.joints:
        sup, inf = vertebra_label(j.child_body), vertebra_label(j.parent_body)
        if sup != j.child_body and inf != j.parent_body:
            out[f"{sup}/{inf}"] = j.name
    return out


def _joint(model: OsimModel, name: str):
    for j in model.joints:
        if j.name == name:
            return j
    raise UnknownNameError("joint", name, [j.name for j in model.joints])


def _midhip(x: Mapping[str, np.ndarray]) -> np.ndarray:
    return (x["femur_r"][:3, 3] + x["femur_l"][:3, 3]) / 2


def measure(model: Model) -> dict[str, float]:
    """Segmental angles (keyed by level label) and ``PT``, ``SS``, ``PI`` (deg) at neutral."""
    q = model.pose()
    x = model.body_placements(q)
    mk = model.marker_positions(q)
    out = {}
    for j in model.sidecar.joints:
        sup, inf = vertebra_label(j.child), vertebra_label(j.parent)
        if sup == j.child or inf == j.parent or inf == "S1":
            continue
        out[f"{sup}/{inf}"] = sagittal_angle_deg(x[j.parent][:3, :3].T @ x[j.child][:3, :3])
    centre = x["lumbar5"][:3, 3]
    d = _midhip(x)
    out["PT"] = math.degrees(math.atan2(d[0] - centre[0], centre[1] - d[1]))
    if all(m in mk for m in ENDPLATE_MARKERS):
        a, p = (mk[m] for m in ENDPLATE_MARKERS)
        ss = math.degrees(math.atan2(p[1] - a[1], a[0] - p[0]))
        out["SS"] = ss
        out["PI"] = out["PT"] + ss
        out["L5/S1"] = sagittal_angle_deg(x["lumbar5"][:3, :3]) + ss
    return out


def _turn_parent_frame(joint, angle_rad: float) -> None:
    t = joint.transform_parent_body_to_parent_frame.copy()
    t[:3, :3] = t[:3, :3] @ rotation_z(angle_rad)
    joint.transform_parent_body_to_parent_frame = t


def _bend_parent_frame(joint, lb_rad: float, ar_rad: float) -> None:
    """Post-rotate the joint's parent frame so that the superior body's orientation relative to
    the inferior one gains ``Rx(lb) Ry(ar)`` about the superior body's own axes."""
    c = joint.transform_child_body_to_child_frame[:3, :3]
    t = joint.transform_parent_body_to_parent_frame.copy()
    t[:3, :3] = t[:3, :3] @ c.T @ rotation_x(lb_rad) @ rotation_y(ar_rad) @ c
    joint.transform_parent_body_to_parent_frame = t


def _turn_pelvis(model: OsimModel, angle_rad: float) -> None:
    """Turn the pelvis (and everything on it) about its origin by ``angle_rad`` about z, the
    ground-pelvis joint's axes staying ground-aligned."""
    joint = _joint(model, PELVIS_JOINT)
    t = joint.transform_child_body_to_child_frame.copy()
    t[:3, :] = rotation_z(-angle_rad) @ t[:3, :]
    joint.transform_child_body_to_child_frame = t


def _check_sagittal(model: Model, bodies) -> None:
    x = model.body_placements(model.pose())
    for b in bodies:
        tilt = math.degrees(math.acos(min(1.0, abs(float(x[b][2, 2])))))
        if tilt > SAGITTAL_TOL_DEG:
            raise BuildError(model.name, f"tilt of {b}'s z axis from ground z (deg)", tilt, 0, 0)


def _endplate_markers(model: OsimModel, x, sacral_slope_deg: float) -> OsimModel:
    """A copy of ``model`` with the sacral endplate markers on the sacrum (module docstring);
    only the marker list is new, the rest is shared with ``model`` (``align``'s own copy)."""
    out = copy.copy(model)
    r_sacrum, p_sacrum = x["sacrum"][:3, :3], x["sacrum"][:3, 3]
    centre = r_sacrum.T @ (x["lumbar5"][:3, 3] - p_sacrum)
    ss = math.radians(sacral_slope_deg)
    along = r_sacrum.T @ np.array([math.cos(ss), -math.sin(ss), 0.0])  # anterior and down
    out.markers = [m for m in out.markers if m[0] not in ENDPLATE_MARKERS]
    out.markers.append((ENDPLATE_MARKERS[0], "sacrum", centre + ENDPLATE_HALF_LENGTH_M * along))
    out.markers.append((ENDPLATE_MARKERS[1], "sacrum", centre - ENDPLATE_HALF_LENGTH_M * along))
    return out


def _keep_orientations(model: OsimModel, before, after) -> None:
    """Turn each :data:`KEEP_ORIENTATION` joint's parent frame so its child frame has the ground
    orientation it had ``before``."""
    for name in KEEP_ORIENTATION:
        joint = _joint(model, name)
        parent = joint.parent_body
        t = joint.transform_parent_body_to_parent_frame.copy()
        t[:3, :3] = after[parent][:3, :3].T @ before[parent][:3, :3] @ t[:3, :3]
        joint.transform_parent_body_to_parent_frame = t


def align(
    model: OsimModel,
    loaded,
    segmental_deg: Mapping[str, float],
    pelvic_tilt_deg: float,
    sacral_slope_deg: float,
    lateral_bending_deg: Mapping[str, float] | None = None,
    axial_rotation_deg: Mapping[str, float] | None = None,
) -> OsimModel:
    """A copy of ``model`` with the given neutral-pose alignment (module docstring).

    Args:
        loaded: ``OsimModel -> Model`` (loads a model in Pinocchio, to measure it).
        segmental_deg: level label -> target segmental (FE) angle (deg), every level.
        lateral_bending_deg, axial_rotation_deg: level label -> LB / AR (deg); a level not
            given has 0 (module docstring for the order and signs).
    """
    lateral_bending_deg = lateral_bending_deg or {}
    axial_rotation_deg = axial_rotation_deg or {}
    base = loaded(model)
    levels = spinal_levels(model)
    for label in [*lateral_bending_deg, *axial_rotation_deg]:
        if label not in levels:
            raise UnknownNameError("spinal level", label, list(levels))
    _check_sagittal(
        base, ["pelvis", "sacrum", *(_joint(model, j).child_body for j in levels.values())]
    )
    now = measure(base)
    x0 = base.body_placements(base.pose())
    out = copy.deepcopy(model)
    d_pt = pelvic_tilt_deg - now["PT"]
    _turn_pelvis(out, math.radians(d_pt))
    l5_now = sagittal_angle_deg(x0["lumbar5"][:3, :3]) + d_pt
    for label, joint in levels.items():
        target = float(segmental_deg[label])
        if label == "L5/S1":
            delta = (target - sacral_slope_deg) - l5_now
        else:
            delta = target - now[label]
        _turn_parent_frame(_joint(out, joint), math.radians(delta))
        lb = float(lateral_bending_deg.get(label, 0.0))
        ar = float(axial_rotation_deg.get(label, 0.0))
        if lb != 0.0 or ar != 0.0:
            _bend_parent_frame(_joint(out, joint), math.radians(lb), math.radians(ar))
    mid = loaded(out)
    _keep_orientations(out, x0, mid.body_placements(mid.pose()))
    return _endplate_markers(out, mid.body_placements(mid.pose()), sacral_slope_deg)
