"""Draw a :class:`~pedspine.viewer.objects.Scene` with meshcat: live in a browser, or as a
self-contained static HTML page.

meshcat is imported here only (``pip install 'pedspine[viewer]'``). The model's ground frame
is Y up; meshcat's is Z up: the scene hangs under ``/meshcat/pedspine``, turned +90 degrees
about x and shifted so that the model's centre sits at meshcat's origin, where the camera
looks. meshcat's floor grid is hidden unless asked for (``grid=True``: at the lowest point of
the scene).

The static page (:func:`static_html`) is meshcat's static export made without a server: the
drawing commands are recorded as the server would receive them (msgpack), embedded in order
in the page with meshcat's own viewer script (``meshcat/viewer/dist/main.min.js``) and
replayed when it loads. A legend panel (HTML, top left) explains the colours: meshcat has no
text objects.
"""

from __future__ import annotations

import base64
import html
import json
import subprocess
import time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..exceptions import InvalidValueError
from ..model import Model
from ..outputs import check_output_file, write_file_atomically
from ..version import __version__
from . import colors
from .errors import NotAvailableError
from .objects import Scene, SceneObject
from .scene import build_scene

ROOT = "pedspine"
#: Camera position relative to the model's centre, in meshcat's camera frame ("rotated": y up,
#: x forward of the model, z to its left), m per m of model height.
CAMERA_PER_HEIGHT = (0.65, 0.08, 0.65)
#: Camera presets: the direction the camera looks from, in the model's frame (x anterior, y up,
#: z right), at the default view's distance. ``front``: an anterior (AP) view; ``back``: a
#: posterior (PA) view, as scoliosis radiographs are read; ``right``/``left``: lateral views
#: from that side; ``top``: from above (a little in front, so that the orbit keeps its up).
CAMERA_VIEWS = {
    "oblique": CAMERA_PER_HEIGHT,  # the default: front right, a little above
    "front": (1.0, 0.0, 0.0),
    "back": (-1.0, 0.0, 0.0),
    "right": (0.0, 0.0, 1.0),
    "left": (0.0, 0.0, -1.0),
    "top": (0.05, 1.0, 0.0),
}
BACKGROUND = (1.0, 1.0, 1.0)
#: How a page pedspine wrote starts, and the generator tag in its head (:func:`is_pedspine_page`)
PAGE_STARTS = "<!DOCTYPE html>\n<html><head><meta charset='utf-8'>\n"
GENERATOR = "<meta name='generator' content='pedspine"
OLD_PAGE_TITLE = "<title>pedspine: "  # pages before the generator tag: their third line
PAGE_HEAD_BYTES = 4096
ARROW_HEAD = 0.22  # share of an arrow's length
ARROW_HEAD_RADIUS = 2.5  # x shaft radius
Y_UP_TO_Z_UP = np.array([[1.0, 0, 0, 0], [0, 0, -1, 0], [0, 1, 0, 0], [0, 0, 0, 1]])


def meshcat_modules():
    """(meshcat, meshcat.geometry, meshcat.animation), or NotAvailableError with the hint."""
    try:
        import meshcat
        import meshcat.animation
        import meshcat.geometry
    except ImportError as exc:
        raise NotAvailableError(
            "the viewer",
            f"needs meshcat, which is missing ({exc})",
            "pip install 'pedspine[viewer]'",
        ) from None
    return meshcat, meshcat.geometry, meshcat.animation


@dataclass(frozen=True)
class AnimationFrame:
    """One frame of an animation: a configuration q, optionally its solution, and optionally
    its own model (an age sweep: each frame another pediatric model; default: the animation's
    model)."""

    q: np.ndarray
    result: object = None
    model: Model | None = None


class _Recorder:
    """A meshcat window that records the commands instead of sending them to a server."""

    def __init__(self) -> None:
        import umsgpack

        self._pack = umsgpack.packb
        self.commands: list[bytes] = []

    def send(self, command) -> None:
        self.commands.append(self._pack(command.lower()))


