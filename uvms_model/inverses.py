"""Generalised inverses of task Jacobians for task-priority redundancy resolution (MATH.md §4.1).

Shared by the planner (the task-priority resolution) and the c1 controller (the damped inverse
of the task-space mobility), so it lives in the model package below both.

J is an (m, N) task Jacobian acting on ζ = [ν; q̇] (N = 9 for the 6-DOF vehicle and 3 joints);
the inverses are (N, m). A diagonal weight W is given as its diagonal, a positive (N,) vector.

* pinv: J⁺ = Jᵀ(JJᵀ)⁻¹ (SVD based, also defined at rank loss);
* weighted_pinv: J_W⁺ = W⁻¹Jᵀ(JW⁻¹Jᵀ)⁻¹, computed as W^-1/2 (J W^-1/2)⁺;
* damped_pinv: J^# = W⁻¹Jᵀ(JW⁻¹Jᵀ + λ²I)⁻¹ with the variable damping λ² of variable_damping,
  from the eigendecomposition of J W⁻¹ Jᵀ; damped_pinv_svd, the same from the SVD U Σ Vᵀ of
  J W^-1/2 as W^-1/2 V diag(σ_i / (σ_i² + λ²)) Uᵀ; damped_pinv_symmetric, the same for a
  symmetric matrix from its own eigendecomposition;
* null_space_projector: I - J#J.
"""

from __future__ import annotations

import math

import numpy as np

from . import small_linalg

DEFAULT_EPSILON = 0.05
DEFAULT_LAMBDA_MAX = 0.05


class WeightError(ValueError):
    """A weight vector is not a positive, finite diagonal of the right length."""


def pinv(J: np.ndarray) -> np.ndarray:
    """Moore-Penrose pseudoinverse J⁺: (m, N) -> (N, m)."""
    return np.linalg.pinv(J)


