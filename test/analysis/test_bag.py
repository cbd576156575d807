"""uvms_analysis/bag.py, run_record.py and salvage.py on bags written by the test itself
(rosbags Writer, msg_defs messages).

The messages are made with msg_defs.convert (rclpy types) and turned into rosbags' own message
objects for serialization: rclpy's serialize_message leaves stray bytes behind the CDR payload
(DDS does not), which rosbags rightly refuses to decode.
"""

from __future__ import annotations

import array
import io
import json
import shutil
from pathlib import Path

import numpy as np
import pytest
import yaml
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.qos import QoSProfile
from rosbags.rosbag2 import Reader, StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

from msg_defs import convert
from msg_defs.topics import TOPICS, type_name
from uvms_analysis.analyse import analyse
from uvms_analysis.bag import BagError, custom_data
from uvms_analysis.contract import contract_warnings
from uvms_analysis.metrics import RunRecord, compute_metrics
from uvms_analysis.run_record import metrics_from_bag, read_run
from uvms_analysis.salvage import recover_bag
from uvms_bringup.recorder import BagWriter, rosbags_qos
from uvms_model.frames import rotation_from_rpy
from uvms_model.kinematics import Kinematics
from uvms_model.reference import ControlReference
from uvms_model.scenario import load_scenario, scenario_path
from uvms_model.state import UvmsState

TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
STEPS = 201
DT = 0.01


def rosbags_message(msg):
    """The rosbags typestore object of an rclpy message (fields copied recursively)."""
    cls = TYPESTORE.types[_type_name(msg)]
    fields = {}
    for name in msg.get_fields_and_field_types():
        value = getattr(msg, name)
        if hasattr(value, "get_fields_and_field_types"):
            value = rosbags_message(value)
        elif isinstance(value, list) and value and hasattr(value[0], "get_fields_and_field_types"):
            value = [rosbags_message(item) for item in value]
        elif isinstance(value, array.array | np.ndarray):
            value = np.array(value)
        elif isinstance(value, bytes) and len(value) == 1:
            value = value[0]
        fields[name] = value
    return cls(**fields)


def _type_name(msg) -> str:
    module = type(msg).__module__.split(".")[0]
    return f"{module}/msg/{type(msg).__name__}"


def serialize(msg) -> bytes:
    return bytes(TYPESTORE.serialize_cdr(rosbags_message(msg), _type_name(msg)))


@pytest.fixture(scope="module")
def scenario():
    return load_scenario(scenario_path("paper_arc"))


@pytest.fixture(scope="module")
def run(scenario):
    """Synthetic series of a run (seeded) and its RunRecord, EE pose from the kinematics."""
    rng = np.random.default_rng(4)
    description = scenario.description
    kinematics = Kinematics(description)
    s0 = scenario.initial_state
    t = np.arange(STEPS) * DT
    q = s0.q + np.outer(np.sin(t), [0.3, 0.2, 1.2])  # joint 3 crosses q_max for a while
    states = [
        UvmsState.from_eta(
            np.r_[s0.p + 0.1 * np.sin(tk), 0.02 * np.sin(3 * tk), 0.1 * np.sin(tk), 0.3 * tk],
            qk,
            nu=rng.normal(0, 0.1, 6),
            q_dot=rng.normal(0, 0.1, 3),
        )
        for tk, qk in zip(t, q, strict=True)
    ]
    poses = [kinematics.ee_pose(s.q_pin) for s in states]
    p_d = np.array([p for p, _ in poses]) + rng.normal(0, 0.01, (STEPS, 3))
    R_d = np.array([R @ rotation_from_rpy(rng.normal(0, 0.01, 3)) for _, R in poses])
    tau = rng.normal(0, 20, (STEPS, 9))
    u_min, u_max = description.thruster_limits
    thrust = np.clip(rng.normal(0, 15, (STEPS, 8)), u_min, u_max)
    record = RunRecord(
        t=t,
        p_ee=np.array([p for p, _ in poses]),
        R_ee=np.array([R for _, R in poses]),
        p_d=p_d,
        R_d=R_d,
        quat=np.array([s.quat for s in states]),
        zeta=np.array([s.zeta for s in states]),
        q=np.array([s.q for s in states]),
        tau=tau,
        thruster_saturated=np.any((thrust <= u_min) | (thrust >= u_max), axis=1),
        thrust=thrust,
    )
    return {"states": states, "thrust": thrust, "record": record}


