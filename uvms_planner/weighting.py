"""The weighting matrix W = W_JL · W_coord of the weighted inverse J_W^# (MATH.md §4.6).

All matrices are diagonal and handled as their diagonals, (6 + n,) vectors over ζ = [ν; q̇]
(vehicle body velocity in FSD first, then the n joint rates).

* W_JL, joint-limit weighted least norm (Chan & Dubey 1995): with the joint-limit measure
  H(q) = Σ_k (q_max,k - q_min,k)² / [4 (q_max,k - q_k)(q_k - q_min,k)] [rad⁰],
  w_k = 1 + |∂H/∂q_k| while joint k moves toward its nearer limit, else 1; vehicle entries 1.
  Chan & Dubey's test Δ|∂H/∂q_k| >= 0 is replaced by its rate form: H is convex in each q_k,
  so |∂H/∂q_k| grows exactly when ∂H/∂q_k · q̇_k > 0.
* W_coord, vehicle/manipulator sharing from β ∈ [0, 1] (the vehicle's share), regularised:
  W_coord⁻¹ = blockdiag((β + ε_w) I_6, (1 - β + ε_w) I_n), ε_w = 0.05 by default.
Both are diagonal, so W_JL W_coord = W_coord W_JL, and every entry of W is >= 1/(1 + ε_w) > 0.

ActuatedSubspace restricts the vehicle columns to the actuated body directions of an
under-actuated vehicle: ζ = S ζ_r with S = blockdiag(B_v, I_n), B_v (6, r) orthonormal.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

N_VEHICLE = 6
DEFAULT_EPSILON_W = 0.05
_ORTHONORMAL_TOLERANCE = 1e-9


class ActuationError(ValueError):
    """An actuated-direction basis or an allocation matrix is malformed."""


def joint_limit_cost(q: np.ndarray, q_min: np.ndarray, q_max: np.ndarray) -> float:
    """H(q) (dimensionless; n at mid-range, growing without bound at a limit): (n,) -> float.

    As in joint_limit_gradient, q is first clipped a millionth of the range inside the limits.
    """
    span = q_max - q_min
    q = _inside(q, q_min, q_max)
    return float(np.sum(span**2 / (4.0 * (q_max - q) * (q - q_min))))


def joint_limit_gradient(q: np.ndarray, q_min: np.ndarray, q_max: np.ndarray) -> np.ndarray:
    """∂H/∂q (n,) [1/rad]: q, q_min, q_max (n,).

    ∂H/∂q_k = span² (2 q_k - q_max - q_min) / [4 (q_max - q_k)² (q_k - q_min)²]; q is clipped a
    millionth of the span inside the limits so the gradient stays finite at (and beyond) a bound.
    """
    span = q_max - q_min
    q = _inside(q, q_min, q_max)
    return span**2 * (2.0 * q - q_max - q_min) / (4.0 * (q_max - q) ** 2 * (q - q_min) ** 2)


def _inside(q: np.ndarray, q_min: np.ndarray, q_max: np.ndarray) -> np.ndarray:
    margin = 1e-6 * (q_max - q_min)
    return np.minimum(np.maximum(q, q_min + margin), q_max - margin)


def joint_limit_weights(
    q: np.ndarray,
    q_dot: np.ndarray,
    q_min: np.ndarray,
    q_max: np.ndarray,
    rate_band: float = 0.0,
) -> np.ndarray:
    """Diagonal of W_JL (6 + n,): q, q_dot, q_min, q_max (n,).

    With ``rate_band`` = 0 the switch is Chan & Dubey's step. A positive ``rate_band`` [rad/s]
    makes it continuous: w_k = 1 + a_k |∂H/∂q_k| with a_k = clip(sign(∂H/∂q_k) q̇_k / band, 0, 1),
    so a joint that reverses slowly does not make W (and ζ_r) jump between two control periods.
    """
    gradient = joint_limit_gradient(q, q_min, q_max)
    toward = np.sign(gradient) * q_dot
    if rate_band > 0.0:
        activation = np.minimum(np.maximum(toward / rate_band, 0.0), 1.0)
    else:
        activation = (toward > 0.0).astype(float)
    weights = np.ones(N_VEHICLE + gradient.size)
    weights[N_VEHICLE:] = 1.0 + activation * np.abs(gradient)
    return weights


def coordination_weights(
    beta: float, n_joints: int, epsilon_w: float = DEFAULT_EPSILON_W
) -> np.ndarray:
    """Diagonal of W_coord (6 + n,) for the vehicle share β (clipped to [0, 1])."""
    beta = min(max(float(beta), 0.0), 1.0)
    weights = np.empty(N_VEHICLE + n_joints)
    weights[:N_VEHICLE] = 1.0 / (beta + epsilon_w)
    weights[N_VEHICLE:] = 1.0 / (1.0 - beta + epsilon_w)
    return weights


def combined_weights(
    q: np.ndarray,
    q_dot: np.ndarray,
    q_min: np.ndarray,
    q_max: np.ndarray,
    beta: float,
    epsilon_w: float = DEFAULT_EPSILON_W,
) -> np.ndarray:
    """Diagonal of W = W_JL · W_coord (6 + n,): q, q_dot, q_min, q_max (n,), β ∈ [0, 1]."""
    return joint_limit_weights(q, q_dot, q_min, q_max) * coordination_weights(
        beta, len(q), epsilon_w
    )


@dataclass(frozen=True, eq=False)
class ActuatedSubspace:
    """ζ = S ζ_r with S = blockdiag(B_v, I_n) (6 + n, r + n); B_v (6, r) orthonormal columns."""

    S: np.ndarray

    @classmethod
    def from_basis(cls, B_v: np.ndarray, n_joints: int) -> ActuatedSubspace:
        """From an orthonormal basis B_v (6, r) of the actuated body directions."""
        B_v = np.asarray(B_v, dtype=float)
        if B_v.ndim != 2 or B_v.shape[0] != N_VEHICLE or not 1 <= B_v.shape[1] <= N_VEHICLE:
            raise ActuationError(f"B_v must have shape (6, r) with 1 <= r <= 6, got {B_v.shape}")
        if not np.allclose(B_v.T @ B_v, np.eye(B_v.shape[1]), atol=_ORTHONORMAL_TOLERANCE):
            raise ActuationError("B_v must have orthonormal columns (B_vᵀ B_v = I)")
        r = B_v.shape[1]
        S = np.zeros((N_VEHICLE + n_joints, r + n_joints))
        S[:N_VEHICLE, :r] = B_v
        S[N_VEHICLE:, r:] = np.eye(n_joints)
        return cls(S)

    @classmethod
    def from_allocation(
        cls, allocation: np.ndarray, n_joints: int, tolerance: float = 1e-9
    ) -> ActuatedSubspace:
        """From a thruster allocation matrix (6, m): B_v spans its range (rank r).

        Singular values below tolerance × the largest count as zero.
        """
        allocation = np.asarray(allocation, dtype=float)
        if allocation.ndim != 2 or allocation.shape[0] != N_VEHICLE:
            raise ActuationError(f"allocation must have shape (6, m), got {allocation.shape}")
        U, sigma, _ = np.linalg.svd(allocation, full_matrices=False)
        rank = int(np.sum(sigma > tolerance * sigma[0])) if sigma.size and sigma[0] > 0 else 0
        if rank == 0:
            raise ActuationError("allocation matrix is zero: no actuated vehicle direction")
        return cls.from_basis(U[:, :rank], n_joints)

    def restrict_jacobian(self, J: np.ndarray) -> np.ndarray:
        """J S: (m, 6 + n) -> (m, r + n)."""
        return J @ self.S

    def expand(self, zeta_reduced: np.ndarray) -> np.ndarray:
        """ζ = S ζ_r: (r + n,) -> (6 + n,)."""
        return self.S @ zeta_reduced

    def restrict_weights(self, weights: np.ndarray) -> np.ndarray:
        """Diagonal of Sᵀ W S (r + n,) for W = diag(weights) (6 + n,).

        Sᵀ W S is diagonal whenever the vehicle weights are equal (as in W_JL · W_coord) or B_v is
        a selection of body axes; otherwise ActuationError.
        """
        reduced = self.S.T @ (weights[:, None] * self.S)
        diagonal = np.diag(reduced).copy()
        if not np.allclose(reduced, np.diag(diagonal), atol=1e-12 * np.max(np.abs(diagonal))):
            raise ActuationError("Sᵀ W S is not diagonal: give equal vehicle weights")
        return diagonal
