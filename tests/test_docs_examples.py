"""The Python examples of README.md and docs/ run as written."""

from __future__ import annotations

import re

import pytest
from conftest import REPO

DOCS = ["README.md", "docs/statics.md", "docs/base_models.md", "docs/tasks.md"]


@pytest.mark.parametrize("doc", DOCS)
def test_python_examples_run(doc):
    text = (REPO / doc).read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, flags=re.S)
    assert blocks, f"{doc} has no python example"
    namespace: dict = {}
    exec(compile("\n".join(blocks), doc, "exec"), namespace)
