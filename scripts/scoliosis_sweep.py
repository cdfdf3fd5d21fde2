"""Run the scoliosis sweep of docs/ and draw its figure (issue 21).

    python scripts/scoliosis_sweep.py             # docs/scoliosis_sweep.toml -> its .png
    python scripts/scoliosis_sweep.py --spec S --figure F --out DIR --workers 2

The spec varies one curve's Cobb angle and apex (the sweep knobs ``scoliosis.*``,
``tables/sweep_knobs.csv``); the figure draws, against the Cobb angle and one line per apex,
the compression of the apical level (the disc below the apex vertebra), its lateral shear and
the erector spinae's convex/concave activation ratio there; open markers: cases with a warning
(static optimisation's ``check()`` flagged a reserve). The table is printed too.
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import pandas as pd

from pedspine.models.scoliosis import VERTEBRAE
from pedspine.sweep import run_sweep
from pedspine.sweep.knobs import knob
from pedspine.sweep.spine_knobs import APEX, COBB

REPO = Path(__file__).resolve().parents[1]
SPEC = REPO / "docs" / "scoliosis_sweep.toml"
FIGURE = REPO / "docs" / "scoliosis_sweep.png"


def apical_level(apex_number: int) -> str:
    """The disc below the apex vertebra (``8`` -> ``"T8/T9"``; L5's is L5/S1)."""
    below = VERTEBRAE[apex_number] if apex_number < len(VERTEBRAE) else "S1"
    return f"{VERTEBRAE[apex_number - 1]}/{below}"


def _value(case: pd.DataFrame, output: str) -> float:
    return float(case.loc[case["output"] == output, "value"].iloc[0])


def apex_frame(table: pd.DataFrame) -> pd.DataFrame:
    """One row per case: Cobb angle, apex, apical level, its compression and lateral shear (N),
    the erector spinae's convex/concave activation ratio there, the status."""
    rows = []
    for _, case in table.groupby("case_id", sort=False):
        cobb, apex = (
            float(case[k].iloc[0]) if k in case else knob(k).default for k in (COBB, APEX)
        )
        apex = int(apex)
        level = apical_level(apex)
        right, left = (_value(case, f"muscle_level.ES@{level}.mean_activation_{s}") for s in "rl")
        rows.append({
            "cobb_deg": cobb,
            "apex": VERTEBRAE[apex - 1],
            "apical_level": level,
            "compression_N": _value(case, f"spinal_load.{level}.compression_N"),
            "shear_ml_N": _value(case, f"spinal_load.{level}.shear_ml_N"),
            "es_convex_concave": right / left if cobb >= 0 else left / right,
            "status": str(case["status"].iloc[0]),
        })  # fmt: skip
    return pd.DataFrame(rows).sort_values(["apex", "cobb_deg"], key=_apex_order, ignore_index=True)


def _apex_order(column: pd.Series) -> pd.Series:
    return column.map(VERTEBRAE.index) if column.name == "apex" else column


def draw(frame: pd.DataFrame, path: Path) -> Path:
    """The figure (module docstring), written to ``path``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    panels = (
        ("compression_N", "apical compression (N)", "linear"),
        ("shear_ml_N", "apical lateral shear (N, + right)", "linear"),
        ("es_convex_concave", "erector spinae convex / concave", "log"),
    )
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.8), constrained_layout=True)
    for ax, (column, label, scale) in zip(axes, panels, strict=True):
        for apex, rows in frame.groupby("apex", sort=False):
            line = ax.plot(rows["cobb_deg"], rows[column], "-", label=f"apex {apex}")[0]
            flagged = rows["status"] != "ok"
            ax.plot(rows["cobb_deg"][~flagged], rows[column][~flagged], "o", color=line.get_color())
            ax.plot(rows["cobb_deg"][flagged], rows[column][flagged], "o", mfc="none",
                    color=line.get_color())  # fmt: skip
        ax.set(xlabel="Cobb angle (deg, convex right)", ylabel=label, yscale=scale)
    axes[0].legend()
    fig.suptitle("Scoliosis sweep (docs/scoliosis_sweep.toml), open markers: a reserve flagged")
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def main(argv: list[str] | None = None) -> pd.DataFrame:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--spec", type=Path, default=SPEC)
    parser.add_argument("--figure", type=Path, default=FIGURE)
    parser.add_argument("--out", type=Path, default=None, help="sweep folder (default: temporary)")
    parser.add_argument("--workers", type=int, default=None)
    parser.add_argument("--executor", default="process", choices=("process", "inprocess"))
    args = parser.parse_args(argv)
    out = args.out or Path(tempfile.mkdtemp(prefix="scoliosis_sweep_"))
    table = run_sweep(args.spec, out, executor=args.executor, workers=args.workers,
                      progress=False)  # fmt: skip
    frame = apex_frame(table)
    draw(frame, args.figure)
    print(frame.to_string(index=False, float_format=lambda v: f"{v:.4g}"))
    print(f"figure: {args.figure}; sweep folder: {out}")
    return frame


if __name__ == "__main__":
    main()
