"""Intradiscal pressure (Schmid et al. 2020, 2.3.3): Table 2 on the 18-year-old models.

The Schultz tasks (lumbar, L3/L4) and the Polga tasks (thoracic: middle T6/T7 and T7/T8, lower
T9/T10 and T10/T11) on the 18-year-old male and female models. Each level's compression becomes
a pressure by the paper's equation (1), ``IDP = F_comp / (CSA_vert x 0.66)``, with the endplate
of ``tables/idp_levels.csv`` and its area of ``tables/endplate_areas.csv`` (L4 17.4 cm²; T10-11
9.6/7.7 cm², T7-8 7.1/5.7 cm² male/female); the thoracic regions are the mean of their two
levels' pressures. Male and female are weighted by ``tables/study_sex_weights.csv``: the sex
ratios of Schultz et al. 1982 and Polga et al. 2004 are not available to us, so 1:1.
"""

from __future__ import annotations

from functools import cache

import numpy as np

from ..data import load_table
from ..statics.disc_mechanics import endplate_area_m2, intradiscal_pressure_Pa
from ..tasks import load_task, task_names
from .common import errors, select, study_frame, weighted_rows

STUDY = "IDP"
AGES = (18,)
#: region -> (its levels, weights key of study_sex_weights.csv)
REGIONS = {
    "lumbar L3/L4": (("L3/L4",), "IDP_lumbar"),
    "mid-thoracic T6/T7-T7/T8": (("T6/T7", "T7/T8"), "IDP_thoracic"),
    "lower-thoracic T9/T10-T10/T11": (("T9/T10", "T10/T11"), "IDP_thoracic"),
}
PA_PER_MPA = 1e6


def _idp_tasks() -> tuple[str, ...]:
    return tuple(n for n in task_names() if n.startswith(("idp_schultz_", "idp_polga_")))


TASKS = _idp_tasks()


@cache
def endplate_of(level: str) -> str:
    """The endplate (``L4``, ``T7-T8``, ``T10-T11``) whose area converts ``level``."""
    rows = {str(r["level"]): str(r["endplate"]) for r in load_table("idp_levels")}
    return rows[level]


@cache
def table2_label(task: str) -> str:
    t = load_task(task).table2
    return f"{t[0]} {t[1]}" if t else ""


def _level_rows(frame) -> list[dict]:
    levels = [lv for lvs, _ in REGIONS.values() for lv in lvs]
    comp = select(frame, kind="spinal_load", quantity="compression_N", tasks=TASKS)
    rows = []
    for r in comp[comp["name"].isin(levels)].itertuples():
        plate = endplate_of(r.name)
        area_m2 = endplate_area_m2(plate, r.sex)
        idp = float(intradiscal_pressure_Pa(r.value, area_m2)) / PA_PER_MPA
        head = {"sex": r.sex, "age_years": r.age_years, "task": r.task, "level": r.name,
                "status": r.status}  # fmt: skip
        note = f"{table2_label(r.task)}; endplate {plate} {area_m2 * 1e4:g} cm²"
        rows.append({**head, "quantity": "compression_N", "value": r.value, "unit": "N",
                     "note": note})  # fmt: skip
        rows.append({**head, "quantity": "idp_MPa", "value": idp, "unit": "MPa", "note": note})
    return rows


def _region_rows(levels) -> list[dict]:
    rows = []
    idp = levels[levels["quantity"] == "idp_MPa"]
    for region, (lvs, _) in REGIONS.items():
        part = idp[idp["level"].isin(lvs)]
        for (sex, age, task), g in part.groupby(["sex", "age_years", "task"], sort=False):
            ok = len(g) == len(lvs) and (g["status"] == "solved").all()
            rows.append({"sex": sex, "age_years": age, "task": task, "level": region,
                         "quantity": "idp_region_MPa",
                         "value": float(g["value"].mean()) if ok else np.nan, "unit": "MPa",
                         "status": "solved" if ok else "not solved",
                         "note": f"{table2_label(task)}; mean of {', '.join(lvs)}"})  # fmt: skip
    return rows


def table(frame):
    """Tidy IDP table: per sex, task and level the compression (N) and IDP (MPa); per region
    the mean IDP (``idp_region_MPa``) and its sex-weighted value (``sex="weighted"``)."""
    levels = study_frame(STUDY, _level_rows(frame))
    regions = study_frame(STUDY, _region_rows(levels))
    weighted = [weighted_rows(regions[regions["level"] == region], key, ("task", "level"))
                for region, (_, key) in REGIONS.items()]  # fmt: skip
    parts = [levels, regions, *weighted]
    rows = [r for p in parts for r in p.to_dict("records")] + errors(frame, TASKS)
    return study_frame(STUDY, rows)
