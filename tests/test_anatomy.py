"""tables/segments.csv, segment_landmarks.csv and muscle_taxonomy.csv against the shipped base
models (read here straight from their sidecar JSON), and the pedspine.anatomy loader."""

from __future__ import annotations

import csv
import importlib.util
import json
import re
from collections import Counter

import pytest
from conftest import REPO

from pedspine import anatomy
from pedspine.exceptions import UnknownNameError

MODELS = ("adult_male", "adult_female")
PAPER_SEGMENTS = {  # reference paper Table A2 columns
    "head_neck",
    "upper_trunk",
    "lower_trunk_pelvis",
    "thigh",
    "shank",
    "foot",
    "upper_arm",
    "forearm",
    "hand",
}
GROUPS = {"ES", "MF", "PM", "QL", "RA", "IO", "EO", "LD", "Trap", "other_trunk", "neck"}
GROUPS |= {"upper_limb", "lower_limb"}


def sidecar(name: str) -> dict:
    return json.loads((REPO / "urdf" / "base" / name / f"{name}.sidecar.json").read_text())


def table(name: str) -> list[dict[str, str]]:
    with (REPO / "tables" / f"{name}.csv").open(newline="", encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    for r in rows:
        assert None not in r, f"{name}.csv: a row has more cells than the header: {r}"
    return rows


TAXONOMY = table("muscle_taxonomy")
SEGMENT_ROWS = table("segments")


@pytest.mark.parametrize("model", MODELS)
def test_every_fascicle_once_in_the_taxonomy(model):
    muscles = [m["name"] for m in sidecar(model)["muscles"]]
    rows = [r["muscle"] for r in TAXONOMY]
    assert len(muscles) == 486  # 24 of them wrap (docs/base_models.md)
    assert sorted(rows) == sorted(muscles)  # each once, nothing else
    side = {m["name"]: m["side"] for m in sidecar(model)["muscles"]}
    assert {r["muscle"]: r["side"] for r in TAXONOMY} == side


def test_male_and_female_have_the_same_muscles():
    assert [m["name"] for m in sidecar(MODELS[0])["muscles"]] == [
        m["name"] for m in sidecar(MODELS[1])["muscles"]
    ]


@pytest.mark.parametrize("model", MODELS)
def test_every_body_in_exactly_one_segment(model):
    bodies = [r["body"] for r in SEGMENT_ROWS]
    assert sorted(bodies) == sorted(sidecar(model)["bodies"])
    assert {r["segment"] for r in SEGMENT_ROWS} == PAPER_SEGMENTS
    for segment in PAPER_SEGMENTS:
        assert anatomy.landmarks(segment).segment == segment


def test_trunk_split_follows_the_stated_rule():
    """Upper trunk: T1-T11 with their ribs, sternum, clavicles, scapulae; lower trunk + pelvis:
    T12, lumbar, sacrum, pelvis, rib 12 and the abdomen bodies (tables/SOURCES.md)."""
    upper = set(anatomy.bodies_of("upper_trunk"))
    lower = set(anatomy.bodies_of("lower_trunk_pelvis"))
    assert {f"thoracic{k}" for k in range(1, 12)} <= upper
    assert {f"rib{k}_{s}" for k in range(1, 12) for s in "RL"} <= upper
    assert {"sternum", "clavicle_R", "clavicle_L", "scapula_R", "scapula_L"} <= upper
    assert {"thoracic12", "rib12_R", "rib12_L", "pelvis", "sacrum", "Abdomen"} <= lower
    assert {f"lumbar{k}" for k in range(1, 6)} <= lower
    assert {f"Abd_{s}_L{k}" for s in "RL" for k in range(1, 6)} <= lower
    assert len(upper) + len(lower) == 78 - 1 - 2 * (1 + 2 + 1 + 1 + 1 + 3)
    assert set(anatomy.bodies_of("trunk")) == upper | lower


def test_segment_landmarks_are_those_the_build_report_measures():
    """The shipped build report's segment endpoints (written before the table existed) are the
    table's landmarks, right side."""
    report = json.loads(
        (REPO / "urdf/base/adult_male/adult_male.build_report.json").read_text(encoding="utf-8")
    )
    names = {"head": "head_neck"}
    for key, seg in report["segments"].items():
        ends = anatomy.landmarks(names.get(key, key)).endpoints("r")
        assert (None if ends is None else list(ends)) == seg["endpoints"], key
    assert anatomy.landmarks("foot").endpoints("l") == ("marker:lcal", "marker:ltoe")


SPINE_LEVEL = [
    (r"sacrum", "S1"),
    *((rf"lumbar{k}", f"L{k}") for k in range(5, 0, -1)),
    *((rf"thoracic{k}", f"T{k}") for k in range(12, 0, -1)),
    (r"head_neck", "C"),
]


@pytest.mark.parametrize("model", MODELS)
def test_levels_agree_with_the_path_bodies(model):
    order = [label for _, label in SPINE_LEVEL]
    body_level = {body: label for body, label in SPINE_LEVEL}
    rows = {r["muscle"]: r for r in TAXONOMY}
    for m in sidecar(model)["muscles"]:
        levels = sorted(
            {body_level[p["link"]] for p in m["path"] if p["link"] in body_level}, key=order.index
        )
        r = rows[m["name"]]
        expected = (levels[0], levels[-1]) if levels else ("", "")
        assert (r["level_inferior"], r["level_superior"]) == expected, m["name"]


def test_csa_levels_follow_from_the_attachments():
    """A fascicle attached below vertebra Lk (a lower vertebra, sacrum, pelvis or femur) and to a
    vertebra above it crosses Lk's transverse plane; one attached only above (or only below) Lk
    does not (one attached at Lk itself may or may not: the plane is at mid-height).
    Only ES, MF, PM, QL have CSA levels, QL not at L5 (Table A5). ES, MF and PM count where
    their fibres cross (tables/SOURCES.md): a part of the path, so never where it does not."""
    order = ["femur", "pelvis", "S1", "L5", "L4", "L3", "L2", "L1"] + [
        f"T{k}" for k in range(12, 0, -1)
    ]
    body_level = {body: label for body, label in SPINE_LEVEL}
    paths = {m["name"]: m["path"] for m in sidecar("adult_male")["muscles"]}
    for r in TAXONOMY:
        csa = r["csa_levels"].split()
        if r["group"] not in ("ES", "MF", "PM", "QL"):
            assert csa == [], r["muscle"]
            continue
        spinal = set()
        for p in paths[r["muscle"]]:
            link = re.sub(r"_[rl]$", "", p["link"])
            rib = re.fullmatch(r"rib(\d+)_[RL]", p["link"])
            if rib:  # a rib is at the level of the thoracic vertebra it articulates with
                spinal.add(f"T{rib.group(1)}")
            elif link in ("femur", "pelvis") or p["link"] in body_level:
                spinal.add(link if link in ("femur", "pelvis") else body_level[p["link"]])
        idx = [order.index(s) for s in spinal if s in order]
        fibres = r["group"] in ("ES", "MF", "PM")  # by the fibres: part of the path's crossings
        for k in (3, 4, 5):
            if r["group"] == "QL" and k == 5:
                assert "L5" not in csa
                continue
            i = order.index(f"L{k}")
            if min(idx) < i < max(idx) and not fibres:
                assert f"L{k}" in csa, (r["muscle"], k)
            if min(idx) > i or max(idx) < i:
                assert f"L{k}" not in csa, (r["muscle"], k)
        assert r["strength_rule"] == ("csa_A5" if csa else f"factor:{r['group']}")


def test_left_right_counts_equal_and_group_sizes():
    counts = Counter((r["group"], r["side"]) for r in TAXONOMY)
    assert {g for g, _ in counts} == GROUPS
    assert {s for _, s in counts} == {"r", "l"}
    sizes = {g: counts[(g, "r")] for g in GROUPS}
    for g in GROUPS:
        assert counts[(g, "r")] == counts[(g, "l")], g
    # per side, counted from the fascicle names of the sidecar by hand (docs/base_models.md)
    assert sizes == {
        "ES": 38,  # IL 12 + LTpT 21 + LTpL 5
        "MF": 48,  # MF_ 25 lumbar + multifidus_ 23 thoracic
        "PM": 11,
        "QL": 18,
        "RA": 1,
        "IO": 6,
        "EO": 8,
        "LD": 14,
        "Trap": 14,
        "other_trunk": 15,  # transversus TR1-TR5 + serratus anterior 10
        "neck": 26,
        "upper_limb": 21,  # 13 + the 8 wrapping arm muscles (TRI x3, ANC, SUP, BIC x2, BRD)
        "lower_limb": 23,
    }


def test_rectus_abdominis_and_femoris_differ_tibialis_both_lower_limb():
    assert anatomy.muscle_group("rect_abd_r") == "RA"
    assert anatomy.muscle_group("rect_fem_r") == "lower_limb"
    assert anatomy.muscle_group("tib_ant_l") == "lower_limb"
    assert anatomy.muscle_group("tib_post_l") == "lower_limb"
    assert anatomy.muscle_group("E0_R8_r") == "EO"
    assert anatomy.muscle_taxon("IL_L3_r").subgroup == "iliocostalis"
    assert anatomy.muscle_taxon("LTpL_L3_l").subgroup == "longissimus"


def test_strength_rules_are_table_a5_columns():
    allowed = {"csa_A5"} | {
        f"factor:{c}" for c in ("ES", "MF", "PM", "QL", "RA_IO_EO", "LD_Trap", "Overall")
    }
    rules = {r["strength_rule"] for r in TAXONOMY}
    assert rules <= allowed
    by_group = {r["group"]: r["strength_rule"] for r in TAXONOMY if r["group"] in ("RA", "LD")}
    assert by_group == {"RA": "factor:RA_IO_EO", "LD": "factor:LD_Trap"}
    for g in ("neck", "upper_limb", "lower_limb"):
        assert {r["strength_rule"] for r in TAXONOMY if r["group"] == g} == {"factor:Overall"}


def test_loader_groups_and_errors():
    assert set(anatomy.muscles_of_group("RA")) == {"rect_abd_r", "rect_abd_l"}
    assert anatomy.muscles_of_group("PM", side="l")[0] == "Ps_L1_VB_l"
    assert set(anatomy.muscle_groups()) == GROUPS
    assert anatomy.segment_of("rib12_L") == "lower_trunk_pelvis"
    assert anatomy.bodies_of("foot", "r") == ("talus_r", "calcn_r", "toes_r")
    with pytest.raises(UnknownNameError, match="did you mean 'rect_abd_r'"):
        anatomy.muscle_group("rect_abd_R")
    with pytest.raises(UnknownNameError, match="did you mean 'MF'"):
        anatomy.muscles_of_group("MFF")
    with pytest.raises(UnknownNameError, match="did you mean 'thoracic1'"):
        anatomy.segment_of("thoracic01")
    with pytest.raises(UnknownNameError, match="unknown segment 'torso'"):
        anatomy.landmarks("torso")


def test_script_regenerates_the_committed_csv():
    spec = importlib.util.spec_from_file_location(
        "make_muscle_taxonomy", REPO / "scripts" / "make_muscle_taxonomy.py"
    )
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    text = module.csv_text(module.taxonomy_rows())
    assert text.encode("utf-8") == (REPO / "tables" / "muscle_taxonomy.csv").read_bytes()
