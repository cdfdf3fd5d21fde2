"""Write ``tables/muscle_taxonomy.csv``: every fascicle of the adult base models with its group.

    python scripts/make_muscle_taxonomy.py [--check]

Deterministic; reads only the shipped base models (``urdf/base/``) and ``tables/segments.csv``.
The rules (sources and reasons in ``tables/SOURCES.md``):

1. Group and subgroup: the first of :data:`RULES` whose pattern matches the start of the
   fascicle name. A name no rule matches is an error.
2. Body checks: every body the path attaches to must be of a class :data:`ALLOWED` allows for
   the group (class = the body's ``kind`` in ``tables/segments.csv``, or its segment for a limb
   bone), and limb groups must reach their limb; a violation is an error.
3. Levels: the most inferior and most superior spinal body among the path's bodies
   (sacrum ``S1``, ``L5``..``L1``, ``T12``..``T1``, head-neck ``C``).
4. CSA levels (ES, MF, PM, QL): the Table A5 levels (L3, L4, L5; QL: L3, L4) whose transverse
   plane the path crosses at the neutral pose: the plane through the mid-point of the
   vertebra's two intervertebral joint centres, normal to the line joining them; crossed when
   the active path points lie on both sides. Must agree between the male and female models.
5. Strength rule: ``csa_A5`` for an ES, MF, PM or QL fascicle with CSA levels, else the Table A5
   scaling factor of :data:`FACTOR`.
"""

from __future__ import annotations

import argparse
import csv
import io
import re
import sys
from functools import cache
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
OUT = REPO / "tables" / "muscle_taxonomy.csv"
MODELS = ("adult_male", "adult_female")
UP = 1  # ground axis pointing up (OpenSim: y)

