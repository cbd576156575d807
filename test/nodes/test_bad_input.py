"""NaN or Inf in a state, reference or command is rejected, counted, reported, and never
reaches an output; no node publishes NaN."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
from rclpy.node import Node
from rclpy.parameter import Parameter

from msg_defs.convert import (
    clock_msg,
    reference_to_messages,
    state_to_messages,
    tau_to_messages,
)
from msg_defs.topics import (
    CLOCK,
    EE_REFERENCE,
    JOINT_EFFORT_COMMAND,
    JOINT_REFERENCE,
    JOINT_STATES,
    ODOMETRY,
    VEHICLE_REFERENCE,
    WRENCH_COMMAND,
)
from uvms_controller.node import ControllerNode
from uvms_model.paths import ros_parameters
from uvms_model.scenario import load_scenario, scenario_path
from uvms_planner.node import PlannerNode
from uvms_planner.parameters import planner_from_parameters
from uvms_plant.node import PlantNode
from uvms_ros import diagnostics as diag
from uvms_ros.endpoints import publisher

OUTPUTS = (
    "planner/vehicle_reference",
    "planner/joint_reference",
    "planner/ee_reference",
    "planner/internals",
    "controller/wrench",
    "controller/joint_effort",
    "controller/internals",
)


class Feeder(Node):
    """Publishes hand-made states, references and commands."""

    def __init__(self, **kwargs: Any):
        super().__init__("test_feeder", **kwargs)
        self.pubs = {
            topic.name: publisher(self, topic)
            for topic in (
                ODOMETRY,
                JOINT_STATES,
                VEHICLE_REFERENCE,
                JOINT_REFERENCE,
                EE_REFERENCE,
                WRENCH_COMMAND,
                JOINT_EFFORT_COMMAND,
            )
        }

    def ready(self, subscribers: int) -> bool:
        return self.pubs[ODOMETRY.name].get_subscription_count() >= subscribers

    def send(self, *pairs: tuple[str, Any]) -> None:
        for name, msg in pairs:
            self.pubs[name].publish(msg)


def reported(listener: Any, node: str, expected: dict[str, str]) -> bool:
    """Whether the node's last status holds these values (keys of uvms_ros.diagnostics)."""
    status = listener.last_status(node)
    values = diag.status_values(status) if status is not None else {}
    return all(values.get(key) == value for key, value in expected.items())


def rejected(listener: Any, node: str) -> bool:
    status = listener.last_status(node)
    return status is not None and int(diag.status_values(status)[diag.REJECTED]) >= 1


def test_nan_odometry_is_rejected_counted_reported_and_never_published(
    ros: Any, message_numbers: Any
) -> None:
    scenario = load_scenario(scenario_path("paper_arc"))
    joints = scenario.description.arm_joints
    listener = ros.listen(*OUTPUTS)
    ros.add(PlannerNode(context=ros.context))
    ros.add(
        ControllerNode(
            context=ros.context, parameter_overrides=[Parameter("auto_arm", value=True)]
        )
    )
    feeder = ros.add(Feeder(context=ros.context))
    ros.spin_until(lambda: feeder.ready(2), 10.0, "planner and controller to subscribe")

    odometry, joint_states = state_to_messages(scenario.initial_state, joints, 0.0)
    odometry.pose.pose.position.x = math.nan
    feeder.send((ODOMETRY.name, odometry), (JOINT_STATES.name, joint_states))
    ros.spin_until(
        lambda: rejected(listener, "uvms_planner") and rejected(listener, "uvms_controller"),
        10.0,
        "both nodes to report the rejection",
    )
    for node in ("uvms_planner", "uvms_controller"):
        status = listener.last_status(node)
        assert diag.status_level(status) == diag.Level.WARN
        assert "not finite" in status.message
        assert "odometry" in diag.status_values(status)[diag.LAST_REJECTION]
    assert all(not listener.messages[name] for name in OUTPUTS)

    # A valid state afterwards is answered by both, and nothing published holds NaN.
    odometry, joint_states = state_to_messages(scenario.initial_state, joints, 0.01)
    feeder.send((ODOMETRY.name, odometry), (JOINT_STATES.name, joint_states))
    ros.spin_until(
        lambda: listener.messages["controller/wrench"], 10.0, "the answer to a valid state"
    )
    inf_odometry, joint_states = state_to_messages(scenario.initial_state, joints, 0.02)
    inf_odometry.twist.twist.angular.z = math.inf
    feeder.send((ODOMETRY.name, inf_odometry), (JOINT_STATES.name, joint_states))
    ros.spin_until(
        lambda: diag.status_values(listener.last_status("uvms_planner"))[diag.REJECTED] == "2",
        10.0,
        "the second rejection",
    )
    for name in OUTPUTS:
        for msg in listener.messages[name]:
            assert all(math.isfinite(v) for v in message_numbers(msg)), name
    assert len(listener.by_stamp("planner/ee_reference")) == 1
    assert len(listener.by_stamp("controller/wrench")) == 1


