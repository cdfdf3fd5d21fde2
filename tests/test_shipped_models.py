"""The models shipped in urdf/: they load, are valid, and are what the importer makes (up to
rounding; over the shipped files byte for byte)."""

from __future__ import annotations

import json

import numpy as np
import pytest
from conftest import SOURCE_MODELS, slow_except, source_model
from shipped_files import TOLERANCE, changed_bytes_in_place, text_problems

from pedspine import data
from pedspine.model import Model
from pedspine.osim import import_osim, read_osim
from pedspine.osim.urdf_writer import parse_order


def test_all_source_models_are_shipped():
    assert set(SOURCE_MODELS) <= set(data.shipped_models()), sorted(data.shipped_models())


@pytest.mark.parametrize("name", SOURCE_MODELS)
def test_shipped_model_loads_in_pinocchio_and_yourdfpy(name):
    import yourdfpy

    model = Model.shipped(name)
    urdf = yourdfpy.URDF.load(str(model.urdf_path), build_scene_graph=True, load_meshes=False)
    assert set(model.bodies) <= set(urdf.link_map), f"{name}: bodies missing in yourdfpy"
    # every independent coordinate has one configuration variable; defaults are inside ranges
    assert model.pin_model.nq == len(model.independent_coordinates), name
    q0 = model.configuration()
    for c in model.independent_coordinates:
        lo, hi = model.coordinates[c].range_si
        assert lo <= model.coordinate_values(q0)[c] <= hi, f"{name}: default of {c} out of range"


@pytest.mark.parametrize("name", SOURCE_MODELS)
def test_pinocchio_parse_order_is_predicted(name):
    """The importer picks each coordinate's Pinocchio joint from its predicted parse order."""
    import xml.etree.ElementTree as ET

    from pedspine.osim.urdf_writer import UrdfJoint

    model = Model.shipped(name)
    root = ET.parse(model.urdf_path).getroot()
    joints = [
        UrdfJoint(
            j.get("name"),
            j.get("type"),
            j.find("parent").get("link"),
            j.find("child").get("link"),
            np.eye(4),
        )
        for j in root.iter("joint")
    ]
    predicted = [
        n
        for n in parse_order("ground", joints)
        if root.find(f"joint[@name='{n}']").get("type") != "fixed"
    ]
    actual = [n for n in list(model.pin_model.names)[1:]]
    assert actual == predicted, f"{name}: Pinocchio visits joints in another order"


@pytest.mark.parametrize("name", SOURCE_MODELS)
def test_total_mass_equals_the_source(name):
    source = read_osim(source_model(name))
    expected = sum(b.mass_kg for b in source.bodies.values())
    assert Model.shipped(name).total_mass_kg() == pytest.approx(expected, rel=1e-12), name


def _import_texts(result) -> dict[str, str]:
    paths = (result.urdf_path, result.sidecar_path, result.report_path, result.report_text_path)
    return {p.name: p.read_text(encoding="utf-8") for p in paths}


@pytest.mark.parametrize(
    "name", slow_except(SOURCE_MODELS, ["gait2354_simbody", "Christophy2012_lumbar_skeleton"])
)
def test_shipped_files_are_what_the_importer_writes(name, tmp_path):
    """Importing the source twice gives the same bytes; into an empty folder, the shipped files
    up to rounding (outside numbers byte for byte, every number within pedspine.number_text's
    tolerance); over the shipped files, no byte changes."""
    osim = source_model(name)
    shipped_dir = data.model_files(name)[0].parent
    first = _import_texts(import_osim(osim, tmp_path / "a"))
    second = _import_texts(import_osim(osim, tmp_path / "b"))
    assert first == second, f"{name}: two imports differ"
    problems = [
        line
        for f, text in first.items()
        for line in text_problems(str(shipped_dir / f), (shipped_dir / f).read_text(), text)
    ]
    assert not problems, (
        f"{name}: a fresh import differs from the shipped files beyond rounding "
        f"({TOLERANCE}):\n  " + "\n  ".join(problems) + "\nif the change is meant, "
        "regenerate: python scripts/import_shared_models.py"
    )
    changed = changed_bytes_in_place(
        shipped_dir, tmp_path / "in_place", lambda d: import_osim(osim, d)
    )
    assert not changed, f"{name}: importing over the shipped files rewrote {changed}"


@pytest.mark.parametrize("relative_change", [1e-6, 1e-9])
def test_a_changed_parameter_is_not_taken_for_rounding(relative_change, tmp_path, monkeypatch):
    """The comparison above is not blind: a muscle's maximum force and a body's mass changed by
    1e-6 (or 1e-9) relative are reported in the sidecar and the URDF, by file, line and both
    numbers, beyond tolerance; importing over the shipped files rewrites exactly the files they
    are in."""
    import pedspine.osim as osim_package

    name = "gait2354_simbody"
    shipped_dir = data.model_files(name)[0].parent
    real_read = osim_package.read_osim

    def changed_read(path):
        model = real_read(path)
        model.muscles[0].max_isometric_force_N *= 1 + relative_change
        body = next(b for b in model.bodies.values() if b.mass_kg > 1.0)
        body.mass_kg *= 1 + relative_change
        return model

    monkeypatch.setattr(osim_package, "read_osim", changed_read)
    texts = _import_texts(import_osim(source_model(name), tmp_path / "new"))
    for f in (f"{name}.sidecar.json", f"{name}.urdf"):
        problems = text_problems(f, (shipped_dir / f).read_text(), texts[f])
        assert problems and "beyond tolerance" in problems[0], f"{f}: change not found"
        assert problems[0].startswith(f"{f}: line ") and " -> " in problems[0], problems[0]
    changed = changed_bytes_in_place(
        shipped_dir, tmp_path / "in_place", lambda d: import_osim(source_model(name), d)
    )
    # the JSON report records the total mass; its text (mass to 1 g) and the licence stay
    expected = [f"{name}.import_report.json", f"{name}.sidecar.json", f"{name}.urdf"]
    assert changed == expected, changed


@pytest.mark.parametrize("name", SOURCE_MODELS)
def test_sidecar_records_source_provenance(name):
    import hashlib

    _, sidecar = data.model_files(name)
    doc = json.loads(sidecar.read_text())
    assert doc["source"]["file"] == f"{name}.osim"
    path = source_model(name)
    assert doc["source"]["sha256"] == hashlib.sha256(path.read_bytes()).hexdigest(), name


def test_cyclist_counts_match_its_description():
    """../shared/models/README.md: 80 bodies, 171 coordinates (54 locked), 2 couplers,
    520 muscles (422 Thelen2003, 98 Millard2012)."""
    model = Model.shipped("cyclistFullBodyMuscle")
    side = model.sidecar
    assert len(side.bodies) == 80
    assert len(side.coordinates) == 171
    assert sum(c.locked for c in side.coordinates) == 54
    assert sum(c.coupling is not None for c in side.coordinates) == 2
    types = [m.type for m in side.muscles]
    assert (types.count("Thelen2003Muscle"), types.count("Millard2012EquilibriumMuscle")) == (
        422,
        98,
    )
    assert model.pin_model.nq == 171 - 54 - 2
