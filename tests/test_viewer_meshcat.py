"""The meshcat side of the viewer without a browser: the static page's commands and the
``pedspine view`` command line."""

from __future__ import annotations

import base64
import importlib.util
import json
import os
import queue
import re
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest
from conftest import REPO

from pedspine import Model
from pedspine.cli import main

pytestmark = pytest.mark.skipif(
    importlib.util.find_spec("meshcat") is None,
    reason="meshcat is not installed: pip install 'pedspine[viewer]'",
)


def commands_of(page: str) -> list[dict]:
    """The meshcat commands embedded in a static page, decoded."""
    import umsgpack

    encoded = json.loads(re.search(r"var pedspineCommands = (\[.*?\]);", page, re.S).group(1))
    return [umsgpack.unpackb(base64.b64decode(c)) for c in encoded]


@pytest.fixture(scope="module")
def gait():
    return Model.shipped("gait2354_simbody")


def test_static_page_draws_every_muscle_and_bone(gait):
    from pedspine.viewer import static_html

    page = static_html(gait, gait.pose(knee_angle_r=-40))
    assert page.startswith("<!DOCTYPE html>") and "MeshCat.Viewer" in page
    assert "pedspine-legend" in page and "no solution" in page
    cmds = commands_of(page)
    objects = {c["path"]: c for c in cmds if c["type"] == "set_object"}
    lines = [p for p in objects if p.startswith("/meshcat/pedspine/muscles/")]
    assert sorted(lines) == sorted(
        f"/meshcat/pedspine/muscles/{m.name}" for m in gait.sidecar.muscles
    )
    # a muscle's line carries its path points (float32, column-major xyz)
    m = gait.sidecar.muscles[0]
    geometry = objects[f"/meshcat/pedspine/muscles/{m.name}"]["object"]["geometries"][0]
    position = geometry["data"]["attributes"]["position"]
    n_points = len(m.path)
    assert position["itemSize"] == 3 and len(position["array"].data) == 4 * 3 * n_points
    # a capsule is a cylinder and two spheres, placed by the bone's transform
    for part, kind in (("shaft", "CylinderGeometry"), ("end_a", "SphereGeometry")):
        obj = objects[f"/meshcat/pedspine/skeleton/bones/femur_r/{part}"]["object"]
        assert obj["geometries"][0]["type"] == kind
    transforms = {c["path"]: c["matrix"] for c in cmds if c["type"] == "set_transform"}
    femur = np.array(transforms["/meshcat/pedspine/skeleton/bones/femur_r"]).reshape(4, 4).T
    knee = gait.body_placements(gait.pose(knee_angle_r=-40))["tibia_r"][:3, 3]
    hip = gait.body_placements(gait.pose(knee_angle_r=-40))["femur_r"][:3, 3]
    np.testing.assert_allclose(femur[:3, 3], (hip + knee) / 2, atol=1e-6)
    # the model is turned Z-up for meshcat
    root = np.array(transforms["/meshcat/pedspine"]).reshape(4, 4).T
    np.testing.assert_allclose(root[:3, :3] @ [0, 1, 0], [0, 0, 1], atol=1e-12)


def test_animation_page_shows_one_frame_at_a_time(gait):
    from pedspine.viewer import static_html

    frames = [(gait.pose(knee_angle_r=-a), None) for a in (0, 30, 60)]
    cmds = commands_of(static_html(gait, frames=frames))
    (animation,) = [c for c in cmds if c["type"] == "set_animation"]
    clips = {a["path"]: a["clip"] for a in animation["animations"]}
    assert sorted(clips) == [f"/meshcat/pedspine/frames/{i}" for i in range(3)]
    track = clips["/meshcat/pedspine/frames/1"]["tracks"][0]
    assert track["name"] == ".visible"
    assert [k["value"] for k in track["keys"]] == [False, True, False]


def test_write_html_never_overwrites_a_file_pedspine_did_not_write(gait, tmp_path):
    from pedspine.exceptions import OutputPathError
    from pedspine.viewer import write_html

    mine = tmp_path / "notes.html"
    mine.write_text("my notes\n", encoding="utf-8")
    with pytest.raises(OutputPathError, match="was not written by pedspine") as caught:
        write_html(mine, gait)
    assert caught.value.value == mine
    assert mine.read_text(encoding="utf-8") == "my notes\n"
    with pytest.raises(OutputPathError, match="is a folder"):
        write_html(tmp_path, gait)
    page = write_html(tmp_path / "view.html", gait)
    first = page.read_text(encoding="utf-8")
    assert write_html(page, gait, gait.pose(knee_angle_r=-40)) == page  # its own page: replaced
    assert page.read_text(encoding="utf-8") != first
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notes.html", "view.html"]