PARAMETERS = {
    "uvms_planner": {"ros__parameters": {"method": "proposed", "feedback": "measured"}},
    "uvms_controller": {"ros__parameters": {"controller": "c1"}},
}


def write_bag(
    path: Path, scenario, run, *, plant_topics: bool = True, tamper=None, diagnostics_values=()
) -> Path:
    """A bag of the synthetic run with the recorder's custom_data (rosbags Writer).

    tamper(topic, k, msg): a hook changing the message of a step before it is written;
    diagnostics_values: more (node, key, value) reported on /diagnostics at the end."""
    description = scenario.description
    joints = description.arm_joints
    thrusters = [thruster.name for thruster in description.thrusters]
    record = run["record"]
    writer = Writer(path, version=9, storage_plugin=StoragePlugin.MCAP)
    writer.open()
    connections = {}

    def write(topic: str, msg, stamp_ns: int) -> None:
        if tamper is not None:
            tamper(topic, round(stamp_ns / (DT * 1e9)), msg)
        if topic not in connections:
            contract = TOPICS[topic]
            name = topic if topic.startswith("/") else f"/{topic}"
            qos = [rosbags_qos(QoSProfile(**_qos_fields(contract.qos)))]
            connections[topic] = writer.add_connection(
                name, type_name(contract), typestore=TYPESTORE, offered_qos_profiles=qos
            )
        writer.write(connections[topic], stamp_ns, serialize(msg))

    for k, state in enumerate(run["states"]):
        stamp = convert.nanoseconds_to_stamp(round(k * DT * 1e9))
        ns = convert.stamp_to_nanoseconds(stamp)
        write("/clock", convert.clock_msg(stamp), ns)
        odometry, joint_states = convert.state_to_messages(state, joints, stamp)
        write("odometry", odometry, ns)
        write("joint_states", joint_states, ns)
        reference = ControlReference(
            zeta_r=np.zeros(9),
            p_r=state.p,
            quat_r=state.quat,
            q_r=state.q,
            p_d=record.p_d[k],
            R_d=record.R_d[k],
            v_d=np.zeros(6),
        )
        for topic, msg in zip(
            ("planner/vehicle_reference", "planner/joint_reference", "planner/ee_reference"),
            convert.reference_to_messages(reference, joints, stamp),
            strict=True,
        ):
            write(topic, msg, ns)
        wrench, effort = convert.tau_to_messages(record.tau[k], joints, stamp)
        write("controller/wrench", wrench, ns)
        write("controller/joint_effort", effort, ns)
        if plant_topics:
            write(
                "plant/ee_pose", convert.ee_pose_to_msg(record.p_ee[k], record.R_ee[k], stamp), ns
            )
            write(
                "plant/thrusters", convert.thrusters_to_msg(run["thrust"][k], thrusters, stamp), ns
            )
            write("plant/disturbance", convert.wrench_to_msg(np.zeros(6), stamp), ns)
    diagnostics = DiagnosticArray(
        status=[
            DiagnosticStatus(
                level=DiagnosticStatus.OK,
                name="uvms_plant",
                message="finished",
                values=[KeyValue(key="missed_steps", value="0")],
            ),
            *(
                DiagnosticStatus(
                    level=DiagnosticStatus.OK,
                    name=node,
                    message="running",
                    values=[KeyValue(key=key, value=value)],
                )
                for node, key, value in diagnostics_values
            ),
        ]
    )
    diagnostics.header.stamp = convert.nanoseconds_to_stamp(round((STEPS - 1) * DT * 1e9))
    write("/diagnostics", diagnostics, convert.stamp_to_nanoseconds(diagnostics.header.stamp))
    writer.set_custom_data("scenario", yaml.safe_dump(dict(scenario.raw), sort_keys=False))
    writer.set_custom_data("scenario_name", scenario.name)
    writer.set_custom_data("parameters", yaml.safe_dump(PARAMETERS))
    writer.set_custom_data("git_revision", "0123abc")
    writer.close()
    return path


