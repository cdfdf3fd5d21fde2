"""The viewer's scene of a model at a pose: skeleton, muscles, loads, supports and discs.

:func:`build_scene` is a pure function of (model, q, result): it draws nothing and imports no
meshcat, so scenes can be tested without a browser. With a
:class:`~pedspine.statics.result.StaticOptimizationResult`:

* muscles with wraps follow their wrapped paths (the arcs on the surfaces), and the wrap surfaces
  are drawn when asked for (``show_wrap_surfaces``);
* muscles are coloured by activation on :data:`~pedspine.viewer.colors.ACTIVATION_RAMP`
  (otherwise all in :data:`~pedspine.viewer.colors.MUSCLE_FIXED`);
* each intervertebral disc is coloured by its compression in body weights
  (``result.spinal_loads``) on :data:`~pedspine.viewer.colors.COMPRESSION_RAMP_BW`;
* external loads (point forces, held masses' weights) and support forces (point actuators)
  are arrows ``ARROW_M_PER_BODY_WEIGHT`` m long per body weight of force, whose head touches
  the application point (the arrow pushes on the body). Pure moments are not drawn.
"""

from __future__ import annotations

import numpy as np

from ..frame import Frame
from ..model import Model
from ..muscles.geometry import MuscleGeometry
from ..statics.loads import as_wrenches
from . import colors
from .objects import LegendItem, Scene, SceneObject
from .skeleton import Posed, placement_along, skeleton
from .wraps import wrap_surface_objects, wrapped_points_m

#: Arrow length (m) per body weight of force.
ARROW_M_PER_BODY_WEIGHT = 1.0
ARROW_SHAFT_RADIUS_M = 0.006
MIN_ARROW_N = 1e-3  # forces below this draw no arrow
MUSCLE_LINE_PX = 2.0


def posed(model: Model, q: np.ndarray) -> Posed:
    q = model.check_configuration(q)
    return Posed(model, model.body_placements(q), model.marker_positions(q))


def muscles(model: Model, q: np.ndarray, activations=None) -> list[SceneObject]:
    """One polyline per muscle through its active path points (ground, m) -- a muscle with wraps
    along its wrapped path, arcs on the surfaces (:mod:`.wraps`) -- coloured by its activation
    when given."""
    geometry = MuscleGeometry(model)
    frame = Frame(model, q)
    state = geometry.at(frame, with_moment_arms=False)
    which = geometry.point_muscle_index
    out = []
    for i, m in enumerate(model.sidecar.muscles):
        if m.wraps:
            pts = wrapped_points_m(frame, m)
        else:
            pts = state.points_in_ground_m[(which == i) & state.active]
        a = None if activations is None else float(activations[i])
        color = colors.MUSCLE_FIXED if a is None else colors.ramp_color(colors.ACTIVATION_RAMP, a)
        out.append(
            SceneObject(
                f"muscles/{m.name}",
                "polyline",
                (MUSCLE_LINE_PX,),
                np.eye(4),
                color,
                points_m=pts,
                body=m.path[0].link,
                value=a,
            )
        )
    return out


def arrow(name: str, point, force_N, body_weight_N: float, color, body: str):
    """An arrow whose head touches ``point`` (ground, m), along ``force_N``, or None."""
    f = np.asarray(force_N, dtype=float)
    magnitude = float(np.linalg.norm(f))
    if magnitude < MIN_ARROW_N:
        return None
    length = ARROW_M_PER_BODY_WEIGHT * magnitude / body_weight_N
    tail = np.asarray(point, dtype=float) - length * f / magnitude
    t = placement_along(tail, f)
    return SceneObject(
        name, "arrow", (length, ARROW_SHAFT_RADIUS_M), t, color, body=body, value=magnitude
    )


def force_arrows(p: Posed, result) -> list[SceneObject]:
    """Arrows of the result's supports and external loads."""
    out = []
    bw = result.body_weight_N
    for act, f in zip(result.point_actuators, result.point_actuator_forces_N, strict=True):
        point = p.to_ground(act.body, np.array(act.point_m))
        out.append(arrow(f"supports/{act.name}", point, f, bw, colors.SUPPORT_ARROW, act.body))
    gravity = np.asarray(p.model.sidecar.gravity_m_per_s2, dtype=float)
    for k, (body, point, force, _moment, frame) in enumerate(as_wrenches(result.loads, gravity)):
        if point is None or force is None:
            continue
        rot = p.placements[body][:3, :3]
        f = rot @ force if frame == "body" else force
        out.append(
            arrow(f"loads/{k}_{body}", p.to_ground(body, point), f, bw, colors.LOAD_ARROW, body)
        )
    return [o for o in out if o is not None]


def disc_colours(result) -> tuple[dict, dict]:
    """(colour, compression N) per intervertebral joint name."""
    col, val = {}, {}
    for row in result.spinal_loads.levels:
        bw = row.compression_N / result.body_weight_N
        col[row.level] = colors.ramp_color(colors.COMPRESSION_RAMP_BW, bw)
        val[row.level] = row.compression_N
    return col, val


def legend(result) -> tuple[LegendItem, ...]:
    if result is None:
        return (
            LegendItem(
                "muscles",
                (("no solution: one colour", colors.MUSCLE_FIXED),),
                "run with a solution (--solve) to colour by activation",
            ),
        )
    act = tuple((f"{v:g}", c) for v, c in colors.ACTIVATION_RAMP)
    comp = tuple((f"{v:g} BW", c) for v, c in colors.COMPRESSION_RAMP_BW)
    return (
        LegendItem("muscle activation", act),
        LegendItem("disc compression (body weights)", comp, "negative: tension"),
        LegendItem(
            "arrows",
            (("support", colors.SUPPORT_ARROW), ("external load", colors.LOAD_ARROW)),
            f"{ARROW_M_PER_BODY_WEIGHT:g} m per body weight ({result.body_weight_N:.0f} N); "
            "the head touches the point",
        ),
    )


def build_scene(
    model: Model, q: np.ndarray, result=None, *, show_wrap_surfaces: bool = False
) -> Scene:
    """The scene of ``model`` at configuration ``q`` (and a static-optimisation result of that
    pose, if given: activations, supports, loads, disc compression); with
    ``show_wrap_surfaces`` the model's wrap surfaces too (:mod:`.wraps`)."""
    q = model.check_configuration(q)
    p = posed(model, q)
    colours, values = disc_colours(result) if result is not None else (None, None)
    objects = skeleton(p, colours, values)
    activations = None if result is None else result.activations
    objects += muscles(model, q, activations)
    if show_wrap_surfaces:
        objects += wrap_surface_objects(Frame(model, q))
    title = f"{model.name}"
    if result is not None:
        objects += force_arrows(p, result)
        title += f" - static optimisation: {result.status}, cost {result.cost:.3g}"
    return Scene(model.name, tuple(objects), legend(result), title)
