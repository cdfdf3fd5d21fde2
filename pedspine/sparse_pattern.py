"""Sparse matrices that share one fixed pattern, frame after frame.

The moment arms and the static-optimisation QP's constraint matrix keep their sparsity pattern
for the life of a solver; only their numbers change. scipy's constructor checks the pattern
again each time (about 10 us); :func:`with_data` makes the matrix from a template that passed
those checks once (about 2 us).
"""

from __future__ import annotations

import copy

import numpy as np
import scipy.sparse as sp


def pattern_template(matrix: sp.csr_matrix | sp.csc_matrix) -> sp.csr_matrix | sp.csc_matrix:
    """A template of ``matrix``'s pattern (its index arrays, shape and format flags), data
    zeroed: give it to :func:`with_data`."""
    template = matrix.copy()
    template.data = np.zeros_like(template.data, dtype=float)
    return template


def with_data(template: sp.csr_matrix | sp.csc_matrix, data: np.ndarray):
    """A matrix of ``template``'s class, shape and index arrays (shared, as scipy's own
    constructor shares them) with ``data`` (float, one value per stored entry, not copied)."""
    if data.shape != template.data.shape:
        from .exceptions import InvalidValueError

        raise InvalidValueError(
            "sparse data", f"shape {data.shape}", f"shape {template.data.shape} (the pattern's)"
        )
    out = copy.copy(template)
    out.data = data
    return out