def _qos_fields(profile):
    return {
        "history": profile.history,
        "depth": profile.depth,
        "reliability": profile.reliability,
        "durability": profile.durability,
    }


def assert_same_metrics(actual, expected, skip=()):
    for key, value in expected.items():
        if key in skip:
            continue
        if value is None:
            assert actual[key] is None, key
        else:
            assert actual[key] == pytest.approx(value, rel=1e-9, abs=1e-12), key


def _expected(scenario, record):
    d = scenario.description
    return compute_metrics(record, d.q_min, d.q_max, scenario.control_period_s)


def test_metrics_from_bag_equal_compute_metrics_on_the_same_arrays(tmp_path, scenario, run):
    bag = write_bag(tmp_path / "bag", scenario, run)
    metrics = metrics_from_bag(bag)
    expected = _expected(scenario, run["record"])
    assert expected["joint_limit_violation_s"] > 0  # the series exercise every metric
    assert 0 < expected["thruster_saturation_fraction"] < 1
    assert_same_metrics(metrics, expected)
    assert metrics["case"] == "proposed_c1"
    assert metrics["scenario"] == "paper_arc"
    assert metrics["git_revision"] == "0123abc"
    assert metrics["missed_steps"] == 0
    assert metrics["ee_pose_source"] == "plant/ee_pose"


def test_read_run_returns_the_recorded_arrays_and_the_stored_run_info(tmp_path, scenario, run):
    bag = write_bag(tmp_path / "bag", scenario, run)
    record, extras = read_run(bag)
    expected = run["record"]
    np.testing.assert_allclose(record.t, expected.t, rtol=0, atol=1e-12)
    np.testing.assert_allclose(record.q, expected.q, rtol=0, atol=0)
    np.testing.assert_allclose(record.tau, expected.tau, rtol=0, atol=0)
    np.testing.assert_allclose(record.R_ee, expected.R_ee, atol=1e-12)
    np.testing.assert_array_equal(record.thruster_saturated, expected.thruster_saturated)
    assert extras["scenario"].name == "paper_arc"
    assert extras["parameters"]["uvms_controller"] == {"controller": "c1"}
    assert extras["topic_counts"]["odometry"] == STEPS
    assert extras["incomplete_steps"] == 0 and extras["missing"].get("plant/ee_pose") is None
    assert custom_data(bag)["git_revision"] == "0123abc"


def test_bag_without_plant_topics_recomputes_the_ee_pose_and_has_no_saturation(
    tmp_path, scenario, run
):
    bag = write_bag(tmp_path / "bag", scenario, run, plant_topics=False)
    with Reader(bag) as reader:
        assert not [c for c in reader.connections if c.topic.startswith("/plant/")]
    metrics = metrics_from_bag(bag)
    expected = _expected(scenario, run["record"])
    assert metrics["ee_pose_source"] == "kinematics"
    without_thrusters = {
        "thruster_saturation_fraction",
        "energy_electrical_J",
        "control_effort_u_N2s",
    }
    assert all(metrics[key] is None for key in without_thrusters)
    assert_same_metrics(metrics, expected, skip=without_thrusters)


def test_a_step_without_its_commands_is_left_out_and_counted(tmp_path, scenario, run):
    short = dict(run)
    bag = write_bag(tmp_path / "bag", scenario, short)
    # Drop the last controller/wrench by rewriting the bag without it.
    pruned = tmp_path / "pruned"
    with Reader(bag) as reader:
        writer = Writer(pruned, version=9, storage_plugin=StoragePlugin.MCAP)
        writer.open()
        out = {
            c.id: writer.add_connection(
                c.topic,
                c.msgtype,
                typestore=TYPESTORE,
                offered_qos_profiles=c.ext.offered_qos_profiles,
            )
            for c in reader.connections
        }
        last = round((STEPS - 1) * DT * 1e9)
        for connection, stamp, raw in reader.messages():
            if connection.topic == "/controller/wrench" and stamp == last:
                continue
            writer.write(out[connection.id], stamp, raw)
        for key, value in custom_data(bag).items():
            writer.set_custom_data(key, value)
        writer.close()
    record, extras = read_run(pruned)
    assert record.t.size == STEPS - 1
    assert extras["incomplete_steps"] == 1
    assert extras["missing"] == {"controller/wrench": 1}


