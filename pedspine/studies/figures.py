"""The validation figures (matplotlib, PNG), in the spirit of the paper's Figures 1-6.

Each function takes the study tables (:func:`.validate.study_tables`) and returns a matplotlib
Figure; :data:`FIGURES` lists them by file name with their caption. No in vivo values are drawn
except the one public range in ``tables/in_vivo_public.csv`` (Sinaki et al. 1996: 80-774 N for
all subjects); each figure says which in vivo data are not available to us.
"""

from __future__ import annotations

import numpy as np

from ..data import load_table

SEX_STYLE = {"male": ("tab:blue", "o"), "female": ("tab:red", "s"), "weighted": ("0.3", "D")}
NOT_AVAILABLE = "in vivo values: not available to us ({})"


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _footnote(fig, text: str) -> None:
    fig.text(0.01, 0.01, text, fontsize=7, color="0.35", ha="left", va="bottom", wrap=True)


def _strength_panel(ax, mtms, task: str, title: str) -> None:
    t = mtms[mtms["task"] == task]
    for sex in ("male", "female"):
        color, marker = SEX_STYLE[sex]
        for quantity, style, label in (("strength_exact_N", "-", "exact"),
                                       ("strength_steps_N", "none", "10 N steps")):  # fmt: skip
            s = t[(t["sex"] == sex) & (t["quantity"] == quantity)].sort_values("age_years")
            value = s["value"].where(s["status"] == "limited")  # no point where no limit
            ax.plot(s["age_years"], value, linestyle=style, color=color,
                    marker=marker if style == "none" else None, markersize=4,
                    mfc="none", label=f"{sex}, {label}")  # fmt: skip
    missing = t[(t["quantity"] == "strength_exact_N") & (t["status"] != "limited")]
    lines = [f"not drawn, {status}: {sex} " + ", ".join(f"{a:g}" for a in g["age_years"])
             for (status, sex), g in missing.groupby(["status", "sex"])]  # fmt: skip
    if lines:
        ax.text(0.02, 0.98, "\n".join(lines), transform=ax.transAxes, fontsize=6, va="top")
    ax.set_title(title, fontsize=9)
    ax.set_xlabel("age (years)")
    ax.set_ylabel("strength (N)")
    ax.grid(alpha=0.3)


def _sinaki_band(ax) -> None:
    row = next(r for r in load_table("in_vivo_public") if r["study"] == "Sinaki1996")
    ax.axhspan(float(row["low"]), float(row["high"]), color="0.85", zorder=0,
               label=f"range of all in vivo subjects, {row['low']:g}-{row['high']:g} N "
               "(Sinaki 1996 abstract)")  # fmt: skip


def mtms_standing(tables):
    plt = _plt()
    fig, axes = plt.subplots(1, 2, figsize=(9, 4), sharey=True)
    _strength_panel(axes[0], tables["MTMS"], "mtms_standing_extension", "standing extension (T5-6)")
    _strength_panel(axes[1], tables["MTMS"], "mtms_standing_flexion",
                    "standing flexion (sternum, top of lower third)")  # fmt: skip
    axes[1].legend(fontsize=7)
    _footnote(fig, NOT_AVAILABLE.format("Andersen & Henckel 1987, Peltonen et al. 1998"))
    fig.tight_layout(rect=(0, 0.05, 1, 1))
    return fig


def mtms_prone_supine(tables):
    plt = _plt()
    fig, axes = plt.subplots(1, 2, figsize=(9, 4), sharey=True)
    _strength_panel(axes[0], tables["MTMS"], "mtms_prone_extension", "prone extension (T1-3)")
    _strength_panel(axes[1], tables["MTMS"], "mtms_supine_flexion", "supine flexion (sternum base)")
    for ax in axes:
        _sinaki_band(ax)
    axes[1].legend(fontsize=6)
    _footnote(fig, NOT_AVAILABLE.format("Sinaki et al. 1996's regression equations; only the "
                                        "range of all subjects is public"))  # fmt: skip
    fig.tight_layout(rect=(0, 0.05, 1, 1))
    return fig


def mtms_bias(tables):
    plt = _plt()
    t = tables["MTMS"]
    exact = t[t["quantity"] == "strength_exact_N"].set_index(["sex", "age_years", "task"])
    bias = t[t["quantity"] == "bias_N"].set_index(["sex", "age_years", "task"])
    fig, ax = plt.subplots(figsize=(6, 3.5))
    for sex in ("male", "female"):
        color, marker = SEX_STYLE[sex]
        idx = [k for k in bias.index if k[0] == sex]
        ax.scatter(exact.loc[idx, "value"], bias.loc[idx, "value"], color=color, marker=marker,
                   s=14, label=sex)  # fmt: skip
    ax.axhline(-5, color="0.5", linestyle=":", label="-5 N (half a step)")
    ax.set_ylim(-10.5, 0.5)
    ax.set_xlabel("exact strength (N)")
    ax.set_ylabel("steps - exact (N)")
    ax.set_title("bias of the 10 N step protocol", fontsize=9)
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return fig


