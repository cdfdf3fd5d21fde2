"""The report's figures are redrawn exactly when what they are drawn from changed."""

from __future__ import annotations

import pandas as pd

from pedspine.studies import figure_cache

STEMS = ["fig1", "fig2"]


def _tables(value: float = 1.0) -> dict:
    return {"mtms": pd.DataFrame({"level": ["L4/L5"], "value": [value]}), "ldc": pd.DataFrame()}


def _drawn(tmp_path, tables) -> str:
    for stem in STEMS:
        (tmp_path / f"{stem}.png").write_bytes(b"png")
    digest = figure_cache.inputs_digest(tables)
    figure_cache.record(tmp_path, digest, STEMS)
    return digest


def test_same_tables_are_up_to_date(tmp_path):
    digest = _drawn(tmp_path, _tables())
    assert figure_cache.up_to_date(tmp_path, figure_cache.inputs_digest(_tables()), STEMS)
    assert digest == figure_cache.inputs_digest(_tables())
    assert [p.name for p in tmp_path.iterdir() if p.name.endswith(".tmp")] == []


def test_a_changed_value_a_missing_png_or_a_new_figure_redraws(tmp_path):
    digest = _drawn(tmp_path, _tables())
    assert figure_cache.inputs_digest(_tables(1.0 + 1e-9)) != digest
    assert not figure_cache.up_to_date(tmp_path, figure_cache.inputs_digest(_tables(2.0)), STEMS)
    assert not figure_cache.up_to_date(tmp_path, digest, [*STEMS, "fig3"])
    (tmp_path / "fig2.png").unlink()
    assert not figure_cache.up_to_date(tmp_path, digest, STEMS)


def test_a_missing_or_corrupt_record_redraws(tmp_path):
    assert not figure_cache.up_to_date(tmp_path, "0" * 64, STEMS)
    digest = _drawn(tmp_path, _tables())
    (tmp_path / figure_cache.DIGEST_FILE).write_text("{not json", encoding="utf-8")
    assert not figure_cache.up_to_date(tmp_path, digest, STEMS)
    (tmp_path / figure_cache.DIGEST_FILE).write_text("[1, 2]", encoding="utf-8")
    assert not figure_cache.up_to_date(tmp_path, digest, STEMS)
