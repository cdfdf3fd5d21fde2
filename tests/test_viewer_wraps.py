"""The viewer's wrapped muscle paths and wrap surfaces (pedspine.viewer.wraps), without a browser.

On the small wrap models of wrap_cases.py (imported by pedspine): at seeded poses every drawn
point of a wrapping muscle that is not one of its path points lies on a wrap surface of the
muscle, by the surface's own equation in its frame (cylinder x^2 + y^2 = r^2, sphere |x| = r,
ellipsoid sum (x_i / a_i)^2 = 1), and the polyline's length is the wrapped path's length (less
the chords' deficit; the ellipsoid's length is its polyline's already); the
scene with ``show_wrap_surfaces`` has one object per surface, of the right kind, size and
placement; without it, none.
"""

from __future__ import annotations

import numpy as np
import pytest

from pedspine.frame import Frame
from pedspine.viewer.scene import build_scene

#: the surface equation's residual: m for a cylinder or sphere, relative for an ellipsoid
ON_SURFACE_TOL = 1e-9
#: an ellipsoid's tangent points are on it only to OpenSim's iteration's stopping rule (every
#: residual below sqrt(1e-8) in scaled units; tests/test_wrapping.py), its arc's interior exactly
ELLIPSOID_TANGENT_TOL = 1e-4
LENGTH_TOL_M = 1e-9
#: the drawn arcs are chords of the arcs: at most this much shorter, relative
CHORD_DEFICIT = 1e-3
POINT_TOL_M = 1e-12
KINDS = ("cylinder", "sphere", "ellipsoid")


def _case(name):
    from wrap_cases import load_case

    return load_case(name)


def _poses(n=8):
    from wrap_cases import random_poses

    return random_poses(n)


def _surface_residual(spec, placement: np.ndarray, point: np.ndarray) -> float:
    """How far ``point`` (ground) is from the surface: metres (cylinder, sphere) or the
    ellipsoid's equation's residual."""
    x = placement[:3, :3].T @ (point - placement[:3, 3])
    d = spec.dimensions_m
    if spec.kind == "cylinder":
        return abs(float(np.hypot(x[0], x[1])) - d[0])
    if spec.kind == "sphere":
        return abs(float(np.linalg.norm(x)) - d[0])
    return abs(float(np.sum((x / np.asarray(d)) ** 2)) - 1.0)


def _ground(model, q, link, local):
    t = model.body_placements(q)[link]
    return t[:3, :3] @ np.asarray(local) + t[:3, 3]


@pytest.mark.parametrize("kind", KINDS)
def test_drawn_wrapped_paths_lie_on_their_surfaces(kind):
    from pedspine.muscles.wrapping.muscle import muscle_wrapped_path
    from pedspine.viewer.wraps import surface_placement_in_ground

    case = _case(kind)
    model = case.model
    surfaces = {s.name: s for s in model.sidecar.wrap_surfaces}
    tangent_tol = ELLIPSOID_TANGENT_TOL if kind == "ellipsoid" else ON_SURFACE_TOL
    on_surface, failures = 0, []
    for k, pose in enumerate(_poses()):
        q = model.configuration(pose)
        scene = build_scene(model, q)
        frame = Frame(model, q)
        for m in model.sidecar.muscles:
            drawn = scene.object(f"muscles/{m.name}").points_m
            path = muscle_wrapped_path(frame, m)
            seg = np.linalg.norm(np.diff(drawn, axis=0), axis=1).sum()
            deficit = path.length_m - seg  # chords of an arc are shorter than the arc
            # OpenSim's far-side sphere wrap has a negative arc length (docs/wrapping.md): no
            # drawing has that length
            odd = any(w is not None and w.arc_length_m < 0 for w in path.wraps)
            checked = kind != "ellipsoid" and not odd
            if checked and not -LENGTH_TOL_M <= deficit <= CHORD_DEFICIT * seg:
                failures.append(f"pose {k} {m.name}: drawn {seg} vs path {path.length_m} m")
            ends = [_ground(model, q, p.link, p.location_m) for p in m.path]
            specs = [surfaces[w.surface] for w in m.wraps]
            for x in drawn:
                if min(np.linalg.norm(x - e) for e in ends) < POINT_TOL_M:
                    continue
                residual = min(
                    _surface_residual(s, surface_placement_in_ground(frame, s), x) for s in specs
                )
                on_surface += 1
                tangent = np.min(np.linalg.norm(path.points_m - x, axis=1)) < POINT_TOL_M
                if residual > (tangent_tol if tangent else ON_SURFACE_TOL):
                    failures.append(f"pose {k} {m.name}: point {x} off by {residual:.3g}")
    assert on_surface > 100, f"{kind}: only {on_surface} drawn points on surfaces"
    assert not failures, f"{len(failures)} failures: " + "; ".join(failures[:5])


