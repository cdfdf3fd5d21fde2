"""Write the viewer's documentation figure: a static page and its headless-Chromium screenshot.

The adult female base model with the trunk flexed 30 degrees (pelvis tilt -15, 3 degrees of
flexion at each lumbar level, hips flexed 15 degrees to keep the legs upright) holding 5 kg in
front of T6, solved on heel and toe point actuators; muscles coloured by activation, discs by
compression, arrows for the supports and the weight. ``python scripts/viewer_screenshot.py``
writes ``docs/viewer.png`` (and keeps the page with ``--html``).
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

from pedspine import HeldMass, Model
from pedspine.viewer import write_html
from pedspine.viewer.browser import screenshot
from pedspine.viewer.command import stand

DOCS = Path(__file__).resolve().parents[1] / "docs"
LUMBAR_LEVELS = ("T12_L1", "L1_L2", "L2_L3", "L3_L4", "L4_L5")


def figure_case(model_name: str = "adult_female"):
    """(model, q, result) of the figure."""
    model = Model.shipped(model_name)
    flexion = {f"{level}_FE": -3.0 for level in LUMBAR_LEVELS}
    q = model.pose(pelvis_tilt=-15, hip_flexion_r=15, hip_flexion_l=15, **flexion)
    result = stand(model, q, [HeldMass("thoracic6", (0.15, 0.0, 0.0), 5.0)])
    return model, q, result


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--png", default=str(DOCS / "viewer.png"), help="the screenshot to write")
    p.add_argument("--html", default=None, help="also keep the static page here")
    p.add_argument("--size", default="800x1000", help="WIDTHxHEIGHT in pixels")
    args = p.parse_args(argv)
    width, height = (int(v) for v in args.size.split("x"))
    model, q, result = figure_case()
    with tempfile.TemporaryDirectory() as tmp:
        page = Path(args.html) if args.html else Path(tmp) / "viewer.html"
        write_html(page, model, q, result)
        screenshot(page, args.png, size_px=(width, height))
    print(
        f"wrote {args.png}: {model.name}, status {result.status}, "
        f"max activation {result.activations.max():.2f}, checks {result.check() or 'clean'}"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