def weighted_pinv(J: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """J_W⁺ = W⁻¹Jᵀ(JW⁻¹Jᵀ)⁻¹ for W = diag(weights): J (m, N), weights (N,) -> (N, m)."""
    scale = _inverse_sqrt(weights, J.shape[1])
    return scale[:, None] * np.linalg.pinv(J * scale)


def variable_damping(
    sigma_min: float, epsilon: float = DEFAULT_EPSILON, lambda_max: float = DEFAULT_LAMBDA_MAX
) -> float:
    """λ² = 0 if σ_min >= ε, else (1 - (σ_min/ε)²) λ_max² (MATH §4.1)."""
    if sigma_min >= epsilon:
        return 0.0
    return (1.0 - (sigma_min / epsilon) ** 2) * lambda_max**2


def damped_pinv(
    J: np.ndarray,
    weights: np.ndarray | None = None,
    epsilon: float = DEFAULT_EPSILON,
    lambda_max: float = DEFAULT_LAMBDA_MAX,
) -> np.ndarray:
    """Damped least-squares inverse J^# with variable damping: J (m, N), weights (N,) -> (N, m).

    Without weights W = I. σ_min is the smallest singular value of A = J W^-1/2. Every gain
    σ_i/(σ_i² + λ²) is at most 1/ε (for any λ_max > 0), so ‖J^#‖₂ <= max(W^-1/2)/ε even at a
    singular J; a zero singular value gets gain 0.

    For m <= N (a task Jacobian, a square mobility) the equation itself, from one symmetric
    eigendecomposition of the (m, m) A Aᵀ = U diag(σ_i²) Uᵀ (cheaper than the SVD of A):
    J^# = W^-1/2 Aᵀ U diag(1/(σ_i² + λ²)) Uᵀ = W^-1/2 Aᵀ (A Aᵀ + λ²I)⁻¹, the same matrix as the
    SVD form (Aᵀ u_i = σ_i v_i) to rounding (at most 2.5e-14 of its largest entry over the
    four paper_arc runs' planner steps);
    :func:`damped_pinv_svd` is the SVD form, also used for m > N.
    """
    if J.shape[0] > J.shape[1]:
        return damped_pinv_svd(J, weights, epsilon, lambda_max)
    scale, A = _scaled(J, weights)
    sigma_sq, U = small_linalg.eigh(A @ A.T)  # ascending; rounding may leave a zero slightly < 0
    sigma_sq = np.maximum(sigma_sq, 0.0)
    damping_sq = variable_damping(math.sqrt(sigma_sq[0]), epsilon, lambda_max)
    gain = _gains(1.0, sigma_sq + damping_sq)
    inverse = A.T @ ((U * gain) @ U.T)
    return inverse if scale is None else scale[:, None] * inverse


def damped_pinv_svd(
    J: np.ndarray,
    weights: np.ndarray | None = None,
    epsilon: float = DEFAULT_EPSILON,
    lambda_max: float = DEFAULT_LAMBDA_MAX,
) -> np.ndarray:
    """:func:`damped_pinv` from the SVD U Σ Vᵀ of A = J W^-1/2: W^-1/2 V diag(σ_i/(σ_i² + λ²)) Uᵀ
    (the reference form, and the one for a tall J, m > N)."""
    scale, A = _scaled(J, weights)
    U, sigma, Vt = np.linalg.svd(A, full_matrices=False)
    damping_sq = variable_damping(float(sigma[-1]), epsilon, lambda_max)
    gain = _gains(sigma, sigma * sigma + damping_sq)
    inverse = (Vt.T * gain) @ U.T
    return inverse if scale is None else scale[:, None] * inverse


def damped_pinv_symmetric(
    A: np.ndarray, epsilon: float = DEFAULT_EPSILON, lambda_max: float = DEFAULT_LAMBDA_MAX
) -> np.ndarray:
    """:func:`damped_pinv` (W = I) of a symmetric A (m, m), e.g. a mobility J M⁻¹ Jᵀ, from its
    eigendecomposition A = U diag(e_i) Uᵀ (its lower triangle read): the singular values are
    σ_i = |e_i| and A^# = U diag(e_i/(e_i² + λ²)) Uᵀ, the SVD form's matrix to rounding (at
    most 3.4e-13 of its largest entry for c1's mobility over the paper_arc runs, condition
    number 200 to 1400; the A Aᵀ of damped_pinv would square it: 2e-10 in the closed loop)."""
    e, U = small_linalg.eigh(A)
    damping_sq = variable_damping(float(abs(e).min()), epsilon, lambda_max)
    return (U * _gains(e, e * e + damping_sq)) @ U.T


def _gains(numerator: float | np.ndarray, denominator: np.ndarray) -> np.ndarray:
    """numerator / denominator (σ_i² + λ² > 0), 0 where the denominator is 0: a zero singular
    value without damping (λ_max = 0) gets the pseudoinverse's gain 0."""
    if denominator.min() > 0.0:
        return numerator / denominator
    return np.divide(
        numerator, denominator, out=np.zeros_like(denominator), where=denominator > 0.0
    )


def _scaled(J: np.ndarray, weights: np.ndarray | None) -> tuple[np.ndarray | None, np.ndarray]:
    """(W^-1/2 as its diagonal, or None for W = I; A = J W^-1/2)."""
    if weights is None:
        return None, J
    scale = _inverse_sqrt(weights, J.shape[1])
    return scale, J * scale


def null_space_projector(J: np.ndarray, J_inverse: np.ndarray) -> np.ndarray:
    """I - J#J for J (m, N) and any generalised inverse J# (N, m) -> (N, N)."""
    return np.eye(J.shape[1]) - J_inverse @ J


def _inverse_sqrt(weights: np.ndarray, n: int) -> np.ndarray:
    weights = np.asarray(weights, dtype=float)
    # min > 0 and max < inf also fail for NaN entries
    if weights.shape != (n,) or not (weights.min() > 0.0 and weights.max() < np.inf):
        raise WeightError(f"weights must be {n} positive finite numbers, got {weights}")
    return 1.0 / np.sqrt(weights)
