"""Strength knobs as per-fascicle max-force multipliers (no model rebuild).

``csa_scale.<GROUP>`` multiplies the max isometric force of every fascicle of that group
(``tables/muscle_taxonomy.csv``: force is proportional to cross-sectional area);
``mms_N_per_cm2`` multiplies every trunk fascicle's (groups other than :data:`NON_TRUNK_GROUPS`)
by ``value / default``, the default being the stress the model was built with (100 N/cm²,
Schmid et al. 2020, §2.2.2). Multipliers of several knobs multiply.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from .. import anatomy
from ..exceptions import UnknownNameError
from .knobs import knob

NON_TRUNK_GROUPS = ("neck", "upper_limb", "lower_limb")


def fascicle_groups(muscle_names: Sequence[str]) -> np.ndarray:
    """Each fascicle's group (``""`` for a fascicle the taxonomy does not list)."""
    out = []
    for name in muscle_names:
        try:
            out.append(anatomy.muscle_group(name))
        except UnknownNameError:
            out.append("")
    return np.array(out, dtype=object)


def strength_multipliers(values: Mapping[str, float], groups: np.ndarray) -> np.ndarray:
    """(n_fascicles,) max-force multipliers of the strength knobs ``values`` (name -> value)
    for fascicles of ``groups`` (:func:`fascicle_groups`)."""
    scale = np.ones(len(groups))
    trunk = ~np.isin(groups, NON_TRUNK_GROUPS) & (groups != "")
    for name, value in values.items():
        if name == "mms_N_per_cm2":
            scale[trunk] *= value / knob(name).default
        elif name.startswith("csa_scale."):
            scale[groups == name.split(".", 1)[1]] *= value
        else:
            raise KeyError(f"{name!r} is not a strength knob")
    return scale