def test_drawn_straight_muscle_is_its_path_points():
    """A muscle without wraps is drawn through its active points only (as before wrapping)."""
    from pedspine.models import load_model

    model = load_model("male", 12)
    q = model.pose()
    scene = build_scene(model, q)
    m = model.sidecar.muscles[0]
    assert not m.wraps
    drawn = scene.object(f"muscles/{m.name}").points_m
    assert len(drawn) == len(m.path)
    assert np.allclose(drawn[0], _ground(model, q, m.path[0].link, m.path[0].location_m))


@pytest.mark.parametrize("kind", ("cylinder", "sphere", "ellipsoid", "torus", "special"))
def test_scene_draws_every_wrap_surface_when_asked(kind):
    model = _case(kind).model
    q = model.configuration(_poses(1)[0])
    assert not build_scene(model, q).under("wrap_surfaces")
    scene = build_scene(model, q, show_wrap_surfaces=True)
    drawn = scene.under("wrap_surfaces")
    assert [o.name for o in drawn] == [
        f"wrap_surfaces/{s.name}" for s in model.sidecar.wrap_surfaces
    ]
    for s in model.sidecar.wrap_surfaces:
        o = scene.object(f"wrap_surfaces/{s.name}")
        body = model.body_placements(q)[s.link]
        centre = body[:3, :3] @ s.translation_m + body[:3, 3]
        axes = body[:3, :3] @ s.rotation  # the surface frame's axes in ground
        assert np.allclose(o.transform[:3, 3], centre, atol=1e-12), s.name
        if s.kind == "cylinder":
            assert o.kind == "cylinder" and o.size == pytest.approx(s.dimensions_m[::-1])
            assert np.allclose(o.transform[:3, 1], axes[:, 2], atol=1e-12), s.name
        elif s.kind == "torus":
            assert o.kind == "polyline"
            x = o.points_m
            ring = np.hypot(x[:, 0], x[:, 1]) - s.dimensions_m[1]
            tube = np.hypot(ring, x[:, 2]) - s.dimensions_m[0]
            assert np.max(np.abs(tube)) < 1e-12, s.name
            assert np.allclose(o.transform[:3, :3], axes, atol=1e-12), s.name
        else:
            assert o.kind == s.kind and o.size == pytest.approx(s.dimensions_m)
            assert np.allclose(o.transform[:3, :3], axes, atol=1e-12), s.name
        assert o.opacity <= 1.0 and o.body == s.link


def test_static_page_draws_wrap_surfaces(tmp_path):
    pytest.importorskip("meshcat", reason="the viewer's meshcat extra is not installed")
    from pedspine.viewer.meshcat_view import static_html

    model = _case("special").model
    with_surfaces = static_html(model, show_wrap_surfaces=True)
    without = static_html(model)
    assert len(with_surfaces) > len(without)


def test_view_command_draws_the_cyclists_wrap_surfaces(tmp_path, capsys):
    """``pedspine view --wrap-surfaces`` on the shipped cyclist model (69 wrap surfaces): the
    page has every surface and the wrapping muscles' wrapped paths."""
    pytest.importorskip("meshcat", reason="the viewer's meshcat extra is not installed")
    from test_viewer_meshcat import commands_of

    from pedspine.cli import main

    out = tmp_path / "view.html"
    args = ["view", "--model", "cyclistFullBodyMuscle", "--html", str(out)]
    assert main([*args, "--wrap-surfaces"]) == 0
    paths = {c["path"] for c in commands_of(out.read_text())}
    surfaces = {p for p in paths if p.startswith("/meshcat/pedspine/wrap_surfaces/")}
    assert len({p.split("/")[4] for p in surfaces}) == 69
    assert main(args) == 0
    assert not any("wrap_surfaces" in c["path"] for c in commands_of(out.read_text()))


def test_animation_page_draws_wrap_surfaces_in_every_frame():
    pytest.importorskip("meshcat", reason="the viewer's meshcat extra is not installed")
    from test_viewer_meshcat import commands_of

    from pedspine.viewer.meshcat_view import static_html

    model = _case("special").model
    frames = [(model.configuration(p), None) for p in _poses(2)]
    page = static_html(model, frames=frames, show_wrap_surfaces=True)
    paths = {c["path"] for c in commands_of(page) if "/wrap_surfaces/" in c["path"]}
    for i in range(2):
        drawn = {p.split("/wrap_surfaces/")[1] for p in paths if f"/frames/{i}/" in p}
        assert drawn == {s.name for s in model.sidecar.wrap_surfaces}, i