#: (name pattern, group, subgroup), first match wins
RULES = (
    (r"Ps_", "PM", "psoas_major"),
    (r"rect_abd_", "RA", "rectus_abdominis"),
    (r"IL_", "ES", "iliocostalis"),
    (r"LTp[TL]_", "ES", "longissimus"),
    (r"QL_", "QL", "quadratus_lumborum"),
    (r"MF_", "MF", "multifidus_lumbar"),
    (r"multifidus_", "MF", "multifidus_thoracic"),
    (r"E0_", "EO", "external_oblique"),
    (r"IO\d", "IO", "internal_oblique"),
    (r"LD_", "LD", "latissimus_dorsi"),
    (r"trap_", "Trap", "trapezius"),
    (r"TR\d", "other_trunk", "transversus_abdominis"),
    (r"SerrAnt", "other_trunk", "serratus_anterior"),
    (r"(stern|cleid)_", "neck", "sternocleidomastoid"),
    (r"scalenus_", "neck", "scalenes"),
    (r"long_col_", "neck", "longus_colli"),
    (r"splen_", "neck", "splenius"),
    (r"semi_", "neck", "semispinalis"),
    (r"levator_scap", "neck", "levator_scapulae"),
    (r"longissi_cerv_", "neck", "longissimus_cervicis"),
    (r"iliocost_cerv_", "neck", "iliocostalis_cervicis"),
    (r"(sup|deep)mult-", "neck", "multifidus_cervical"),
    (r"DELT", "upper_limb", "deltoid"),
    (r"SUPSP", "upper_limb", "supraspinatus"),
    (r"INFSP", "upper_limb", "infraspinatus"),
    (r"SUBSC", "upper_limb", "subscapularis"),
    (r"TMIN", "upper_limb", "teres_minor"),
    (r"TMAJ", "upper_limb", "teres_major"),
    (r"PECM", "upper_limb", "pectoralis_major"),
    (r"CORB", "upper_limb", "coracobrachialis"),
    (r"BRA_", "upper_limb", "brachialis"),
    (r"TRI(long|lat|med)_", "upper_limb", "triceps_brachii"),
    (r"ANC_", "upper_limb", "anconeus"),
    (r"SUP_", "upper_limb", "supinator"),
    (r"BIC(long|short)_", "upper_limb", "biceps_brachii"),
    (r"BRD_", "upper_limb", "brachioradialis"),
    (r"glut_med", "lower_limb", "gluteus_medius"),
    (r"glut_max", "lower_limb", "gluteus_maximus"),
    (r"bifemlh_", "lower_limb", "biceps_femoris_long_head"),
    (r"bifemsh_", "lower_limb", "biceps_femoris_short_head"),
    (r"sar_", "lower_limb", "sartorius"),
    (r"add_mag", "lower_limb", "adductor_magnus"),
    (r"tfl_", "lower_limb", "tensor_fasciae_latae"),
    (r"pect_", "lower_limb", "pectineus"),
    (r"grac_", "lower_limb", "gracilis"),
    (r"iliacus_", "lower_limb", "iliacus"),
    (r"quad_fem_", "lower_limb", "quadratus_femoris"),
    (r"gem_", "lower_limb", "gemelli"),
    (r"peri_", "lower_limb", "piriformis"),
    (r"rect_fem_", "lower_limb", "rectus_femoris"),
    (r"vas_", "lower_limb", "vasti"),
    (r"med_gas_", "lower_limb", "gastrocnemius_medialis"),
    (r"soleus_", "lower_limb", "soleus"),
    (r"tib_post_", "lower_limb", "tibialis_posterior"),
    (r"tib_ant_", "lower_limb", "tibialis_anterior"),
)
ARM = {"upper_arm", "forearm", "hand"}
LEG = {"thigh", "shank", "foot"}
#: group -> body classes its fascicles may attach to
ALLOWED = {
    "ES": {"pelvis", "sacrum", "vertebra", "rib"},
    "MF": {"pelvis", "sacrum", "vertebra", "head_neck"},
    "PM": {"pelvis", "vertebra", "thigh"},
    "QL": {"pelvis", "vertebra", "rib"},
    "RA": {"pelvis", "abdomen_helper", "rib"},
    "IO": {"pelvis", "abdomen_helper", "rib"},
    "EO": {"pelvis", "abdomen_helper", "rib"},
    "LD": {"upper_arm", "rib", "vertebra", "pelvis"},
    "Trap": {"shoulder_girdle", "vertebra", "rib", "head_neck"},
    "other_trunk": {"abdomen_helper", "rib", "shoulder_girdle", "vertebra", "pelvis"},
    "neck": {"head_neck", "vertebra", "rib", "sternum", "shoulder_girdle"},
    "upper_limb": {"shoulder_girdle", "sternum", *ARM},
    "lower_limb": {"pelvis", *LEG},
}
#: limb groups must reach their limb
REACHES = {"upper_limb": ARM, "lower_limb": LEG}
#: Table A5 factor of the fascicles without CSA levels
FACTOR = {
    "ES": "ES",
    "MF": "MF",
    "PM": "PM",
    "QL": "QL",
    "RA": "RA_IO_EO",
    "IO": "RA_IO_EO",
    "EO": "RA_IO_EO",
    "other_trunk:transversus_abdominis": "RA_IO_EO",
    "LD": "LD_Trap",
    "Trap": "LD_Trap",
    "other_trunk:serratus_anterior": "LD_Trap",
    "neck": "Overall",
    "upper_limb": "Overall",
    "lower_limb": "Overall",
}
#: Table A5 levels with a CSA, per group
CSA_LEVELS = {"ES": (3, 4, 5), "MF": (3, 4, 5), "PM": (3, 4, 5), "QL": (3, 4)}
#: groups whose area at Lk counts the fascicles whose muscle fibres cross Lk's plane (the
#: optimal fibre length measured along the path from its cranial end; the tendon caudal), not
#: the whole path (tables/SOURCES.md: the base model's ES crossing the L3-L5 planes with its
#: whole path is 3-25 times Table A5's, with its fibres 1.5-1.9 times; PM's whole paths can
#: only grow caudally, its fibres follow Table A5's fall from L4 to L5)
CSA_BY_FIBRES = ("ES", "MF", "PM")
#: spinal bodies, inferior to superior, and their level labels
SPINE = (
    ("sacrum", "S1"),
    *((f"lumbar{k}", f"L{k}") for k in range(5, 0, -1)),
    *((f"thoracic{k}", f"T{k}") for k in range(12, 0, -1)),
    ("head_neck", "C"),
)
COLUMNS = (
    "muscle",
    "group",
    "subgroup",
    "side",
    "level_inferior",
    "level_superior",
    "csa_levels",
    "strength_rule",
)


def classify(name: str) -> tuple[str, str]:
    """(group, subgroup) of a fascicle by :data:`RULES`."""
    for pattern, group, subgroup in RULES:
        if re.match(pattern, name):
            return group, subgroup
    raise SystemExit(f"error: no rule matches muscle {name!r}; add one to RULES")


@cache
def _segment_rows() -> dict[str, dict[str, object]]:
    from pedspine.data import load_table

    return {str(r["body"]): r for r in load_table("segments")}


def body_class(body: str) -> str:
    """The body's kind in ``tables/segments.csv``, or its segment for a limb bone."""
    r = _segment_rows()[body]
    return str(r["segment"] if r["kind"] == "limb_bone" else r["kind"])


