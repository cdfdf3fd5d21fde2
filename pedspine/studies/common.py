"""What the four studies share: their output columns, the sex weighting and row selection.

Every study table has the columns :data:`STUDY_COLUMNS` (tidy: one value per row; TMA names its
muscle groups in ``muscle_group`` instead of ``level``, :func:`columns_for`). The male and
female predictions are combined "based on the male-female ratios provided in the respective
studies" (Schmid et al. 2020, 2.3); the ratios pedspine uses, and where each comes from (or that
it is not available to us and equal weights were used), are ``tables/study_sex_weights.csv``.
"""

from __future__ import annotations

from functools import cache

import numpy as np

from ..data import load_table
from ..exceptions import UnknownNameError

STUDY_COLUMNS = (
    "study", "sex", "age_years", "task", "level", "quantity", "value", "unit", "status", "note",
)  # fmt: skip
WEIGHTED = "weighted"
#: what a study table's ``level`` column holds, where it is not a spinal level
WHERE_COLUMN = {"TMA": "muscle_group"}
#: columns a study's table has after ``age_years`` besides :data:`STUDY_COLUMNS`
EXTRA_COLUMNS = {"SCOLIOSIS": ("curve", "cobb_deg")}


def columns_for(study: str) -> tuple[str, ...]:
    """The columns of ``study``'s table: :data:`STUDY_COLUMNS`, ``level`` renamed by
    :data:`WHERE_COLUMN`, :data:`EXTRA_COLUMNS` after ``age_years``."""
    where = WHERE_COLUMN.get(study, "level")
    out: list[str] = []
    for c in STUDY_COLUMNS:
        out.append(where if c == "level" else c)
        if c == "age_years":
            out += EXTRA_COLUMNS.get(study, ())
    return tuple(out)


@cache
def sex_weights(study: str) -> tuple[float, float, str]:
    """(male weight, female weight, source) of ``study`` (a row of study_sex_weights.csv)."""
    rows = {str(r["study"]): r for r in load_table("study_sex_weights")}
    if study not in rows:
        raise UnknownNameError("study of study_sex_weights.csv", study, rows)
    r = rows[study]
    return float(r["male"]), float(r["female"]), str(r["source"])  # type: ignore[arg-type]


def weight_note(study: str) -> str:
    m, f, source = sex_weights(study)
    return f"male:female weighted {m:g}:{f:g} ({source})"


def weighted_rows(table, study_key: str, keys: tuple[str, ...]):
    """Rows ``sex="weighted"``: per ``keys`` group, the male and female ``value`` weighted by
    ``study_key``'s ratio; only where both sexes solved (else the group is left out)."""
    import pandas as pd

    m, f, _ = sex_weights(study_key)
    note = weight_note(study_key)
    out = []
    for _key, group in table.groupby(list(keys), sort=False, dropna=False):
        by_sex = {s: g for s, g in group.groupby("sex")}
        if set(by_sex) != {"male", "female"}:
            continue
        male, female = by_sex["male"].iloc[0], by_sex["female"].iloc[0]
        ok = male["status"] == "solved" and female["status"] == "solved"
        value = (m * male["value"] + f * female["value"]) / (m + f) if ok else np.nan
        row = male.to_dict()
        row.update(sex=WEIGHTED, value=value, note=note,
                   status="solved" if ok else "not solved (a sex)")  # fmt: skip
        out.append(row)
    return pd.DataFrame(out, columns=table.columns)


def select(frame, *, kind: str, quantity: str | None = None, tasks=None):
    """Rows of a records frame of ``kind`` (and ``quantity``, of ``tasks``)."""
    rows = frame[frame["kind"] == kind]
    if quantity is not None:
        rows = rows[rows["quantity"] == quantity]
    if tasks is not None:
        rows = rows[rows["task"].isin(list(tasks))]
    return rows


def errors(frame, tasks, where: str = "level"):
    """The error rows of ``tasks`` as study rows (value NaN, status "error", note the message;
    ``where``: the table's level column)."""
    rows = select(frame, kind="error", tasks=tasks)
    return [{"sex": r.sex, "age_years": r.age_years, "task": r.task, where: "",
             "quantity": "error", "value": np.nan, "unit": "", "status": "error",
             "note": f"{r.name}: {r.note}"} for r in rows.itertuples()]  # fmt: skip


def study_frame(study: str, rows):
    """A study table (:func:`columns_for` ``study``) from a list of row dicts or a DataFrame."""
    import pandas as pd

    columns = columns_for(study)
    where = WHERE_COLUMN.get(study, "level")
    table = pd.DataFrame(rows) if not isinstance(rows, pd.DataFrame) else rows.copy()
    table["study"] = study
    text = [where, "note", *(c for c in EXTRA_COLUMNS.get(study, ()) if c == "curve")]
    for col in columns:
        if col not in table:
            table[col] = "" if col in text else np.nan
    table[text] = table[text].fillna("")
    return table[list(columns)].reset_index(drop=True)
