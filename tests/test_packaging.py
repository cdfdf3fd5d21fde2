"""The wheel ships urdf/ and tables/: build it, install it in a fresh venv, load a model from
outside the repository."""

from __future__ import annotations

import importlib.util
import os
import site
import subprocess
import sys
import sysconfig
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


def running_site_packages() -> list[str]:
    """The running interpreter's site-packages folders (a venv's own when run in one)."""
    paths = [*site.getsitepackages(), sysconfig.get_paths()["purelib"]]
    paths.append(sysconfig.get_paths()["platlib"])
    return list(dict.fromkeys(p for p in paths if Path(p).is_dir()))


def venv_seeing_these_packages(env: Path) -> Path:
    """A new venv without system site packages that also sees this interpreter's
    site-packages, so pin, proxsuite... come from here with no network; works whether this
    interpreter is a venv or a system one. Returns its python.

    A .pth file adds each folder with ``site.addsitedir`` (appended after the venv's own
    site-packages, so the wheel installed there wins), which also runs those folders' own .pth
    files: Pinocchio's wheel (cmeel) is found through one."""
    venv.EnvBuilder(system_site_packages=False, with_pip=True).create(env)
    py = env / "bin" / "python"
    purelib = subprocess.run(
        [str(py), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
        capture_output=True,
        text=True,
        check=True,
    ).stdout.strip()
    lines = [f"import site; site.addsitedir({p!r})\n" for p in running_site_packages()]
    (Path(purelib) / "zz_running_interpreter.pth").write_text("".join(lines))
    return py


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
    py = venv_seeing_these_packages(tmp_path / "venv")
    # no PYTHONPATH: the installed wheel, not a checkout, must provide pedspine
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    install = subprocess.run(
        [str(py), "-m", "pip", "install", "--no-deps", "--no-index", "--quiet", str(wheel)],
        capture_output=True,
        text=True,
        timeout=300,
        env=env,
    )
    assert install.returncode == 0, install.stderr[-2000:]
    run = subprocess.run(
        [str(py), "-c", CHECK], capture_output=True, text=True, timeout=300, cwd=tmp_path, env=env
    )
    assert run.returncode == 0, run.stderr[-2000:]
    assert run.stdout.startswith("OK 23 54"), run.stdout