# -- drawing --------------------------------------------------------------------------------
def _solid(g, obj: SceneObject):
    """meshcat (path suffix, geometry, local 4x4) parts of one solid object."""
    length = obj.size[0]
    shift = np.eye(4)
    if obj.kind == "cylinder":
        return [("", g.Cylinder(length, obj.size[1]), shift)]
    if obj.kind == "sphere":
        return [("", g.Sphere(obj.size[0]), shift)]
    if obj.kind == "box":
        return [("", g.Box(list(obj.size)), shift)]
    if obj.kind == "ellipsoid":
        return [("", g.Ellipsoid(list(obj.size)), shift)]
    if obj.kind == "capsule":
        r = obj.size[1]
        ends = []
        for name, y in (("end_a", -length / 2), ("end_b", length / 2)):
            t = np.eye(4)
            t[1, 3] = y
            ends.append((name, g.Sphere(r), t))
        return [("shaft", g.Cylinder(length, r), shift), *ends]
    if obj.kind == "arrow":
        r, head = obj.size[1], ARROW_HEAD * length
        shaft_t, head_t = np.eye(4), np.eye(4)
        shaft_t[1, 3] = (length - head) / 2
        head_t[1, 3] = length - head / 2
        cone = g.Cylinder(head, radiusTop=0.0, radiusBottom=ARROW_HEAD_RADIUS * r)
        return [("shaft", g.Cylinder(length - head, r), shaft_t), ("head", cone, head_t)]
    raise InvalidValueError(f"kind of {obj.name!r}", obj.kind, "a solid kind")


def _see_through(obj: SceneObject) -> dict:
    """meshcat material options of a transparent object (none for an opaque one)."""
    return {} if obj.opacity >= 1.0 else {"transparent": True, "opacity": obj.opacity}


def draw_object(g, vis, obj: SceneObject) -> None:
    node = vis[obj.name]
    color = colors.to_hex(obj.color)
    if obj.kind == "polyline":
        pts = np.asarray(obj.points_m, dtype=np.float32).reshape(-1, 3).T
        material = g.LineBasicMaterial(color=color, linewidth=obj.size[0], **_see_through(obj))
        node.set_object(g.Line(g.PointsGeometry(pts), material))
        node.set_transform(obj.transform)
        return
    material = g.MeshLambertMaterial(color=color, **_see_through(obj))
    parts = _solid(g, obj)
    for suffix, geometry, local in parts:
        target = node[suffix] if suffix else node
        target.set_object(geometry, material)
        if suffix:
            target.set_transform(local)
    node.set_transform(obj.transform)


def draw_scene(vis, scene: Scene, path: str = ROOT) -> None:
    """Every object of the scene under ``path`` (model axes: the caller places ``path``)."""
    _, g, _ = meshcat_modules()
    node = vis[path]
    for obj in scene.objects:
        draw_object(g, node, obj)


def check_view(view: str) -> None:
    """UnknownNameError (with the close names) unless ``view`` is one of :data:`CAMERA_VIEWS`."""
    if view not in CAMERA_VIEWS:
        from ..exceptions import UnknownNameError

        raise UnknownNameError("camera view", view, sorted(CAMERA_VIEWS))


def camera_position(view: str, height_m: float) -> list[float]:
    """The camera's position for a preset of :data:`CAMERA_VIEWS` (a model ``height_m`` tall),
    in meshcat's camera frame ``/Cameras/default/rotated``, which is Y-up as the model's frame
    is (the model's x anterior, y up, z right; the root turns both Z-up alike), at the default
    view's distance from the model's centre."""
    check_view(view)
    if view == "oblique":
        return [float(c * height_m) for c in CAMERA_PER_HEIGHT]
    direction = np.asarray(CAMERA_VIEWS[view], dtype=float)
    distance = float(np.linalg.norm(CAMERA_PER_HEIGHT)) * height_m
    return [float(c) for c in distance * direction / np.linalg.norm(direction)]


