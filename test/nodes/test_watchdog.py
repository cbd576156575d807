"""Real time: the controller's input watchdog and the plant's command timeout.

When the references stop, the controller publishes the failsafe (zero wrench, the joints held by
uvms_controller.failsafe on the last state) and reports it on /diagnostics; when they come back it
controls again and reports OK. The plant in real time integrates with the failsafe while no fresh
command pair is there.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
import pytest
import yaml
from rclpy.node import Node
from rclpy.parameter import Parameter

from msg_defs.convert import (
    reference_to_messages,
    state_to_messages,
    tau_from_messages,
    tau_to_messages,
)
from msg_defs.topics import (
    EE_REFERENCE,
    JOINT_EFFORT_COMMAND,
    JOINT_REFERENCE,
    JOINT_STATES,
    ODOMETRY,
    VEHICLE_REFERENCE,
    WRENCH_COMMAND,
)
from uvms_controller.node import ControllerNode
from uvms_controller.parameters import joint_hold_from_parameters
from uvms_model.paths import ros_parameters
from uvms_model.scenario import load_scenario, scenario_path
from uvms_planner.parameters import planner_from_parameters
from uvms_plant.node import PlantNode
from uvms_ros import diagnostics as diag
from uvms_ros.endpoints import publisher

SCENARIO = load_scenario(scenario_path("paper_arc"))
JOINTS = SCENARIO.description.arm_joints


class Bridge(Node):
    """Stands in for a vehicle and a planner in real time: state and references every 20 ms of
    wall time, stamped with the bridge's clock (as drivers do)."""

    def __init__(self, **kwargs: Any):
        super().__init__("test_bridge", **kwargs)
        self.send_references = True
        self._pubs = [
            publisher(self, topic)
            for topic in (ODOMETRY, JOINT_STATES, VEHICLE_REFERENCE, JOINT_REFERENCE, EE_REFERENCE)
        ]
        planner = planner_from_parameters(SCENARIO, ros_parameters("uvms_planner"))
        self._reference = planner.update(0.0, SCENARIO.initial_state).reference
        self.create_timer(0.02, self._tick)

    def _tick(self) -> None:
        stamp = self.get_clock().now().to_msg()
        messages = list(state_to_messages(SCENARIO.initial_state, JOINTS, stamp))
        if self.send_references:
            messages += reference_to_messages(self._reference, JOINTS, stamp)
        for pub, msg in zip(self._pubs, messages, strict=False):
            pub.publish(msg)


def commands(listener: Any) -> list[tuple[int, np.ndarray]]:
    """(stamp, τ) of each wrench + joint effort pair, in arrival order of the wrench."""
    efforts = listener.by_stamp("controller/joint_effort")
    return [
        (key, tau_from_messages(wrench, efforts[key], JOINTS))
        for key, wrench in listener.by_stamp("controller/wrench").items()
        if key in efforts
    ]


def level(listener: Any, name: str = "uvms_controller") -> diag.Level | None:
    status = listener.last_status(name)
    return None if status is None else diag.status_level(status)


