"""Reference implementations the frame-state path is checked against: written the slow,
direct way, per muscle and per point, on Pinocchio's own frame Jacobians and RNEA with every
muscle point force as an external force (the method pedspine used before the frame state).
A muscle with wraps applies its forces where the single-muscle wrapping code puts them
(``muscle_wrapped_path``, ``point_forces_per_tension``: the tangent points on the surfaces'
bodies included)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from conftest import pin_data

from pedspine.frame import Frame
from pedspine.muscles.paths import is_active, path_points_in_ground
from pedspine.muscles.wrapping import point_forces_per_tension
from pedspine.muscles.wrapping.muscle import muscle_wrapped_path


def muscle_point_forces(model, q, tensions_N):
    """[(body, point in ground, force in ground)] of every active path point, per muscle (the
    muscles of zero tension, which apply no force, left out)."""
    data = pin_data(model.pin_model)
    pin.framesForwardKinematics(model.pin_model, data, q)
    values = model.coordinate_values(q)
    frame = None
    out = []
    for m, tension in zip(model.sidecar.muscles, tensions_N, strict=True):
        if tension == 0:
            continue
        if m.wraps:
            frame = frame or Frame(model, q)
            path = muscle_wrapped_path(frame, m)
            forces = tension * point_forces_per_tension(path)
            out += list(zip(path.bodies, path.points_m, forces, strict=True))
            continue
        links = [p.link for p in m.path if is_active(p, values)]
        pts = path_points_in_ground(model, data, m, values)
        for k in range(len(pts)):
            f = np.zeros(3)
            if k + 1 < len(pts):
                f += tension * (pts[k + 1] - pts[k]) / np.linalg.norm(pts[k + 1] - pts[k])
            if k > 0:
                f += tension * (pts[k - 1] - pts[k]) / np.linalg.norm(pts[k - 1] - pts[k])
            out.append((links[k], pts[k], f))
    return out


def generalized_forces_of_points(model, q, point_forces):
    """sum_k J_k^T f_k (coordinate order) with J_k from Pinocchio's getFrameJacobian."""
    pm = model.pin_model
    data = pin_data(pm)
    pin.computeJointJacobians(pm, data, q)
    pin.updateFramePlacements(pm, data)
    tau = np.zeros(pm.nv)
    for body, p, f in point_forces:
        fid = model.body_frame_id(body)
        jac = pin.getFrameJacobian(pm, data, fid, pin.LOCAL_WORLD_ALIGNED)
        r = p - data.oMf[fid].translation
        jp = jac[:3] - np.cross(r[:, None], jac[3:], axis=0)
        tau += jp.T @ f
    return model.forces_from_pin(tau)


def spinal_wrenches(model, q, point_forces, levels):
    """(n_levels, 6) [force; moment] of each level in its disc frame: RNEA with every point
    force as fext, then Data.f of the level's last URDF joint expressed in the disc frame."""
    pm = model.pin_model
    data = pin_data(pm)
    pin.forwardKinematics(pm, data, q)
    fext = [pin.Force.Zero() for _ in range(pm.njoints)]
    for body, p, f in point_forces:
        joint = pm.frames[model.body_frame_id(body)].parentJoint
        placement = data.oMi[joint]
        f_local = placement.rotation.T @ f
        fext[joint] = fext[joint] + pin.Force(f_local, np.cross(placement.actInv(p), f_local))
    zero = np.zeros(pm.nv)
    pin.rnea(pm, data, q, zero, zero, fext)
    out = []
    for j in levels:
        first, last = pm.getJointId(j.urdf_joints[0]), pm.getJointId(j.urdf_joints[-1])
        disc = data.oMi[pm.parents[first]] * pm.jointPlacements[first]
        w = disc.actInv(data.oMi[last]).act(data.f[last])
        out.append(np.concatenate([w.linear, w.angular]))
    return np.array(out)
