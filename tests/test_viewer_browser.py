"""End to end in a real headless Chromium (Debian's ``chromium``): the static page loads,
meshcat draws the model where the camera looks, and muscle colours follow activation.

Pixels are judged against the page's white background; the legend panel (top left) and
meshcat's control bar (top right) are masked out.
"""

from __future__ import annotations

import dataclasses
import importlib.util

import numpy as np
import pytest

from pedspine import HeldMass, Model
from pedspine.viewer.browser import find_chromium

pytestmark = [
    pytest.mark.skipif(
        find_chromium() is None,
        reason="Debian's chromium is not installed (apt-get install -y chromium)",
    ),
    pytest.mark.skipif(
        importlib.util.find_spec("meshcat") is None,
        reason="meshcat is not installed: pip install 'pedspine[viewer]'",
    ),
    pytest.mark.slow,
]

WIDTH, HEIGHT = 800, 1000
LEGEND = (slice(0, 240), slice(0, 280))  # rows, columns
CONTROLS = (slice(0, 24), slice(540, WIDTH))


def render(tmp_path, name, model, q, result=None) -> np.ndarray:
    from PIL import Image

    from pedspine.viewer import write_html
    from pedspine.viewer.browser import screenshot

    page = write_html(tmp_path / f"{name}.html", model, q, result)
    png = screenshot(page, tmp_path / f"{name}.png", size_px=(WIDTH, HEIGHT))
    image = np.asarray(Image.open(png).convert("RGB")).astype(int)
    assert image.shape == (HEIGHT, WIDTH, 3)
    return image


def drawn(image: np.ndarray) -> np.ndarray:
    """Pixels that are not the white background, legend and control bar masked out."""
    mask = np.abs(image - 255).max(axis=2) > 40
    mask[LEGEND] = False
    mask[CONTROLS] = False
    return mask


def blue(image):
    r, g, b = image[..., 0], image[..., 1], image[..., 2]
    return drawn(image) & (b > r + 80) & (b > g + 40)


def red(image):
    r, g, b = image[..., 0], image[..., 1], image[..., 2]
    return drawn(image) & (r > g + 100) & (r > b + 100)


@pytest.fixture(scope="module")
def case():
    from pedspine.viewer.command import stand

    model = Model.shipped("adult_male")
    q = model.pose(L3_L4_FE=-5)
    result = stand(model, q, [HeldMass("thoracic6", (-0.15, 0.0, 0.0), 5.0)])
    assert result.solved
    return model, q, result


def test_the_model_is_drawn_where_the_camera_looks(case, tmp_path):
    model, q, _ = case
    mask = drawn(render(tmp_path, "plain", model, q))
    rows, cols = np.nonzero(mask)
    # the figure is tall and centred: it spans most of the height in the middle of the page
    box = mask[50 : HEIGHT - 50, WIDTH // 4 : 3 * WIDTH // 4]
    assert box.mean() > 0.03, f"only {box.mean():.1%} of the centre is drawn"
    assert mask.sum() - box.sum() < 0.1 * box.sum()  # little outside it
    assert abs(cols.mean() - WIDTH / 2) < 0.1 * WIDTH
    assert rows.max() - rows.min() > 0.6 * HEIGHT
    # the upper quarter holds the head and shoulders, the lower quarter the feet
    assert mask[: HEIGHT // 4].sum() > 200 and mask[3 * HEIGHT // 4 :].sum() > 200


def test_muscle_colours_follow_activation(case, tmp_path):
    model, q, result = case
    n = len(result.activations)
    low = render(
        tmp_path, "low", model, q, dataclasses.replace(result, activations=np.full(n, 0.05))
    )
    high = render(
        tmp_path, "high", model, q, dataclasses.replace(result, activations=np.full(n, 0.95))
    )
    # same skeleton, supports and discs: only the muscles change colour, blue to red
    assert blue(low).sum() > 2000, blue(low).sum()
    assert red(high).sum() > red(low).sum() + 2000, (red(high).sum(), red(low).sum())
    assert blue(high).sum() < 0.1 * blue(low).sum(), (blue(high).sum(), blue(low).sum())
    assert abs(int(drawn(low).sum()) - int(drawn(high).sum())) < 0.1 * drawn(low).sum()


def test_the_documentation_figure_script_runs(tmp_path, capsys):
    import importlib.util as iu
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / "scripts" / "viewer_screenshot.py"
    spec = iu.spec_from_file_location("viewer_screenshot", path)
    script = iu.module_from_spec(spec)
    spec.loader.exec_module(script)
    png = tmp_path / "figure.png"
    assert script.main(["--png", str(png), "--size", "400x500"]) == 0
    assert png.stat().st_size > 10_000 and "status solved" in capsys.readouterr().out


def test_live_viewer_serves_the_scene(tmp_path):
    """show() starts meshcat's server; Chromium opening its URL sees the model drawn."""
    from PIL import Image

    from pedspine.viewer import show
    from pedspine.viewer.browser import screenshot_url

    gait = Model.shipped("gait2354_simbody")
    vis = show(gait, gait.pose(), open_browser=False)
    try:
        png = screenshot_url(vis.url(), tmp_path / "live.png", size_px=(400, 500))
        image = np.asarray(Image.open(png).convert("RGB")).astype(int)
        mask = np.abs(image - 255).max(axis=2) > 40
        mask[:24, 270:] = False  # meshcat's control bar
        assert mask[:, 100:300].mean() > 0.02, mask.mean()
        assert "MeshCat" in vis.static_html()  # meshcat's own export of the served scene
    finally:
        vis.window.server_proc.terminate()
        vis.window.server_proc.wait(timeout=10)