def test_controller_publishes_the_failsafe_without_references_and_recovers(ros: Any) -> None:
    listener = ros.listen("controller/wrench", "controller/joint_effort", "controller/internals")
    ros.add(
        ControllerNode(
            context=ros.context,
            parameter_overrides=[
                Parameter("mode", value="realtime"),
                Parameter("auto_arm", value=True),
                Parameter("reference_timeout_s", value=0.15),
                Parameter("realtime_priority", value=0),
            ],
        )
    )
    bridge = ros.add(Bridge(context=ros.context))

    def answered() -> list[np.ndarray]:  # a controller step publishes its internals too
        steps = listener.by_stamp("controller/internals")
        return [tau for key, tau in commands(listener) if key in steps]

    def failsafes() -> list[np.ndarray]:
        steps = listener.by_stamp("controller/internals")
        return [tau for key, tau in commands(listener) if key not in steps]

    ros.spin_until(lambda: len(answered()) >= 5, 15.0, "five controlled steps")
    assert all(np.any(tau != 0) for tau in answered())
    ros.spin_until(lambda: level(listener) == diag.Level.OK, 5.0, "the controller's OK")

    earlier = len(failsafes())  # from start-up, before the first inputs
    bridge.send_references = False
    stopped = time.monotonic()
    ros.spin_until(lambda: len(failsafes()) >= earlier + 3, 5.0, "the failsafe")
    assert time.monotonic() - stopped >= 0.15 - 0.02  # the last reference's age, not less
    # the bridge's state stays the initial one: the hold torque is the one that holds it there
    hold = joint_hold_from_parameters(SCENARIO, ros_parameters("uvms_controller"))
    expected = hold.tau(SCENARIO.initial_state)
    assert np.any(expected[6:] != 0) and np.all(expected[:6] == 0)
    for tau in failsafes()[earlier:]:
        np.testing.assert_allclose(tau, expected, atol=1e-9)
    status = listener.last_status("uvms_controller")
    assert diag.status_level(status) == diag.Level.STALE
    assert "references" in status.message and "failsafe" in status.message
    assert diag.status_values(status)[diag.FAILSAFE] == "true"

    before = len(answered())
    bridge.send_references = True
    ros.spin_until(lambda: len(answered()) >= before + 3, 5.0, "control to come back")
    assert all(np.any(tau != 0) for tau in answered()[before:])
    ros.spin_until(lambda: level(listener) == diag.Level.OK, 5.0, "the controller's OK again")
    assert listener.last_status("uvms_controller").message == "running"


def test_a_realtime_controller_is_disarmed_until_armed_and_disarming_zeroes_it(ros: Any) -> None:
    """No auto_arm (the YAML default): τ = 0 with fresh inputs; ~/arm true: control; false: 0."""
    listener = ros.listen("controller/wrench", "controller/joint_effort")
    ros.add(
        ControllerNode(
            context=ros.context,
            parameter_overrides=[
                Parameter("mode", value="realtime"),
                Parameter("realtime_priority", value=0),
            ],
        )
    )
    ros.add(Bridge(context=ros.context))
    ros.spin_until(lambda: len(commands(listener)) >= 30, 15.0, "30 disarmed commands")
    assert all(np.all(tau == 0.0) for _, tau in commands(listener))
    ros.spin_until(lambda: level(listener) is not None, 5.0, "the controller's diagnostics")
    status = listener.last_status("uvms_controller")
    assert diag.status_values(status)["armed"] == "false" and "disarmed" in status.message

    armed_at = ros.arm(True) + 50_000_000  # commands stamped 50 ms after the answer

    def controlled() -> list[np.ndarray]:
        return [tau for key, tau in commands(listener) if key > armed_at]

    ros.spin_until(lambda: len(controlled()) >= 10, 10.0, "control after arming")
    assert all(np.any(tau != 0) for tau in controlled())

    disarmed_at = ros.arm(False)
    ros.spin_until(
        lambda: sum(key > disarmed_at for key, _ in commands(listener)) >= 10, 10.0, "more"
    )
    after = [tau for key, tau in commands(listener) if key > disarmed_at]
    assert all(np.all(tau == 0.0) for tau in after), "not zero after disarming"


def test_a_lockstep_controller_without_parameters_answers_zero(ros: Any) -> None:
    """The executable's defaults (lockstep, auto_arm false): every stamp answered with τ = 0."""
    listener = ros.listen("controller/wrench", "controller/joint_effort")
    ros.add(ControllerNode(context=ros.context))
    ros.add(Bridge(context=ros.context))
    # 0.4 s of the bridge alone; over 15 s once in the suite at a load of 14 on 2 cores
    ros.spin_until(lambda: len(commands(listener)) >= 20, 60.0, "20 answered stamps")
    assert all(np.all(tau == 0.0) for _, tau in commands(listener))
    ros.arm(True)
    ros.spin_until(lambda: any(np.any(tau != 0) for _, tau in commands(listener)), 10.0, "τ")


