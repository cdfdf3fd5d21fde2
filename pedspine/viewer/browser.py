"""Screenshots of a static viewer page in headless Chromium (Debian's ``chromium``), for
documentation and tests; no downloaded browsers.

Chromium renders WebGL in software here (SwiftShader, ``--enable-unsafe-swiftshader``: the page
is our own local file). ``--virtual-time-budget`` lets the page load and draw before the shot.
"""

from __future__ import annotations

import shutil
import subprocess
import tempfile
from pathlib import Path

from .errors import NotAvailableError, ScreenshotError

CHROMIUM_NAMES = ("chromium", "chromium-browser")
FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--hide-scrollbars",
)


def find_chromium() -> str | None:
    """Path of a Chromium executable on PATH, or None."""
    for name in CHROMIUM_NAMES:
        path = shutil.which(name)
        if path:
            return path
    return None


def screenshot(
    html_path: str | Path,
    png_path: str | Path,
    *,
    size_px: tuple[int, int] = (800, 1000),
    budget_ms: int = 8000,
    timeout_s: float = 180.0,
) -> Path:
    """Render a local HTML page to a PNG of ``size_px`` (width, height)."""
    url = Path(html_path).resolve().as_uri()
    return screenshot_url(url, png_path, size_px=size_px, budget_ms=budget_ms, timeout_s=timeout_s)


def screenshot_url(
    url: str,
    png_path: str | Path,
    *,
    size_px: tuple[int, int] = (800, 1000),
    budget_ms: int = 8000,
    timeout_s: float = 180.0,
) -> Path:
    """Render a page (a ``file://`` URL, or a live viewer's ``http://127.0.0.1`` URL) to a
    PNG of ``size_px`` (width, height)."""
    chromium = find_chromium()
    if chromium is None:
        raise NotAvailableError(
            "screenshots", "need Chromium, which is not on PATH", "apt-get install -y chromium"
        )
    png_path = Path(png_path).resolve()
    png_path.unlink(missing_ok=True)
    with tempfile.TemporaryDirectory(prefix="pedspine-chromium-") as profile:
        cmd = [
            chromium,
            *FLAGS,
            f"--user-data-dir={profile}",
            f"--window-size={size_px[0]},{size_px[1]}",
            f"--virtual-time-budget={budget_ms}",
            f"--screenshot={png_path}",
            url,
        ]
        run = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout_s)
    if not png_path.is_file():
        tail = " | ".join((run.stderr or run.stdout).strip().splitlines()[-3:])
        raise ScreenshotError(
            f"chromium exited with {run.returncode} and wrote no {png_path}: {tail}"
        )
    return png_path