def check_bodies(name: str, group: str, bodies: set[str]) -> None:
    classes = {body_class(b) for b in bodies}
    bad = classes - ALLOWED[group]
    if bad:
        raise SystemExit(f"error: {name} ({group}) attaches to {sorted(bad)}: not allowed")
    if group in REACHES and not classes & REACHES[group]:
        raise SystemExit(f"error: {name} ({group}) does not reach {sorted(REACHES[group])}")


def levels(bodies: set[str]) -> tuple[str, str]:
    """(most inferior, most superior) spinal level among ``bodies``, or ('', '')."""
    found = [label for body, label in SPINE if body in bodies]
    return (found[0], found[-1]) if found else ("", "")


def fibre_part(points, fibre_length_m: float):
    """The part of a path (points in ground, either end first) from its cranial end to
    ``fibre_length_m`` along it: where the fibres are, the tendon taken at the caudal end."""
    import numpy as np

    pts = points if points[0, UP] >= points[-1, UP] else points[::-1]
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))])
    n = int(np.searchsorted(s, fibre_length_m))
    if n >= len(pts):
        return pts
    a = (fibre_length_m - s[n - 1]) / (s[n] - s[n - 1])
    return np.vstack([pts[:n], pts[n - 1] + a * (pts[n] - pts[n - 1])])


def crossed_levels(model_name: str) -> dict[str, tuple[tuple[int, ...], tuple[int, ...]]]:
    """Muscle -> (lumbar levels k whose transverse plane its path crosses at the neutral pose,
    those its fibres cross): the horizontal plane (ground y up) through the mid-point of
    vertebra Lk's two joint centres (the origins of ``lumbar{k}`` and ``lumbar{k-1}``)."""
    import pinocchio as pin

    from pedspine.model import Model
    from pedspine.muscles.paths import path_points_in_ground

    model = Model.shipped(model_name)
    q = model.pose()
    data = model.pin_model.createData()
    pin.framesForwardKinematics(model.pin_model, data, q)
    values = model.coordinate_values(q)
    x = model.body_placements(q)
    height = {k: (x[f"lumbar{k}"][UP, 3] + x[f"lumbar{k - 1}"][UP, 3]) / 2 for k in (3, 4, 5)}
    out = {}
    for m in model.sidecar.muscles:
        points = path_points_in_ground(model, data, m, values)
        y, f = points[:, UP], fibre_part(points, m.optimal_fiber_length_m)[:, UP]
        out[m.name] = (
            tuple(k for k, h in height.items() if y.min() < h < y.max()),
            tuple(k for k, h in height.items() if f.min() < h < f.max()),
        )
    return out


def taxonomy_rows() -> list[dict[str, str]]:
    from pedspine.sidecar import load

    from_models = {n: load(REPO / "urdf" / "base" / n / f"{n}.sidecar.json") for n in MODELS}
    names = {n: [m.name for m in s.muscles] for n, s in from_models.items()}
    if names[MODELS[0]] != names[MODELS[1]]:
        raise SystemExit("error: the male and female base models have different muscles")
    crossings = {n: crossed_levels(n) for n in MODELS}
    rows = []
    for m in from_models[MODELS[0]].muscles:
        group, subgroup = classify(m.name)
        bodies = {p.link for p in m.path}
        check_bodies(m.name, group, bodies)
        low, high = levels(bodies)
        which = 1 if group in CSA_BY_FIBRES else 0
        csa, csa_female = (
            [k for k in crossings[n][m.name][which] if k in CSA_LEVELS.get(group, ())]
            for n in MODELS
        )
        if csa != csa_female:
            raise SystemExit(f"error: {m.name} crosses {csa} (male) but {csa_female} (female)")
        factor = FACTOR.get(f"{group}:{subgroup}", FACTOR.get(group))
        rows.append(
            {
                "muscle": m.name,
                "group": group,
                "subgroup": subgroup,
                "side": m.side,
                "level_inferior": low,
                "level_superior": high,
                "csa_levels": " ".join(f"L{k}" for k in sorted(csa)),
                "strength_rule": "csa_A5" if csa else f"factor:{factor}",
            }
        )
    return rows


def csv_text(rows: list[dict[str, str]]) -> str:
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=COLUMNS, lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    return buf.getvalue()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="compare with the committed CSV")
    args = parser.parse_args(argv)
    text = csv_text(taxonomy_rows())
    if args.check:
        same = OUT.is_file() and OUT.read_text(encoding="utf-8") == text
        print(f"{OUT}: {'up to date' if same else 'differs from what the rules give'}")
        return 0 if same else 1
    OUT.write_text(text, encoding="utf-8")
    print(f"wrote {OUT} ({text.count(chr(10)) - 1} fascicles)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