def ldc(tables):
    plt = _plt()
    from .ldc import BACKPACKS, LEVELS

    t = tables["LDC"]
    t = t[t["quantity"] == "compression_pct_of_standing"]
    fig, axes = plt.subplots(1, len(BACKPACKS), figsize=(10, 3.8), sharey=True)
    y = np.arange(len(LEVELS))
    for ax, task in zip(axes, BACKPACKS, strict=True):
        for k, sex in enumerate(("male", "female", "weighted")):
            s = t[(t["task"] == task) & (t["sex"] == sex)].set_index("level")
            values = [s["value"].get(lv, np.nan) for lv in LEVELS]
            ax.barh(y + (k - 1) * 0.27, values, height=0.27, color=SEX_STYLE[sex][0], label=sex)
        ax.axvline(100, color="k", linestyle=":")
        ax.set_yticks(y, LEVELS)
        ax.invert_yaxis()
        ax.set_title(task.replace("ldc_backpack_", "backpack "), fontsize=9)
        ax.set_xlabel("compression (% of unloaded standing)")
        ax.set_xlim(left=90)
    axes[-1].legend(fontsize=7)
    _footnote(fig, NOT_AVAILABLE.format("Neuschwander et al. 2010 per-level values; "
                                        "weighted 3:5 male:female, its sex ratio"))  # fmt: skip
    fig.tight_layout(rect=(0, 0.05, 1, 1))
    return fig


def _bars(ax, t, tasks, title: str, ylabel: str) -> None:
    x = np.arange(len(tasks))
    for k, sex in enumerate(("male", "female", "weighted")):
        s = t[t["sex"] == sex].set_index("task")["value"]
        ax.bar(x + (k - 1) * 0.27, [s.get(n, np.nan) for n in tasks], width=0.27,
               color=SEX_STYLE[sex][0], label=sex)  # fmt: skip
    ax.set_xticks(x, [n.split("_", 3)[-1].replace("_", " ") for n in tasks], rotation=60,
                  ha="right", fontsize=6)  # fmt: skip
    ax.set_title(title, fontsize=9)
    ax.set_ylabel(ylabel)
    ax.grid(axis="y", alpha=0.3)


def idp(tables):
    plt = _plt()
    from .idp import REGIONS, TASKS

    t = tables["IDP"]
    t = t[t["quantity"] == "idp_region_MPa"]
    fig, axes = plt.subplots(1, 3, figsize=(12, 4.4))
    for ax, region in zip(axes, REGIONS, strict=True):
        prefix = "idp_schultz_" if region.startswith("lumbar") else "idp_polga_"
        tasks = [n for n in TASKS if n.startswith(prefix)]
        _bars(ax, t[t["level"] == region], tasks, region, "IDP (MPa)")
    axes[0].legend(fontsize=7)
    _footnote(fig, NOT_AVAILABLE.format("Schultz et al. 1982, Polga et al. 2004; "
                                        "male:female 1:1, their ratios not available"))  # fmt: skip
    fig.tight_layout(rect=(0, 0.05, 1, 1))
    return fig


def tma(tables):
    plt = _plt()
    from .records import tma_fascicles
    from .tma import TASKS

    t = tables["TMA"]
    t = t[t["quantity"] == "activation_pct_of_relaxed"]
    muscles = list(tma_fascicles())
    fig, axes = plt.subplots(1, len(muscles), figsize=(12, 4.2))
    for ax, muscle in zip(axes, muscles, strict=True):
        _bars(ax, t[t["level"] == muscle], list(TASKS), muscle, "activation (% of relaxed)")
        ax.axhline(100, color="k", linestyle=":")
    axes[0].legend(fontsize=7)
    _footnote(fig, NOT_AVAILABLE.format("Schultz et al. 1982 EMG; fascicles in "
                                        "tables/tma_fascicles.csv"))  # fmt: skip
    fig.tight_layout(rect=(0, 0.05, 1, 1))
    return fig


#: file stem -> (function, caption)
FIGURES = {
    "fig1_mtms_standing": (mtms_standing, "Standing trunk extensor and flexor strength by "
                           "age and sex: exact limit (line) and 10 N step protocol (markers)."),
    "fig2_mtms_prone_supine": (mtms_prone_supine, "Prone extensor and supine flexor strength "
                               "by age and sex, with the only public in vivo range."),
    "fig3_mtms_bias": (mtms_bias, "Bias of the 10 N step protocol (steps - exact) for every "
                       "model and MTMS task."),
    "fig4_ldc": (ldc, "Lumbar disc compression of the 11-year-old models with 4, 8 and 12 kg "
                 "backpacks, % of unloaded standing (dotted line)."),
    "fig5_idp": (idp, "Intradiscal pressure (equation 1) of the Table 2 tasks on the "
                 "18-year-old models: L3/L4 and the two thoracic regions."),
    "fig6_tma": (tma, "Erector spinae, rectus abdominis and abdominal oblique activation in the "
                 "Schultz tasks, left/right averaged, % of relaxed standing."),
}  # fmt: skip
