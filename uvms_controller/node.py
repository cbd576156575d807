"""ROS 2 shell of the sliding-mode controller (c1 or c2, uvms_controller.factory).

In: the measured state (``odometry`` + ``joint_states``, from the plant or a real vehicle bridge,
never ``plant/*``) and the planner's three references. Out: τ = controller.update(state,
reference) as ``controller/wrench`` (τ_v, base_link_fsd) and ``controller/joint_effort`` (τ_q),
with ``controller/internals`` (sliding variable ``s[i]``, error ``e[i]``, ``saturated[i]`` as 0/1
and ``valid``; every ``internals_every`` control steps, 0 never and no publisher: a lighter step,
msg_defs.topics.OPTIONAL, and not computed at the other steps). Bad input (NaN, Inf, wrong
size, frame or joints; a stamp far ahead) is refused through msg_defs (MessageError) or the input
checks, counted under its reason and reported on /diagnostics; it never reaches the controller.
An invalid controller result is published as the failsafe (zero τ, ``valid`` 0) and counted.
Nothing with NaN is published.

``mode: lockstep`` (simulation, ARCHITECTURE.md 4): the state and the references of one stamp t_k
are joined by that exact stamp (uvms_ros.matching) and answered stamped t_k; a stamp answered
already gets the same answer again (uvms_ros.answers: the plant re-publishes the initial state
during discovery), an older one is dropped and one far ahead of the clock or of the last answer
is refused. A watchdog (wall clock) reports STALE when no complete set came for
``input_timeout_s``; the plant handles a missing answer.

``mode: realtime`` (a vehicle's drivers, or the plant in real time): every input is its latest
valid sample with its own stamp and age (uvms_ros.inputs; keep-last-1 QoS, so a node that falls
behind builds no backlog). The node steps on its own timer at the control rate (``step_trigger:
timer``) or on the arrival of ``odometry`` / ``joint_states``, with dt measured from the clock.
On sim time, before its clock runs (no /clock past 0 yet) it takes no input: a stamp ahead of a
clock at 0 is the start-up, counted apart, not refused (uvms_ros.inputs.clock_started).
Delay compensation (``delay_compensation``): the state is carried to t_act = now +
``actuation_delay_s`` with the nominal model under the commands already sent, the vehicle from
its odometry stamp and the joints from theirs (uvms_model.prediction), the reference along its
own velocity; the commands are stamped now.
An input older than its limit (``odometry_timeout_s``, ``joint_states_timeout_s``,
``reference_timeout_s``) puts out the failsafe every control period: zero wrench, the joints
held where they were (uvms_controller.failsafe), STALE with the reason. When the inputs are back
the controller restarts (integrators, filters) after a spell longer than ``restart_after_s``, and
resumes as it was after a shorter one: a single late odometry on a loaded computer must not throw
away the integrators' estimate of the current and payload (against the bridge double under load,
runs with such restarts gave 13-154 mm of EE RMS, runs without 8-9 mm). /diagnostics carries
the ages of the inputs at each step, the step period and the sense-to-command latency (median,
p99, max).
``realtime_priority`` and ``cpu_affinity`` set the scheduling of the executor thread and of the
middleware's threads (uvms_ros.scheduling).

Frames: ``frame_convention`` (ned | enu), ``world_frame_id``, ``body_frame_id`` say how the
driver's ``odometry`` and ``controller/wrench`` are framed (msg_defs.convert.WireFrames); the
references from the planner stay NED.

Arming (both modes): the node starts disarmed unless ``auto_arm`` is true (the simulation runner
sets it; the YAML default is false, so an executable started without parameters never drives a
thruster). Disarmed, it publishes τ = 0 (zero wrench, zero joint effort: neutral thrusters, arm
motors without torque) every control period in real time and as the answer of every stamp in
lockstep, whatever its inputs. The service ``~/arm`` (std_srvs/SetBool) arms (``data: true``:
the controller restarts from rest, integrators and filters empty) and disarms (``data: false``:
back to τ = 0 at once). Armed, the real-time input watchdog's failsafe (zero wrench, joints
held) still takes over whenever an input is stale. /diagnostics reports ``armed``.

Hardware commands (msg_defs.topics HARDWARE_COMMANDS, std_msgs/Float64MultiArray, published
with every τ, after the two contract commands): ``thruster_output`` force | pwm adds
``controller/thrusters``, τ_v allocated with saturation to the true description's thrusters, as
forces [N] or ESC PWM [us] (uvms_controller.outputs); τ = 0 (disarmed, failsafe) is 0 N / 1500 us
neutral. ``joint_effort_array`` adds ``controller/joint_effort_array`` (τ_q in joint order).

A live change of a gain builds a new controller, which takes over (from rest) at the next step.
A backward jump of the node's clock (a new run, a replay restarted) resets the node.
"""

