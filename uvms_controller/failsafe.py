"""The failsafe command of the input watchdog: zero body wrench, the joints held (ARCHITECTURE 4).

When state or references go stale in real time, the vehicle gets no thrust (it drifts, it does not
fight a stale reference) and the arm holds the joint positions it had when the failsafe began:

    τ_v = 0,    τ_q = g_q(q) + K_p (q_hold − q) − K_d q̇,    clipped to ± the effort limit,

with g_q the arm rows of the nominal restoring forces n(q, ζ = 0) without current (gravity and
buoyancy of the links, MATH.md 2.2; the nominal model knows no payload, so a payload leaves a
PD offset), K_p [N m/rad] and K_d [N m s/rad]
per joint. While the state is fresh the PD acts on it; when the state itself is stale the last
state received is used, so the torque stays the one that held the arm at that instant (a hold
without feedback, the best a controller without state can do). A real arm's brakes replace this.
"""

from __future__ import annotations

import numpy as np

from uvms_model.description import UvmsDescription
from uvms_model.dynamics import Dynamics
from uvms_model.state import UvmsState


class JointHold:
    """τ = [0; τ_q] holding the arm at q_hold on the nominal model."""

    def __init__(
        self,
        nominal: UvmsDescription,
        kp: np.ndarray,
        kd: np.ndarray,
        effort_limit: np.ndarray,
    ):
        n = nominal.n_joints
        self._kp, self._kd, self._limit = (
            np.broadcast_to(np.asarray(v, dtype=float), (n,)).copy()
            for v in (kp, kd, effort_limit)
        )
        if np.any(self._kp < 0) or np.any(self._kd < 0) or np.any(self._limit <= 0):
            raise ValueError("JointHold: need kp >= 0, kd >= 0 and a positive effort limit")
        self._dynamics = Dynamics(nominal)
        self._nv = 6 + n
        self.q_hold: np.ndarray | None = None

    def hold(self, state: UvmsState) -> None:
        """Start holding the joints where ``state`` has them."""
        self.q_hold = state.q.copy()

    def release(self) -> None:
        """Forget the hold position (the controller is back in charge)."""
        self.q_hold = None

    def tau(self, state: UvmsState | None) -> np.ndarray:
        """τ (6+n,): zero wrench and the holding joint torques; all zero without any state."""
        tau = np.zeros(self._nv)
        if state is None or not state.is_finite():
            return tau
        if self.q_hold is None:
            self.hold(state)
        rest = np.zeros(self._nv)
        _, n = self._dynamics.terms(state.q_pin, rest)
        tau_q = n[6:] + self._kp * (self.q_hold - state.q) - self._kd * state.q_dot
        tau[6:] = np.clip(tau_q, -self._limit, self._limit)
        if not np.all(np.isfinite(tau)):
            return np.zeros(self._nv)
        return tau