def test_view_writes_a_page(tmp_path, capsys):
    out = tmp_path / "view.html"
    assert (
        main(
            [
                "view",
                "--model",
                "gait2354_simbody",
                "--pose",
                "knee_angle_r=-30",
                "--solve",
                "--html",
                str(out),
            ]
        )
        == 0
    )
    page = out.read_text()
    assert "muscle activation" in page and "static optimisation: solved" in page
    assert any(c["path"].startswith("/meshcat/pedspine/supports/") for c in commands_of(page))
    assert f"wrote {out}" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--model", "adult_mal"], "unknown shipped model 'adult_mal'; did you mean 'adult_male'"),
        (["--model", "adult_male", "--pose", "hip_flex_r=10"], "unknown coordinate 'hip_flex_r'"),
        (["--model", "adult_male", "--pose", "hip_flexion_r=400"], "within"),
        (["--model", "adult_male", "--pose", "hip_flexion_r"], "COORDINATE=NUMBER"),
        (["--sex", "female", "--age", "19"], "age_years"),
        (["--model", "adult_male", "--task", "standing"], "unknown task 'standing'"),
        ([], "--model NAME, or --sex and --age"),
    ],
)
def test_bad_arguments_fail_fast_with_one_line(args, message, tmp_path, capsys):
    out = tmp_path / "never.html"
    assert main(["view", *args, "--html", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("pedspine: error: ") and err.count("\n") == 1
    assert message in err
    assert not out.exists()


def test_a_task_on_a_pediatric_model_is_drawn_with_its_solution(tmp_path, capsys):
    """--sex/--age load the pediatric model, --task runs the task on it and colours by the
    solution's activations."""
    out = tmp_path / "task.html"
    args = ["view", "--sex", "female", "--age", "10", "--task", "standing_relaxed", "--solve"]
    assert main([*args, "--html", str(out)]) == 0, capsys.readouterr().err
    page = out.read_text()
    assert "female_10" in page and "muscle activation" in page


@pytest.mark.slow
def test_an_age_sweep_animates_each_frame_on_its_own_model():
    """(q, result, model) frames: each frame is drawn from its own pediatric model, so the
    6-year-old's femur sits lower than the 18-year-old's."""
    from pedspine import load_model
    from pedspine.viewer import static_html

    young, old = load_model("male", 6), load_model("male", 18)
    frames = [(m.pose(), None, m) for m in (young, old)]
    cmds = commands_of(static_html(young, frames=frames))
    transforms = {c["path"]: c["matrix"] for c in cmds if c["type"] == "set_transform"}
    heights = []
    for i, m in enumerate((young, old)):
        t = np.array(transforms[f"/meshcat/pedspine/frames/{i}/skeleton/bones/femur_r"])
        x = m.body_placements(m.pose())
        hip, knee = x["femur_r"][:3, 3], x["tibia_r"][:3, 3]
        np.testing.assert_allclose(t.reshape(4, 4).T[:3, 3], (hip + knee) / 2, atol=1e-6)
        heights.append(t.reshape(4, 4).T[1, 3])
    assert heights[0] < heights[1], heights


def child_pids(pid: int) -> dict[int, str]:
    """The processes whose parent is ``pid`` (Linux /proc), with their command lines."""
    out = {}
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/stat") as fh:
                parent = int(fh.read().rsplit(")", 1)[1].split()[1])
            with open(f"/proc/{entry}/cmdline", "rb") as fh:
                cmdline = fh.read().replace(b"\0", b" ").decode(errors="replace")
        except OSError:  # the process ended while listed
            continue
        if parent == pid:
            out[int(entry)] = cmdline
    return out


def running(pid: int) -> bool:
    """Whether ``pid`` is a live process (not gone, not a zombie)."""
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


#: How long the live viewer may take to start, and its server to go after SIGTERM (s)
START_TIMEOUT_S, STOP_TIMEOUT_S = 90.0, 15.0


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc (Linux only)")
def test_sigterm_stops_the_live_viewer_and_its_meshcat_server(tmp_path):
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(REPO), env.get("PYTHONPATH")]))
    view = subprocess.Popen(
        [sys.executable, "-m", "pedspine", "view", "--model", "gait2354_simbody", "--no-browser"],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        cwd=tmp_path,
        env=env,
    )
    servers = {}
    try:
        lines: queue.Queue[str] = queue.Queue()
        threading.Thread(target=lambda: [lines.put(x) for x in view.stdout], daemon=True).start()
        printed = []
        deadline = time.monotonic() + START_TIMEOUT_S
        while not printed or not printed[-1].startswith("viewer at "):  # once the scene is drawn
            try:
                printed.append(lines.get(timeout=max(deadline - time.monotonic(), 0.01)))
            except queue.Empty:
                pytest.fail(f"no viewer URL in {START_TIMEOUT_S} s: {''.join(printed)}")
        url = printed[-1]
        assert url.startswith("viewer at http://127.0.0.1:"), "".join(printed)  # loopback only
        servers = {p: c for p, c in child_pids(view.pid).items() if "meshcat" in c}
        assert len(servers) == 1, child_pids(view.pid)
        view.send_signal(signal.SIGTERM)
        assert view.wait(timeout=STOP_TIMEOUT_S) == 0
        (server,) = servers
        deadline = time.monotonic() + STOP_TIMEOUT_S
        while running(server) and time.monotonic() < deadline:
            time.sleep(0.1)
        assert not running(server), f"meshcat server {server} still runs: {servers[server]}"
    finally:
        if view.poll() is None:
            view.kill()
            view.wait()
        for pid in servers:  # only the server this test's viewer started
            if running(pid):
                os.kill(pid, signal.SIGKILL)


