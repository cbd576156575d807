"""uvms_model/inverses.py: generalised inverses and null-space projectors (MATH.md 4.1)."""

import numpy as np
import pytest

from uvms_model.inverses import (
    WeightError,
    damped_pinv,
    damped_pinv_svd,
    damped_pinv_symmetric,
    null_space_projector,
    pinv,
    variable_damping,
    weighted_pinv,
)

EPSILON, LAMBDA_MAX = 0.05, 0.05


def _jacobian(rng, sigma=None):
    """A random 6×9 Jacobian, with prescribed singular values if given."""
    J = rng.standard_normal((6, 9))
    if sigma is None:
        return J
    U, _, Vt = np.linalg.svd(J, full_matrices=False)
    return U @ np.diag(sigma) @ Vt


def _weights(rng):
    return rng.uniform(0.1, 20.0, 9)


def _inverses(J, w):
    """Every inverse of the module, away from singularities (no damping active)."""
    return {
        "pinv": pinv(J),
        "weighted": weighted_pinv(J, w),
        "dls": damped_pinv(J),
        "weighted_dls": damped_pinv(J, w),
    }


@pytest.mark.parametrize("seed", range(10))
def test_jacobian_annihilates_the_null_space_projector(seed):
    rng = np.random.default_rng(seed)
    J, w = _jacobian(rng), _weights(rng)
    assert np.linalg.svd(J * w**-0.5, compute_uv=False)[-1] > EPSILON
    for name, J_inv in _inverses(J, w).items():
        P = null_space_projector(J, J_inv)
        np.testing.assert_allclose(J @ P, 0.0, atol=1e-10, err_msg=name)
        np.testing.assert_allclose(P @ P, P, atol=1e-10, err_msg=name)


@pytest.mark.parametrize("seed", range(10))
def test_every_inverse_is_a_right_inverse_away_from_singularities(seed):
    rng = np.random.default_rng(seed)
    J, w = _jacobian(rng), _weights(rng)
    for name, J_inv in _inverses(J, w).items():
        np.testing.assert_allclose(J @ J_inv, np.eye(6), atol=1e-10, err_msg=name)


@pytest.mark.parametrize("seed", range(5))
def test_weighted_inverse_with_identity_weights_is_the_pseudoinverse(seed):
    J = _jacobian(np.random.default_rng(seed))
    np.testing.assert_allclose(weighted_pinv(J, np.ones(9)), pinv(J), atol=1e-12)
    np.testing.assert_allclose(damped_pinv(J, np.ones(9)), pinv(J), atol=1e-12)
    np.testing.assert_allclose(pinv(J), J.T @ np.linalg.inv(J @ J.T), atol=1e-12)


@pytest.mark.parametrize("seed", range(5))
def test_weighted_inverse_matches_the_closed_form(seed):
    rng = np.random.default_rng(seed)
    J, w = _jacobian(rng), _weights(rng)
    W_inv = np.diag(1.0 / w)
    expected = W_inv @ J.T @ np.linalg.inv(J @ W_inv @ J.T)
    np.testing.assert_allclose(weighted_pinv(J, w), expected, atol=1e-10)


@pytest.mark.parametrize("sigma_min", [0.0, 1e-4, 0.01, 0.03, 0.049])
def test_damped_inverse_matches_the_closed_form_with_variable_damping(sigma_min):
    rng = np.random.default_rng(7)
    w = _weights(rng)
    A = _jacobian(rng, [3.0, 2.0, 1.5, 1.0, 0.5, sigma_min])  # A = J W^-1/2
    J = A * np.sqrt(w)
    damping_sq = variable_damping(sigma_min, EPSILON, LAMBDA_MAX)
    assert damping_sq > 0.0
    W_inv = np.diag(1.0 / w)
    expected = W_inv @ J.T @ np.linalg.inv(J @ W_inv @ J.T + damping_sq * np.eye(6))
    np.testing.assert_allclose(damped_pinv(J, w), expected, atol=1e-9)


def test_variable_damping_vanishes_above_epsilon_and_reaches_lambda_max_at_zero():
    assert variable_damping(EPSILON) == 0.0
    assert variable_damping(1.0) == 0.0
    assert variable_damping(0.0) == pytest.approx(LAMBDA_MAX**2)
    values = [variable_damping(s) for s in np.linspace(0.0, EPSILON, 20)]
    assert np.all(np.diff(values) <= 0.0)


