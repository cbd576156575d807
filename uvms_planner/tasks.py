"""Secondary tasks of the task-priority planner (MATH.md §4.4-§4.5).

A task is a function σ(η, q) of the configuration: vehicle pose η = [x y z φ θ ψ] (NED position
[m], ZYX Euler angles of the FSD body [rad]) and joint positions q [rad]. Its Jacobian J_σ
(m, 6 + n) maps ζ = [ν; q̇] (body velocity in FSD, then joint rates) to σ̇ = J_σ ζ; its error is
σ̃ = σ_d - σ and its desired rate σ̇_d.

* JointLimitTask: σ_JL = [q2, q3] [rad], J_JL = [0_{2×6} | selection], σ_d = mid-range
  (q_max + q_min)/2, σ̇_d = 0 (MATH §4.4);
* VehiclePitchTask: σ_VA = θ [rad]; θ̇ = cφ q - sφ r gives J_VA = [0 0 0 0 cφ -sφ | 0 ... 0],
  σ_d = 0, σ̃ = -θ (MATH §4.5).

distance_to_nearest_bound gives the fuzzy network's inputs d_k = min(q_k - q_min,k, q_max,k - q_k).
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass, field

import numpy as np

N_VEHICLE = 6


def distance_to_nearest_bound(q: np.ndarray, q_min: np.ndarray, q_max: np.ndarray) -> np.ndarray:
    """d = min(q - q_min, q_max - q) [rad], negative beyond a bound: arrays of one shape."""
    return np.minimum(q - q_min, q_max - q)


class Task(ABC):
    """A secondary task of dimension m over ζ (6 + n)."""

    dimension: int

    @abstractmethod
    def value(self, eta: np.ndarray, q: np.ndarray) -> np.ndarray:
        """σ (m,) of η (6,) and q (n,)."""

    @abstractmethod
    def jacobian(self, eta: np.ndarray, q: np.ndarray) -> np.ndarray:
        """J_σ (m, 6 + n) with σ̇ = J_σ ζ, at η (6,) and q (n,)."""

    @abstractmethod
    def error(self, eta: np.ndarray, q: np.ndarray) -> np.ndarray:
        """σ̃ = σ_d - σ (m,) at η (6,) and q (n,)."""

    @property
    def desired_rate(self) -> np.ndarray:
        """σ̇_d (m,): both tasks regulate to a constant."""
        return np.zeros(self.dimension)


@dataclass(frozen=True, eq=False)
class JointLimitTask(Task):
    """Hold the selected joints (default q2, q3: indices 1, 2) at mid-range; limits (n,) [rad]."""

    q_min: np.ndarray
    q_max: np.ndarray
    joints: tuple[int, ...] = (1, 2)
    dimension: int = field(init=False)
    _jacobian: np.ndarray = field(init=False, repr=False)
    _index: np.ndarray = field(init=False, repr=False)
    _desired: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        q_min = np.asarray(self.q_min, dtype=float)
        q_max = np.asarray(self.q_max, dtype=float)
        J = np.zeros((len(self.joints), N_VEHICLE + q_min.size))
        J[np.arange(len(self.joints)), N_VEHICLE + np.array(self.joints)] = 1.0
        J.setflags(write=False)
        object.__setattr__(self, "q_min", q_min)
        object.__setattr__(self, "q_max", q_max)
        object.__setattr__(self, "dimension", len(self.joints))
        object.__setattr__(self, "_jacobian", J)
        index = np.array(self.joints, dtype=int)
        object.__setattr__(self, "_index", index)
        object.__setattr__(self, "_desired", 0.5 * (q_max[index] + q_min[index]))

    @property
    def desired(self) -> np.ndarray:
        """σ_d = (q_max + q_min)/2 of the selected joints (m,) [rad]."""
        return self._desired.copy()

    def value(self, eta: np.ndarray, q: np.ndarray) -> np.ndarray:
        """σ_JL = q of the selected joints (m,) [rad]."""
        return q[self._index]

    def jacobian(self, eta: np.ndarray, q: np.ndarray) -> np.ndarray:
        """J_JL (m, 6 + n), constant: ones at the selected joint columns (read-only)."""
        return self._jacobian

    def error(self, eta: np.ndarray, q: np.ndarray) -> np.ndarray:
        """σ̃_JL = q_mid - q (m,) [rad]."""
        return self._desired - self.value(eta, q)

    def distances(self, q: np.ndarray) -> np.ndarray:
        """Distances of the selected joints to their nearest bound (m,) [rad] (fuzzy inputs)."""
        index = self._index
        return distance_to_nearest_bound(q[index], self.q_min[index], self.q_max[index])


@dataclass(frozen=True)
class VehiclePitchTask(Task):
    """Keep the vehicle level in pitch: σ_VA = θ, σ_d = 0, for a vehicle with n_joints joints."""

    n_joints: int = 3
    dimension: int = field(default=1, init=False)

    def value(self, eta: np.ndarray, q: np.ndarray) -> np.ndarray:
        """σ_VA = [θ] (1,) [rad]."""
        return eta[4:5]

    def jacobian(self, eta: np.ndarray, q: np.ndarray) -> np.ndarray:
        """J_VA (1, 6 + n) = [0 0 0 0 cφ -sφ 0 ... 0]."""
        J = np.zeros((1, N_VEHICLE + self.n_joints))
        roll = float(eta[3])
        J[0, 4], J[0, 5] = math.cos(roll), -math.sin(roll)
        return J

    def error(self, eta: np.ndarray, q: np.ndarray) -> np.ndarray:
        """σ̃_VA = -θ (1,) [rad]."""
        return -self.value(eta, q)


def manipulability(J_a: np.ndarray) -> float:
    """w = sqrt(det(J_a J_aᵀ)) = Π σ_i of the actuated EE Jacobian J_a = J S (6, r + n) (our
    extension, docs/math.md); 0 where J_a has rank < 6."""
    return float(np.prod(np.linalg.svd(J_a, compute_uv=False)[:6]))


def manipulability_activation(sigma_min: float, sigma_on: float) -> float:
    """The manipulability task's weight h = 1 − σ_min/σ_on ∈ (0, 1] while the smallest singular
    value σ_min of J S is below σ_on, 0 from σ_on on (our extension, docs/math.md)."""
    return max(0.0, 1.0 - float(sigma_min) / sigma_on)
