"""The registry of sweep knobs (``tables/sweep_knobs.csv``): every parameter a sweep may vary.

A knob is one of three kinds:

* ``model_strength``: applied to a built model as per-fascicle max-force multipliers (no
  rebuild): ``mms_N_per_cm2``, ``csa_scale.<GROUP>``;
* ``model_geometry``: part of what builds the model (a rebuild per value):
  ``alignment_offset_deg.<LEVEL>``, ``scoliosis.*`` (one curve: :mod:`.spine_knobs`);
* ``task``: passed to the task runner: ``load_scale``.

Each row has its unit, default (the model or task as built), and the range a sweep accepts
(plausibility bounds of pedspine's own, not literature values; see ``tables/SOURCES.md``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

from ..data import load_table

KINDS = ("model_strength", "model_geometry", "task")


@dataclass(frozen=True)
class Knob:
    """One row of ``tables/sweep_knobs.csv``."""

    name: str
    kind: str
    unit: str
    default: float
    low: float
    high: float
    description: str

    def accepts(self, value: float) -> bool:
        """Whether ``value`` is finite and inside ``[low, high]``."""
        return math.isfinite(value) and self.low <= value <= self.high


@lru_cache(maxsize=1)
def knobs() -> dict[str, Knob]:
    """Every registered knob by name, in the table's order."""
    out = {}
    for row in load_table("sweep_knobs"):
        knob = Knob(
            name=str(row["knob"]),
            kind=str(row["kind"]),
            unit=str(row["unit"]),
            default=float(row["default"]),
            low=float(row["low"]),
            high=float(row["high"]),
            description=str(row["description"]),
        )
        out[knob.name] = knob
    return out


def knob(name: str) -> Knob:
    """The registered knob ``name`` (KeyError if unknown: :mod:`.spec` names the spec key)."""
    return knobs()[name]


def knobs_of_kind(kind: str) -> tuple[str, ...]:
    """Names of the registered knobs of one kind."""
    return tuple(n for n, k in knobs().items() if k.kind == kind)