def armed_controller(ros: Any, *parameters: Parameter) -> tuple[Any, Feeder]:
    """A listener of controller/wrench and a feeder, matched with an armed lockstep controller
    (given these parameters too)."""
    listener = ros.listen("controller/wrench")
    overrides = [Parameter("auto_arm", value=True), *parameters]
    ros.add(ControllerNode(context=ros.context, parameter_overrides=overrides))
    feeder = ros.add(Feeder(context=ros.context))
    ros.spin_until(lambda: feeder.ready(1), 10.0, "the controller to subscribe")
    return listener, feeder


def test_nan_reference_to_the_controller_is_rejected(ros: Any) -> None:
    scenario = load_scenario(scenario_path("paper_arc"))
    joints = scenario.description.arm_joints
    listener, feeder = armed_controller(ros)

    planner = planner_from_parameters(scenario, ros_parameters("uvms_planner"))
    reference = planner.update(0.0, scenario.initial_state)
    vehicle, joint_reference, ee = reference_to_messages(reference.reference, joints, 0.0)
    joint_reference.velocity[1] = math.nan
    odometry, joint_states = state_to_messages(scenario.initial_state, joints, 0.0)
    feeder.send(
        (ODOMETRY.name, odometry),
        (JOINT_STATES.name, joint_states),
        (VEHICLE_REFERENCE.name, vehicle),
        (JOINT_REFERENCE.name, joint_reference),
        (EE_REFERENCE.name, ee),
    )
    ros.spin_until(lambda: rejected(listener, "uvms_controller"), 10.0, "the rejection")
    status = listener.last_status("uvms_controller")
    assert "planner/joint_reference" in diag.status_values(status)[diag.LAST_REJECTION]
    ros.spin_for(0.2)
    assert not listener.messages["controller/wrench"]


def test_nan_command_to_the_plant_is_rejected_and_never_integrated(ros: Any) -> None:
    scenario = load_scenario(scenario_path("paper_arc"))
    joints = scenario.description.arm_joints
    listener = ros.listen("odometry")
    plant = ros.add(
        PlantNode(
            context=ros.context, parameter_overrides=[Parameter("startup_timeout_s", value=0.0)]
        )
    )
    feeder = ros.add(Feeder(context=ros.context))
    ros.spin_until(
        lambda: feeder.pubs[WRENCH_COMMAND.name].get_subscription_count() >= 1,
        10.0,
        "the plant to subscribe",
    )
    tau = np.zeros(9)
    tau[2] = math.nan
    wrench, effort = tau_to_messages(np.zeros(9), joints, 0.0)
    wrench.wrench.force.z = tau[2]
    feeder.send((WRENCH_COMMAND.name, wrench), (JOINT_EFFORT_COMMAND.name, effort))
    ros.spin_until(lambda: rejected(listener, "uvms_plant"), 10.0, "the plant's rejection")
    assert (
        "controller/wrench"
        in diag.status_values(listener.last_status("uvms_plant"))[diag.LAST_REJECTION]
    )
    ros.spin_for(0.2)
    assert plant._k == 0  # still waiting at t = 0: the bad command was not integrated
    assert all(
        msg.header.stamp.sec == 0 == msg.header.stamp.nanosec
        for msg in listener.messages["odometry"]
    )


def lockstep_planner(ros: Any) -> tuple[Any, Feeder, Callable[[float], list[tuple[str, Any]]]]:
    """A lockstep planner heard on planner/ee_reference, a feeder it hears, and state(t): the
    (topic, message) pairs of paper_arc's initial state stamped t."""
    scenario = load_scenario(scenario_path("paper_arc"))
    joints = scenario.description.arm_joints
    listener = ros.listen("planner/ee_reference")
    ros.add(PlannerNode(context=ros.context))
    feeder = ros.add(Feeder(context=ros.context))
    ros.spin_until(lambda: feeder.ready(1), 10.0, "the planner to subscribe")

    def state(t: float) -> list[tuple[str, Any]]:
        messages = state_to_messages(scenario.initial_state, joints, t)
        return list(zip((ODOMETRY.name, JOINT_STATES.name), messages, strict=True))

    return listener, feeder, state


