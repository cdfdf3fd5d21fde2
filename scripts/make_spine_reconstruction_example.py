"""Write ``docs/spine_reconstruction.csv``: a synthetic example of the 3-D reconstruction input.

Not patient data: the vertebrae of pedspine's own ``female_12`` model with a right thoracic
curve (T5-T12, apex T8, 40 deg Cobb, apical rotation 15 deg, trunk compensated), exported in the
reconstruction's frame and columns (:mod:`pedspine.models.reconstruction`): body centres (the
mid-point of a vertebra's two joint centres) in mm, orientations as ``Rz Rx Ry`` Cardan angles
in deg, rounded as a reconstruction export would be (0.1 mm, 0.01 deg). T6, T10 and L3 are left
out to show the interpolation.

    python scripts/make_spine_reconstruction_example.py [--out docs/spine_reconstruction.csv]
"""

from __future__ import annotations

import argparse
import itertools
import sys
from pathlib import Path

LEFT_OUT = ("T6", "T10", "L3")
DEFAULT_OUT = Path(__file__).resolve().parents[1] / "docs" / "spine_reconstruction.csv"


def rows(left_out: tuple[str, ...] = LEFT_OUT) -> list[list[str]]:
    """The file's rows (header first), without the vertebrae ``left_out``."""
    from pedspine import load_model
    from pedspine.models.alignment import cardan_zxy_deg
    from pedspine.models.reconstruction import BODIES, COLUMNS, VERTEBRAE
    from pedspine.models.scoliosis import Curve

    m = load_model("female", 12, spine=[Curve("T5", "T12", "T8", 40.0, "right", 15.0)])
    x = m.body_placements(m.pose())
    joint = {v: x[BODIES[v]][:3, 3] for v in VERTEBRAE}
    joint["C7"] = x["head_neck"][:3, 3]
    out = [list(COLUMNS)]
    for above, v in itertools.pairwise(("C7", *VERTEBRAE)):
        if v in left_out:
            continue
        centre = (joint[v] + joint[above]) / 2 * 1000
        angles = cardan_zxy_deg(x[BODIES[v]][:3, :3])
        out.append([v, *(f"{c:.1f}" for c in centre), *(f"{a:.2f}" for a in angles)])
    mk = m.marker_positions(m.pose())
    a, p = mk["sacral_endplate_anterior"], mk["sacral_endplate_posterior"]
    import math

    slope = math.degrees(math.atan2(p[1] - a[1], a[0] - p[0]))
    centre = joint["L5"] * 1000
    out.append(["S1", *(f"{c:.1f}" for c in centre), f"{-slope:.2f}", "0.00", "0.00"])
    return out


def text(table: list[list[str]]) -> str:
    return "\n".join(",".join(r) for r in table) + "\n"


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", type=Path, default=DEFAULT_OUT)
    args = p.parse_args(argv)
    args.out.write_text(text(rows()), encoding="utf-8")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
