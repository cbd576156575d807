"""uvms_model/small_linalg.py: np.linalg's inv, solve and eigh without the wrappers."""

import numpy as np
import pytest

from uvms_model import small_linalg


@pytest.mark.parametrize("n", [3, 6, 9])
def test_the_same_bits_as_np_linalg(n):
    rng = np.random.default_rng(n)
    A = rng.standard_normal((n, n))
    S = A @ A.T + np.eye(n)
    b = rng.standard_normal(n)
    np.testing.assert_array_equal(small_linalg.inv(S), np.linalg.inv(S))
    np.testing.assert_array_equal(small_linalg.solve(A, b), np.linalg.solve(A, b))
    values, vectors = small_linalg.eigh(S)
    expected_values, expected_vectors = np.linalg.eigh(S)
    np.testing.assert_array_equal(values, expected_values)
    np.testing.assert_array_equal(vectors, expected_vectors)


def test_a_singular_matrix_raises_linalg_error_as_np_linalg_does():
    singular = np.array([[1.0, 2.0], [2.0, 4.0]])
    with np.errstate(all="ignore"):
        for call in (
            lambda: small_linalg.inv(singular),
            lambda: small_linalg.solve(singular, np.ones(2)),
            lambda: small_linalg.eigh(np.full((2, 2), np.nan)),
        ):
            with pytest.raises(np.linalg.LinAlgError):
                call()