#: (view, the model-frame axis the camera lies on, its sign): x anterior, y up, z right
CAMERA_AXES = {"front": (0, 1), "back": (0, -1), "right": (2, 1), "left": (2, -1), "top": (1, 1)}


@pytest.mark.parametrize("view", sorted(CAMERA_AXES))
def test_camera_presets_look_from_their_side_at_the_default_distance(gait, view):
    """The page's camera (meshcat's Y-up camera frame, the model's frame turned as the model
    is) lies on the preset's side of the model, on its axis, as far as the default view's."""
    from pedspine.viewer import static_html

    def camera(page):
        cmds = commands_of(page)
        (c,) = [c for c in cmds if c["path"].endswith("/Cameras/default/rotated/<object>")]
        return np.array(c["value"])

    default, preset = camera(static_html(gait)), camera(static_html(gait, view=view))
    axis, sign = CAMERA_AXES[view]
    assert np.isclose(np.linalg.norm(preset), np.linalg.norm(default)), (view, preset)
    assert sign * preset[axis] > 0.99 * np.linalg.norm(preset), (view, preset)


def test_an_unknown_camera_view_is_refused_with_the_known_ones(gait):
    from pedspine.exceptions import UnknownNameError
    from pedspine.viewer import static_html

    with pytest.raises(UnknownNameError, match="front"):
        static_html(gait, view="frontal")


SPINE_TOML = """[[curve]]
upper_end = "T5"
lower_end = "T12"
apex = "T8"
cobb_deg = 40.0
convex_side = "right"
apical_rotation_deg = 15.0
"""


@pytest.mark.slow
@pytest.mark.parametrize(
    "subject, title",
    [
        (["--age", "10.5"], "female_10.5"),
        (["--age", "12", "--spine", "SPINE", "--view", "back"], "female_12_scoliosis_R40T5-T12"),
    ],
    ids=["fractional-age", "scoliosis"],
)
def test_view_draws_a_model_built_in_memory(tmp_path, capsys, subject, title):
    """A fractional age or a child's own spine is built in memory (no URDF file); the page
    draws it (before, the skeleton read the URDF file and failed with an AttributeError)."""
    spine = tmp_path / "spine.toml"
    spine.write_text(SPINE_TOML)
    out = tmp_path / "page.html"
    subject = [str(spine) if a == "SPINE" else a for a in subject]
    assert main(["view", "--sex", "female", *subject, "--html", str(out)]) == 0
    page = out.read_text()
    assert title in page, title
    bones = [c for c in commands_of(page) if "/skeleton/bones/" in c.get("path", "")]
    assert len(bones) > 20, len(bones)


def test_view_refuses_a_spine_on_a_shipped_model(tmp_path, capsys):
    assert main(["view", "--model", "adult_male", "--spine", "x.toml", "--html", "p.html"]) == 2
    assert "either --model or --sex/--age" in capsys.readouterr().err
