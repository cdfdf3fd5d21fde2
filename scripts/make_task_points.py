"""Rewrite the adult-male numbers of tables/task_points.csv from its recipes.

    python scripts/make_task_points.py

Each point's recipe (method, refs, fraction) is kept; x_m, y_m, z_m become the recipe's result
on the shipped adult male base model, in the point's body frame, rounded to 0.1 mm.
"""

from __future__ import annotations

import csv

from pedspine.data import tables_dir
from pedspine.model import Model
from pedspine.tasks.points import task_point, task_point_specs


def main() -> None:
    model = Model.shipped("adult_male")
    path = tables_dir() / "task_points.csv"
    with path.open(newline="", encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    task_point_specs.cache_clear()
    for row in rows:
        _, point = task_point(model, row["name"])
        row.update(
            {
                k: f"{round(v, 4) + 0.0:.4f}"
                for k, v in zip(("x_m", "y_m", "z_m"), point, strict=True)
            }
        )
    with path.open("w", newline="", encoding="utf-8") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(rows[0]), lineterminator="\n")
        writer.writeheader()
        writer.writerows(rows)
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