from __future__ import annotations

import time
from functools import partial
from typing import Any

import numpy as np
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from std_srvs.srv import SetBool

from msg_defs.convert import (
    MessageError,
    array_to_msg,
    joints_from_msg,
    named_values_to_msg,
    nanoseconds_to_stamp,
    reference_from_messages,
    state_from_messages,
    tau_to_messages,
    vehicle_from_odometry,
)
from msg_defs.topics import (
    CLOCK,
    CONTROLLER_INTERNALS,
    DIAGNOSTICS,
    EE_REFERENCE,
    JOINT_EFFORT_ARRAY,
    JOINT_EFFORT_COMMAND,
    JOINT_REFERENCE,
    JOINT_STATES,
    ODOMETRY,
    THRUSTER_COMMAND,
    VEHICLE_REFERENCE,
    WRENCH_COMMAND,
    published_at,
)
from uvms_model.dynamics import Dynamics
from uvms_model.prediction import (
    CommandHistory,
    StatePredictor,
    align_joints,
    compensate_delay,
)
from uvms_model.reference import ControlReference
from uvms_model.state import UvmsState
from uvms_ros import diagnostics as diag
from uvms_ros.answers import AnswerCache, Verdict, ahead_reason
from uvms_ros.clock import now_ns, now_stamp, on_backward_jump
from uvms_ros.endpoints import (
    fewest_publishers,
    optional_publisher,
    publisher,
    report_once_matched,
    subscription,
)
from uvms_ros.inputs import LatestInput
from uvms_ros.matching import StampMatcher, stamp_key
from uvms_ros.parameters import ParameterError, declare_node_parameters, load_scenario_parameter
from uvms_ros.realtime import cpu_list, wire_frames
from uvms_ros.scheduling import apply_scheduling
from uvms_ros.spin import run_node
from uvms_ros.stats import RollingStats
from uvms_ros.stepping import RealtimeLoop

from .interface import Controller, ControlOutput
from .outputs import thruster_commands_from_parameters
from .parameters import (
    NODE_NAME,
    PARAMETERS,
    controller_from_parameters,
    joint_hold_from_parameters,
)

_NS = 1_000_000_000
_LOCKSTEP_WATCH_PERIOD_S = 0.1
_MAX_AHEAD_STEPS = 3  # lockstep: a stamp more control periods past the last answer is refused


