"""The plant under faults (issue 11): a flood of foreign command stamps in lockstep, stale or
future commands in real time, a diverging simulation.

A flood never displaces a real command in lockstep; a real-time command older than
``command_timeout_s`` (now - its stamp) or stamped ahead of the plant's clock is never applied;
a diverging state stops the run (ERROR "aborted: diverged: ...", exit code 1) before it is
published.
"""

from __future__ import annotations

import os
import threading
from pathlib import Path
from typing import Any

import numpy as np
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter

from msg_defs.convert import nanoseconds_to_stamp, tau_to_messages
from msg_defs.topics import JOINT_EFFORT_COMMAND, ODOMETRY, WRENCH_COMMAND
from uvms_controller.node import ControllerNode
from uvms_model.scenario import load_scenario, scenario_path
from uvms_planner.node import PlannerNode
from uvms_plant.node import ABORTED_EXIT_CODE, PlantNode
from uvms_ros import diagnostics as diag
from uvms_ros.endpoints import publisher, subscription
from uvms_ros.matching import stamp_key
from uvms_ros.process import END_SIGNAL

JOINTS = load_scenario(scenario_path("paper_arc")).description.arm_joints
DT_NS = 10_000_000


class Flooder(Node):
    """On each of the first ``floods`` states the plant publishes (a step's odometry), ``count``
    command pairs with stamps that are not a step's (the state's stamp + 1 .. + count ns): they
    reach the plant's queues around the real commands of that step."""

    def __init__(self, count: int, floods: int, **kwargs: Any):
        super().__init__("test_flooder", **kwargs)
        self.count, self.floods = count, floods
        self.sent = 0
        self.flooded: list[int] = []  # the stamps [ns] of the states flooded, once sent
        self._wrench = publisher(self, WRENCH_COMMAND)
        self._effort = publisher(self, JOINT_EFFORT_COMMAND)
        subscription(self, ODOMETRY, self._on_state)

    def _on_state(self, msg: Any) -> None:
        key = stamp_key(msg.header.stamp)
        if len(self.flooded) >= self.floods or key in self.flooded:
            return  # enough floods, or a re-published state
        tau = np.full(9, 50.0)
        for i in range(self.count):
            stamp = nanoseconds_to_stamp(key + 1 + i)  # never a step's stamp
            wrench, effort = tau_to_messages(tau, JOINTS, stamp)
            self._wrench.publish(wrench)
            self._effort.publish(effort)
        self.sent += self.count
        self.flooded.append(key)


def test_a_flood_of_foreign_stamps_never_displaces_a_real_command_in_lockstep(ros: Any) -> None:
    listener = ros.listen("odometry")
    plant = ros.add(
        PlantNode(
            context=ros.context,
            parameter_overrides=[
                # longer than it takes: the run is ended (END_SIGNAL) once the floods are out. A
                # flood is slow and, in its own thread, the flooder falls behind the plant's states
                # by a machine-dependent amount (a 2 s run saw two floods on CI)
                Parameter("duration_s", value=60.0),
                Parameter("exit_on_finish", value=False),
                # a flooded step takes long (the plant takes and drops 2000 messages of it, in
                # one process with the flooder): wait long, so that only a lost command misses
                Parameter("step_timeout_s", value=30.0),
                Parameter("max_missed_steps", value=1),  # a displaced command: abort
            ],
        )
    )
    ros.add(PlannerNode(context=ros.context))
    ros.add(
        ControllerNode(
            context=ros.context, parameter_overrides=[Parameter("auto_arm", value=True)]
        )
    )
    flooder = Flooder(1000, 3, context=ros.context)
    executor = SingleThreadedExecutor(context=ros.context)  # another thread, as another process
    executor.add_node(flooder)
    thread = threading.Thread(target=executor.spin, daemon=True)
    thread.start()

    def steps_past_the_last_flood() -> int:
        states = listener.by_stamp("odometry")
        return sum(1 for key in states if key > flooder.flooded[-1])

    try:
        ros.spin_until(lambda: len(flooder.flooded) == 3, 60.0, "three floods")
        # the flooded commands reach the plant around its next steps: let 20 more go by
        ros.spin_until(lambda: steps_past_the_last_flood() >= 20, 60.0, "20 steps after them")
        os.kill(os.getpid(), END_SIGNAL)  # the plant's graceful end (the runner's stop)
        ros.spin_until(plant.done.done, 60.0, "the end of the run")
    finally:
        executor.shutdown()
        thread.join(timeout=5.0)
        flooder.destroy_node()
    assert plant.done.result() == 0
    ros.spin_until(
        lambda: listener.has_status("uvms_plant", diag.run_finished), 10.0, "'finished'"
    )
    values = diag.status_values(listener.last_status("uvms_plant"))
    assert values[diag.MISSED_STEPS] == "0"
    assert flooder.sent == 3 * 1000  # three steps flooded
    assert int(values["ignored_commands"]) >= 1000  # the flood was heard, and dropped


def _huge_current(tmp_path: Path) -> Path:
    path = tmp_path / "huge_current.yaml"
    path.write_text(
        "extends: paper_arc\nname: huge_current\nduration_s: 5.0\n"
        "disturbances:\n  current:\n    velocity_ned_m_s: [100.0, 0.0, 0.0]\n"
    )
    return path


