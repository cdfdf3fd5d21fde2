"""The source OpenSim models are the project's own copies (urdf/sources), identical to the files
handed to the project in ../shared/models, with their provenance and licences beside them."""

from __future__ import annotations

import hashlib

import pytest
from conftest import SHARED_MODELS, SOURCE_MODELS, SOURCES

from pedspine import data
from pedspine.exceptions import UnknownNameError

LICENCES = ("cyclistFullBodyMuscle.LICENSE", "Christophy2012_lumbar_skeleton.LICENSE")
FILES = (*(f"{n}.osim" for n in SOURCE_MODELS), *LICENCES)


def sha256(path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


@pytest.mark.skipif(
    not SHARED_MODELS.is_dir(),
    reason=f"no ../shared/models at {SHARED_MODELS} to compare the project's copies with",
)
@pytest.mark.parametrize("name", FILES)
def test_project_copy_equals_the_shared_file(name):
    assert sha256(SOURCES / name) == sha256(SHARED_MODELS / name), (
        f"urdf/sources/{name} differs from {SHARED_MODELS / name}"
    )


@pytest.mark.parametrize("name", FILES)
def test_readme_states_each_files_sha256(name):
    readme = (SOURCES / "README.md").read_text(encoding="utf-8")
    assert f"`{name}`" in readme, name
    assert sha256(SOURCES / name) in readme, f"README's sha256 of {name} is stale"


def test_data_finds_the_sources_and_names_the_known_ones():
    assert data.sources_dir() == data.urdf_dir() / "sources"
    for name in SOURCE_MODELS:
        assert data.source_model(name) == SOURCES / f"{name}.osim"
    with pytest.raises(UnknownNameError, match="gait2354_simbody"):
        data.source_model("gait2354")


def test_sources_are_not_listed_as_shipped_models():
    """Sources have no sidecar: they are not loadable models and are not listed as such."""
    shipped = data.shipped_models()
    for _, (urdf, _sidecar) in shipped.items():
        assert "sources" not in urdf.relative_to(data.urdf_dir()).parts, urdf
