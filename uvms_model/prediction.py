"""Delay compensation: the state and the reference carried forward to when a command acts.

In real time a command computed now acts at t_act = now + d_a (d_a: the expected actuation delay,
bus and thruster ESCs), on a state measured at t_s < now (the odometry stamp; the age now − t_s is
measured). The classic answer for a known delay (a Smith-predictor-like step) is to act on the
state predicted to t_act with the nominal model, driven by the commands already sent, each from
the instant it acts (:class:`CommandHistory`).

What is predicted is the change the measurement cannot show yet: the motion measured at t_s is
carried on (constant ζ), and the commands sent since then add M̂⁻¹ (τ(t) − τ_s) to ζ̇, τ_s being
the command acting at t_s. Integrating the nominal model's whole ζ̇ = M̂⁻¹(τ − n̂) instead was
tried and is wrong in closed loop: the robust controller's torque includes what cancels the
unknown payload and current, which the nominal model does not have, so it predicted arm
accelerations of 25 rad/s² where the arm was still, and the EE error grew from 4 mm to 49 mm with
odometry at 50 Hz (bench/bench_delay.py). The measured state already carries the disturbance's
effect. A disturbance observer (d̂ from finite differences of the measured ζ, low-pass 0.2 s)
was tried as well and was worse still (sensor noise: 25 mm with no delay at all). Over the
10-100 ms horizons of a vehicle loop the neglected terms (the change of M̂, n̂
and of the disturbance over the horizon) are small; the pose moves on the free-flyer manifold
(pinocchio.integrate) with the mean ζ of each sub-step of at most ``max_step_s``.

Joint states come from another driver with stamps of their own. :func:`compensate_delay` predicts
the vehicle (pose, ν) from the odometry stamp and the joints (q, q̇) from their own stamp: the
measured q̇ already holds the commands' effect up to its stamp, and predicting it from the older
odometry stamp counted that effect twice (with odometry at 50 Hz, 20 ms late and joints at
100 Hz, the predicted q̇ was 0.3-0.7 rad/s off and the loop oscillated: 19 mm EE RMS and 55° of
pitch against 7 mm and 6° when each part starts at its own stamp, bench/bench_delay.py
--node-timing). :func:`align_joints` carries q to another stamp with its measured rate (the
planner's kinematic extrapolation, the uncompensated controller). The reference is carried
to t_act along its own velocity (:func:`advance_reference`), which is how the planner meant it.
Times are integer nanoseconds of one clock; states are in the frames of uvms_model.state.
"""

from __future__ import annotations

from collections import deque
from dataclasses import replace

import numpy as np
import pinocchio as pin

from .dynamics import Dynamics
from .frames import rotation_from_quaternion
from .reference import ControlReference
from .state import UvmsState

_NS = 1e-9


class CommandHistory:
    """The generalized forces τ (6 + n,) sent, each with the instant t_act [ns] it acts from.

    Before the first command, and for instants before the oldest kept, τ = 0 (what a vehicle
    with disarmed thrusters or a fresh bridge applies). Keeps the last ``depth`` commands.
    """

    def __init__(self, nv: int, depth: int = 64):
        self._times: deque[int] = deque(maxlen=depth)
        self._taus: deque[np.ndarray] = deque(maxlen=depth)
        self._zero = np.zeros(nv)

    def add(self, t_act_ns: int, tau: np.ndarray) -> None:
        """τ acts from t_act_ns (a later instant than the previous command's)."""
        if self._times and t_act_ns < self._times[-1]:
            t_act_ns = self._times[-1]
        self._times.append(t_act_ns)
        self._taus.append(np.array(tau, dtype=float))

    def clear(self) -> None:
        """Forget every command (a restart of the controller)."""
        self._times.clear()
        self._taus.clear()

    def segments(self, t0_ns: int, t1_ns: int) -> list[tuple[int, int, np.ndarray]]:
        """[(start, end, τ)] covering [t0, t1] with the τ acting over each piece."""
        if t1_ns <= t0_ns:
            return []
        times, taus = list(self._times), list(self._taus)
        tau = self._zero
        for t, value in zip(times, taus, strict=True):  # the command acting at t0
            if t > t0_ns:
                break
            tau = value
        pieces, start = [], t0_ns
        for t, value in zip(times, taus, strict=True):
            if t <= t0_ns:
                continue
            if t >= t1_ns:
                break
            pieces.append((start, t, tau))
            start, tau = t, value
        pieces.append((start, t1_ns, tau))
        return pieces


