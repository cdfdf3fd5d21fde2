"""docs/api.md is generated from the docstrings of ``pedspine.__all__`` and kept in sync."""

from __future__ import annotations

import dataclasses
import difflib
import importlib.util
import inspect
import re

import pytest
from conftest import REPO

import pedspine

API_MD = REPO / "docs" / "api.md"
PUBLIC = sorted(n for n in pedspine.__all__ if not n.startswith("__"))


def load_script():
    path = REPO / "scripts" / "make_api_docs.py"
    spec = importlib.util.spec_from_file_location("make_api_docs", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def script():
    return load_script()


@pytest.fixture(scope="module")
def rendered(script) -> str:
    return script.render()


def test_api_md_is_up_to_date(rendered):
    written = API_MD.read_text(encoding="utf-8") if API_MD.is_file() else ""
    if written != rendered:
        diff = "".join(
            list(
                difflib.unified_diff(
                    written.splitlines(True), rendered.splitlines(True), "docs/api.md", "render()"
                )
            )[:40]
        )
        pytest.fail(
            "docs/api.md differs from the docstrings: run `python scripts/make_api_docs.py` "
            f"and commit docs/api.md\n{diff}"
        )


def test_api_md_documents_every_public_name_and_no_machine_detail(rendered):
    headings = set(re.findall(r"^### `([^`]+)`", rendered, flags=re.M))
    assert headings == set(PUBLIC)
    assert "pedspine.__version__" in rendered
    assert re.search(r"0x[0-9a-fA-F]{6,}", rendered) is None  # no memory addresses
    for path in (str(REPO), "/home/", "/tmp/", "/usr/", "site-packages"):
        assert path not in rendered, path
    prose = re.sub(r"^```\n.*?^```$", "", rendered, flags=re.M | re.S)
    assert "```" not in prose  # every code fence closed
    assert re.search(r":[a-z]+:`", prose) is None and "``" not in prose  # no reST left


def test_render_is_stable(script, rendered):
    assert script.render() == rendered


def test_main_writes_the_rendered_text(script, rendered, tmp_path, capsys):
    out = tmp_path / "api.md"
    assert script.main(["--out", str(out)]) == 0
    assert out.read_text(encoding="utf-8") == rendered
    assert str(out) in capsys.readouterr().out


def test_docstring_sections_come_out_as_written(script):
    def example(model, q_rad, *, clamp: bool = False) -> float:
        """Do a thing with :class:`~pedspine.model.Model` and ``q``.

        More text that the reference leaves out.

        Args:
            model: the model.
            q_rad: configuration in radians,
                continued on a second line.

        Returns:
            The answer (N).

        Raises:
            InvalidValueError: ``q_rad`` is not finite.
        """

    text = script.entry("example", "example(model, q_rad, *, clamp: bool = False)", "", "###")
    assert "example(model, q_rad, *, clamp: bool = False)" in text
    sig = inspect.signature(example)
    assert script.format_signature("example", sig) == (
        "example(model, q_rad, *, clamp: bool = False) -> float"
    )
    assert script.entry("example", None, example.__doc__, "###") == (
        "### `example`\n\n"
        "Do a thing with `Model` and `q`.\n\n"
        "**Args**\n\n"
        "- `model`: the model.\n"
        "- `q_rad`: configuration in radians, continued on a second line.\n\n"
        "**Returns**\n\n"
        "The answer (N).\n\n"
        "**Raises**\n\n"
        "- `InvalidValueError`: `q_rad` is not finite."
    )


def own_docstring(obj) -> str:
    """The docstring an object itself has: not inherited, not a dataclass's generated one."""
    doc = obj.__dict__.get("__doc__") if inspect.isclass(obj) else obj.__doc__
    doc = (doc or "").strip()
    name = getattr(obj, "__name__", "")
    if dataclasses.is_dataclass(obj) and doc.startswith(f"{name}("):
        return ""  # dataclass's generated "Name(field: type, ...)"
    return doc


@pytest.mark.parametrize("name", PUBLIC)
def test_every_public_name_has_a_docstring(name):
    assert own_docstring(getattr(pedspine, name)), f"pedspine.{name} has no docstring"


def test_docstring_check_catches_the_undocumented():
    @dataclasses.dataclass
    class Bare:
        x: float

    def bare():
        pass

    class Child(pedspine.PedspineError):
        pass

    assert own_docstring(Bare) == own_docstring(bare) == own_docstring(Child) == ""


def test_readme_links_the_api_reference():
    assert "(docs/api.md)" in (REPO / "README.md").read_text(encoding="utf-8")
