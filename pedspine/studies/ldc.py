"""Lumbar disc compressibility (Schmid et al. 2020, 2.3.2): 11-year-olds with backpacks.

4, 8 and 12 kg backpacks (bilateral forces of 16.6, 39.3 and 58.9 N as printed, 20 deg dorsal,
at the lateral third of each scapula's upper edge) on the 11-year-old male and female models;
disc compression at T12/L1 ... L5/S1 as a percentage of unloaded upright standing (task
``standing_relaxed``). The paper converted compression to disc height change with Markolf's
(1972) force-displacement curve; that curve is not available to us, so this study reports
compression, not height change (a disc whose height change is proportional to force would give
the same percentages; a non-linear curve would not). Male and female are weighted 3:5, the
sex ratio of Neuschwander et al. 2010 (``tables/study_sex_weights.csv``).
"""

from __future__ import annotations

from .common import errors, select, study_frame, weighted_rows

STUDY = "LDC"
BACKPACKS = ("ldc_backpack_4kg", "ldc_backpack_8kg", "ldc_backpack_12kg")
BASELINE = "standing_relaxed"
TASKS = (*BACKPACKS, BASELINE)
AGES = (11,)
LEVELS = ("T12/L1", "L1/L2", "L2/L3", "L3/L4", "L4/L5", "L5/S1")


def _compressions(frame):
    rows = select(frame, kind="spinal_load", quantity="compression_N", tasks=TASKS)
    return rows[rows["name"].isin(LEVELS)]


def table(frame):
    """Tidy LDC table: per sex, backpack and level the compression (N), the unloaded
    standing compression (N) and their ratio in % (``compression_pct_of_standing``); weighted
    rows (``sex="weighted"``) for the percentage."""
    comp = _compressions(frame)
    base = comp[comp["task"] == BASELINE].set_index(["model", "name"])
    rows = []
    for r in comp[comp["task"] != BASELINE].itertuples():
        key = (r.model, r.name)
        head = {"sex": r.sex, "age_years": r.age_years, "task": r.task, "level": r.name}
        rows.append({**head, "quantity": "compression_N", "value": r.value, "unit": "N",
                     "status": r.status})  # fmt: skip
        if key not in base.index:
            continue
        b = base.loc[key]
        status = r.status if b["status"] == "solved" else f"baseline {b['status']}"
        rows.append({**head, "quantity": "compression_standing_N", "value": b["value"],
                     "unit": "N", "status": b["status"]})  # fmt: skip
        rows.append(
            {
                **head,
                "quantity": "compression_pct_of_standing",
                "value": 100.0 * r.value / b["value"],
                "unit": "%",
                "status": status,
            }
        )
    table = study_frame(STUDY, rows)
    pct = table[table["quantity"] == "compression_pct_of_standing"]
    weighted = weighted_rows(pct, "LDC", ("task", "level"))
    return study_frame(STUDY, [*table.to_dict("records"), *weighted.to_dict("records"),
                               *errors(frame, TASKS)])  # fmt: skip