class StatePredictor:
    """x(t_from) -> x(t_to): the measured motion carried on, plus the response of the nominal
    inertia to the commands changed since the measurement (see the module docstring).

    ζ(t) = ζ_s + M̂⁻¹ (τ(t) − τ_s) (t − t_s) over each piece of the command history, τ_s the
    command acting at the measurement instant; the pose follows with the mean ζ of each piece on
    the free-flyer manifold. M̂ is evaluated once, at the measured configuration.
    """

    def __init__(self, dynamics: Dynamics, max_step_s: float = 0.01):
        if not max_step_s > 0.0:
            raise ValueError(f"max_step_s must be positive, got {max_step_s}")
        self.dynamics = dynamics
        self.max_step_s = max_step_s

    def predict(
        self, state: UvmsState, t_from_ns: int, t_to_ns: int, commands: CommandHistory
    ) -> UvmsState:
        """The state at t_to_ns [ns] from ``state`` at t_from_ns (itself when t_to <= t_from)."""
        if t_to_ns <= t_from_ns:
            return state
        model = self.dynamics.model
        q_pin, zeta = state.q_pin, state.zeta
        pieces = commands.segments(t_from_ns, t_to_ns)
        tau_s = pieces[0][2]
        M = None
        for start, end, tau in pieces:
            change = tau - tau_s
            if np.any(change):
                if M is None:
                    M, _ = self.dynamics.terms(state.q_pin, state.zeta)
                zeta_dot = np.linalg.solve(M, change)
            else:
                zeta_dot = np.zeros_like(zeta)
            span = (end - start) * _NS
            n_steps = max(1, int(np.ceil(span / self.max_step_s - 1e-9)))
            h = span / n_steps
            for _ in range(n_steps):
                zeta_next = zeta + h * zeta_dot
                q_pin = pin.integrate(model, q_pin, 0.5 * (zeta + zeta_next) * h)
                zeta = zeta_next
        return UvmsState.from_pinocchio(q_pin, zeta)


def compensate_delay(
    predictor: StatePredictor,
    commands: CommandHistory,
    state: UvmsState,
    state_stamp_ns: int,
    reference: ControlReference,
    reference_stamp_ns: int,
    t_act_ns: int,
    joints_stamp_ns: int | None = None,
) -> tuple[UvmsState, ControlReference]:
    """The state and the reference both carried to t_act, when the next command acts.

    ``state``: the vehicle part (p, quat, ν) measured at state_stamp_ns (the odometry's), the
    joint part (q, q̇) at joints_stamp_ns (the joint states'; None: the same stamp). Each part is
    predicted from its own stamp (module docstring); [ns] of one clock."""
    vehicle = predictor.predict(state, state_stamp_ns, t_act_ns, commands)
    if joints_stamp_ns is not None and joints_stamp_ns != state_stamp_ns:
        arm = predictor.predict(state, joints_stamp_ns, t_act_ns, commands)
        vehicle = replace(vehicle, q=arm.q, q_dot=arm.q_dot)
    return vehicle, advance_reference(reference, (t_act_ns - reference_stamp_ns) * _NS)


def extrapolate(state: UvmsState, dt_s: float, model: pin.Model) -> UvmsState:
    """The state carried ``dt_s`` [s] forward at constant ζ (kinematics only, no model)."""
    if dt_s == 0.0:
        return state
    return UvmsState.from_pinocchio(
        pin.integrate(model, state.q_pin, state.zeta * dt_s), state.zeta
    )


def align_joints(state: UvmsState, joints_stamp_ns: int, to_ns: int) -> UvmsState:
    """q carried from the joint states' stamp to ``to_ns`` with the measured q̇ (first order)."""
    dt = (to_ns - joints_stamp_ns) * _NS
    if dt == 0.0:
        return state
    return replace(state, q=state.q + state.q_dot * dt)


def advance_reference(reference: ControlReference, dt_s: float) -> ControlReference:
    """The reference carried ``dt_s`` [s] forward along its own velocity.

    x_d: p_d + ṗ_d dt, R_d ← exp(ω_d dt) R_d (ω_d in NED); η_r: p_r + R(quat_r) ν_r,lin dt, the
    attitude by the body rate ν_r,ang dt; q_r + q̇_r dt. ζ_r and ẋ_d are kept (first order).
    """
    if dt_s == 0.0:
        return reference
    n = reference.q_r.size
    nu_r, q_dot_r = reference.zeta_r[:6], reference.zeta_r[6 : 6 + n]
    R_r = rotation_from_quaternion(reference.quat_r)
    quat = pin.Quaternion(R_r @ pin.exp3(nu_r[3:6] * dt_s))
    quat.normalize()
    return replace(
        reference,
        p_r=reference.p_r + R_r @ nu_r[:3] * dt_s,
        quat_r=quat.coeffs().copy(),
        q_r=reference.q_r + q_dot_r * dt_s,
        p_d=reference.p_d + reference.v_d[:3] * dt_s,
        R_d=pin.exp3(reference.v_d[3:6] * dt_s) @ reference.R_d,
    )
