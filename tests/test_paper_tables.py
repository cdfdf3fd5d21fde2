"""tables/paper_*.csv: the reference paper's Tables 1, 2 and A1-A8.

Every cell of every paper CSV is compared, as the printed string, with the paper's Markdown
tables parsed here by a small parser of our own (both ways: nothing missing, nothing extra);
then invariants of the printed values that need no paper file, and the loader
``pedspine.paper_tables``.
"""

from __future__ import annotations

import csv
import re
from collections import defaultdict
from decimal import ROUND_HALF_UP, Decimal

import numpy as np
import pytest
from conftest import REPO

from pedspine import paper_tables as pt
from pedspine.exceptions import InvalidValueError, UnknownNameError

PAPER = REPO.parent / "shared" / "reference" / "000_7345ba304787c34a.txt"
needs_paper = pytest.mark.skipif(
    not PAPER.is_file(),
    reason=f"the reference paper is not at {PAPER} (it lives outside the project)",
)
TABLES = REPO / "tables"
AGES = [str(a) for a in range(6, 19)]
SEX_SECTIONS = {"Male": "male", "Female": "female"}
POSTURE_CSVS = {
    "Table A6": "paper_a6_posture_lower_lumbar",
    "Table A7": "paper_a7_posture_thoracic_t6_t12",
    "Table A8": "paper_a8_posture_thoracic_t1_t6_arms",
}


# ---------------------------------------------------------------- reading both sides as text


def csv_rows(name: str) -> list[dict[str, str]]:
    """A paper CSV as raw strings (not pedspine.data's floats: the printed digits matter)."""
    with (TABLES / f"{name}.csv").open(newline="", encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


def markdown_rows(caption: str) -> list[list[str]]:
    """Rows of the Markdown table that follows ``**<caption>:**``, separator row dropped."""
    lines = PAPER.read_text(encoding="utf-8").splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith(f"**{caption}:**"))
    rows: list[list[str]] = []
    for line in lines[start + 1 :]:
        line = line.strip()
        if not line.startswith("|"):
            if rows:
                break
            continue
        inner = line[1:-1] if line.endswith("|") else line[1:]  # one outer pipe each side
        cells = [c.strip() for c in inner.split("|")]
        if not all(re.fullmatch(r":?-+:?", c) for c in cells):
            rows.append(cells)
    return rows


def column_labels(header: list[list[str]], width: int) -> list[str]:
    """One label per column: a spanning top-row label carried right over its empty cells,
    joined with the second row's label, e.g. "ES L3", "Height [m] Girls"."""
    top, labels, group = [*header[0], *[""] * (width - len(header[0]))], [], ""
    for i in range(width):
        group = top[i] or group
        sub = header[1][i] if len(header) > 1 and i < len(header[1]) else ""
        labels.append(" ".join(x for x in (group, sub) if x))
    return labels


def paper_cells(caption: str, header_rows: int) -> dict[tuple[str, str, str], str]:
    """{(section, row label, column label): printed cell}; a section is a bold row such as
    ``**Male**`` or ``**Polga**`` with no other cell filled (None before the first)."""
    rows = markdown_rows(caption)
    width = len(rows[header_rows])
    labels = column_labels(rows[:header_rows], width)
    cells, section = {}, None
    for row in rows[header_rows:]:
        bold = re.fullmatch(r"\*\*(.+)\*\*", row[0])
        if bold and not any(row[1:]):
            section = bold[1]
            continue
        assert len(row) == width, f"{caption}: row {row[0]!r} has {len(row)} cells, not {width}"
        for label, value in zip(labels[1:], row[1:]):
            key = (section, row[0], label)
            assert key not in cells, f"{caption}: duplicate cell {key}"
            cells[key] = value
    return cells


def assert_same_cells(paper: dict, ours: dict, what: str) -> None:
    missing = sorted(set(paper) - set(ours), key=str)
    extra = sorted(set(ours) - set(paper), key=str)
    differ = sorted((k for k in set(paper) & set(ours) if paper[k] != ours[k]), key=str)
    assert not missing, f"{what}: {len(missing)} paper cells missing, e.g. {missing[:5]}"
    assert not extra, f"{what}: {len(extra)} cells not in the paper, e.g. {extra[:5]}"
    assert not differ, f"{what}: {[(k, paper[k], ours[k]) for k in differ[:5]]}"