@pytest.mark.parametrize("seed", range(5))
def test_damped_inverse_is_bounded_at_an_exactly_singular_jacobian(seed):
    rng = np.random.default_rng(seed)
    J = _jacobian(rng)
    J[5] = 0.3 * J[0] - 2.0 * J[2]  # rank 5
    assert np.linalg.matrix_rank(J) == 5
    J_inv = damped_pinv(J, epsilon=EPSILON, lambda_max=LAMBDA_MAX)
    assert np.all(np.isfinite(J_inv))
    bound = min(1.0 / EPSILON, 1.0 / (2.0 * LAMBDA_MAX))
    for _ in range(20):
        x = rng.standard_normal(6)
        assert np.linalg.norm(J_inv @ x) <= bound * np.linalg.norm(x) * (1 + 1e-12)


@pytest.mark.parametrize("sigma_min", [0.0, 1e-6, 1e-3, 0.02, 0.049, 0.05, 0.2])
def test_damped_inverse_norm_stays_below_one_over_epsilon_near_singularities(sigma_min):
    rng = np.random.default_rng(11)
    J = _jacobian(rng, [2.0, 1.0, 0.5, 0.3, 0.2, sigma_min])
    assert np.linalg.norm(damped_pinv(J), 2) <= (1.0 + 1e-12) / EPSILON


@pytest.mark.parametrize("sigma_min", [0.0, 1e-4, 0.03, 0.049, 0.05, 0.2, 1.0])
def test_the_eigendecomposition_forms_equal_the_svd_form(sigma_min):
    """damped_pinv (A Aᵀ) and damped_pinv_symmetric (A itself) give the SVD form's matrix to
    rounding, damped or not, weighted or not; a tall J goes to the SVD form itself."""
    rng = np.random.default_rng(3)
    w = _weights(rng)
    A = _jacobian(rng, [3.0, 2.0, 1.5, 1.0, 0.5, sigma_min])
    J = A * np.sqrt(w)  # J W^-1/2 = A
    reference = damped_pinv_svd(J, w, EPSILON, LAMBDA_MAX)
    scale = np.max(np.abs(reference))
    np.testing.assert_allclose(
        damped_pinv(J, w, EPSILON, LAMBDA_MAX), reference, atol=1e-12 * scale
    )
    np.testing.assert_allclose(damped_pinv(A), damped_pinv_svd(A), atol=1e-12 * scale)
    tall = A.T
    np.testing.assert_array_equal(damped_pinv(tall), damped_pinv_svd(tall))
    # A symmetric positive semi-definite (a mobility) and an indefinite one, same |eigenvalues|
    U = np.linalg.qr(rng.standard_normal((6, 6)))[0]
    for signs in (np.ones(6), np.array([1.0, -1.0, 1.0, -1.0, 1.0, -1.0])):
        S = (U * (signs * [6.0, 2.0, 1.0, 0.3, 0.1, sigma_min])) @ U.T
        S = 0.5 * (S + S.T)
        reference = damped_pinv_svd(S, None, EPSILON, LAMBDA_MAX)
        np.testing.assert_allclose(
            damped_pinv_symmetric(S, EPSILON, LAMBDA_MAX),
            reference,
            atol=1e-12 * np.max(np.abs(reference)),
        )


def test_without_damping_a_zero_singular_value_gets_gain_zero():
    """λ_max = 0 at an exactly singular A: the pseudoinverse on the rest, no blow-up."""
    A = np.diag([2.0, 1.0, 0.0])
    expected = np.diag([0.5, 1.0, 0.0])
    np.testing.assert_allclose(damped_pinv(A, lambda_max=0.0), expected, atol=1e-15)
    np.testing.assert_allclose(damped_pinv_symmetric(A, lambda_max=0.0), expected, atol=1e-15)
    np.testing.assert_allclose(damped_pinv_svd(A, lambda_max=0.0), expected, atol=1e-15)


def test_weights_must_be_positive_finite_and_match_the_columns():
    J = _jacobian(np.random.default_rng(0))
    for bad in (np.ones(8), np.r_[np.ones(8), 0.0], np.r_[np.ones(8), np.inf]):
        with pytest.raises(WeightError, match="weights"):
            weighted_pinv(J, bad)
        with pytest.raises(WeightError, match="weights"):
            damped_pinv(J, bad)