def set_stage(vis, scene: Scene, *, grid: bool = False, view: str = "oblique") -> None:
    """Turn the model Z-up and centre it, move the grid to its feet, aim the camera from
    ``view`` (:data:`CAMERA_VIEWS`)."""
    lo, hi = scene.bounds_m()
    centre = (lo + hi) / 2
    height = max(float(hi[1] - lo[1]), 0.3)
    root = Y_UP_TO_Z_UP.copy()
    root[:3, 3] = -Y_UP_TO_Z_UP[:3, :3] @ centre
    vis[ROOT].set_transform(root)
    floor = np.eye(4)
    floor[2, 3] = float(lo[1] - centre[1])
    vis["/Grid"].set_transform(floor)
    vis["/Grid"].set_property("visible", grid)
    vis["/Axes"].set_property("visible", False)
    vis["/Background"].set_property("top_color", list(BACKGROUND))
    vis["/Background"].set_property("bottom_color", list(BACKGROUND))
    vis["/Cameras/default/rotated/<object>"].set_property("position", camera_position(view, height))


def legend_text(scene: Scene) -> str:
    """The legend as plain text (printed by :func:`show`)."""
    lines = [scene.title]
    for item in scene.legend:
        stops = ", ".join(f"{label} {colors.to_css(c)}" for label, c in item.stops)
        lines.append(f"{item.title}: {stops}" + (f" ({item.note})" if item.note else ""))
    return "\n".join(lines)


def legend_html(scene: Scene) -> str:
    """The legend panel of the static page: a colour bar per ramp, swatches, notes."""
    parts = [f"<div class='t'>{html.escape(scene.title)}</div>"]
    for item in scene.legend:
        parts.append(f"<div class='h'>{html.escape(item.title)}</div>")
        if len(item.stops) > 2 or item.title.startswith(("muscle activation", "disc")):
            gradient = ", ".join(colors.to_css(c) for _, c in item.stops)
            labels = "".join(f"<span>{html.escape(label)}</span>" for label, _ in item.stops)
            parts.append(
                f"<div class='bar' style='background: linear-gradient(to right, "
                f"{gradient})'></div><div class='lab'>{labels}</div>"
            )
        else:
            parts += [
                f"<div><span class='sw' style='background:{colors.to_css(c)}'></span>"
                f"{html.escape(label)}</div>"
                for label, c in item.stops
            ]
        if item.note:
            parts.append(f"<div class='n'>{html.escape(item.note)}</div>")
    return "<div id='pedspine-legend'>" + "".join(parts) + "</div>"


PAGE_STYLE = """
body { margin: 0; }
#meshcat-pane { width: 100vw; height: 100vh; overflow: hidden; }
#pedspine-legend { position: absolute; left: 8px; top: 8px; width: 240px; padding: 6px 8px;
  background: rgba(255,255,255,0.85); font: 12px sans-serif; color: #222;
  border: 1px solid #bbb; border-radius: 4px; }
#pedspine-legend .t { font-weight: bold; margin-bottom: 4px; }
#pedspine-legend .h { margin-top: 6px; font-weight: bold; }
#pedspine-legend .bar { height: 10px; border: 1px solid #888; }
#pedspine-legend .lab { display: flex; justify-content: space-between; font-size: 11px; }
#pedspine-legend .sw { display: inline-block; width: 12px; height: 10px; margin-right: 4px;
  border: 1px solid #888; }
#pedspine-legend .n { font-size: 11px; color: #555; }
"""

PAGE_SCRIPT = """
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
var pedspineCommands = %s;
for (const text of pedspineCommands) {
  const raw = atob(text);
  const bytes = new Uint8Array(raw.length);
  for (let i = 0; i < raw.length; i++) { bytes[i] = raw.charCodeAt(i); }
  viewer.handle_command_bytearray(bytes);
}
window.pedspineReady = true;
"""


