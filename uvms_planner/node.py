"""ROS 2 shell of the task-priority motion planner (uvms_planner.priority).

In: ``odometry`` and ``joint_states`` (the measured state; from the plant or a real vehicle
bridge, never ``plant/*``). Out: ``planner/vehicle_reference``, ``planner/joint_reference``,
``planner/ee_reference`` (the ControlReference) and ``planner/internals`` (PlannerOutput.internals:
EE task error, fuzzy memberships and rule activations, α_JL, α_VA, β, secondary-task errors,
velocity scale; every ``internals_every`` control steps, 0 never and no publisher: a lighter
step, msg_defs.topics.OPTIONAL). A state that breaks the contract (NaN, Inf, wrong frame, size
or joints) or whose stamp is far ahead is refused, counted under its reason and reported on
/diagnostics; nothing is published for it, and no answer with NaN leaves the node.

``mode: lockstep``: the two inputs are paired by their identical stamp and the answer is stamped
with it. The planner's time is the state's stamp minus the stamp of the first state (0 in a
simulation); the first state also resets the integrated reference, as the library loop does. A
stamp answered already gets the same answer again (uvms_ros.answers; the plant re-publishes the
initial state until the first command arrives), an older one is dropped, one far ahead of the
clock or of the last answer refused. The watchdog reports STALE after ``input_timeout_s``.

``mode: realtime``: each input is its latest valid sample (uvms_ros.inputs); the node steps on
its own timer at the control rate (or on the arrival of ``step_trigger``), with dt measured from
the clock (on sim time it takes no input before the clock runs, uvms_ros.inputs.clock_started);
the planner's time is now minus the time of the first step. With
``delay_compensation`` the measured state is carried from its odometry stamp to now at its own
velocity. Outputs are stamped now. An input older than its limit stops the references (the
controller then goes to its failsafe) and reports STALE; the planner restarts at the state
when the inputs are back.

Arming and the path's start: the planner's time 0 is its first step after it is armed, and
that step's state starts the planner (TaskPriorityPlanner.start: the integrated reference there,
and with ``trajectory_anchor: ee_at_arming`` the scenario's path moved to start at that state's EE
pose, turned by the vehicle's heading change from the scenario's initial heading). ``auto_arm``
(the default, true: as in a simulation) arms it at start-up, so its first state starts the path;
false leaves it disarmed, publishing no reference (an armed controller then holds its failsafe)
until the service ``~/arm`` (std_srvs/SetBool) is called: ``data: true`` arms it (the path starts
at the next state), ``data: false`` disarms it (no references; arming again starts the path again,
from where the vehicle then is). On a vehicle: arm the controller, then the planner.

A live change of a gain builds a new planner, which takes over at the next state, restarted at
that state (its integrated reference and filters start again there), on the same placed path. A
backward jump of the node's clock resets the node: the path starts again at the next state.
"""

from __future__ import annotations

import time
from functools import partial
from typing import Any

from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from std_srvs.srv import SetBool

from msg_defs.convert import (
    MessageError,
    joints_from_msg,
    named_values_to_msg,
    nanoseconds_to_stamp,
    reference_to_messages,
    state_from_messages,
    vehicle_from_odometry,
)
from msg_defs.topics import (
    CLOCK,
    DIAGNOSTICS,
    EE_REFERENCE,
    JOINT_REFERENCE,
    JOINT_STATES,
    ODOMETRY,
    PLANNER_INTERNALS,
    VEHICLE_REFERENCE,
    published_at,
)
from uvms_model.prediction import align_joints, extrapolate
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
from uvms_ros.stepping import RealtimeLoop

from .parameters import NODE_NAME, PARAMETERS, planner_from_parameters
from .priority import TaskPriorityPlanner

_NS = 1_000_000_000
_MAX_AHEAD_STEPS = 3  # lockstep: a stamp more control periods past the last answer is refused