class CommandSource(Node):
    """Answers every state with a constant command pair while ``answering``."""

    def __init__(self, **kwargs: Any):
        super().__init__("test_commands", **kwargs)
        self.answering = True
        self._wrench = publisher(self, WRENCH_COMMAND)
        self._effort = publisher(self, JOINT_EFFORT_COMMAND)
        self.create_subscription(ODOMETRY.msg_type, ODOMETRY.name, self._on_state, ODOMETRY.qos)

    def _on_state(self, msg: Any) -> None:
        if self.answering:
            tau = np.zeros(9)
            tau[2] = 10.0
            wrench, effort = tau_to_messages(tau, JOINTS, msg.header.stamp)
            self._wrench.publish(wrench)
            self._effort.publish(effort)


def test_realtime_plant_uses_the_failsafe_when_commands_are_old(ros: Any) -> None:
    listener = ros.listen("plant/thrusters")
    ros.add(
        PlantNode(
            context=ros.context,
            parameter_overrides=[
                Parameter("mode", value="realtime"),
                Parameter("command_timeout_s", value=0.1),
                Parameter("exit_on_finish", value=False),
                Parameter("start_when_heard", value=False),  # the source hears no /clock
            ],
        )
    )
    source = ros.add(CommandSource(context=ros.context))

    def thrust() -> np.ndarray:
        return np.array(listener.messages["plant/thrusters"][-1].effort)

    ros.spin_until(
        lambda: level(listener, "uvms_plant") == diag.Level.OK, 10.0, "the plant to get commands"
    )
    ros.spin_until(lambda: np.any(thrust() != 0), 5.0, "thrust from the command")
    source.answering = False
    ros.spin_until(
        lambda: level(listener, "uvms_plant") == diag.Level.STALE, 5.0, "the plant's failsafe"
    )
    assert "failsafe" in listener.last_status("uvms_plant").message
    ros.spin_until(lambda: np.all(thrust() == 0), 5.0, "zero thrust")
    source.answering = True
    ros.spin_until(
        lambda: level(listener, "uvms_plant") == diag.Level.OK, 5.0, "the plant to recover"
    )


@pytest.mark.parametrize("role", ["planner", "controller", "allocator"])
def test_the_vehicle_parameter_files_start_the_nodes_disarmed_in_enu(ros: Any, role: str) -> None:
    """config/params/vehicle/<role>.yaml is a valid override set (as --params-file gives it)."""
    from uvms_controller.allocator import AllocatorNode
    from uvms_model.paths import config_dir
    from uvms_planner.node import PlannerNode

    path = config_dir() / "params" / "vehicle" / f"{role}.yaml"
    values = yaml.safe_load(path.read_text())[f"uvms_{role}"]["ros__parameters"]
    if role != "allocator":
        # The file's SCHED_FIFO priority and CPU affinity would apply to this test's main thread.
        values.update(realtime_priority=0, cpu_affinity="all")
    overrides = [Parameter(name, value=value) for name, value in _flat(values).items()]
    cls = {"controller": ControllerNode, "planner": PlannerNode, "allocator": AllocatorNode}[role]
    node = ros.add(cls(context=ros.context, parameter_overrides=overrides))
    assert node._frames.enu and node._frames.world == "odom"
    if role == "allocator":
        return
    assert node.get_parameter("mode").value == "realtime"
    assert not node._armed
    if role == "planner":
        assert node._planner.config.trajectory_anchor == "ee_at_arming"
    if role == "controller":
        # the delay-aware c1 gains of the file (nested keys: one parameter each)
        assert list(node.get_parameter("c1.k_s").value) == values["c1"]["k_s"]
        assert list(node._controller.gains.phi) == values["c1"]["phi"]


def _flat(values: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    """Nested parameter blocks as --params-file gives them: ``{"c1": {"k_s": v}}`` -> c1.k_s."""
    flat: dict[str, Any] = {}
    for name, value in values.items():
        if isinstance(value, dict):
            flat.update(_flat(value, f"{prefix}{name}."))
        else:
            flat[f"{prefix}{name}"] = value
    return flat
