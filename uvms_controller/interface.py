"""What a UVMS controller takes and gives, as arrays (ARCHITECTURE.md 3, MATH.md 3 and 6.3).

The reference (uvms_model.reference.ControlReference) is exactly what the planner publishes:
ζ_r, the integrated reference pose (η_r, q_r) and the desired EE pose and twist. Accelerations
(ζ̇_r, ẍ_d) are not on the topics: each controller differentiates with a first-order filter
(MATH.md 3.4), so it behaves the same over ROS as in the library loop. The output is
τ = [τ_v (body wrench, FSD, N and N m); τ_q (joint torques, N m)],
saturated at configured limits, and never non-finite.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np

from uvms_model.reference import ControlReference
from uvms_model.state import UvmsState


@dataclass(frozen=True)
class ControlOutput:
    """τ (6+n,), the sliding variable s and the error it is built on, which outputs saturated.

    ``valid`` is False when the inputs were not finite or the model could not be evaluated: τ is
    then the failsafe (zero wrench and zero joint torque) and s, error are NaN-free zeros.
    """

    tau: np.ndarray
    sliding: np.ndarray
    error: np.ndarray
    saturated: np.ndarray
    valid: bool


class FilteredDifferentiator:
    """First-order filtered derivative ẏ ≈ (y_k − y_{k−1})/dt through 1/(T_f s + 1) (MATH.md 3.4).

    The first sample gives a zero derivative. dt [s] > 0, T_f [s] >= 0 (0: plain difference).
    """

    def __init__(self, dt: float, time_constant: float):
        if not dt > 0 or not time_constant >= 0:
            raise ValueError(f"need dt > 0 and T_f >= 0, got dt={dt}, T_f={time_constant}")
        self._dt, self._alpha = dt, dt / (time_constant + dt)
        self._previous: np.ndarray | None = None
        self._rate: np.ndarray | None = None

    def reset(self) -> None:
        """Forget the history."""
        self._previous, self._rate = None, None

    def set_period(self, dt: float) -> None:
        """The sample period [s] of the next samples (measured in real time)."""
        if not dt > 0:
            raise ValueError(f"need dt > 0, got {dt}")
        time_constant = self._dt / self._alpha - self._dt
        self._dt, self._alpha = dt, dt / (time_constant + dt)

    def update(self, y: np.ndarray) -> np.ndarray:
        """Feed y_k, return the filtered rate (same shape as y)."""
        if self._previous is None:
            self._previous, self._rate = y.copy(), np.zeros_like(y)
            return self._rate.copy()
        raw = (y - self._previous) / self._dt
        self._rate = self._rate + self._alpha * (raw - self._rate)
        self._previous = y.copy()
        return self._rate.copy()


def boundary_layer(s: np.ndarray, phi: np.ndarray) -> np.ndarray:
    """sat(s/Φ) component-wise (MATH.md 3.2): s/Φ inside the layer, sign(s) outside."""
    return np.minimum(np.maximum(s / phi, -1.0), 1.0)  # np.clip, without its wrapper


class Controller(ABC):
    """A UVMS controller at a fixed rate 1/dt: ``update`` once per control period."""

    def __init__(self, tau_limit: np.ndarray, n_sliding: int):
        self.tau_limit = np.asarray(tau_limit, dtype=float)
        self._n_sliding = n_sliding

    @abstractmethod
    def reset(self) -> None:
        """Forget integrators and filters (a new run)."""

    @abstractmethod
    def set_period(self, dt: float) -> None:
        """The control period [s] of the next updates (integrators and differentiators)."""

    @abstractmethod
    def _compute(
        self, state: UvmsState, reference: ControlReference
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Unsaturated τ, sliding variable and error for finite inputs."""

    def update(
        self, state: UvmsState, reference: ControlReference, dt: float | None = None
    ) -> ControlOutput:
        """τ for this period; the failsafe (zeros, valid=False) on non-finite inputs or results.

        dt [s]: the period this step stands for, measured from the clock in real time; None
        keeps the last one (the control period at construction).
        """
        if dt is not None:
            self.set_period(dt)
        if not (state.is_finite() and reference.is_finite()):
            return self._invalid()
        with np.errstate(all="ignore"):
            try:
                tau, sliding, error = self._compute(state, reference)
            except np.linalg.LinAlgError:
                return self._invalid()
        if not (np.isfinite(tau).all() and np.isfinite(sliding).all()):
            return self._invalid()
        saturated = np.abs(tau) > self.tau_limit
        tau = np.minimum(np.maximum(tau, -self.tau_limit), self.tau_limit)
        return ControlOutput(tau, sliding, error, saturated, True)

    def _invalid(self) -> ControlOutput:
        n, m = self.tau_limit.size, self._n_sliding
        return ControlOutput(np.zeros(n), np.zeros(m), np.zeros(m), np.zeros(n, bool), False)
