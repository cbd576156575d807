"""The task-priority motion planner: ζ_r from the EE path and the UVMS state (MATH.md 4, 6).

Three redundancy resolutions, chosen by ``method``:

* ``pse``: ζ_r = J^#(ẋ_d + K_p e) (MATH.md 6.1), J^# the damped pseudoinverse;
* ``wpse``: the same with a constant weight W = blockdiag(w_v I_6, w_m I_n) (MATH.md 6.2);
* ``proposed``: the networked-fuzzy weighted task priority (S29)-(S30)

      ζ_r = J_W^#(ẋ_d + K_p e) + (I − J_W^# J) [α_JL J_JL^#(K_JL σ̃_JL) + α_VA J_VA^#(K_VA σ̃_VA)]

  with the joint-limit task of q2, q3 and the vehicle-pitch task in the null space of the EE task,
  α_JL, α_VA, β from the fuzzy network (MATH.md 5), W = W_JL(q, q̇) · W_coord(β) (MATH.md 4.6).

J is the 6×(6+n) EE Jacobian (NED twist), e = [p_d − p; e_o(R, R_d)]. The damping of J^# varies
near singularities (MATH.md 4.1). ζ_r is scaled down uniformly when it exceeds the velocity limits.

``feedback`` picks where e (and J, the fuzzy inputs) come from: ``measured`` (the c1 cases: the
measured state closes the kinematic error through the dynamics) or ``integrated`` (the decoupled
proposed_c2 case: the planner integrates its own reference (η_r, q_r) = ∫ζ_r). Either way the
integrated reference is what the planner publishes as η_r, q_r. For a vehicle whose thrusters span
only r < 6 body directions (ζ = S ζ_a, S = blockdiag(B_v, I_n), weighting.ActuatedSubspace), the
vehicle columns are restricted to those directions: J^# = S (J S)^#, and the secondary tasks'
velocity is projected onto them first, ζ_0 → S Sᵀ ζ_0, so that ζ_r (and the null-space motion
(I − J^# J) S Sᵀ ζ_0 = S (I − (J S)^# J S) Sᵀ ζ_0) never asks for a body velocity the thrusters
cannot produce.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Final

import numpy as np
import pinocchio as pin

from uvms_model.config_reader import (
    ConfigReader,
    choice,
    flag,
    in_range,
    non_negative,
    positive,
    text,
    vector,
)
from uvms_model.description import UvmsDescription
from uvms_model.frames import orientation_error, rotation_from_quaternion, rpy_from_rotation
from uvms_model.inverses import damped_pinv
from uvms_model.kinematics import Kinematics
from uvms_model.reference import ControlReference
from uvms_model.scenario import Scenario
from uvms_model.state import UvmsState

from .fuzzy import MEMBERSHIP_NAMES, RULE_NAMES, FuzzyNetwork
from .tasks import (
    JointLimitTask,
    VehiclePitchTask,
    manipulability,
    manipulability_activation,
)
from .trajectory import AnchoredTrajectory, Trajectory, heading, trajectory_from_config
from .weighting import ActuatedSubspace, coordination_weights, joint_limit_weights

METHODS = ("pse", "wpse", "proposed")
FEEDBACKS = ("measured", "integrated")
ANCHORS = ("absolute", "ee_at_arming")
_MANIPULABILITY_STEP_RAD = 1e-4  # forward-difference step of the manipulability gradient
# The names of the per-step internals, formatted once.
_ERROR_KEYS = tuple(f"e_{k}" for k in "xyzabc")
_MEMBERSHIP_KEYS = tuple(f"mu_{name}" for name in MEMBERSHIP_NAMES)
_RULE_KEYS = tuple(f"rule_{name}" for name in RULE_NAMES)


class PlannerConfigError(ValueError):
    """A planner parameter is missing, unknown or out of range."""


PLANNER_RULES: Final = {
    "method": choice(
        METHODS,
        "redundancy resolution: pse (pseudoinverse), wpse (weighted pseudoinverse), proposed "
        "(networked-fuzzy task priority)",
        read_only=True,
    ),
    "feedback": choice(
        FEEDBACKS,
        "where the EE error comes from: measured (the measured state) or integrated (the "
        "planner's own integrated reference)",
        read_only=True,
    ),
    "k_p": vector(non_negative("EE task gain K_p, [x y z | rot x y z]", "1/s"), 6),
    "k_jl": non_negative("joint-limit task gain K_JL", "1/s"),
    "k_va": non_negative("vehicle-pitch task gain K_VA", "1/s"),
    "wpse_vehicle_weight": positive(
        "W-pse vehicle weight w_v / w_m (W = blockdiag(w_v I6, I_n))", "-"
    ),
    "beta_source": choice(
        ("network", "rule"),
        "where beta comes from: network (third fuzzy output) or rule "
        "(beta_0 + (1 - beta_0) c_beta max(alpha))",
        read_only=True,
    ),
    "beta_0": in_range(0.0, 1.0, "beta rule: base coordination weight", "-"),
    "c_beta": in_range(0.0, 1.0, "beta rule: gain", "-"),
    "epsilon_w": positive("regularisation of W_coord", "-"),
    "dls_epsilon": positive(
        "variable damping of J^#: smallest singular value below which damping starts", "-"
    ),
    "dls_lambda_max": non_negative("variable damping of J^#: largest damping", "-"),
    "jl_rate_band": non_negative(
        "W_JL: joint-rate band over which a joint's weight switches on (0: a step)", "rad/s"
    ),
    "max_joint_rate": positive("joint-rate limit of zeta_r", "rad/s"),
    "max_vehicle_linear": positive("vehicle linear-velocity limit of zeta_r", "m/s"),
    "max_vehicle_angular": positive("vehicle angular-velocity limit of zeta_r", "rad/s"),
    "fuzzy_network": text(
        "fuzzy network description file, relative to the config folder or absolute",
        read_only=True,
    ),
    "fuzzy_filter_time_constant_s": non_negative(
        "time constant of the first-order filter on the fuzzy outputs", "s"
    ),
    "gain_source": choice(
        ("network", "fixed"),
        "where alpha_JL, alpha_VA, beta come from: network (fuzzy) or fixed (fixed_gains)",
        read_only=True,
    ),
    "fixed_gains": vector(
        in_range(0.0, 1.0, "[alpha_JL, alpha_VA, beta] when gain_source is fixed", "-"), 3
    ),
    "pitch_lead_s": non_negative(
        "our extension (docs/math.md): the fuzzy network's pitch input is the pitch predicted "
        "this far ahead, theta + T theta_dot (0: the article's theta)",
        "s",
    ),
    "trajectory_anchor": choice(
        ANCHORS,
        "where the scenario's EE path is: absolute (in map_ned, from its point A) or "
        "ee_at_arming (moved to start at the EE pose of the state where the path starts, the "
        "planner's arming, and turned by the vehicle's heading change from the scenario's "
        "initial heading; shape, timing and gravity direction kept)",
        read_only=True,
    ),
    "pitch_guard": flag(
        "our extension (docs/math.md), the pitch guard: alpha_VA >= g(|theta + T_g theta_dot|)"
    ),
    "pitch_guard_on_deg": non_negative(
        "the pitch guard: g rises from 0 at this |predicted pitch|", "deg"
    ),
    "pitch_guard_band_deg": positive(
        "the pitch guard: g reaches 1 this far above pitch_guard_on_deg", "deg"
    ),
    "pitch_guard_lead_s": non_negative(
        "the pitch guard: T_g of its predicted pitch theta + T_g theta_dot", "s"
    ),
    "manipulability_gain": non_negative(
        "our extension (docs/math.md), under-actuated vehicles only: gain k_m of the joint "
        "rates k_m h grad_q w of the actuated EE Jacobian's manipulability w (0: off)",
        "1/s",
    ),
    "manipulability_sigma_on": positive(
        "the manipulability task acts while the smallest singular value of J S is below this",
        "-",
    ),
}
"""The schema of PlannerConfig (the ``uvms_planner`` block of config/params/planner.yaml): read
by PlannerConfig.from_params and declared as the node's ROS parameters (uvms_planner.parameters).
A limit of zeta_r is > 0: the velocity scaling divides by it."""


@dataclass(frozen=True)
class PlannerConfig:
    """Planner parameters (config/params/planner.yaml, PLANNER_RULES); gains in s⁻¹, limits in
    m/s and rad/s; fuzzy_network names the network file (loaded by uvms_planner.parameters)."""

    method: str
    feedback: str
    k_p: np.ndarray
    k_jl: float
    k_va: float
    wpse_vehicle_weight: float
    beta_source: str
    beta_0: float
    c_beta: float
    epsilon_w: float
    dls_epsilon: float
    dls_lambda_max: float
    jl_rate_band: float
    max_joint_rate: float
    max_vehicle_linear: float
    max_vehicle_angular: float
    fuzzy_network: str
    fuzzy_filter_time_constant_s: float
    gain_source: str
    fixed_gains: np.ndarray
    pitch_lead_s: float
    trajectory_anchor: str
    pitch_guard: bool
    pitch_guard_on_deg: float
    pitch_guard_band_deg: float
    pitch_guard_lead_s: float
    manipulability_gain: float
    manipulability_sigma_on: float

    @classmethod
    def from_params(cls, params: Mapping[str, Any]) -> PlannerConfig:
        """Validate a flat parameter mapping (the ``ros__parameters`` of uvms_planner) by
        PLANNER_RULES: every key present, none other, each keeping its rule."""
        reader = ConfigReader(params, PlannerConfigError, "planner")
        return cls(**reader.read_all(PLANNER_RULES))


@dataclass(frozen=True)
class PlannerOutput:
    """The reference for the controller and the planner's internals (names -> values)."""

    reference: ControlReference
    internals: dict[str, float]


