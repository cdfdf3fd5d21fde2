"""Model recipes -> model files: the 26 pediatric models of the reference paper (§2.2).

Data flow: ``tables/paper_*.csv`` (Tables A1-A5) -> :mod:`.recipe` (one recipe per sex and age,
fractional ages interpolated, subject sizes) -> :mod:`.pediatric` (the build pipeline:
:mod:`.alignment`, :mod:`.segments`, :mod:`.inertia`, :mod:`.strength`) -> files under
``urdf/pediatric/NAME/`` with a model card (:mod:`.card`) -> :func:`load_model`.
"""

from .load import load_model

__all__ = ["load_model"]