class PlannerNode(Node):
    """Publishes the reference ζ_r for the controller from the measured UVMS state."""

    def __init__(self, **kwargs: Any):
        super().__init__(NODE_NAME, **kwargs)  # kwargs: context, parameter_overrides (tests)
        self._params = declare_node_parameters(
            self, NODE_NAME, PARAMETERS, on_change=self._on_parameters
        )
        p = self._params
        self._scenario = load_scenario_parameter(p["scenario"])
        try:
            self._planner = planner_from_parameters(self._scenario, p.values)
        except ValueError as error:
            raise ParameterError("", str(error)) from None
        self._pending: TaskPriorityPlanner | None = None
        self._joint_names = self._scenario.description.arm_joints
        self._period_s = self._scenario.control_period_s
        self._realtime = p["mode"] == "realtime"
        self._frames = wire_frames(p.values)  # of odometry on the wire (ned or enu)

        self._t0_ns: int | None = None  # the planner's time origin [ns of stamps or the clock]
        self._last_t_ns: int | None = None
        self._internal_names: tuple[str, ...] = ()
        self._steps = 0
        self._rejected = 0
        self._invalid = 0
        self._last_rejection = ""
        self._last_input = time.monotonic()
        self._stale = False
        self._armed = bool(p["auto_arm"])

        self._internals_every: int = p["internals_every"]
        self._period_ns = round(self._period_s * _NS)
        self._internals_pub = optional_publisher(self, PLANNER_INTERNALS, self._internals_every)
        # The references, then the internals (when published at all): a cached answer is
        # re-published through these in order.
        self._answer_pubs = tuple(
            publisher(self, topic) for topic in (VEHICLE_REFERENCE, JOINT_REFERENCE, EE_REFERENCE)
        ) + ((self._internals_pub,) if self._internals_pub is not None else ())
        diagnostics_pub = publisher(self, DIAGNOSTICS)
        self._health = diag.Health(
            self.get_name(), diagnostics_pub.publish, partial(now_stamp, self), self._values
        )
        self._health.set_condition(
            diag.Level.OK,
            "waiting for the state" if self._armed else "disarmed: no references until ~/arm",
        )
        self.create_service(SetBool, "~/arm", self._on_arm)
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(p["diagnostics_period_s"], self._report, clock=steady)
        self._time_jump = on_backward_jump(self, self._on_time_jump)  # keep the handle
        if self._realtime:
            self._setup_realtime()
        else:
            self._answers = AnswerCache(
                max_ahead_ns=_MAX_AHEAD_STEPS * round(self._period_s * _NS)
            )
            self._state_matcher = StampMatcher(2)
            subscription(self, ODOMETRY, self._lockstep_input(0))
            subscription(self, JOINT_STATES, self._lockstep_input(1))
        self.get_logger().info(
            f"{p['method']} planner ({p['feedback']} feedback, {p['mode']}) on "
            f"'{self._scenario.name}' at {self._scenario.control_rate_hz} Hz"
        )

    def _on_parameters(self, candidate: dict[str, Any]) -> None:
        """A live change: build the new planner now (refused if it fails), use it next step."""
        self._pending = planner_from_parameters(self._scenario, candidate)

    def _on_arm(self, request: Any, response: Any) -> Any:
        """~/arm: data true arms (the path starts at the next state), false disarms."""
        armed = bool(request.data)
        if armed != self._armed:
            self._armed = armed
            self._t0_ns = None  # the next armed step starts the path
            if self._realtime:
                self._loop.reset()
            state = "armed: the path starts at the next state" if armed else "disarmed"
            self.get_logger().warning(state)
            self._health.set_condition(
                diag.Level.OK, state if armed else "disarmed: no references until ~/arm"
            )
        response.success = True
        response.message = "armed" if armed else "disarmed"
        return response

    def _on_time_jump(self) -> None:
        """The clock went back (a new run, a replay restarted): start again from nothing."""
        self.get_logger().warning("the clock jumped back: planner reset")
        if self._realtime:
            self._loop.reset()
        else:
            self._answers.reset()
            self._state_matcher.clear()
        self._t0_ns = self._last_t_ns = None

    # --- lockstep --------------------------------------------------------------------------------

    def _lockstep_input(self, slot: int) -> Any:
        def callback(msg: Any) -> None:
            key = stamp_key(msg.header.stamp)
            if self._answers.too_far_ahead(key, now_ns(self)):
                # before the join: its partner never comes, so it would wait there unseen
                self._reject(ahead_reason(key))
                return
            pair = self._state_matcher.add(slot, key, msg)
            if pair is not None:
                self._lockstep_state(pair[0], pair[1])

        return callback

    def _lockstep_state(self, odometry: Any, joints: Any) -> None:
        """One lockstep step: the reference for the state of one stamp."""
        stamp = odometry.header.stamp
        key = stamp_key(stamp)
        self._last_input = time.monotonic()
        try:  # validity first, so that a bad message is counted whatever its stamp
            measured = state_from_messages(odometry, joints, self._joint_names, self._frames)
        except MessageError as error:
            self._reject(str(error))
            return
        if not self._armed:
            return
        verdict = self._answers.classify(key, now_ns(self))
        if verdict is Verdict.REPEAT:
            for pub, msg in zip(self._answer_pubs, self._answers.answer, strict=False):
                pub.publish(msg)
            return
        if verdict is not Verdict.NEW:  # OLD, or AHEAD (not seen: refused on arrival already)
            return
        answer = self._step(key, stamp, measured, None)
        if answer:
            self._answers.store(key, answer)

    # --- real time -------------------------------------------------------------------------------

    def _setup_realtime(self) -> None:
        p = self._params
        tolerance = round(p["future_stamp_tolerance_s"] * _NS)
        self._odometry: LatestInput[tuple[Any, ...]] = LatestInput(
            ODOMETRY.name, round(p["odometry_timeout_s"] * _NS), tolerance
        )
        self._joints: LatestInput[tuple[Any, ...]] = LatestInput(
            JOINT_STATES.name, round(p["joint_states_timeout_s"] * _NS), tolerance
        )
        self._loop = RealtimeLoop(
            (self._odometry, self._joints), self._period_s, p["step_trigger"]
        )
        subscription(self, ODOMETRY, self._realtime_odometry, latest=True)
        subscription(self, JOINT_STATES, self._realtime_joints, latest=True)
        self._inputs = (CLOCK, ODOMETRY, JOINT_STATES)  # input_publishers on /diagnostics
        report_once_matched(self, self._inputs, self._health.report)
        self.create_timer(self._period_s, self._realtime_timer)
        for refusal in apply_scheduling(p["realtime_priority"], cpu_list(p["cpu_affinity"])):
            self.get_logger().warning(refusal)

    def _realtime_odometry(self, msg: Any) -> None:
        self._realtime_input(self._odometry, msg, lambda m: vehicle_from_odometry(m, self._frames))

    def _realtime_joints(self, msg: Any) -> None:
        self._realtime_input(self._joints, msg, lambda m: joints_from_msg(m, self._joint_names))

    def _realtime_input(self, item: LatestInput, msg: Any, convert: Any) -> None:
        now = now_ns(self)
        try:
            value = convert(msg)
        except MessageError as error:
            item.reject("contract", str(error))
            self._reject(str(error))
            return
        offered = item.offer_when_running(value, stamp_key(msg.header.stamp), now)
        if offered is None:  # no /clock yet: nothing adopted, nothing refused
            return
        if not offered:
            self._reject(item.last_refusal)
            return
        self._last_input = time.monotonic()
        if self._loop.triggered_by(item.name):
            self._realtime_step(now)

    def _realtime_timer(self) -> None:
        now = now_ns(self)
        if self._loop.timer_due(now):
            self._realtime_step(now)

    def _realtime_step(self, now: int) -> None:
        """One real-time step at ``now`` [ns]: the reference for the newest state."""
        if not self._armed:
            return
        tick = self._loop.tick(now)
        if tick.stale:
            if not self._stale:
                self._stale = True
                reason = "; ".join(tick.stale) + ": no references"
                self.get_logger().warning(reason)
                self._health.set_condition(diag.Level.STALE, reason)
            return
        odometry, joints = tick.samples
        p, quat, nu = odometry.value
        q, q_dot = joints.value
        state = align_joints(UvmsState(p, quat, q, nu, q_dot), joints.stamp_ns, odometry.stamp_ns)
        if self._params["delay_compensation"]:
            state = extrapolate(
                state, (now - odometry.stamp_ns) / _NS, self._planner.kinematics.model
            )
        if tick.dt_s is None and self._t0_ns is not None:  # back from stale inputs: restart
            self._planner.reset(state)
        self._step(now, nanoseconds_to_stamp(now), state, tick.dt_s)

    # --- one step, both modes --------------------------------------------------------------------

    def _step(self, t_ns: int, stamp: Any, measured: UvmsState, dt: float | None) -> tuple:
        """Plan for ``measured`` at t_ns, publish stamped ``stamp``; the messages sent."""
        if self._pending is not None:
            self._pending.follow_path_of(self._planner)
            self._planner, self._pending = self._pending, None
            self._planner.reset(measured)
        if self._t0_ns is None:
            self._t0_ns = t_ns
            self._planner.start(measured)
        try:
            plan = self._planner.update((t_ns - self._t0_ns) / _NS, measured, dt)
            references = reference_to_messages(plan.reference, self._joint_names, stamp)
        except (MessageError, ArithmeticError, ValueError) as error:
            self._invalid += 1
            self._health.event(diag.Level.ERROR, f"no reference for t = {t_ns / _NS}: {error}")
            return ()
        for pub, msg in zip(self._answer_pubs, references, strict=False):
            pub.publish(msg)
        answer: tuple = references
        if self._internals_pub is None or not published_at(
            round(t_ns / self._period_ns), self._internals_every
        ):
            return self._stepped(t_ns, answer)
        internals = plan.internals
        if len(internals) != len(self._internal_names):
            self._internal_names = tuple(internals)
        try:  # after the references: the controller does not wait for it
            internals_msg = named_values_to_msg(
                self._internal_names, list(internals.values()), stamp, topic=PLANNER_INTERNALS.name
            )
        except MessageError as error:
            self._invalid += 1
            self._health.event(diag.Level.WARN, f"internals not published: {error}")
        else:
            self._internals_pub.publish(internals_msg)
            answer = (*references, internals_msg)
        return self._stepped(t_ns, answer)

    def _stepped(self, t_ns: int, answer: tuple) -> tuple:
        """The step at t_ns is done: count it; its messages ``answer``."""
        self._last_t_ns = t_ns
        self._steps += 1
        if self._stale or self._steps == 1:
            self._stale = False
            self._health.set_condition(diag.Level.OK, "running")
        return answer

    # --- diagnostics -----------------------------------------------------------------------------

    def _reject(self, reason: str) -> None:
        self._rejected += 1
        self._last_rejection = reason
        self._health.event(diag.Level.WARN, f"rejected: {reason}")

    def _report(self) -> None:
        """The periodic report; in lockstep STALE when no state came for input_timeout_s."""
        age = time.monotonic() - self._last_input
        timeout = self._params["input_timeout_s"]
        if not self._realtime and age > timeout and not self._stale:
            self._stale = True
            self._health.set_condition(diag.Level.STALE, f"no state for {timeout} s")
        self._health.report_period()

    def _values(self) -> dict[str, object]:
        values: dict[str, object] = {
            diag.MODE: self._params["mode"],
            diag.SIM_TIME: (self._last_t_ns or 0) / _NS,
            diag.STEPS: self._steps,
            diag.REJECTED: self._rejected,
            diag.INVALID_OUTPUTS: self._invalid,
            diag.INPUT_AGE: time.monotonic() - self._last_input,
            "method": self._params["method"],
            "armed": self._armed,
        }
        if self._realtime:
            values.update(self._loop.summary())
            values[diag.INPUT_PUBLISHERS] = fewest_publishers(self, self._inputs)
        else:
            values["repeated_states"] = self._answers.repeated
            values[diag.DROPPED_OLD] = self._answers.old
            values[diag.REFUSED_AHEAD] = self._answers.ahead
            values[diag.INCOMPLETE_STAMPS] = self._state_matcher.dropped
        if self._last_rejection:
            values[diag.LAST_REJECTION] = self._last_rejection
        return values


def main(args: list[str] | None = None) -> None:
    """Run the planner node until SIGINT or SIGTERM (``--help``: its parameters)."""
    run_node(PlannerNode, NODE_NAME, PARAMETERS, args, summary=__doc__.split("\n\n")[0])
