"""``pedspine stand``: relaxed standing of a shipped model.

The expected figures come from the shipped URDF's masses (read here with the standard XML
parser, not through pedspine) and from statics: the floor carries the whole weight, and the disc
below a part of the body carries at least that part's weight, since the muscles crossing the
disc pull the part down, not up.
"""

from __future__ import annotations

import math
import os
import re
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
from conftest import REPO

STANDARD_GRAVITY = 9.80665  # m/s^2 (the shipped sidecars' gravity is 9.8066)
URDF = REPO / "urdf" / "base" / "adult_male" / "adult_male.urdf"
LUMBAR_LEVELS = ("T12/L1", "L1/L2", "L2/L3", "L3/L4", "L4/L5", "L5/S1")
#: Superior vertebra (URDF link) of each lumbar level: the disc carries it and all above it.
SUPERIOR_LINK = {
    "T12/L1": "thoracic12",
    "L1/L2": "lumbar1",
    "L2/L3": "lumbar2",
    "L3/L4": "lumbar3",
    "L4/L5": "lumbar4",
    "L5/S1": "lumbar5",
}
ROW = re.compile(r"^([LTS]\d+/[LTS]\d+)\s+(\S+)\s+(\S+)\s+(\S+)\s+(\S+)\s+(\S+)$")


def urdf_masses_kg(urdf: Path) -> tuple[dict[str, float], dict[str, list[str]]]:
    """Every link's mass and every link's child links, read from the URDF text."""
    root = ET.parse(urdf).getroot()
    masses = {}
    for link in root.iter("link"):
        mass = link.find("inertial/mass")
        masses[link.get("name")] = float(mass.get("value")) if mass is not None else 0.0
    children: dict[str, list[str]] = {}
    for joint in root.iter("joint"):
        parent = joint.find("parent").get("link")
        children.setdefault(parent, []).append(joint.find("child").get("link"))
    return masses, children


def subtree_mass_kg(link: str, masses: dict[str, float], children: dict[str, list[str]]) -> float:
    stack, total = [link], 0.0
    while stack:
        here = stack.pop()
        total += masses[here]
        stack += children.get(here, [])
    return total


def run_pedspine(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    """``python -m pedspine ARGS`` with this checkout's pedspine first on the path."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(REPO), env.get("PYTHONPATH")]))
    return subprocess.run(
        [sys.executable, "-m", "pedspine", *args],
        capture_output=True,
        text=True,
        timeout=300,
        cwd=cwd,
        env=env,
    )


@pytest.fixture(scope="module")
def stand_run(tmp_path_factory) -> subprocess.CompletedProcess:
    return run_pedspine("stand", cwd=tmp_path_factory.mktemp("stand"))


def table(stdout: str) -> dict[str, tuple[float, ...]]:
    """The printed spinal-load rows: label -> (compression N, BW, AP shear N, lateral shear N,
    flexion-extension moment N·m)."""
    rows = {}
    for line in stdout.splitlines():
        m = ROW.match(line.strip())
        if m:
            rows[m.group(1)] = tuple(float(v) for v in m.groups()[1:])
    return rows


def test_stand_exits_0_and_says_what_it_shows(stand_run):
    assert stand_run.returncode == 0, stand_run.stderr
    assert stand_run.stderr == ""
    out = stand_run.stdout
    masses, _ = urdf_masses_kg(URDF)
    assert f"{sum(masses.values()):.2f} kg" in out  # the body mass, from the URDF
    for words in ("adult_male", "neutral", "heel and toe", "reserves", "check     passed"):
        assert words in out, words
    header = "level      compression N     BW  AP shear N  lat. shear N  FE moment N·m"
    assert header in out


def test_stand_prints_every_level_with_plausible_compression(stand_run):
    rows = table(stand_run.stdout)
    for label in LUMBAR_LEVELS:
        assert label in rows, f"{label} missing from\n{stand_run.stdout}"
    assert len(rows) == 17  # T1/T2 to L5/S1: the base model's articulated thoracolumbar spine
    masses, children = urdf_masses_kg(URDF)
    weight_N = sum(masses.values()) * STANDARD_GRAVITY
    for label, (compression, bw, *_) in rows.items():
        assert compression > 0, label
        assert bw == pytest.approx(compression / weight_N, abs=0.006), label
    for label in LUMBAR_LEVELS:
        compression, _, shear_ap, shear_ml, _ = rows[label]
        above_N = subtree_mass_kg(SUPERIOR_LINK[label], masses, children) * STANDARD_GRAVITY
        # the disc's force holds the weight above it plus the muscles' downward pull
        assert math.hypot(compression, shear_ap, shear_ml) > above_N, label
        # wide sanity bound (no literature figure): unloaded standing below 2 body weights
        assert compression < 2 * weight_N, label
    above_pelvis_N = subtree_mass_kg("lumbar5", masses, children) * STANDARD_GRAVITY
    assert 0.3 * weight_N < above_pelvis_N < 0.6 * weight_N  # the test's own arithmetic
    assert rows["L5/S1"][0] > 0.9 * above_pelvis_N


def test_relaxed_standing_floor_carries_the_weight():
    from pedspine import Model
    from pedspine.statics.standing import relaxed_standing

    standing = relaxed_standing(Model.shipped("adult_female"))
    assert standing.problems == ()
    female_urdf = REPO / "urdf" / "base" / "adult_female" / "adult_female.urdf"
    masses, _ = urdf_masses_kg(female_urdf)
    weight_N = sum(masses.values()) * STANDARD_GRAVITY
    assert standing.body_mass_kg == pytest.approx(sum(masses.values()), rel=1e-9)
    assert standing.floor_force_N == pytest.approx(weight_N, rel=1e-4)
    assert [s.body for s in standing.supports] == ["calcn_r", "calcn_r", "calcn_l", "calcn_l"]


@pytest.mark.parametrize(
    ("model", "words"),
    [
        ("adult_nope", "unknown shipped model 'adult_nope'; did you mean"),
        # an age typed without zero padding: the shipped model of that sex and age
        ("male_5", "unknown shipped model 'male_5'; did you mean 'male_06'?"),
        ("gait2354_simbody", "expected a model with intervertebral joints"),
        ("Christophy2012_lumbar_skeleton", "expected a full-body model with feet"),
    ],
)
def test_stand_refuses_a_model_it_cannot_stand(tmp_path, model, words):
    run = run_pedspine("stand", "--model", model, cwd=tmp_path)
    assert run.returncode == 2
    assert run.stdout == ""
    lines = run.stderr.splitlines()
    assert len(lines) == 1, run.stderr
    assert lines[0].startswith("pedspine: error: ") and words in lines[0], lines[0]
    assert model in lines[0]
    assert list(tmp_path.iterdir()) == []


@pytest.mark.slow
def test_stand_exits_1_and_lists_the_problems_when_the_check_fails(tmp_path):
    # the cyclist model's rib coordinates (T6_r6R_X...) have no muscles that hold them in
    # standing: their reserves do the work, which result.check() reports
    run = run_pedspine("stand", "--model", "cyclistFullBodyMuscle", cwd=tmp_path)
    assert run.returncode == 1
    assert "check     FAILED" in run.stdout
    assert "L5/S1" in run.stdout  # the table is still printed
    problems = run.stderr.splitlines()
    assert problems and all(p.startswith("pedspine: check failed: reserve on ") for p in problems)
