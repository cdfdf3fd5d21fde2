"""The small HTML page of ``pedspine trial``: the plots people look at first (marker errors,
joint angles, ground reactions, spinal compression per level over time), as PNG images
embedded in one self-contained file (matplotlib)."""

from __future__ import annotations

import base64
import html
import io

import numpy as np

FIGSIZE_IN = (8.0, 3.2)


def _png(fig) -> str:
    import matplotlib.pyplot as plt

    buf = io.BytesIO()
    fig.tight_layout()
    fig.savefig(buf, format="png", dpi=90)
    plt.close(fig)
    return base64.b64encode(buf.getvalue()).decode("ascii")


def _figure():
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    return plt.subplots(figsize=FIGSIZE_IN)


def marker_error_figure(result) -> str:
    fig, ax = _figure()
    ik = result.ik
    ax.plot(ik.time_s, ik.marker_rms_m * 1e3, label="RMS")
    ax.plot(ik.time_s, ik.marker_max_m * 1e3, label="max")
    ax.set(xlabel="time (s)", ylabel="marker error (mm)", title="Inverse kinematics: marker errors")
    ax.legend()
    return _png(fig)


def joint_angle_figure(result) -> str:
    fig, ax = _figure()
    ik, model = result.ik, result.model
    for k, c in enumerate(ik.coordinates):
        if model.coordinate(c).motion == "rotational" and np.ptp(ik.values[:, k]) > 1e-6:
            ax.plot(ik.time_s, np.rad2deg(ik.values[:, k]), label=c, lw=1)
    ax.set(xlabel="time (s)", ylabel="angle (deg)", title="Joint angles")
    ax.legend(fontsize=5, ncol=4)
    return _png(fig)


def ground_reaction_figure(result) -> str | None:
    applied = [a for a in result.frames.applied if a.force_N is not None]
    if not applied:
        return None
    fig, ax = _figure()
    for a in applied:
        for i, axis in enumerate("xyz"):
            ax.plot(result.frames.time_s, a.force_N[:, i], label=f"{a.force.name} {axis}", lw=1)
    ax.set(xlabel="time (s)", ylabel="force (N)", title="External loads (ground reactions)")
    ax.legend(fontsize=6, ncol=3)
    return _png(fig)


def spinal_figure(result) -> str | None:
    so = result.so
    if not so.levels:
        return None
    fig, ax = _figure()
    c = so.spinal("compression_N").T
    t = so.time_s
    im = ax.imshow(
        c, aspect="auto", origin="lower", extent=(t[0], t[-1], -0.5, len(so.levels) - 0.5)
    )
    ax.set_yticks(range(len(so.levels)), so.levels, fontsize=6)
    ax.set(xlabel="time (s)", title="Intervertebral compression per level (N)")
    fig.colorbar(im, ax=ax)
    return _png(fig)


def trial_page(result) -> str:
    """The page's HTML (one file, images inline)."""
    spec = result.spec
    so = result.so
    warned = len(so.warnings)
    facts = [
        f"model {result.model.name!r}, {result.model.total_mass_kg():.1f} kg",
        f"{len(result.ik.time_s)} frames, {result.ik.time_s[0]:.3f}-{result.ik.time_s[-1]:.3f} s",
        f"marker RMS mean {np.nanmean(result.ik.marker_rms_m) * 1e3:.1f} mm",
        f"static optimisation: {warned} of {len(so.results)} frames with check() warnings",
        "seconds per step: " + ", ".join(f"{k} {v:.2f}" for k, v in result.seconds.items()),
    ]
    figures = [
        marker_error_figure(result),
        joint_angle_figure(result),
        ground_reaction_figure(result),
        spinal_figure(result),
    ]
    images = "".join(
        f'<p><img alt="plot" src="data:image/png;base64,{f}"></p>' for f in figures if f
    )
    items = "".join(f"<li>{html.escape(f)}</li>" for f in facts)
    return (
        "<!DOCTYPE html><html><head><meta charset='utf-8'>"
        f"<title>pedspine trial {html.escape(spec.name)}</title></head><body>"
        f"<h1>pedspine trial {html.escape(spec.name)}</h1><ul>{items}</ul>{images}"
        "<p>Written by pedspine trial.</p></body></html>\n"
    )