def wide_cells(name: str, columns: dict[str, str], sexed: bool) -> dict:
    """A wide CSV (one row per sex and age) as paper-keyed cells; its columns must be exactly
    the key columns and ``columns``' values."""
    rows = csv_rows(name)
    keys = ["sex", "age_years"] if sexed else ["age_years"]
    assert list(rows[0]) == [*keys, *columns.values()], name
    cells = {}
    for row in rows:
        section = {v: k for k, v in SEX_SECTIONS.items()}[row["sex"]] if sexed else None
        for label, column in columns.items():
            cells[(section, row["age_years"], label)] = row[column]
    return cells


# ------------------------------------------------------------- the paper's labels -> columns

T1_COLUMNS = {
    "Height [m] Boys": "height_m_male",
    "Height [m] Girls": "height_m_female",
    "Upper body height / Height Boys": "upper_body_height_fraction_of_height_male",
    "Upper body height / Height Girls": "upper_body_height_fraction_of_height_female",
    "Mass [kg] Boys": "mass_kg_male",
    "Mass [kg] Girls": "mass_kg_female",
    "Head+Neck mass / Mass": "head_neck_mass_fraction_of_mass",
    "Upper trunk mass[1] / Mass": "upper_trunk_mass_fraction_of_mass",
    "Lower trunk mass[2] / Mass": "lower_trunk_mass_fraction_of_mass",
    "Pelvic incidence [°]": "pelvic_incidence_deg",
    "Lumbar lordosis [°]": "lumbar_lordosis_deg",
    "Thoracic kyphosis [°]": "thoracic_kyphosis_deg",
}
_SLP = "Segmental length proportions "
A1_COLUMNS = {
    "Height": "height_cm",
    _SLP + "Trunk+Head+Neck": "trunk_head_neck_fraction_of_height",
    _SLP + "Thigh": "thigh_fraction_of_height",
    _SLP + "Shank": "shank_fraction_of_height",
    _SLP + "UpperArm": "upper_arm_fraction_of_height",
    _SLP + "Forearm": "forearm_fraction_of_height",
    _SLP + "Hand": "hand_fraction_of_height",
}
_A2_SEGMENTS = {
    "HeadNeck": "head_neck",
    "UpTrunk": "upper_trunk",
    "LowTrunkPelvis": "lower_trunk_pelvis",
    "UpLeg": "upper_leg",
    "LowLeg": "lower_leg",
    "Foot": "foot",
    "UpperArm": "upper_arm",
    "Forearm": "forearm",
    "Hand": "hand",
}
A2_COLUMNS = {"Total": "mass_kg"} | {
    f"Segmental mass proportions {k}": f"{v}_fraction_of_mass" for k, v in _A2_SEGMENTS.items()
}
A3_COLUMNS = {
    f"Center of mass position {k}": f"{_A2_SEGMENTS[k]}_com_fraction_of_length"
    for k in ("UpLeg", "LowLeg", "UpperArm", "Forearm", "Hand")
} | {
    f"Radius of gyration (transverse axis) {k}": (
        f"{_A2_SEGMENTS[k]}_rg_transverse_fraction_of_length"
    )
    for k in ("HeadNeck", "LowTrunkPelvis", "UpLeg", "UpperArm", "Forearm", "Hand")
}
A5_COLUMNS = {
    f"{m} {lv}": f"{m}_{lv}_cm2"
    for m in ("ES", "MF", "PM", "QL")
    for lv in (("L3", "L4") if m == "QL" else ("L3", "L4", "L5"))
} | {
    f"Scaling factors {g}": f"{g.replace(',', '_')}_factor"
    for g in ("Overall", "ES", "MF", "PM", "QL", "RA,IO,EO", "LD,Trap")
}


# ----------------------------------------------------------- every cell against the paper


