"""Real time: planner and controller against drivers with stamps, rates and delays of their own.

A stand-in for two drivers publishes odometry at 50 Hz stamped 20 ms before it is sent (a
DVL/EKF delay) and joint states at 100 Hz with stamps of their own; the planner and controller
step on their own timers with the newest inputs (no stamp pairing), put out commands every control
period, report the inputs' ages, and refuse NaN and stamps far ahead without ever latching.

On sim time (use_sim_time, /clock from the test), a backward jump of /clock (a new run, a replay
restarted) resets both nodes: they take the new run's inputs instead of refusing them as older
than the ones they hold, and start again from them.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.parameter import Parameter

from msg_defs.convert import (
    clock_msg,
    reference_to_messages,
    state_to_messages,
    tau_from_messages,
)
from msg_defs.topics import (
    CLOCK,
    EE_REFERENCE,
    JOINT_REFERENCE,
    JOINT_STATES,
    ODOMETRY,
    VEHICLE_REFERENCE,
)
from uvms_controller.node import ControllerNode
from uvms_model.paths import ros_parameters
from uvms_model.scenario import load_scenario, scenario_path
from uvms_planner.node import PlannerNode
from uvms_planner.parameters import planner_from_parameters
from uvms_ros import diagnostics as diag
from uvms_ros.endpoints import publisher

SCENARIO = load_scenario(scenario_path("paper_arc"))
JOINTS = SCENARIO.description.arm_joints
# Generous staleness limits: the four nodes share one executor thread here, which a loaded
# machine starves for tenths of seconds; the limits themselves are tested in test/ros.
REALTIME = [
    Parameter("mode", value="realtime"),
    Parameter("realtime_priority", value=0),
    Parameter("cpu_affinity", value="all"),
    Parameter("odometry_timeout_s", value=1.0),
    Parameter("joint_states_timeout_s", value=1.0),
]
CONTROLLER = [
    *REALTIME,
    Parameter("reference_timeout_s", value=1.0),
    Parameter("auto_arm", value=True),
]


class Drivers(Node):
    """Odometry at 50 Hz, 20 ms old when sent, joint states at 100 Hz: the initial state."""

    def __init__(self, **kwargs: Any):
        super().__init__("test_drivers", **kwargs)
        self.odometry_on = True
        self.nan_to_send = 0  # how many odometry messages with a NaN to send next
        self.ahead_to_send = 0  # how many stamped 1000 s ahead
        self._odometry = publisher(self, ODOMETRY)
        self._joints = publisher(self, JOINT_STATES)
        self.create_timer(0.02, self._send_odometry)
        self.create_timer(0.01, self._send_joints)

    def _now(self, offset_s: float = 0.0) -> Any:
        return (self.get_clock().now() + Duration(seconds=offset_s)).to_msg()

    def _send_odometry(self) -> None:
        if not self.odometry_on:
            return
        ahead = 1000.0 if self.ahead_to_send else 0.0
        odometry, _ = state_to_messages(SCENARIO.initial_state, JOINTS, self._now(ahead - 0.02))
        if self.nan_to_send:
            odometry.pose.pose.position.z = math.nan
            self.nan_to_send -= 1
        elif self.ahead_to_send:
            self.ahead_to_send -= 1
        self._odometry.publish(odometry)

    def _send_joints(self) -> None:
        _, joints = state_to_messages(SCENARIO.initial_state, JOINTS, self._now(-0.003))
        self._joints.publish(joints)


def values(listener: Any, node: str) -> dict[str, str]:
    status = listener.last_status(node)
    return {} if status is None else diag.status_values(status)


def commands(listener: Any) -> list[np.ndarray]:
    efforts = listener.by_stamp("controller/joint_effort")
    return [
        tau_from_messages(wrench, efforts[key], JOINTS)
        for key, wrench in listener.by_stamp("controller/wrench").items()
        if key in efforts
    ]


def start(ros: Any) -> tuple[Drivers, Any]:
    listener = ros.listen(
        "planner/ee_reference",
        "controller/wrench",
        "controller/joint_effort",
        "controller/internals",
    )
    ros.add(PlannerNode(context=ros.context, parameter_overrides=REALTIME))
    ros.add(ControllerNode(context=ros.context, parameter_overrides=CONTROLLER))
    drivers = ros.add(Drivers(context=ros.context))
    ros.spin_until(
        lambda: len(listener.by_stamp("controller/internals")) >= 20, 30.0, "20 controlled steps"
    )
    return drivers, listener


def test_the_loop_closes_on_inputs_with_stamps_of_their_own(ros: Any) -> None:
    _, listener = start(ros)
    steps = listener.by_stamp("controller/internals")
    assert all(msg.position[-1] == 1.0 for msg in steps.values())  # "valid" of every step
    assert all(np.isfinite(tau).all() and np.any(tau != 0) for tau in commands(listener)[-10:])
    references = list(listener.by_stamp("planner/ee_reference"))
    assert len(references) >= 5 and references == sorted(references)
    latency = {"sense_to_command_p99_s", "step_period_p50_s"}  # a report after two steps
    ros.spin_until(lambda: latency <= values(listener, "uvms_controller").keys(), 5.0, "latency")
    report = values(listener, "uvms_controller")
    assert 0.015 < float(report["odometry_age_p50_s"]) < 1.0  # 20 ms delay + the wait
    assert 0.0 < float(report["joint_states_age_p50_s"]) < 1.0
    assert "sense_to_command_p99_s" in report and "step_period_p50_s" in report
    assert diag.status_level(listener.last_status("uvms_controller")) == diag.Level.OK


def test_failsafe_when_odometry_stops_and_control_when_it_returns(ros: Any) -> None:
    drivers, listener = start(ros)
    drivers.odometry_on = False
    ros.spin_until(
        lambda: values(listener, "uvms_controller").get(diag.FAILSAFE) == "true", 10.0, "failsafe"
    )
    status = listener.last_status("uvms_controller")
    assert diag.status_level(status) == diag.Level.STALE and "odometry" in status.message
    before = len(listener.by_stamp("controller/internals"))
    drivers.odometry_on = True
    ros.spin_until(
        lambda: len(listener.by_stamp("controller/internals")) >= before + 5, 20.0, "control"
    )


def test_nan_and_far_ahead_stamps_are_refused_counted_and_never_latch(
    ros: Any, message_numbers: Any
) -> None:
    drivers, listener = start(ros)
    # Several of each: a keep-last-1 input may see a newer sample replace one before it is read.
    drivers.nan_to_send = 5
    ros.spin_until(lambda: drivers.nan_to_send == 0, 5.0, "the NaN odometry to go out")
    drivers.ahead_to_send = 5

    def refused(node: str, reason: str) -> int:
        return int(values(listener, node).get(f"odometry_refused_{reason}", 0))

    ros.spin_until(
        lambda: all(
            refused(node, reason) >= 1
            for node in ("uvms_controller", "uvms_planner")
            for reason in ("contract", "stamp_ahead_of_the_clock")
        ),
        10.0,
        "both refusals in both nodes",
    )
    report = values(listener, "uvms_controller")
    assert 1 <= int(report["odometry_refused_contract"]) <= 5
    assert int(report[diag.REJECTED]) >= 2
    before = len(listener.by_stamp("controller/internals"))
    ros.spin_until(
        lambda: len(listener.by_stamp("controller/internals")) >= before + 10, 20.0, "control"
    )
    for name in ("controller/wrench", "controller/joint_effort", "planner/ee_reference"):
        for msg in listener.messages[name]:
            assert all(math.isfinite(v) for v in message_numbers(msg)), name


class SimDrivers(Node):
    """A simulation driven by the test: /clock in steps of 10 ms every 10 ms of wall time from
    ``t_s``, and odometry + joint states of ``state`` stamped 5 ms before it (with a
    ``reference``, the planner's three references too, stamped alike). Setting ``t_s`` back is a
    backward jump of /clock."""

    def __init__(self, t_s: float, state: Any, reference: Any = None, **kwargs: Any):
        super().__init__("test_sim_drivers", **kwargs)
        self.t_s, self.state, self.reference = t_s, state, reference
        self._clock_pub = publisher(self, CLOCK)
        topics = (ODOMETRY, JOINT_STATES, VEHICLE_REFERENCE, JOINT_REFERENCE, EE_REFERENCE)
        self._pubs = [publisher(self, topic) for topic in topics]
        self.create_timer(0.01, self._tick)

    def _tick(self) -> None:
        self.t_s += 0.01
        self._clock_pub.publish(clock_msg(self.t_s))
        stamp = self.t_s - 0.005
        messages = state_to_messages(self.state, JOINTS, stamp)
        if self.reference is not None:
            messages += reference_to_messages(self.reference, JOINTS, stamp)
        for pub, msg in zip(self._pubs, messages, strict=False):
            pub.publish(msg)


SIM_TIME = Parameter("use_sim_time", value=True)
RUN_1_S = 10.0  # /clock of the first run; the second starts at 0 [s]
MOVED = dataclasses.replace(
    SCENARIO.initial_state, p=SCENARIO.initial_state.p + np.array([1.0, 0.0, 0.0])
)
OUT_OF_ORDER = "odometry_refused_stamp_older_than_the_latest"  # uvms_ros.inputs.OUT_OF_ORDER


def stamp_s(msg: Any) -> float:
    return msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9


def test_a_backward_jump_of_the_clock_restarts_the_realtime_planner(ros: Any) -> None:
    """After /clock goes back (a new run, here with the vehicle 1 m further north), the planner
    takes the new run's states, not refusing them as older than the one it holds, and starts
    its path again at the first: its vehicle reference starts where the vehicle now is."""
    listener = ros.listen("planner/vehicle_reference")
    ros.add(PlannerNode(context=ros.context, parameter_overrides=[*REALTIME, SIM_TIME]))
    drivers = ros.add(SimDrivers(RUN_1_S, SCENARIO.initial_state, context=ros.context))

    def references(run_2: bool) -> list[np.ndarray]:
        return [
            np.array([m.pose.pose.position.x, m.pose.pose.position.y, m.pose.pose.position.z])
            for m in listener.messages["planner/vehicle_reference"]
            if (stamp_s(m) < RUN_1_S) == run_2
        ]

    ros.spin_until(lambda: len(references(run_2=False)) >= 5, 30.0, "run 1's references")
    assert np.linalg.norm(references(run_2=False)[0] - SCENARIO.initial_state.p) < 0.05
    drivers.t_s, drivers.state = 0.0, MOVED  # the clock jumps back: a new run starts at t = 0
    ros.spin_until(
        lambda: any(np.linalg.norm(p - MOVED.p) < 0.05 for p in references(run_2=True)),
        30.0,
        "a reference of run 2 at the moved vehicle",
    )
    assert int(values(listener, "uvms_planner").get(OUT_OF_ORDER, 0)) == 0


def test_a_backward_jump_of_the_clock_restarts_the_realtime_controller(ros: Any) -> None:
    """After /clock goes back (a new run, the vehicle 1 m from the reference it is given), the
    controller takes the new run's inputs instead of refusing them as older than the ones it
    holds: its position error goes from zero (run 1: the vehicle on its reference) to 1 m."""
    planner = planner_from_parameters(SCENARIO, ros_parameters("uvms_planner"))
    reference = planner.update(0.0, SCENARIO.initial_state).reference
    listener = ros.listen("controller/internals")
    ros.add(ControllerNode(context=ros.context, parameter_overrides=[*CONTROLLER, SIM_TIME]))
    drivers = ros.add(SimDrivers(RUN_1_S, SCENARIO.initial_state, reference, context=ros.context))

    def position_errors(run_2: bool) -> list[float]:
        """|e[0:3]| of each valid step of a run [m]."""
        errors = []
        for msg in listener.messages["controller/internals"]:
            named = dict(zip(msg.name, msg.position, strict=True))
            if named["valid"] == 1.0 and (stamp_s(msg) < RUN_1_S) == run_2:
                errors.append(float(np.linalg.norm([named[f"e[{i}]"] for i in range(3)])))
        return errors

    ros.spin_until(lambda: len(position_errors(run_2=False)) >= 5, 30.0, "run 1's steps")
    assert max(position_errors(run_2=False)) < 0.05
    drivers.t_s, drivers.state = 0.0, MOVED  # the clock jumps back: a new run starts at t = 0
    ros.spin_until(
        lambda: any(abs(e - 1.0) < 0.05 for e in position_errors(run_2=True)),
        30.0,
        "a step of run 2 with the vehicle 1 m off",
    )
    assert int(values(listener, "uvms_controller").get(OUT_OF_ORDER, 0)) == 0