def test_a_diverging_lockstep_run_aborts_before_a_runaway_state_is_published(
    ros: Any, tmp_path: Path
) -> None:
    listener = ros.listen("odometry")
    scenario = str(_huge_current(tmp_path))
    plant = ros.add(
        PlantNode(
            context=ros.context,
            parameter_overrides=[
                Parameter("scenario", value=scenario),
                Parameter("exit_on_finish", value=False),
            ],
        )
    )
    ros.add(
        PlannerNode(
            context=ros.context, parameter_overrides=[Parameter("scenario", value=scenario)]
        )
    )
    ros.add(
        ControllerNode(
            context=ros.context,
            parameter_overrides=[
                Parameter("scenario", value=scenario),
                Parameter("auto_arm", value=True),
            ],
        )
    )
    ros.spin_until(plant.done.done, 120.0, "the run to abort")
    assert plant.done.result() == ABORTED_EXIT_CODE

    def aborted() -> bool:
        status = listener.last_status("uvms_plant")
        return status is not None and diag.run_aborted(status)

    ros.spin_until(aborted, 10.0, "ERROR 'aborted' on /diagnostics")
    message = listener.last_status("uvms_plant").message
    assert message.startswith("aborted: diverged: ") and "\n" not in message
    ros.spin_for(0.3)
    speeds = [
        np.linalg.norm([m.twist.twist.linear.x, m.twist.twist.linear.y, m.twist.twist.linear.z])
        for m in listener.messages["odometry"]
    ]
    # step 0 (maybe re-published) and no state beyond max_linear_speed_m_s (here 1e14 m/s at 10 ms)
    assert speeds and max(speeds) <= 20.0


class StaleCommands(Node):
    """Answers every state with a command pair stamped ``age_ns`` before the state's stamp."""

    def __init__(self, age_ns: int, **kwargs: Any):
        super().__init__("test_stale_commands", **kwargs)
        self.age_ns = age_ns
        self._wrench = publisher(self, WRENCH_COMMAND)
        self._effort = publisher(self, JOINT_EFFORT_COMMAND)
        subscription(self, ODOMETRY, self._on_state, latest=True)

    def _on_state(self, msg: Any) -> None:
        key = stamp_key(msg.header.stamp) - self.age_ns
        if key >= 0:
            wrench, effort = tau_to_messages(np.full(9, 20.0), JOINTS, nanoseconds_to_stamp(key))
            self._wrench.publish(wrench)
            self._effort.publish(effort)


def _realtime_plant(ros: Any, *overrides: Parameter) -> PlantNode:
    """A real-time plant whose clock starts at once (no graph to hear it), ``overrides`` on top."""
    parameters = [
        Parameter("mode", value="realtime"),
        Parameter("exit_on_finish", value=False),
        Parameter("realtime_priority", value=0),
        Parameter("start_when_heard", value=False),
        *overrides,
    ]
    return ros.add(PlantNode(context=ros.context, parameter_overrides=parameters))


def test_a_realtime_command_older_than_the_timeout_is_never_applied(ros: Any) -> None:
    listener = ros.listen("plant/thrusters")
    plant = _realtime_plant(ros, Parameter("command_timeout_s", value=0.25))
    ros.add(StaleCommands(5 * 1_000_000_000, context=ros.context))  # 5 s old on arrival

    def refused() -> int:
        status = listener.last_status("uvms_plant")
        values = {} if status is None else diag.status_values(status)
        return int(values.get("commands_refused_stamp_older_than_command_timeout_s", 0))

    ros.spin_until(lambda: refused() >= 10, 30.0, "refused stale commands on /diagnostics")
    status = listener.last_status("uvms_plant")
    assert diag.status_level(status) == diag.Level.STALE
    assert int(diag.status_values(status)[diag.REJECTED]) >= 10
    assert "s old" in diag.status_values(status)[diag.LAST_REJECTION]
    thrusts = [np.array(m.effort) for m in listener.messages["plant/thrusters"]]
    assert thrusts and not any(np.any(thrust) for thrust in thrusts)
    assert plant._realtime.commands.accepted == 0


def test_a_realtime_run_ended_by_end_signal_finishes_at_its_next_control_instant(
    ros: Any,
) -> None:
    """END_SIGNAL (the runner's stop) to a real-time plant: the run finishes at its next control
    instant as at the end of its duration (exit code 0, "finished", ``run_steps`` the steps run,
    that step's state the last published)."""
    listener = ros.listen("odometry")
    plant = _realtime_plant(ros, Parameter("duration_s", value=60.0))  # no commands: failsafe
    ros.spin_until(lambda: len(listener.by_stamp("odometry")) >= 20, 30.0, "20 states")
    os.kill(os.getpid(), END_SIGNAL)
    ros.spin_until(plant.done.done, 10.0, "the end of the run")
    assert plant.done.result() == 0
    ros.spin_until(
        lambda: listener.has_status("uvms_plant", diag.run_finished), 10.0, "'finished'"
    )
    values = diag.status_values(listener.last_status("uvms_plant"))
    steps = int(values[diag.STEPS])
    assert values["run_steps"] == str(steps) and 20 <= steps < 6000
    ros.spin_until(
        lambda: max(listener.by_stamp("odometry")) == steps * 10_000_000, 10.0, "the last state"
    )