def page(commands: Sequence[bytes], scene: Scene) -> str:
    """A self-contained HTML page replaying meshcat commands, with the scene's legend."""
    meshcat, _, _ = meshcat_modules()
    script = Path(meshcat.__file__).parent / "viewer" / "dist" / "main.min.js"
    encoded = json.dumps([base64.b64encode(c).decode("ascii") for c in commands])
    return "\n".join(
        [
            "<!DOCTYPE html>",
            "<html><head><meta charset='utf-8'>",
            f"{GENERATOR} {html.escape(__version__)}'>",
            f"<title>pedspine: {html.escape(scene.title)}</title>",
            f"<style>{PAGE_STYLE}</style></head><body>",
            "<div id='meshcat-pane'></div>",
            legend_html(scene),
            f"<script>{script.read_text(encoding='utf-8')}</script>",
            f"<script>{PAGE_SCRIPT % encoded}</script>",
            "</body></html>",
        ]
    )


def _recording_visualizer():
    meshcat, _, _ = meshcat_modules()
    recorder = _Recorder()
    return meshcat.Visualizer(window=recorder), recorder


def _frames(frames: Iterable) -> list[AnimationFrame]:
    """AnimationFrames of frames given as AnimationFrame, (q, result[, model]) or (q,) tuples,
    or q."""
    out = []
    for f in frames:
        if not isinstance(f, AnimationFrame):
            f = AnimationFrame(*f) if isinstance(f, tuple) else AnimationFrame(f)
        out.append(f)
    if not out:
        raise InvalidValueError("frames", "an empty sequence", "at least one (q, result) frame")
    return out


def draw_animation(
    vis,
    model: Model,
    frames: Sequence[AnimationFrame],
    fps: float,
    *,
    show_wrap_surfaces: bool = False,
) -> Scene:
    """Each frame's scene under ``pedspine/frames/<i>``, shown one at a time by a meshcat
    animation of their visibility (meshcat's play controls step through them)."""
    _, _, anim = meshcat_modules()
    scenes = [
        build_scene(f.model or model, f.q, f.result, show_wrap_surfaces=show_wrap_surfaces)
        for f in frames
    ]
    for i, scene in enumerate(scenes):
        draw_scene(vis, scene, f"{ROOT}/frames/{i}")
        vis[f"{ROOT}/frames/{i}"].set_property("visible", i == 0)
    animation = anim.Animation(default_framerate=fps)
    for i in range(len(scenes)):
        for k in range(len(scenes)):
            with animation.at_frame(vis, k) as frame:
                frame[f"{ROOT}/frames/{i}"].set_property("visible", "boolean", i == k)
    if len(scenes) > 1:
        vis.set_animation(animation, play=True, repetitions=0)
    return scenes[0]


def static_html(
    model: Model,
    q=None,
    result=None,
    *,
    frames=None,
    fps: float = 2.0,
    grid: bool = False,
    show_wrap_surfaces: bool = False,
    view: str = "oblique",
) -> str:
    """A self-contained HTML page of the model at q (or of an animation of ``frames``:
    (q, result) pairs or :class:`AnimationFrame`); ``show_wrap_surfaces``: draw the model's
    wrap surfaces too; ``view``: the camera preset (:data:`CAMERA_VIEWS`)."""
    check_view(view)
    vis, recorder = _recording_visualizer()
    if frames is not None:
        scene = draw_animation(
            vis, model, _frames(frames), fps, show_wrap_surfaces=show_wrap_surfaces
        )
    else:
        q = model.pose() if q is None else q
        scene = build_scene(model, q, result, show_wrap_surfaces=show_wrap_surfaces)
        draw_scene(vis, scene)
    set_stage(vis, scene, grid=grid, view=view)
    return page(recorder.commands, scene)


