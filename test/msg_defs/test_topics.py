"""Tests of msg_defs/topics.py: the registry holds exactly the topics of ARCHITECTURE.md 3."""

import dataclasses
import importlib

import pytest
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from msg_defs import topics
from msg_defs.topics import (
    BODY_FRAME,
    BRIDGE_PUBLISHES,
    BRIDGE_SUBSCRIBES,
    BRIDGE_TOPICS,
    HARDWARE_COMMANDS,
    PUBLISHER_DEPTH,
    SIM_ONLY,
    TOPICS,
    WORLD_FRAME,
    type_name,
)

# ARCHITECTURE.md section 3, plus the two internals topics: name -> ROS type name.
ARCHITECTURE_TOPICS = {
    "/clock": "rosgraph_msgs/msg/Clock",
    "odometry": "nav_msgs/msg/Odometry",
    "joint_states": "sensor_msgs/msg/JointState",
    "planner/vehicle_reference": "nav_msgs/msg/Odometry",
    "planner/joint_reference": "sensor_msgs/msg/JointState",
    "planner/ee_reference": "nav_msgs/msg/Odometry",
    "controller/wrench": "geometry_msgs/msg/WrenchStamped",
    "controller/joint_effort": "sensor_msgs/msg/JointState",
    "plant/ee_pose": "geometry_msgs/msg/PoseStamped",
    "plant/disturbance": "geometry_msgs/msg/WrenchStamped",
    "plant/thrusters": "sensor_msgs/msg/JointState",
    "/diagnostics": "diagnostic_msgs/msg/DiagnosticArray",
    "planner/internals": "sensor_msgs/msg/JointState",
    "controller/internals": "sensor_msgs/msg/JointState",
}

STREAMS = sorted(set(ARCHITECTURE_TOPICS) - {"/clock", "/diagnostics"})


def test_registry_holds_every_topic_of_the_architecture_and_nothing_else():
    assert set(TOPICS) == set(ARCHITECTURE_TOPICS)


def test_registry_is_keyed_by_topic_name_and_read_only():
    assert all(key == topic.name for key, topic in TOPICS.items())
    with pytest.raises(TypeError):
        TOPICS["extra"] = TOPICS["odometry"]  # type: ignore[index]


def test_names_are_relative_except_clock_and_diagnostics():
    absolute = {name for name in TOPICS if name.startswith("/")}
    assert absolute == {"/clock", "/diagnostics"}
    assert all(not name.endswith("/") and "//" not in name for name in TOPICS)


@pytest.mark.parametrize("name", sorted(ARCHITECTURE_TOPICS))
def test_type_name_is_the_architecture_type(name):
    assert type_name(TOPICS[name]) == ARCHITECTURE_TOPICS[name]


@pytest.mark.parametrize("name", sorted(ARCHITECTURE_TOPICS))
def test_msg_type_is_importable_from_its_type_name(name):
    package, _, message = type_name(TOPICS[name]).split("/")
    module = importlib.import_module(f"{package}.msg")
    assert getattr(module, message) is TOPICS[name].msg_type
    TOPICS[name].msg_type()  # constructible without a ROS context


def test_every_topic_has_a_description_and_a_rate_hint():
    for topic in TOPICS.values():
        assert topic.description.strip() and topic.rate_hint.strip(), topic.name


def test_topic_is_frozen():
    with pytest.raises(dataclasses.FrozenInstanceError):
        TOPICS["odometry"].name = "other"  # type: ignore[misc]


@pytest.mark.parametrize("name", STREAMS)
def test_state_command_reference_and_internals_qos_is_reliable_keep_last_10_volatile(name):
    qos = TOPICS[name].qos
    assert qos.reliability == ReliabilityPolicy.RELIABLE
    assert qos.history == HistoryPolicy.KEEP_LAST
    assert qos.depth == 10
    assert qos.durability == DurabilityPolicy.VOLATILE


@pytest.mark.parametrize("name", sorted(HARDWARE_COMMANDS))
def test_unstamped_hardware_commands_keep_the_newest_sample_only_on_both_ends(name):
    """No stamp tells a driver a command's age: a stall must not leave old ones to re-send."""
    topic = HARDWARE_COMMANDS[name]
    for qos in (topic.qos, topic.publisher_qos):
        assert (qos.reliability, qos.history, qos.depth) == (
            ReliabilityPolicy.RELIABLE,
            HistoryPolicy.KEEP_LAST,
            1,
        )
    assert TOPICS["controller/wrench"].publisher_qos.depth == PUBLISHER_DEPTH