@needs_paper
@pytest.mark.parametrize(
    "caption, name, columns, sexed",
    [
        ("Table 1", "paper_table1_overview", T1_COLUMNS, False),
        ("Table A1", "paper_a1_lengths", A1_COLUMNS, True),
        ("Table A2", "paper_a2_masses", A2_COLUMNS, True),
        ("Table A5", "paper_a5_muscles", A5_COLUMNS, True),
    ],
)
def test_wide_tables_are_the_papers_cells(caption, name, columns, sexed):
    paper = paper_cells(caption, header_rows=2)
    assert {row for _, row, _ in paper} == set(AGES), caption
    assert_same_cells(paper, wide_cells(name, columns, sexed), name)


@needs_paper
def test_table_a3_is_the_papers_boys_and_girls_are_all_na():
    paper = paper_cells("Table A3", header_rows=2)
    girls = {k: v for k, v in paper.items() if k[0] == "Female"}
    assert len(girls) == 13 * 11 and set(girls.values()) == {"N/A"}
    boys = {k: v for k, v in paper.items() if k[0] == "Male"}
    assert_same_cells(boys, wide_cells("paper_a3_com_gyration_male", A3_COLUMNS, True), "A3")
    assert {r["sex"] for r in csv_rows("paper_a3_com_gyration_male")} == {"male"}


@needs_paper
def test_table_a4_is_the_papers():
    paper = paper_cells("Table A4", header_rows=2)
    group = {"segmental": "Segmental angles", "pelvis": "Pelvis"}
    ours = {
        (None, r["age_years"], f"{group[r['kind']]} {r['quantity']}"): r["angle_deg"]
        for r in csv_rows("paper_a4_alignment")
    }
    assert len(ours) == len(csv_rows("paper_a4_alignment")), "duplicate rows"
    assert_same_cells(paper, ours, "paper_a4_alignment")


@needs_paper
@pytest.mark.parametrize("caption", sorted(POSTURE_CSVS))
def test_posture_tables_are_the_papers(caption):
    rows = csv_rows(POSTURE_CSVS[caption])
    ours = {(r["study"], r["task"], r["coordinate"]): r["angle_deg"] for r in rows}
    assert len(ours) == len(rows), "duplicate rows"
    assert_same_cells(paper_cells(caption, header_rows=1), ours, caption)


def paper_table2() -> list[tuple[str, str, int, str]]:
    """(region, in vivo study, number within the region, task text) of Table 2."""
    out, region, study, number = [], None, None, 0
    for first, task in markdown_rows("Table 2")[1:]:  # the header row is empty
        if first:
            m = re.fullmatch(r"\*\*(.+)\*\* \(from: (.+)\)", first)
            assert m, first
            region, study, number = m[1], m[2], 0
        number += 1
        out.append((region, study, number, task))
    return out


@needs_paper
def test_table2_tasks_and_loads_are_the_papers():
    rows = csv_rows("paper_table2_idp_tasks")
    ours = [(r["region"], r["in_vivo_study"], int(r["task_number"]), r["task"]) for r in rows]
    assert ours == paper_table2()
    for r in rows:
        forces = re.findall(r"(\d+(?:\.\d+)?) N\b", r["task"])
        masses = re.findall(r"(\d+(?:\.\d+)?) ?kg\b", r["task"])
        assert set(forces) == ({r["force_per_point_N"]} - {""}), r["task"]
        assert set(masses) == ({r["printed_mass_kg"]} - {""}), r["task"]
        two = re.search(r"two times|2 x |in each hand", r["task"])
        assert r["points"] == ("2" if two else "1" if forces else "0"), r["task"]


def test_every_paper_csv_is_checked_and_documented():
    checked = {
        "paper_table1_overview",
        "paper_a1_lengths",
        "paper_a2_masses",
        "paper_a3_com_gyration_male",
        "paper_a4_alignment",
        "paper_a5_muscles",
        "paper_table2_idp_tasks",
        *POSTURE_CSVS.values(),
    }
    assert {p.stem for p in TABLES.glob("paper_*.csv")} == checked
    sources = (TABLES / "SOURCES.md").read_text(encoding="utf-8")
    for name in checked:
        assert f"`{name}.csv`" in sources, name