def write_html(path: str | Path, model: Model, q=None, result=None, **options) -> Path:
    """Write :func:`static_html` to ``path`` (UTF-8), whole or not at all (a temporary file
    renamed); returns the path. As ``pedspine view --html``: an existing file is replaced only
    if it is a page pedspine wrote (:func:`is_pedspine_page`), never a file of the user's;
    ``path`` a folder, or an unwritable folder, raises :class:`~pedspine.exceptions.OutputPathError`
    before the page is made."""
    path = check_output_file(Path(path), "page file", is_pedspine_page, "view.html")
    text = static_html(model, q, result, **options)
    return write_file_atomically(Path(path), lambda tmp: tmp.write_text(text, encoding="utf-8"))


def is_pedspine_page(path: str | Path) -> bool:
    """Whether the file at ``path`` is a page :func:`static_html` wrote: its head names
    pedspine as the generator (pages of earlier versions: their exact first lines)."""
    with Path(path).open("rb") as f:
        head = f.read(PAGE_HEAD_BYTES).decode("utf-8", errors="replace")
    return head.startswith(PAGE_STARTS) and (GENERATOR in head or OLD_PAGE_TITLE in head)


def live_visualizer(viewer=None, open_browser: bool = True):
    """The given meshcat Visualizer, or a new one (starts meshcat's server)."""
    meshcat, _, _ = meshcat_modules()
    vis = viewer if viewer is not None else meshcat.Visualizer()
    if open_browser and viewer is None:
        vis.open()
    return vis


def show(
    model: Model,
    q=None,
    result=None,
    *,
    viewer=None,
    open_browser: bool = True,
    show_wrap_surfaces: bool = False,
    view: str = "oblique",
):
    """Draw the model at q (its default pose if None) in a live meshcat viewer; returns the
    Visualizer (its ``url()`` is the page). Prints the legend. ``show_wrap_surfaces``: draw
    the model's wrap surfaces too; ``view``: the camera preset (:data:`CAMERA_VIEWS`)."""
    check_view(view)
    vis = live_visualizer(viewer, open_browser)
    q = model.pose() if q is None else q
    scene = build_scene(model, q, result, show_wrap_surfaces=show_wrap_surfaces)
    vis[ROOT].delete()
    draw_scene(vis, scene)
    set_stage(vis, scene, view=view)
    print(legend_text(scene))
    return vis


def animate(
    model: Model,
    frames,
    *,
    fps: float = 2.0,
    viewer=None,
    open_browser: bool = True,
    show_wrap_surfaces: bool = False,
    view: str = "oblique",
):
    """Play a sequence of frames ((q, result) pairs, (q, result, model) triples or
    :class:`AnimationFrame`) in a live viewer, e.g. a flexion ramp on one model, or an age sweep
    with each frame's own model; meshcat's animation controls replay it. ``show_wrap_surfaces``:
    draw the models' wrap surfaces too; ``view``: the camera preset (:data:`CAMERA_VIEWS`)."""
    check_view(view)
    vis = live_visualizer(viewer, open_browser)
    vis[ROOT].delete()
    scene = draw_animation(vis, model, _frames(frames), fps, show_wrap_surfaces=show_wrap_surfaces)
    set_stage(vis, scene, view=view)
    print(legend_text(scene))
    return vis


def wait_forever(vis, poll_s: float = 1.0) -> None:
    """Keep the process (and meshcat's server) alive until Ctrl-C (KeyboardInterrupt)."""
    print(f"viewer at {vis.url()} (Ctrl-C to stop)", flush=True)
    try:
        while True:
            time.sleep(poll_s)
    except KeyboardInterrupt:
        pass


def stop_server(vis, timeout_s: float = 5.0) -> None:
    """Stop the meshcat server a Visualizer started (its own process, in a session of its own:
    a signal to pedspine does not reach it), if it still runs: SIGTERM, then SIGKILL after
    ``timeout_s``. A Visualizer connected to a server it did not start is left alone."""
    proc = getattr(getattr(vis, "window", None), "server_proc", None)
    if proc is None or proc.poll() is not None:
        return
    proc.terminate()
    try:
        proc.wait(timeout=timeout_s)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()