@pytest.mark.parametrize("lost", [0, 5])
def test_steps_the_plant_reported_but_the_bag_lacks_entirely_are_counted(
    tmp_path, scenario, run, lost
):
    """A recorder that lost a tail of every topic (state included) still shows it: the plant's
    run_steps (states t_0 .. t_K) against the states in the bag."""
    reported = ("uvms_plant", "run_steps", str(STEPS - 1 + lost))
    bag = write_bag(tmp_path / "bag", scenario, run, diagnostics_values=[reported])
    record, extras = read_run(bag)
    assert record.t.size == STEPS
    assert extras["incomplete_steps"] == lost


def test_a_folder_that_is_not_a_bag_is_a_clear_error(tmp_path):
    with pytest.raises(BagError, match=r"no metadata\.yaml"):
        read_run(tmp_path)
    with pytest.raises(BagError, match="not a bag folder"):
        read_run(tmp_path / "missing")


def test_recover_bag_keeps_every_complete_chunk_of_a_killed_recorder(tmp_path, scenario, run):
    """A recorder killed mid-run leaves complete, flushed chunks and a truncated tail."""
    source = write_bag(tmp_path / "bag", scenario, run)
    bag = BagWriter(tmp_path / "live", chunk_kib=16, chunk_interval_s=3600.0)
    bag.open()
    with Reader(source) as reader:
        for connection in reader.connections:
            bag.add_topic(
                connection.topic, connection.msgtype, connection.ext.offered_qos_profiles
            )
        for connection, stamp, raw in reader.messages():
            bag.write(connection.topic, stamp, raw)
    # What a SIGKILL leaves behind: the flushed file as it is now, plus a torn partial record.
    killed = tmp_path / "killed"
    killed.mkdir()
    live_file = next((tmp_path / "live").glob("*.mcap"))
    shutil.copy(live_file, killed / "killed.mcap")
    with (killed / "killed.mcap").open("ab") as torn:
        torn.write(b"\x06\xff\xff\x00")
    bag.close({})

    with pytest.raises(BagError, match="recover_bag"):
        read_run(killed)
    path, kept = recover_bag(killed, custom_data(source))
    assert kept > 0
    record, extras = read_run(path)
    assert 0 < record.t.size < STEPS  # the open chunk is lost, nothing else
    np.testing.assert_allclose(record.t, run["record"].t[: record.t.size], rtol=0, atol=1e-12)
    assert extras["scenario"].name == "paper_arc"
    assert (killed / "killed.mcap.damaged").is_file()


