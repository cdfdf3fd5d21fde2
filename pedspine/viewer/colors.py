"""Colour ramps of the viewer: muscle activation, disc compression, fixed colours.

Colours are RGB triples in [0, 1]. A ramp is a tuple of (value, colour) stops; values between
stops are interpolated linearly in RGB, values outside are clamped to the end stops. These are
drawing choices, not data: they carry no source.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

RGB = tuple[float, float, float]

#: Muscle activation 0 -> 1: blue (idle), yellow (half), red (fully active).
ACTIVATION_RAMP: tuple[tuple[float, RGB], ...] = (
    (0.0, (0.20, 0.35, 0.95)),
    (0.5, (0.95, 0.85, 0.15)),
    (1.0, (0.85, 0.05, 0.05)),
)
#: Disc compression in body weights: tension (negative) blue, 0 white, 1 orange, 2+ dark red.
COMPRESSION_RAMP_BW: tuple[tuple[float, RGB], ...] = (
    (-0.5, (0.20, 0.40, 0.90)),
    (0.0, (0.95, 0.95, 0.95)),
    (1.0, (0.98, 0.55, 0.10)),
    (2.0, (0.55, 0.00, 0.05)),
)
#: Muscles when no solution is given (one colour for all).
MUSCLE_FIXED: RGB = (0.75, 0.30, 0.45)
BONE: RGB = (0.93, 0.90, 0.80)
VERTEBRA: RGB = (0.96, 0.92, 0.78)
DISC_FIXED: RGB = (0.55, 0.75, 0.85)
LOAD_ARROW: RGB = (0.10, 0.60, 0.15)
SUPPORT_ARROW: RGB = (0.15, 0.15, 0.15)
#: Wrap surfaces (OpenSim draws them cyan).
WRAP_SURFACE: RGB = (0.0, 0.8, 0.8)


def ramp_color(stops: Sequence[tuple[float, RGB]], value: float) -> RGB:
    """The colour of ``value`` on a ramp (linear between stops, clamped at the ends)."""
    xs = np.array([s[0] for s in stops], dtype=float)
    cs = np.array([s[1] for s in stops], dtype=float)
    v = float(np.clip(value, xs[0], xs[-1]))
    return tuple(float(np.interp(v, xs, cs[:, k])) for k in range(3))  # type: ignore[return-value]


def to_hex(color: RGB) -> int:
    """0xRRGGBB integer of an RGB triple in [0, 1] (meshcat's colour format)."""
    r, g, b = (round(min(max(c, 0.0), 1.0) * 255) for c in color)
    return (r << 16) | (g << 8) | b


def to_css(color: RGB) -> str:
    """``#rrggbb`` of an RGB triple in [0, 1]."""
    return f"#{to_hex(color):06x}"
