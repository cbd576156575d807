"""c1: the task-space outer-loop sliding-mode controller (MATH.md 3.1-3.5, seed eqs. (5)-(21)).

EE error e = [p_d − p; e_o(R, R_d)] (NED; e_o the rotation-matrix error of MATH.md 1.2), outer PI
loop ẋ_c = ẋ_d + K_P e + K_I ∫e and the sliding variable s = ẋ_c − J ζ (S15)-(S16). With the
nominal model (M̂, n̂: every dynamic parameter off by the configured error, no payload or current):

    Λ̂ = (J M̂⁻¹ P Jᵀ)^#,   μ̂ = Λ̂ (J M̂⁻¹ n̂ − J̇ ζ)                          (S10)-(S11)
    F  = Λ̂ (ẍ_c + K_s s + Γ sat(s/Φ)) + μ̂                                      (S13), (S17)
    τ  = P Jᵀ F + N_d τ_0,   N_d = P − P Jᵀ Λ̂ J M̂⁻¹ P                              (S9)
    τ_0 = M̂ (ζ̇_r + K_N ẽ + K_NI ∫ẽ + Γ_N sat(ẽ/Φ_N)) + n̂,   ẽ = ζ_r − ζ          (3.4, 3.8)

so that the task-space closed loop is ṡ = −K_s s − Γ sat(s/Φ) + Λ̂⁻¹Δ_x (S14) and the planner's
secondary motions are tracked in the dynamically consistent null space (J M̂⁻¹ N_d = 0).

P = blockdiag(B_v B_vᵀ, I_n) projects generalized forces onto those the thrusters can produce
(B_v (6, r): an orthonormal basis of range(B_T), thrusters.ThrusterAllocation): τ = P(·), so c1
never demands a body wrench outside range(B_T), and the EE task is reached through the actuated
directions only (for a fully actuated vehicle P = I and this is the textbook law). Λ̂ is the
damped inverse (uvms_model.inverses.damped_pinv, MATH.md 4.1) of the task-space mobility
J M̂⁻¹ P Jᵀ: its exact inverse while the smallest singular value σ_min >= mobility_epsilon,
damped by λ² = (1 − (σ_min/ε)²) λ_max² below (a singular J, or a task direction the actuated
directions cannot reach), so that F stays bounded (every gain σ/(σ² + λ²) <= 1/ε).

Choice (documented deviation from MATH.md 3.6): K_s, Γ and the null-space gains are given per unit
of task-space (joint-space) inertia, i.e. premultiplied by Λ̂ (M̂), in s⁻¹ and m/s², rad/s². The
task-space mobility J M⁻¹ Jᵀ of this UVMS spans more than two orders of magnitude (eigenvalues
0.025 to 6.3 at the start of the article's scenario), and a discrete-time loop at 100 Hz is
stable only if gain·dt·mobility stays below 1 in every direction (MATH.md 3.8). Scaled by Λ̂ the
condition reads (K_s + Γ/Φ)·dt < 1-2, one number for all directions. The reaching condition of
(S21) becomes Γ_i > |(Λ̂⁻¹Δ_x)_i|. ẍ_c and ζ̇_r come from filtered differentiation
(interface.FilteredDifferentiator).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from uvms_model import small_linalg
from uvms_model.config_reader import non_negative, positive
from uvms_model.description import UvmsDescription
from uvms_model.dynamics import Dynamics
from uvms_model.frames import orientation_error
from uvms_model.inverses import damped_pinv, damped_pinv_symmetric
from uvms_model.kinematics import Kinematics
from uvms_model.reference import ControlReference
from uvms_model.state import UvmsState

from .gains import JOINT, TASK, joint_gain, read_gains, task_gain, time_constant
from .interface import Controller, FilteredDifferentiator, boundary_layer

TASK_SMC_RULES = {
    "k_p": task_gain(non_negative(f"c1 outer PI loop, proportional, {TASK}", "1/s")),
    "k_i": task_gain(non_negative(f"c1 outer PI loop, integral, {TASK}", "1/s^2")),
    "integral_limit": task_gain(
        non_negative(f"c1 outer PI loop, integral clamp, {TASK}", "m s, rad s")
    ),
    "k_s": task_gain(non_negative(f"c1 sliding-surface gain, {TASK}", "1/s")),
    "gamma": task_gain(non_negative(f"c1 switching gain, {TASK}", "m/s^2, rad/s^2")),
    "phi": task_gain(positive(f"c1 boundary layer, {TASK}", "m/s, rad/s")),
    "k_n": joint_gain(non_negative(f"c1 null-space tracking gain, {JOINT}", "1/s")),
    "k_ni": joint_gain(non_negative(f"c1 null-space integral gain, {JOINT}", "1/s^2")),
    "gamma_n": joint_gain(
        non_negative(f"c1 null-space switching gain, {JOINT}", "m/s^2, rad/s^2")
    ),
    "phi_n": joint_gain(positive(f"c1 null-space boundary layer, {JOINT}", "m/s, rad/s")),
    "null_integral_limit": joint_gain(
        non_negative(f"c1 null-space integral clamp, {JOINT}", "m, rad")
    ),
    "filter_time_constant_s": time_constant("c1 time constant T_f of the reference filters"),
    "mobility_epsilon": positive(
        "c1 smallest singular value of J M^-1 P J^T inverted without damping", "m/s^2 per N"
    ),
    "mobility_lambda_max": non_negative(
        "c1 largest damping of the inverse of J M^-1 P J^T (at a singular one)", "m/s^2 per N"
    ),
}
"""The schema of TaskSmcGains (the ``c1`` block of config/params/controller.yaml); a boundary
layer is > 0 (sat(s/Φ) divides by it)."""


@dataclass(frozen=True)
class TaskSmcGains:
    """Gains of c1. Task-space vectors (6,) are [x y z | rot x y z]; joint-space (6+n,) are ζ.

    k_p, k_i: outer PI loop [s⁻¹, s⁻²]; integral_limit [m s, rad s]; k_s [s⁻¹];
    gamma [m/s², rad/s²]; phi: boundary layer [m/s, rad/s]; k_n [s⁻¹], k_ni [s⁻²], gamma_n, phi_n,
    null_integral_limit: null-space tracking of ζ_r; filter_time_constant_s: T_f of the
    differentiators; mobility_epsilon, mobility_lambda_max: the variable damping of the inverse
    of J M̂⁻¹ P Jᵀ (in its units, 1/kg and 1/(kg m²) mixed; 0 damping above ε).
    """

    k_p: np.ndarray
    k_i: np.ndarray
    integral_limit: np.ndarray
    k_s: np.ndarray
    gamma: np.ndarray
    phi: np.ndarray
    k_n: np.ndarray
    k_ni: np.ndarray
    gamma_n: np.ndarray
    phi_n: np.ndarray
    null_integral_limit: np.ndarray
    filter_time_constant_s: float
    mobility_epsilon: float
    mobility_lambda_max: float

    @classmethod
    def from_config(cls, config: Mapping[str, Any], nv: int, where: str = "c1") -> TaskSmcGains:
        """Read from a mapping (the ``c1`` block of config/params/controller.yaml)."""
        return cls(**read_gains(config, TASK_SMC_RULES, nv, where))


class TaskSpaceSmc(Controller):
    """c1 at the control period dt [s] on a nominal model (the description it is given)."""

    def __init__(
        self, nominal: UvmsDescription, gains: TaskSmcGains, dt: float, tau_limit: np.ndarray
    ):
        super().__init__(tau_limit, n_sliding=6)
        self.gains, self.dt = gains, dt
        self._kinematics = Kinematics(nominal)
        self._dynamics = Dynamics(nominal)
        self._nv = self._dynamics.nv
        B_v = nominal.thruster_allocation().actuated_directions
        self._actuation: np.ndarray | None = None  # P; None for a fully actuated vehicle (P = I)
        if B_v.shape[1] < 6:
            P = np.eye(self._nv)
            P[:6, :6] = B_v @ B_v.T
            self._actuation = P
        self._v_d_rate = FilteredDifferentiator(dt, gains.filter_time_constant_s)
        self._zeta_r_rate = FilteredDifferentiator(dt, gains.filter_time_constant_s)
        self.reset()

    def reset(self) -> None:
        self._e_int = np.zeros(6)
        self._null_int = np.zeros(self._nv)
        self._v_d_rate.reset()
        self._zeta_r_rate.reset()

    def set_period(self, dt: float) -> None:
        self.dt = dt
        self._v_d_rate.set_period(dt)
        self._zeta_r_rate.set_period(dt)

    def _compute(
        self, state: UvmsState, reference: ControlReference
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        g, dt = self.gains, self.dt
        q_pin, zeta = state.q_pin, state.zeta
        ee = self._kinematics.evaluate(q_pin, zeta)
        e = np.concatenate([reference.p_d - ee.p, orientation_error(ee.R, reference.R_d)])
        e_dot = reference.v_d - ee.twist
        limit = g.integral_limit
        self._e_int = np.minimum(np.maximum(self._e_int + e * dt, -limit), limit)
        s = e_dot + g.k_p * e + g.k_i * self._e_int
        a_c = self._v_d_rate.update(reference.v_d) + g.k_p * e_dot + g.k_i * e

        M, n = self._dynamics.terms(q_pin, zeta)
        M_inv = small_linalg.inv(M)
        J = ee.J
        JM_inv = J @ M_inv
        P = self._actuation
        eps, lam = g.mobility_epsilon, g.mobility_lambda_max
        if P is None:  # J M̂⁻¹ Jᵀ is symmetric (to rounding; its lower triangle is read)
            PJ_t = J.T
            Lam = damped_pinv_symmetric(JM_inv @ PJ_t, eps, lam)
        else:
            PJ_t = P @ J.T
            Lam = damped_pinv(JM_inv @ P @ J.T, None, eps, lam)
        zeta_err = reference.zeta_r - zeta
        lim = g.null_integral_limit
        self._null_int = np.minimum(np.maximum(self._null_int + zeta_err * dt, -lim), lim)
        zeta_r_dot = self._zeta_r_rate.update(reference.zeta_r)
        accel_0 = (
            zeta_r_dot
            + g.k_n * zeta_err
            + g.k_ni * self._null_int
            + g.gamma_n * boundary_layer(zeta_err, g.phi_n)
        )
        tau_0 = M @ accel_0 + n
        if P is not None:
            tau_0 = P @ tau_0
        # τ = P Jᵀ F + N_d τ_0 with F and N_d of the module docstring, as matrix-vector products
        # only: P Jᵀ Λ̂ (ẍ_c + K_s s + Γ sat(s/Φ) + J M̂⁻¹ (n̂ − P τ_0) − J̇ ζ) + P τ_0.
        task = a_c + g.k_s * s + g.gamma * boundary_layer(s, g.phi) - ee.Jdot_zeta
        return PJ_t @ (Lam @ (task + JM_inv @ (n - tau_0))) + tau_0, s, e
