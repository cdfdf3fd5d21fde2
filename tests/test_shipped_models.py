"""The models shipped in urdf/: they load, are valid, and are exactly what the importer makes."""

from __future__ import annotations

import json

import numpy as np
import pytest
from conftest import SOURCE_MODELS, source_model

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


@pytest.mark.parametrize("name", SOURCE_MODELS)
def test_shipped_files_are_what_the_importer_writes(name, tmp_path):
    """Re-importing the source gives the shipped bytes (the import is deterministic and the
    shipped files are up to date)."""
    osim = source_model(name)
    shipped_urdf, shipped_sidecar = data.model_files(name)
    first = import_osim(osim, tmp_path / "a")
    second = import_osim(osim, tmp_path / "b")
    for a, b in (
        (first.urdf_path, second.urdf_path),
        (first.sidecar_path, second.sidecar_path),
        (first.report_path, second.report_path),
    ):
        assert a.read_bytes() == b.read_bytes(), f"{name}: two imports differ in {a.name}"
    assert first.urdf_path.read_bytes() == shipped_urdf.read_bytes(), (
        f"{name}: urdf/ is stale; run scripts/import_shared_models.py"
    )
    assert first.sidecar_path.read_bytes() == shipped_sidecar.read_bytes(), (
        f"{name}: sidecar in urdf/ is stale; run scripts/import_shared_models.py"
    )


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