def test_a_forged_state_far_ahead_is_refused_and_never_latches_the_lockstep_planner(
    ros: Any,
) -> None:
    """Issue 11: one state stamped 1000 s ahead used to make the planner ignore every true one."""
    listener, feeder, state = lockstep_planner(ros)

    def send(t: float) -> None:
        feeder.send(*state(t))

    send(0.0)
    ros.spin_until(lambda: len(listener.by_stamp("planner/ee_reference")) == 1, 5.0, "step 0")
    send(1000.0)
    for k in range(1, 4):
        send(k * 0.01)
    ros.spin_until(lambda: len(listener.by_stamp("planner/ee_reference")) == 4, 5.0, "steps 1-3")
    assert 1000 * 10**9 not in listener.by_stamp("planner/ee_reference")
    both = {diag.REFUSED_AHEAD: "2", diag.REJECTED: "2"}  # each of the two messages
    ros.spin_until(lambda: reported(listener, "uvms_planner", both), 5.0, "the refusals")
    report = diag.status_values(listener.last_status("uvms_planner"))
    assert "ahead" in report[diag.LAST_REJECTION]


def test_the_lockstep_planner_counts_every_state_half_that_never_found_its_partner(
    ros: Any,
) -> None:
    """A lone odometry or joint_states (its partner lost) waits in the planner's join until a
    newer state completes; then it is dropped and counted (incomplete_stamps), never answered."""
    listener, feeder, state = lockstep_planner(ros)

    def answered() -> list[int]:
        return sorted(listener.by_stamp("planner/ee_reference"))

    feeder.send(*state(0.0))
    ros.spin_until(lambda: len(answered()) == 1, 5.0, "step 0 answered")
    feeder.send(state(0.01)[0])  # a lone odometry: its joint_states is lost
    feeder.send(state(0.02)[1])  # a lone joint_states
    feeder.send(*state(0.03))
    ros.spin_until(lambda: len(answered()) == 2, 5.0, "step 3 answered")
    ros.spin_until(
        lambda: reported(listener, "uvms_planner", {diag.INCOMPLETE_STAMPS: "2"}),
        5.0,
        "incomplete_stamps 2 reported",
    )
    assert answered() == [0, 3 * 10**7]


def controller_inputs(scenario: Any, planner: Any, t: float) -> list[tuple[str, Any]]:
    """The controller's five inputs of stamp t: the scenario's initial state, and the reference
    ``planner`` gives for it (odometry, joint_states, then the three references)."""
    joints = scenario.description.arm_joints
    reference = planner.update(t, scenario.initial_state).reference
    names = (
        ODOMETRY.name,
        JOINT_STATES.name,
        VEHICLE_REFERENCE.name,
        JOINT_REFERENCE.name,
        EE_REFERENCE.name,
    )
    messages = (
        *state_to_messages(scenario.initial_state, joints, t),
        *reference_to_messages(reference, joints, t),
    )
    return list(zip(names, messages, strict=True))


def test_the_lockstep_controller_counts_every_message_its_join_refuses_or_drops(
    ros: Any,
) -> None:
    """Issue 11: a forged state stamped 1000 s ahead waited in the controller's join for
    references that never came, uncounted; so did a lone half of a state."""
    scenario = load_scenario(scenario_path("paper_arc"))
    planner = planner_from_parameters(scenario, ros_parameters("uvms_planner"))
    listener, feeder = armed_controller(ros)

    def state(t: float) -> list[tuple[str, Any]]:
        return controller_inputs(scenario, planner, t)[:2]

    def step(t: float) -> None:
        feeder.send(*controller_inputs(scenario, planner, t))

    def answered() -> dict[int, Any]:
        return listener.by_stamp("controller/wrench")

    step(0.0)
    ros.spin_until(lambda: len(answered()) == 1, 5.0, "step 0 answered")
    feeder.send(*state(1000.0))  # forged: odometry and joint_states 1000 s ahead
    for k in (1, 2):
        step(k * 0.01)
    feeder.send(state(0.03)[0])  # a lone odometry: its joint_states is lost
    step(0.04)
    ros.spin_until(lambda: len(answered()) == 4, 5.0, "steps 1, 2 and 4 answered")
    step(0.01)  # a whole set older than the last answer
    counts = {
        diag.REFUSED_AHEAD: "2",  # the forged odometry and joint_states
        diag.REJECTED: "2",
        diag.INCOMPLETE_STAMPS: "1",  # t = 0.03 s
        diag.DROPPED_OLD: "5",  # the five messages of t = 0.01 s, the second time
    }
    ros.spin_until(
        lambda: reported(listener, "uvms_controller", counts), 5.0, "the counts reported"
    )
    assert sorted(answered()) == [0, 10**7, 2 * 10**7, 4 * 10**7]
    assert (
        "ahead" in diag.status_values(listener.last_status("uvms_controller"))[diag.LAST_REJECTION]
    )