def test_recover_bag_on_a_full_disk_leaves_the_bag_as_it_was_and_no_staging_folder(
    tmp_path, scenario, run, small_disk, fill_disk
):
    """Issue 11 item 6: a bag that cannot be rebuilt in place is said so with what it keeps."""
    source = write_bag(tmp_path / "bag", scenario, run)
    disk = small_disk(2048)
    killed = disk / "killed"
    killed.mkdir()
    original = next(source.glob("*.mcap")).read_bytes()
    (killed / "killed.mcap").write_bytes(original[: len(original) // 2])  # no summary, torn
    fill_disk(disk)
    with pytest.raises(BagError, match=r"cannot rebuild the bag in place .*No space left") as e:
        recover_bag(killed, custom_data(source))
    assert "messages in" in str(e.value) and "uvms analyse reads" in str(e.value)
    assert sorted(p.name for p in disk.iterdir()) == ["filler", "killed"]
    assert [p.name for p in killed.iterdir()] == ["killed.mcap"]
    assert (killed / "killed.mcap").read_bytes() == original[: len(original) // 2]


def _tamper(topic, k, msg):
    """A NaN odometry at step 10, a ``world`` frame on ee_reference at 20 and 21, joints named
    a, b, c on joint_states at 30."""
    if topic == "odometry" and k == 10:
        msg.pose.pose.position.x = float("nan")
    if topic == "planner/ee_reference" and k in (20, 21):
        msg.header.frame_id = "world"
    if topic == "joint_states" and k == 30:
        msg.name = ["a", "b", "c"]


def test_messages_against_the_contract_are_counted_by_topic_and_reason_and_left_out(
    tmp_path, scenario, run
):
    bag = write_bag(
        tmp_path / "bag",
        scenario,
        run,
        tamper=_tamper,
        diagnostics_values=[("uvms_controller", "rejected_messages", "4")],
    )
    record, extras = read_run(bag)
    assert extras["contract"]["messages"] == {
        "odometry": {"pose.pose.position: not finite": 1},
        "planner/ee_reference": {"header.frame_id: frame 'world', expected 'map_ned'": 2},
        "joint_states": {"name: missing joints ['joint1', 'joint2', 'joint3']": 1},
    }
    assert extras["contract"]["nodes"] == {
        "uvms_controller": {"rejected_messages": 4, "last_rejection": ""}
    }
    assert record.t.size == STEPS - 4  # the four steps with a rejected message are left out
    assert np.isfinite(record.zeta).all()
    stream = io.StringIO()
    assert analyse([bag], tmp_path / "out", stream) == 0
    written = json.loads((tmp_path / "out" / "proposed_c1" / "metrics.json").read_text())
    assert written["contract"] == extras["contract"]
    warnings = [line for line in stream.getvalue().splitlines() if "warning: contract:" in line]
    assert len(warnings) == 4
    expected = "odometry: 1 recorded messages rejected (pose.pose.position: not finite)"
    assert any(expected in line for line in warnings)


def test_a_second_publisher_on_a_contract_topic_is_reported(tmp_path, scenario, run):
    bag = write_bag(
        tmp_path / "bag",
        scenario,
        run,
        diagnostics_values=[("uvms_recorder", "matched /controller/wrench", "2")],
    )
    _, extras = read_run(bag)
    assert extras["contract"]["publishers"] == {"controller/wrench": 2}
    assert extras["contract"]["messages"] == {}


def test_a_clean_reference_bag_reports_nothing_against_the_contract():
    _, extras = read_run(Path(__file__).parents[2] / "bags" / "proposed_c1")
    assert extras["contract"] == {"messages": {}, "publishers": {}, "nodes": {}}
    assert contract_warnings(extras["contract"]) == []


def test_an_ee_pose_from_a_noisy_measured_state_is_warned_about(tmp_path, scenario, run):
    """A lighter step without plant/ee_pose on a scenario with sensor noise: the EE pose comes
    from the measured state, and a warning says it is not the true one; without noise, none."""
    folder = tmp_path / "scenarios"
    folder.mkdir()
    shutil.copy(scenario_path("paper_arc"), folder / "paper_arc.yaml")
    noisy_file = folder / "noisy.yaml"
    noisy_file.write_text(
        "extends: paper_arc\nname: noisy\ndisturbances:\n  sensor_noise:\n"
        "    joint_position_rad: 0.005\n"
    )
    noisy = load_scenario(noisy_file)
    warned = {}
    for name, stored, plant_topics in (
        ("noisy", noisy, False),
        ("noisy_truth", noisy, True),
        ("exact", scenario, False),
    ):
        _, extras = read_run(write_bag(tmp_path / name, stored, run, plant_topics=plant_topics))
        warned[name] = [w for w in extras["warnings"] if "sensor noise" in w]
    assert len(warned["noisy"]) == 1 and not warned["noisy_truth"] and not warned["exact"]
    assert f"no plant/ee_pose at {STEPS} of {STEPS} steps" in warned["noisy"][0]
