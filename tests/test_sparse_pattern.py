"""Matrices made on a fixed pattern equal scipy's own construction from the same arrays."""

import numpy as np
import pytest
import scipy.sparse as sp

from pedspine.exceptions import InvalidValueError
from pedspine.sparse_pattern import pattern_template, with_data


@pytest.mark.parametrize("fmt", ["csr", "csc"])
def test_with_data_is_scipys_matrix_of_the_same_arrays(fmt):
    rng = np.random.default_rng(5)
    pattern = sp.random(40, 30, density=0.2, format=fmt, random_state=5)
    template = pattern_template(pattern)
    data = rng.normal(size=pattern.nnz)
    made = with_data(template, data)
    cls = sp.csr_matrix if fmt == "csr" else sp.csc_matrix
    expected = cls((data, pattern.indices, pattern.indptr), shape=pattern.shape)
    assert type(made) is type(expected) and made.shape == expected.shape
    assert np.array_equal(made.toarray(), expected.toarray())
    assert np.array_equal(template.data, np.zeros(pattern.nnz)), "the template keeps no data"
    with pytest.raises(InvalidValueError, match="pattern"):
        with_data(template, data[:-1])