def test_clock_qos_is_reliable_keep_last_1_volatile():
    qos = TOPICS["/clock"].qos
    assert (qos.reliability, qos.history, qos.depth, qos.durability) == (
        ReliabilityPolicy.RELIABLE,
        HistoryPolicy.KEEP_LAST,
        1,
        DurabilityPolicy.VOLATILE,
    )


def test_diagnostics_qos_is_the_ros_default():
    assert TOPICS["/diagnostics"].qos == QoSProfile(depth=10)


def test_each_topic_owns_its_qos_profile():
    profiles = [topic.qos for topic in TOPICS.values()]
    assert len({id(qos) for qos in profiles}) == len(profiles)


def test_frame_ids_follow_the_architecture():
    assert (WORLD_FRAME, BODY_FRAME) == ("map_ned", "base_link_fsd")
    frames = {name: (t.frame_id, t.child_frame_id) for name, t in TOPICS.items()}
    assert frames["odometry"] == (WORLD_FRAME, BODY_FRAME)
    assert frames["planner/vehicle_reference"] == (WORLD_FRAME, BODY_FRAME)
    assert frames["planner/ee_reference"] == (WORLD_FRAME, WORLD_FRAME)
    assert frames["controller/wrench"] == (BODY_FRAME, None)
    assert frames["plant/disturbance"] == (BODY_FRAME, None)
    assert frames["plant/ee_pose"] == (WORLD_FRAME, None)
    for name in ("joint_states", "planner/joint_reference", "controller/joint_effort"):
        assert frames[name] == (None, None)


def test_only_odometry_topics_have_a_child_frame():
    for topic in TOPICS.values():
        is_odometry = type_name(topic) == "nav_msgs/msg/Odometry"
        assert (topic.child_frame_id is not None) == is_odometry, topic.name


def test_bridge_publishes_state_and_consumes_commands():
    assert BRIDGE_PUBLISHES == {"odometry", "joint_states"}
    assert BRIDGE_SUBSCRIBES == {"controller/wrench", "controller/joint_effort"}
    assert BRIDGE_TOPICS == BRIDGE_PUBLISHES | BRIDGE_SUBSCRIBES


def test_sim_only_is_clock_and_every_plant_topic_and_disjoint_from_the_bridge():
    plant = {name for name in TOPICS if name.startswith("plant/")}
    assert SIM_ONLY == plant | {"/clock"}
    assert not SIM_ONLY & BRIDGE_TOPICS
    assert SIM_ONLY <= set(TOPICS) and BRIDGE_TOPICS <= set(TOPICS)


def test_module_constants_are_the_registry_entries():
    constants = [v for v in vars(topics).values() if isinstance(v, topics.Topic)]
    registries = {**TOPICS, **topics.HARDWARE_COMMANDS}
    assert sorted(t.name for t in constants) == sorted(registries)
    assert all(registries[t.name] is t for t in constants)


def test_publishers_keep_a_deep_history_and_the_contract_policies() -> None:
    for topic in TOPICS.values():
        offered = topic.publisher_qos
        assert offered.depth >= PUBLISHER_DEPTH
        assert (offered.reliability, offered.durability, offered.history) == (
            topic.qos.reliability,
            topic.qos.durability,
            topic.qos.history,
        )
        assert topic.qos.depth <= 10  # readers keep the shallow contract depth


def test_hardware_commands_are_unstamped_arrays_outside_the_recorded_registry():
    assert set(topics.HARDWARE_COMMANDS) == {
        "controller/thrusters",
        "controller/joint_effort_array",
    }
    for topic in topics.HARDWARE_COMMANDS.values():
        assert type_name(topic) == "std_msgs/msg/Float64MultiArray"
        assert topic.name not in TOPICS and topic.frame_id is None


def test_the_optional_topics_are_those_no_node_of_the_control_loop_reads():
    assert topics.OPTIONAL == {
        "plant/ee_pose",
        "plant/disturbance",
        "planner/internals",
        "controller/internals",
    }
    assert not topics.OPTIONAL & topics.BRIDGE_TOPICS and topics.OPTIONAL <= set(TOPICS)


@pytest.mark.parametrize(
    ("every", "published", "last_of_10"),
    [(1, list(range(11)), 10), (4, [0, 4, 8], 8), (5, [0, 5, 10], 10), (0, [], None)],
)
def test_a_decimated_topic_is_published_every_n_steps_from_step_0(every, published, last_of_10):
    assert [k for k in range(11) if topics.published_at(k, every)] == published
    assert topics.last_published_step(10, every) == last_of_10