def test_a_backward_jump_of_the_clock_restarts_the_lockstep_planner(ros: Any) -> None:
    """A new run (or a replay restarted) sends /clock back to 0: the planner must answer the new
    run's states, not drop them as older than the last one it answered."""
    scenario = load_scenario(scenario_path("paper_arc"))
    joints = scenario.description.arm_joints
    listener = ros.listen("planner/ee_reference")
    planner = ros.add(
        PlannerNode(
            context=ros.context, parameter_overrides=[Parameter("use_sim_time", value=True)]
        )
    )
    feeder = ros.add(Feeder(context=ros.context))
    clock = publisher(feeder, CLOCK)
    ros.spin_until(lambda: feeder.ready(1), 10.0, "the planner to subscribe")
    ros.spin_until(lambda: clock.get_subscription_count() >= 1, 10.0, "the planner's /clock")

    def step(t: float) -> None:
        clock.publish(clock_msg(t))
        ros.spin_until(  # the planner's clock takes the new time before the state comes
            lambda: planner.get_clock().now().nanoseconds == round(t * 1e9),
            5.0,
            f"the planner's clock at {t} s",
        )
        feeder.send(
            *zip(
                (ODOMETRY.name, JOINT_STATES.name),
                state_to_messages(scenario.initial_state, joints, t),
                strict=True,
            )
        )

    for t in (10.0, 10.01):
        step(t)
    ros.spin_until(lambda: len(listener.by_stamp("planner/ee_reference")) == 2, 5.0, "run 1")
    step(0.0)  # the clock jumps back: a new run starts at t = 0
    ros.spin_until(lambda: 0 in listener.by_stamp("planner/ee_reference"), 5.0, "run 2's step 0")


def test_a_backward_jump_of_the_clock_restarts_the_lockstep_controller(ros: Any) -> None:
    """As the planner: after /clock goes back to 0 (a new run), the controller answers t = 0
    again instead of dropping it as older than its last answer."""
    scenario = load_scenario(scenario_path("paper_arc"))
    planner = planner_from_parameters(scenario, ros_parameters("uvms_planner"))
    listener, feeder = armed_controller(ros, Parameter("use_sim_time", value=True))
    clock = publisher(feeder, CLOCK)
    ros.spin_until(lambda: clock.get_subscription_count() >= 1, 10.0, "the controller's /clock")
    (controller,) = [node for node in ros.nodes if isinstance(node, ControllerNode)]

    def step(t: float) -> None:
        clock.publish(clock_msg(t))
        ros.spin_until(
            lambda: controller.get_clock().now().nanoseconds == round(t * 1e9),
            5.0,
            f"the controller's clock at {t} s",
        )
        feeder.send(*controller_inputs(scenario, planner, t))

    for t in (10.0, 10.01):
        step(t)
    ros.spin_until(lambda: len(listener.by_stamp("controller/wrench")) == 2, 5.0, "run 1")
    step(0.0)  # the clock jumps back: a new run starts at t = 0
    ros.spin_until(lambda: 0 in listener.by_stamp("controller/wrench"), 5.0, "run 2's step 0")


def test_a_realtime_controller_waits_for_its_clock_and_refuses_far_ahead_stamps_once_it_runs(
    ros: Any,
) -> None:
    """Issue 9: on sim time, before /clock came, the controller refused the planner's references
    as 'stamp 2.130 s ahead of the clock'; it counts them apart and waits. Once its clock runs,
    a stamp 1000 s ahead is refused as before."""
    scenario = load_scenario(scenario_path("paper_arc"))
    planner = planner_from_parameters(scenario, ros_parameters("uvms_planner"))
    overrides = [
        Parameter("mode", value="realtime"),
        Parameter("realtime_priority", value=0),
        Parameter("use_sim_time", value=True),
        Parameter("auto_arm", value=True),
    ]
    controller = ros.add(ControllerNode(context=ros.context, parameter_overrides=overrides))
    feeder = ros.add(Feeder(context=ros.context))
    clock = publisher(feeder, CLOCK)
    ros.spin_until(
        lambda: feeder.ready(1) and clock.get_subscription_count() >= 1, 10.0, "the controller"
    )
    inputs = (controller._odometry, controller._joints, controller._reference)

    feeder.send(*controller_inputs(scenario, planner, 2.13))  # the clock still reads 0
    ros.spin_until(lambda: all(item.before_clock >= 1 for item in inputs), 10.0, "all five")
    assert controller._rejected == 0 and controller._steps == 0
    assert all(item.latest is None and item.refused_total == 0 for item in inputs)

    clock.publish(clock_msg(1.0))
    ros.spin_until(
        lambda: controller.get_clock().now().nanoseconds == 1_000_000_000, 10.0, "the clock at 1 s"
    )
    feeder.send(*controller_inputs(scenario, planner, 1000.0))
    # odometry, joint_states and the references (joined by stamp: one offer)
    ros.spin_until(lambda: controller._rejected >= 3, 10.0, "the far-ahead refusals")
    assert "ahead of the clock" in controller._last_rejection
    assert all(item.latest is None for item in inputs)