class ControllerNode(Node):
    """Publishes τ = [τ_v; τ_q] for the measured state and the planner's reference."""

    def __init__(self, **kwargs: Any):
        super().__init__(NODE_NAME, **kwargs)  # kwargs: context, parameter_overrides (tests)
        self._params = declare_node_parameters(
            self, NODE_NAME, PARAMETERS, on_change=self._on_parameters
        )
        p = self._params
        self._scenario = load_scenario_parameter(p["scenario"])
        try:
            self._controller = controller_from_parameters(self._scenario, p.values)
            self._thrusters = thruster_commands_from_parameters(self._scenario, p.values)
        except ValueError as error:
            raise ParameterError("", str(error)) from None
        self._pending: Controller | None = None
        self._joint_names = self._scenario.description.arm_joints
        self._period_s = self._scenario.control_period_s
        self._realtime = p["mode"] == "realtime"
        self._hold = joint_hold_from_parameters(self._scenario, p.values)
        self._latest_state: UvmsState | None = None  # the last valid state, for the failsafe
        self._armed = bool(p["auto_arm"])
        self._frames = wire_frames(p.values)
        self._zero_tau = np.zeros(6 + len(self._joint_names))

        self._internal_names: tuple[str, ...] = ()
        self._internal_sizes = (0, 0, 0)
        self._steps = 0
        self._rejected = 0
        self._invalid = 0
        self._failsafe_periods = 0
        self._last_rejection = ""
        self._last_t_ns: int | None = None  # time of the last step [ns of the node's clock]
        self._last_command = time.monotonic()
        self._inputs_stale = False  # no usable input set lately (the watchdog's condition)
        self._stale_since_ns = 0  # real time: when the failsafe spell began [ns]

        self._wrench_pub = publisher(self, WRENCH_COMMAND)
        self._effort_pub = publisher(self, JOINT_EFFORT_COMMAND)
        self._internals_every: int = p["internals_every"]
        self._period_ns = round(self._period_s * _NS)
        self._internals_pub = optional_publisher(self, CONTROLLER_INTERNALS, self._internals_every)
        self._thrusters_pub = publisher(self, THRUSTER_COMMAND) if self._thrusters else None
        self._effort_array_pub = (
            publisher(self, JOINT_EFFORT_ARRAY) if p["joint_effort_array"] else None
        )
        diagnostics_pub = publisher(self, DIAGNOSTICS)
        self._health = diag.Health(
            self.get_name(), diagnostics_pub.publish, partial(now_stamp, self), self._values
        )
        self._health.set_condition(
            diag.Level.OK,
            "waiting for state and references"
            if self._armed
            else "disarmed: zero commands until ~/arm",
        )
        self.create_service(SetBool, "~/arm", self._on_arm)
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(p["diagnostics_period_s"], self._health.report_period, clock=steady)
        self._time_jump = on_backward_jump(self, self._on_time_jump)  # keep the handle
        if self._realtime:
            self._setup_realtime()
        else:
            self._setup_lockstep()
        self.get_logger().info(
            f"{p['controller']} controller ({p['mode']}) on '{self._scenario.name}' "
            f"at {self._scenario.control_rate_hz} Hz"
        )

    def _on_parameters(self, candidate: dict[str, Any]) -> None:
        """A live change: build the new controller now (refused if it fails), use it next step;
        the failsafe's hold takes its new gains and effort limit at once (same hold position)."""
        pending = controller_from_parameters(self._scenario, candidate)
        hold = joint_hold_from_parameters(self._scenario, candidate)
        hold.q_hold = self._hold.q_hold
        self._pending, self._hold = pending, hold

    def _on_arm(self, request: Any, response: Any) -> Any:
        """~/arm: data true arms (the controller restarts from rest), false disarms (τ = 0)."""
        armed = bool(request.data)
        if armed and not self._armed:
            self._controller.reset()
            self._hold.release()
            self._last_t_ns = None
        if armed != self._armed:
            self._armed = armed
            state = "armed" if armed else "disarmed: zero commands until ~/arm"
            self.get_logger().warning(state)
            self._health.set_condition(diag.Level.OK, state)
        response.success = True
        response.message = "armed" if armed else "disarmed"
        return response

    def _on_time_jump(self) -> None:
        """The clock went back (a new run, a replay restarted): start again from nothing."""
        self.get_logger().warning("the clock jumped back: controller reset")
        if self._realtime:
            self._loop.reset()
            self._reference_matcher.clear()
            self._commands.clear()
        else:
            self._answers.reset()
            self._state_matcher.clear()
            self._reference_matcher.clear()
            self._step_matcher.clear()
        self._last_t_ns = None
        self._controller.reset()

    # --- lockstep --------------------------------------------------------------------------------

    def _setup_lockstep(self) -> None:
        self._answers = AnswerCache(max_ahead_ns=_MAX_AHEAD_STEPS * round(self._period_s * _NS))
        self._state_matcher = StampMatcher(2)
        self._reference_matcher = StampMatcher(3)
        self._step_matcher = StampMatcher(2)
        for slot, topic in enumerate((ODOMETRY, JOINT_STATES)):
            subscription(self, topic, self._lockstep_state(slot))
        for slot, topic in enumerate((VEHICLE_REFERENCE, JOINT_REFERENCE, EE_REFERENCE)):
            subscription(self, topic, self._lockstep_reference(slot))
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(_LOCKSTEP_WATCH_PERIOD_S, self._watch_lockstep, clock=steady)

    def _lockstep_state(self, slot: int) -> Any:
        def callback(msg: Any) -> None:
            key = stamp_key(msg.header.stamp)
            if not self._admitted(key):
                return
            pair = self._state_matcher.add(slot, key, msg)
            if pair is None:
                return
            try:
                state = state_from_messages(pair[0], pair[1], self._joint_names, self._frames)
            except MessageError as error:
                self._reject(str(error))
                return
            self._latest_state = state
            step = self._step_matcher.add(0, key, state)
            if step is not None:
                self._lockstep_step(key, pair[0].header.stamp, step[0], step[1])

        return callback

    def _lockstep_reference(self, slot: int) -> Any:
        def callback(msg: Any) -> None:
            key = stamp_key(msg.header.stamp)
            if not self._admitted(key):
                return
            triple = self._reference_matcher.add(slot, key, msg)
            if triple is None:
                return
            try:
                reference = reference_from_messages(*triple, self._joint_names)
            except MessageError as error:
                self._reject(str(error))
                return
            step = self._step_matcher.add(1, key, reference)
            if step is not None:
                self._lockstep_step(key, triple[0].header.stamp, step[0], step[1])

        return callback

    def _admitted(self, key: int) -> bool:
        """Whether a message of stamp ``key`` may join its stamp's set. One older than the last
        answer is dropped, one too far ahead refused, both counted: their partners never come
        (or come too late), so they would wait in the join unseen."""
        if self._answers.older(key):
            return False
        if self._answers.too_far_ahead(key, now_ns(self)):
            self._reject(ahead_reason(key))
            return False
        return True

    def _lockstep_step(
        self, key: int, stamp: Any, state: UvmsState, reference: ControlReference
    ) -> None:
        """τ for the state and reference of one stamp (or the cached answer of that stamp)."""
        verdict = self._answers.classify(key, now_ns(self))
        if verdict is Verdict.REPEAT:
            self._publish(self._answers.answer)
            return
        if verdict is not Verdict.NEW:  # OLD, or AHEAD (not seen: refused on arrival already)
            return
        if not self._armed:
            self._answers.store(key, self._publish_tau(self._zero_tau, stamp))
            return
        _, answer = self._step(key, stamp, state, reference, None)
        self._answers.store(key, answer)

    def _watch_lockstep(self) -> None:
        """No complete input set for input_timeout_s of wall time: report STALE (only)."""
        age = time.monotonic() - self._last_command
        if age > self._params["input_timeout_s"] and not self._inputs_stale:
            self._inputs_stale = True
            self._health.set_condition(
                diag.Level.STALE, f"no state and references of one stamp for {age:.2f} s"
            )

    # --- real time -------------------------------------------------------------------------------

    def _setup_realtime(self) -> None:
        p = self._params
        tolerance = round(p["future_stamp_tolerance_s"] * _NS)
        self._odometry: LatestInput[tuple[np.ndarray, ...]] = LatestInput(
            ODOMETRY.name, round(p["odometry_timeout_s"] * _NS), tolerance
        )
        self._joints: LatestInput[tuple[np.ndarray, ...]] = LatestInput(
            JOINT_STATES.name, round(p["joint_states_timeout_s"] * _NS), tolerance
        )
        self._reference: LatestInput[ControlReference] = LatestInput(
            "references", round(p["reference_timeout_s"] * _NS), tolerance
        )
        self._loop = RealtimeLoop(
            (self._odometry, self._joints, self._reference), self._period_s, p["step_trigger"]
        )
        self._reference_matcher = StampMatcher(3)
        self._commands = CommandHistory(6 + len(self._joint_names))
        self._predictor = StatePredictor(
            Dynamics(self._scenario.nominal_description()), max_step_s=self._period_s
        )
        self._actuation_delay_ns = round(p["actuation_delay_s"] * _NS)
        self._latency = RollingStats()  # odometry received -> command published [s]
        self._compute = RollingStats()  # step start -> command published [s]
        subscription(self, ODOMETRY, self._realtime_odometry, latest=True)
        subscription(self, JOINT_STATES, self._realtime_joints, latest=True)
        references = (VEHICLE_REFERENCE, JOINT_REFERENCE, EE_REFERENCE)
        for slot, topic in enumerate(references):
            subscription(self, topic, self._realtime_reference(slot), latest=True)
        self._inputs = (CLOCK, ODOMETRY, JOINT_STATES, *references)  # input_publishers
        report_once_matched(self, self._inputs, self._health.report)
        # The timer steps (step_trigger: timer) or, with an input trigger, watches for staleness
        # so that the failsafe goes out even when the trigger input stops.
        self.create_timer(self._period_s, self._realtime_timer)
        cpus = cpu_list(p["cpu_affinity"])
        for refusal in apply_scheduling(p["realtime_priority"], cpus):
            self.get_logger().warning(refusal)

    def _realtime_odometry(self, msg: Any) -> None:
        now = now_ns(self)
        try:
            value = vehicle_from_odometry(msg, self._frames)
        except MessageError as error:
            self._odometry.reject("contract", str(error))
            self._reject(str(error))
            return
        if not self._offer(self._odometry, value, msg, now):
            return
        if self._loop.triggered_by(ODOMETRY.name):
            self._realtime_step(now)

    def _realtime_joints(self, msg: Any) -> None:
        now = now_ns(self)
        try:
            value = joints_from_msg(msg, self._joint_names)
        except MessageError as error:
            self._joints.reject("contract", str(error))
            self._reject(str(error))
            return
        if not self._offer(self._joints, value, msg, now):
            return
        if self._loop.triggered_by(JOINT_STATES.name):
            self._realtime_step(now)

    def _realtime_reference(self, slot: int) -> Any:
        def callback(msg: Any) -> None:
            triple = self._reference_matcher.add(slot, stamp_key(msg.header.stamp), msg)
            if triple is None:
                return
            try:
                reference = reference_from_messages(*triple, self._joint_names)
            except MessageError as error:
                self._reference.reject("contract", str(error))
                self._reject(str(error))
                return
            self._offer(self._reference, reference, triple[0], now_ns(self))

        return callback

    def _offer(self, item: LatestInput, value: Any, msg: Any, now: int) -> bool:
        offered = item.offer_when_running(value, stamp_key(msg.header.stamp), now)
        if offered or offered is None:  # None: no /clock yet, nothing adopted, nothing refused
            return bool(offered)
        self._reject(item.last_refusal)
        return False

    def _realtime_timer(self) -> None:
        now = now_ns(self)
        if not self._armed:
            self._publish_tau(self._zero_tau, nanoseconds_to_stamp(now))
            self._commands.add(now + self._actuation_delay_ns, self._zero_tau)
        elif self._loop.timer_due(now):
            self._realtime_step(now)

    def _realtime_step(self, now: int) -> None:
        """One real-time step at ``now`` [ns]: τ for the newest inputs, or the failsafe."""
        if not self._armed:
            return  # the timer publishes τ = 0 every period
        tick = self._loop.tick(now)
        if tick.stale:
            self._failsafe("; ".join(tick.stale), now)
            return
        odometry, joints, reference = tick.samples
        p, quat, nu = odometry.value
        q, q_dot = joints.value
        measured = UvmsState(p, quat, q, nu, q_dot)
        state = align_joints(measured, joints.stamp_ns, odometry.stamp_ns)
        self._latest_state = state
        t_act = now + self._actuation_delay_ns
        target = reference.value
        if self._params["delay_compensation"]:
            state, target = compensate_delay(
                self._predictor,
                self._commands,
                measured,
                odometry.stamp_ns,
                target,
                reference.stamp_ns,
                t_act,
                joints.stamp_ns,
            )
        output, _ = self._step(now, nanoseconds_to_stamp(now), state, target, tick.dt_s)
        self._commands.add(t_act, output.tau)
        published = now_ns(self)
        self._latency.add((published - odometry.received_ns) / _NS)
        self._compute.add((published - now) / _NS)

    def _failsafe(self, reason: str, now: int) -> None:
        """Zero wrench and the joints held, every control period while an input is stale."""
        if not self._inputs_stale:
            self._inputs_stale = True
            self._stale_since_ns = now
            reason = f"{reason}: failsafe (zero wrench, joints held)"
            self.get_logger().warning(reason)
            self._health.set_condition(diag.Level.STALE, reason)
            if self._latest_state is not None:
                self._hold.hold(self._latest_state)
        self._failsafe_periods += 1
        tau = self._hold.tau(self._latest_state)
        self._publish_tau(tau, nanoseconds_to_stamp(now))
        self._commands.add(now + self._actuation_delay_ns, tau)

    # --- one step, both modes --------------------------------------------------------------------

    def _step(
        self,
        t_ns: int,
        stamp: Any,
        state: UvmsState,
        reference: ControlReference,
        dt: float | None,
    ) -> tuple[ControlOutput, tuple[Any, ...]]:
        """τ = controller.update(...), published stamped ``stamp``; the output and messages."""
        if self._pending is not None:
            self._controller, self._pending = self._pending, None
        if self._inputs_stale:
            self._inputs_stale = False
            if self._realtime:
                spell_s = (t_ns - self._stale_since_ns) / _NS
                restart = spell_s > self._params["restart_after_s"]
                if restart:
                    self._controller.reset()
                self._hold.release()
                what = "restarted" if restart else "resumed"
                self.get_logger().info(f"inputs are back after {spell_s:.2f} s: controller {what}")
            self._health.set_condition(diag.Level.OK, "running")
        output = self._controller.update(state, reference, dt)
        if not output.valid:
            self._invalid += 1
            self._health.event(
                diag.Level.WARN, f"invalid controller output at t = {t_ns / _NS}: failsafe τ = 0"
            )
        answer: tuple[Any, ...] = self._publish_tau(output.tau, stamp)
        pub = self._internals_pub
        if pub is not None and published_at(round(t_ns / self._period_ns), self._internals_every):
            try:  # after the commands: the plant waits for those only
                internals = self._internals(output, stamp)
            except MessageError as error:
                self._invalid += 1
                self._health.event(diag.Level.WARN, f"internals not published: {error}")
            else:
                pub.publish(internals)
                answer = (*answer, (pub, internals))
        self._last_t_ns = t_ns
        self._last_command = time.monotonic()
        self._steps += 1
        if self._steps == 1:
            self._health.set_condition(diag.Level.OK, "running")
        return output, answer

    def _internals(self, output: ControlOutput, stamp: Any) -> Any:
        """controller/internals: s[i], e[i], saturated[i] (0/1) and valid (0/1)."""
        sizes = (output.sliding.size, output.error.size, output.saturated.size)
        if sizes != self._internal_sizes:
            self._internal_sizes = sizes
            self._internal_names = (
                *(f"s[{i}]" for i in range(output.sliding.size)),
                *(f"e[{i}]" for i in range(output.error.size)),
                *(f"saturated[{i}]" for i in range(output.saturated.size)),
                "valid",
            )
        values = np.concatenate(
            (output.sliding, output.error, output.saturated, (float(output.valid),))
        )
        return named_values_to_msg(
            self._internal_names, values, stamp, topic=CONTROLLER_INTERNALS.name
        )

    def _publish_tau(self, tau: np.ndarray, stamp: Any) -> tuple[tuple[Any, Any], ...]:
        """Publish τ (6+n,) as the two command messages stamped ``stamp``, and as the enabled
        hardware commands (per thruster, joint effort array); the (publisher, message) pairs."""
        wrench, effort = tau_to_messages(tau, self._joint_names, stamp, self._frames)
        answer: tuple[tuple[Any, Any], ...] = (
            (self._wrench_pub, wrench),
            (self._effort_pub, effort),
        )
        if self._thrusters_pub is not None:
            commands = self._thrusters.commands(tau[:6])
            answer += (
                (self._thrusters_pub, array_to_msg(commands, "thrusters", THRUSTER_COMMAND.name)),
            )
        if self._effort_array_pub is not None:
            efforts = array_to_msg(tau[6:], "joints", JOINT_EFFORT_ARRAY.name)
            answer += ((self._effort_array_pub, efforts),)
        self._publish(answer)
        return answer

    @staticmethod
    def _publish(answer: tuple[tuple[Any, Any], ...]) -> None:
        for pub, msg in answer:
            pub.publish(msg)

    # --- diagnostics -----------------------------------------------------------------------------

    def _reject(self, reason: str) -> None:
        self._rejected += 1
        self._last_rejection = reason
        self._health.event(diag.Level.WARN, f"rejected: {reason}")

    def _values(self) -> dict[str, object]:
        values: dict[str, object] = {
            diag.MODE: self._params["mode"],
            "armed": self._armed,
            diag.SIM_TIME: (self._last_t_ns or 0) / _NS,
            diag.STEPS: self._steps,
            diag.REJECTED: self._rejected,
            diag.INVALID_OUTPUTS: self._invalid,
            diag.FAILSAFE: self._inputs_stale and self._realtime,
            diag.FAILSAFE_COUNT: self._failsafe_periods,
            diag.INPUT_AGE: time.monotonic() - self._last_command,
            diag.COMMAND_READERS: min(
                pub.get_subscription_count()
                for pub in (self._wrench_pub, self._effort_pub, self._internals_pub)
                if pub is not None
            ),
            "controller": self._params["controller"],
        }
        if self._realtime:
            values.update(self._loop.summary())
            values[diag.INPUT_PUBLISHERS] = fewest_publishers(self, self._inputs)
            values.update(self._latency.summary("sense_to_command"))
            values.update(self._compute.summary("compute"))
        else:
            values["repeated_steps"] = self._answers.repeated
            values[diag.DROPPED_OLD] = self._answers.old
            values[diag.REFUSED_AHEAD] = self._answers.ahead
            values[diag.INCOMPLETE_STAMPS] = sum(
                matcher.dropped
                for matcher in (self._state_matcher, self._reference_matcher, self._step_matcher)
            )
        if self._last_rejection:
            values[diag.LAST_REJECTION] = self._last_rejection
        return values


def main(args: list[str] | None = None) -> None:
    """Run the controller node until SIGINT or SIGTERM (``--help``: its parameters)."""
    run_node(ControllerNode, NODE_NAME, PARAMETERS, args, summary=__doc__.split("\n\n")[0])