def led_pitch(rpy: np.ndarray, omega_body: np.ndarray, lead_s: float) -> float:
    """θ + T θ̇ [rad]: the pitch predicted lead_s = T [s] ahead at its present rate (our
    extension, docs/math.md), θ̇ = q cos φ − r sin φ from the ZYX Euler rates of the body rates
    ω = [p, q, r] (FSD) [rad/s]; T = 0 gives θ itself."""
    roll, pitch = float(rpy[0]), float(rpy[1])
    pitch_rate = float(omega_body[1]) * math.cos(roll) - float(omega_body[2]) * math.sin(roll)
    return pitch + lead_s * pitch_rate


def pitch_guard(predicted_pitch: float, on_deg: float, band_deg: float) -> float:
    """The pitch guard's floor g ∈ [0, 1] of α_VA (our extension, docs/math.md): 0 while the
    predicted pitch |θ + T_g θ̇| [rad] is below on_deg [deg], 1 from on_deg + band_deg on
    (band_deg > 0), linear between."""
    angle = abs(math.degrees(predicted_pitch))
    return min(max((angle - on_deg) / band_deg, 0.0), 1.0)


class TaskPriorityPlanner:
    """The planner of one description at the control period dt [s]."""

    def __init__(
        self,
        description: UvmsDescription,
        config: PlannerConfig,
        dt: float,
        network: FuzzyNetwork,
    ):
        self.description, self.config, self.dt = description, config, dt
        self.kinematics = Kinematics(description)
        n = description.n_joints
        self.nv = 6 + n
        self.network = network
        self.joint_limit_task = JointLimitTask(description.q_min, description.q_max, (1, 2))
        self.pitch_task = VehiclePitchTask(n)
        # ζ = S ζ_a: the vehicle moves only along the directions its thrusters span.
        self._actuated = ActuatedSubspace.from_allocation(description.thruster_matrix, n)
        self._full_rank = self._actuated.S.shape[1] == self.nv
        self._identity = np.eye(self.nv)
        self._wpse_weights = np.r_[np.full(6, config.wpse_vehicle_weight), np.ones(n)]
        self._limits = np.r_[
            np.full(3, config.max_vehicle_linear),
            np.full(3, config.max_vehicle_angular),
            np.full(n, config.max_joint_rate),
        ]
        self._trajectory: Trajectory | None = None
        self._path: Trajectory | None = None  # as set, before any anchoring
        self._path_heading = 0.0
        self.reset(UvmsState.from_eta(np.zeros(6), np.zeros(n)))

    @classmethod
    def from_scenario(
        cls, scenario: Scenario, config: PlannerConfig, network: FuzzyNetwork
    ) -> TaskPriorityPlanner:
        """The planner on a scenario's UVMS and EE path, at its control period, started at its
        initial state (uvms_planner.parameters.planner_from_parameters builds it from values)."""
        planner = cls(scenario.description, config, scenario.control_period_s, network)
        _, R0 = planner.kinematics.ee_pose(scenario.initial_state.q_pin)
        planner.set_trajectory(
            trajectory_from_config(dict(scenario.trajectory), R0, source=str(scenario.source)),
            heading(rotation_from_quaternion(scenario.initial_state.quat)),
        )
        planner.reset(scenario.initial_state)
        return planner

    @property
    def trajectory(self) -> Trajectory | None:
        """The EE path being followed (anchored by :meth:`start` with ``ee_at_arming``)."""
        return self._trajectory

    def set_trajectory(self, trajectory: Trajectory, path_heading: float = 0.0) -> None:
        """The EE path to follow (times in the planner's clock), drawn for a vehicle of heading
        path_heading [rad] (NED yaw; with ``ee_at_arming`` :meth:`start` turns the path by the
        vehicle's heading minus this)."""
        self._trajectory = self._path = trajectory
        self._path_heading = path_heading

    def start(self, state: UvmsState) -> None:
        """The path starts (its time 0) at ``state``: :meth:`reset` to it and, with
        ``trajectory_anchor: ee_at_arming``, the path as set placed at the state's EE pose and
        turned by ψ − ψ_path (ψ the vehicle's heading, trajectory.AnchoredTrajectory)."""
        self.reset(state)
        if self.config.trajectory_anchor == "absolute" or self._path is None:
            return
        p_ee, R_ee = self.kinematics.ee_pose(state.q_pin)
        yaw = heading(rotation_from_quaternion(state.quat)) - self._path_heading
        self._trajectory = AnchoredTrajectory(self._path, p_ee, R_ee, yaw)

    def follow_path_of(self, other: TaskPriorityPlanner) -> None:
        """Follow the path ``other`` follows, placed as it is (a planner that takes over)."""
        self._trajectory, self._path = other._trajectory, other._path
        self._path_heading = other._path_heading

    def reset(self, state: UvmsState) -> None:
        """Start the integrated reference at ``state``; forget filters."""
        self._p_r, self._quat_r, self._q_r = state.p.copy(), state.quat.copy(), state.q.copy()
        self._zeta_r = np.zeros(self.nv)
        self._gains: np.ndarray | None = None

    def _inverse(self, J: np.ndarray, weights: np.ndarray | None) -> np.ndarray:
        """J^# (nv, 6) on the actuated coordinates, damped near singularities."""
        c = self.config
        if self._full_rank:
            return damped_pinv(J, weights, c.dls_epsilon, c.dls_lambda_max)
        a = self._actuated
        w = None if weights is None else a.restrict_weights(weights)
        return a.S @ damped_pinv(a.restrict_jacobian(J), w, c.dls_epsilon, c.dls_lambda_max)

    def _fuzzy_gains(self, q: np.ndarray, theta: float, guard: float) -> tuple[np.ndarray, Any]:
        """[α_JL, α_VA, β] through the first-order output filter, α_VA raised to at least the
        pitch guard's floor ``guard`` (after the filter, which then lets it decay smoothly), and
        the raw evaluation."""
        d = self.joint_limit_task.distances(q)
        out = self.network.evaluate(float(d[0]), float(d[1]), theta)
        raw = np.array([out.alpha_jl, out.alpha_va, out.beta], dtype=float)
        if self.config.gain_source == "fixed":
            gains = self.config.fixed_gains.copy()
            gains[1] = max(gains[1], guard)
            return gains, out
        if self.config.beta_source == "rule":
            c = self.config
            raw[2] = c.beta_0 + (1.0 - c.beta_0) * max(raw[0], raw[1]) * c.c_beta
        if self._gains is None:
            self._gains = raw
        else:
            T = self.config.fuzzy_filter_time_constant_s
            self._gains = self._gains + self.dt / (T + self.dt) * (raw - self._gains)
        self._gains[1] = max(self._gains[1], guard)
        return self._gains, out

    def update(self, t: float, measured: UvmsState, dt: float | None = None) -> PlannerOutput:
        """ζ_r and the reference at time t [s] (the stamp of ``measured``).

        dt [s]: the period this step stands for, measured from the clock in real time; None
        keeps the period of the last step (the control period at construction).
        """
        if dt is not None:
            self.dt = dt
        if self._trajectory is None:
            raise RuntimeError("planner: no trajectory set")
        c = self.config
        sample = self._trajectory.sample(t)
        if c.feedback == "measured":
            q, quat, p, q_dot = measured.q, measured.quat, measured.p, measured.q_dot
        else:
            q, quat, p, q_dot = self._q_r, self._quat_r, self._p_r, self._zeta_r[6:]
        q_pin = np.concatenate([p, quat, q])
        p_ee, R_ee = self.kinematics.ee_pose(q_pin)
        J = self.kinematics.ee_jacobian(q_pin)
        e = np.concatenate([sample.p - p_ee, orientation_error(R_ee, sample.R)])
        v_d = np.concatenate([sample.v, sample.omega])
        task_rate = v_d + c.k_p * e
        internals: dict[str, float] = dict(zip(_ERROR_KEYS, e.tolist(), strict=True))

        if c.method == "pse":
            zeta_r = self._inverse(J, None) @ task_rate
        elif c.method == "wpse":
            zeta_r = self._inverse(J, self._wpse_weights) @ task_rate
        else:
            eta = np.concatenate([p, rpy_from_rotation(rotation_from_quaternion(quat))])
            omega = measured.nu[3:] if c.feedback == "measured" else self._zeta_r[3:6]
            guard = 0.0
            if c.pitch_guard:
                guard = pitch_guard(
                    led_pitch(eta[3:], omega, c.pitch_guard_lead_s),
                    c.pitch_guard_on_deg,
                    c.pitch_guard_band_deg,
                )
            gains, fuzzy = self._fuzzy_gains(q, led_pitch(eta[3:], omega, c.pitch_lead_s), guard)
            alpha_jl, alpha_va, beta = gains
            weights = joint_limit_weights(
                q, q_dot, self.description.q_min, self.description.q_max, c.jl_rate_band
            ) * coordination_weights(beta, self.description.n_joints, c.epsilon_w)
            J_w = self._inverse(J, weights)
            null = self._identity - J_w @ J
            jl = self.joint_limit_task
            va = self.pitch_task
            sigma_jl, sigma_va = jl.error(eta, q), va.error(eta, q)
            secondary = alpha_jl * jl.jacobian(eta, q).T @ (c.k_jl * sigma_jl)
            secondary += alpha_va * va.jacobian(eta, q).T @ (c.k_va * sigma_va)
            if not self._full_rank:
                secondary += self._manipulability_rates(p, quat, q, J)
                S = self._actuated.S
                secondary = S @ (S.T @ secondary)
            zeta_r = J_w @ task_rate + null @ secondary
            internals.update(zip(_MEMBERSHIP_KEYS, fuzzy.memberships.tolist(), strict=True))
            internals.update(zip(_RULE_KEYS, fuzzy.rule_activations.tolist(), strict=True))
            internals.update(
                alpha_jl=float(alpha_jl),
                alpha_va=float(alpha_va),
                pitch_guard=guard,
                beta=float(beta),
                sigma_jl_q2=float(sigma_jl[0]),
                sigma_jl_q3=float(sigma_jl[1]),
                sigma_va_pitch=float(sigma_va[0]),
            )
        scale = float((np.abs(zeta_r) / self._limits).max())
        if scale > 1.0:
            zeta_r = zeta_r / scale
        internals["velocity_scale"] = float(min(1.0, 1.0 / scale) if scale > 0 else 1.0)
        self._zeta_r = zeta_r
        reference = ControlReference(
            zeta_r=zeta_r.copy(),
            p_r=self._p_r.copy(),
            quat_r=self._quat_r.copy(),
            q_r=self._q_r.copy(),
            p_d=sample.p.copy(),
            R_d=sample.R.copy(),
            v_d=v_d,
        )
        self._integrate(zeta_r)
        return PlannerOutput(reference, internals)

    def _manipulability_rates(
        self, p: np.ndarray, quat: np.ndarray, q: np.ndarray, J: np.ndarray
    ) -> np.ndarray:
        """The manipulability task's velocity (nv,) (our extension, docs/math.md): joint rates
        k_m h ∂w/∂q [rad/s], w the manipulability of J S at (p, quat, q), h from the smallest
        singular value of J S (manipulability_activation); zero at h = 0.

        ∂w/∂q by forward differences of _MANIPULABILITY_STEP_RAD: w ~ |sin q1| has a kink at
        the singular pose, where the forward difference picks the side of increasing q."""
        c = self.config
        rates = np.zeros(self.nv)
        J_a = self._actuated.restrict_jacobian(J)
        sigma_min = float(np.linalg.svd(J_a, compute_uv=False)[-1])
        h = manipulability_activation(sigma_min, c.manipulability_sigma_on)
        if h == 0.0 or c.manipulability_gain == 0.0:
            return rates
        w0 = manipulability(J_a)
        for i in range(self.description.n_joints):
            q_step = q.copy()
            q_step[i] += _MANIPULABILITY_STEP_RAD
            J_step = self.kinematics.ee_jacobian(np.concatenate([p, quat, q_step]))
            w = manipulability(self._actuated.restrict_jacobian(J_step))
            rates[6 + i] = (w - w0) / _MANIPULABILITY_STEP_RAD
        return c.manipulability_gain * h * rates

    def _integrate(self, zeta_r: np.ndarray) -> None:
        """(η_r, q_r) ← (η_r, q_r) ⊕ ζ_r dt on the free-flyer manifold (exact for constant ζ_r)."""
        q_pin = np.concatenate([self._p_r, self._quat_r, self._q_r])
        q_pin = pin.integrate(self.kinematics.model, q_pin, zeta_r * self.dt)
        self._p_r, self._quat_r, self._q_r = q_pin[:3], q_pin[3:7], q_pin[7:]
