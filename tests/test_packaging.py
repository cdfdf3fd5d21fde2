"""The wheel ships urdf/ and tables/: build it, install it in a fresh venv, load a model from
outside the repository."""

from __future__ import annotations

import importlib.util
import subprocess
import sys
import venv
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]

CHECK = """
import pathlib, sys
import pedspine
from pedspine import data
from pedspine.model import Model
root = pathlib.Path(sys.prefix).resolve()
assert pathlib.Path(pedspine.__file__).resolve().is_relative_to(root), pedspine.__file__
assert data.urdf_dir().resolve().is_relative_to(root), data.urdf_dir()
assert data.tables_dir().is_dir(), data.tables_dir()
assert data.source_model("gait2354_simbody").resolve().is_relative_to(root)
assert (data.sources_dir() / "README.md").is_file(), data.sources_dir()
m = Model.shipped("gait2354_simbody")
print("OK", m.pin_model.nq, len(m.sidecar.muscles), sorted(data.shipped_models()))
"""


NO_HATCHLING = "hatchling (the build backend, in the [test] extra) is not installed"


@pytest.mark.slow
@pytest.mark.skipif(importlib.util.find_spec("hatchling") is None, reason=NO_HATCHLING)
def test_wheel_installs_and_loads_a_shipped_model(tmp_path):
    dist = tmp_path / "dist"
    build = subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "wheel",
            "--no-deps",
            "--no-build-isolation",
            "-w",
            str(dist),
            str(REPO),
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert build.returncode == 0, build.stderr[-2000:]
    wheel = next(dist.glob("pedspine-*.whl"))
    env = tmp_path / "venv"
    # dependencies (pin, proxsuite, ...) come from this interpreter's site-packages
    venv.EnvBuilder(system_site_packages=True, with_pip=True).create(env)
    py = env / "bin" / "python"
    install = subprocess.run(
        [str(py), "-m", "pip", "install", "--no-deps", "--quiet", str(wheel)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert install.returncode == 0, install.stderr[-2000:]
    run = subprocess.run(
        [str(py), "-c", CHECK], capture_output=True, text=True, timeout=300, cwd=tmp_path
    )
    assert run.returncode == 0, run.stderr[-2000:]
    assert run.stdout.startswith("OK 23 54"), run.stdout
