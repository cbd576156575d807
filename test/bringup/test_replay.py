"""`uvms replay BAG` (uvms_bringup/replay.py): the recorded messages and /clock on a live graph.

`uvms replay` runs as a subprocess on a private ROS domain (domains.DomainLease), while a node of
the test on its own rclpy Context, on that domain, counts what arrives. The bag is a 2 s run of
the graph made once per session (test/analysis/test_offline.py makes the same one). Bad input is
refused with one line and a non-zero exit code, before any ROS context exists.
"""

from __future__ import annotations

import re
import signal
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
from rosbags.rosbag2 import Reader, StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

from msg_defs.topics import ODOMETRY, WRENCH_COMMAND, type_name
from uvms_bringup import cli
from uvms_bringup.domains import DomainLease, graph_environment

REPO = Path(__file__).resolve().parents[2]
TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
DURATION_S = 2.0
CASE = "proposed_c1"
RATE = 5.0


@pytest.fixture(scope="module")
def bag(short_run_bag: Path) -> Path:
    return short_run_bag


def recorded_stamps(bag: Path, topic: str) -> list[int]:
    """The bag timestamps [ns] of a topic's messages (the header stamps), in bag order."""
    with Reader(bag) as reader:
        connections = [c for c in reader.connections if c.topic == topic]
        return [stamp for _, stamp, _ in reader.messages(connections=connections)]


class Listener:
    """A node of the test on a private Context on ``domain_id``: every message it hears.

    ``stamps[topic]`` holds the header stamps [ns] (for /clock: the clock value) in arrival
    order; the queues are deep and reliable, so that a slow test process loses nothing.
    """

    def __init__(self, domain_id: int, topics: dict[str, type]):
        import rclpy
        from rclpy.context import Context
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.node import Node
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        from rclpy.signals import SignalHandlerOptions

        self._context = Context()
        rclpy.init(
            context=self._context,
            domain_id=domain_id,
            signal_handler_options=SignalHandlerOptions.NO,
        )
        self._node = Node("replay_test_listener", context=self._context)
        deep = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
        self.stamps: dict[str, list[int]] = {topic: [] for topic in topics}
        for topic, msg_type in topics.items():
            self._node.create_subscription(msg_type, topic, self._callback(topic), deep)
        self._executor = SingleThreadedExecutor(context=self._context)
        self._executor.add_node(self._node)

    def _callback(self, topic: str) -> Callable[[Any], None]:
        def on_message(msg: Any) -> None:
            stamp = msg.clock if topic == "/clock" else msg.header.stamp
            self.stamps[topic].append(stamp.sec * 1_000_000_000 + stamp.nanosec)

        return on_message

    def spin_until(self, condition: Callable[[], bool], timeout: float, what: str) -> None:
        deadline = time.monotonic() + timeout
        while not condition():
            if time.monotonic() > deadline:
                pytest.fail(f"timed out after {timeout} s waiting for {what}")
            self._executor.spin_once(timeout_sec=0.02)

    def close(self) -> None:
        import rclpy

        self._executor.remove_node(self._node)
        self._node.destroy_node()
        self._executor.shutdown()
        rclpy.try_shutdown(context=self._context)


@pytest.fixture
def domain() -> Iterator[int]:
    """A private ROS domain (locked against other uvms runs); test/conftest.py isolated DDS."""
    with DomainLease() as domain_id:
        yield domain_id


def start_replay(domain_id: int, logs: Path, *args: str) -> subprocess.Popen[str]:
    """`uvms replay ...` in the background on ``domain_id`` (stderr piped)."""
    return subprocess.Popen(
        [sys.executable, "-m", "uvms_bringup.cli", "replay", *args],
        cwd=REPO,
        env=graph_environment(domain_id, logs),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )


def stop(process: subprocess.Popen[str]) -> None:
    if process.poll() is None:
        process.kill()
        process.wait()


@pytest.mark.graph
def test_replay_publishes_the_recorded_state_with_clock_at_the_recorded_stamps(
    bag: Path, domain: int, tmp_path: Path
) -> None:
    odometry = recorded_stamps(bag, "/odometry")
    joint_states = recorded_stamps(bag, "/joint_states")
    assert len(odometry) == round(DURATION_S * 100) + 1
    listener = Listener(
        domain,
        {
            "/clock": Clock,
            "odometry": Odometry,
            "joint_states": JointState,
            WRENCH_COMMAND.name: WrenchStamped,  # recorded, but not asked for
        },
    )
    replay = start_replay(
        domain,
        tmp_path / "logs",
        str(bag),
        *("--rate", str(RATE), "--topics", "odometry", "joint_states", "--wait", "30"),
    )
    try:
        listener.spin_until(
            lambda: (
                replay.poll() is not None
                and len(listener.stamps["odometry"]) >= len(odometry)
                and len(listener.stamps["joint_states"]) >= len(joint_states)
                and len(listener.stamps["/clock"]) >= len(odometry)
            ),
            timeout=60.0,
            what="the replayed odometry, joint_states and /clock",
        )
        stderr = replay.stderr.read() if replay.stderr else ""
    finally:
        stop(replay)
        listener.close()

    assert replay.returncode == 0, stderr
    assert "Traceback" not in stderr
    assert listener.stamps["odometry"] == odometry
    assert listener.stamps["joint_states"] == joint_states
    assert listener.stamps["/clock"] == sorted(set(odometry))  # one tick per recorded stamp
    assert listener.stamps[WRENCH_COMMAND.name] == []
    count = len(odometry) + len(joint_states)
    assert f"replayed {count} of {count} messages and {len(odometry)} /clock ticks" in stderr
    # paced: 2 s of bag at rate 5 cannot take less than 0.4 s of wall time
    wall = float(re.search(r"in ([0-9.]+) s of wall time", stderr).group(1))
    assert wall >= 0.95 * DURATION_S / RATE


@pytest.mark.graph
@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_a_signal_stops_the_replay_with_exit_code_0_and_no_traceback(
    bag: Path, domain: int, tmp_path: Path, signum: int
) -> None:
    listener = Listener(domain, {"/clock": Clock, "odometry": Odometry})
    # 2 s of bag at rate 0.05: 40 s, far longer than the test waits
    replay = start_replay(
        domain,
        tmp_path / "logs",
        str(bag),
        *("--rate", "0.05", "--topics", "odometry", "--wait", "30"),
    )
    try:
        listener.spin_until(
            lambda: len(listener.stamps["/clock"]) >= 2, timeout=30.0, what="the replay's /clock"
        )
        replay.send_signal(signum)
        replay.wait(timeout=20)
        stderr = replay.stderr.read() if replay.stderr else ""
    finally:
        stop(replay)
        listener.close()

    assert replay.returncode == 0, stderr
    assert "Traceback" not in stderr
    assert "uvms replay: stopped after" in stderr


def write_odometry_only_bag(path: Path) -> Path:
    """A bag (rosbags Writer) with one odometry message at t = 0 and no stored scenario."""
    msgtype = type_name(ODOMETRY)
    t = TYPESTORE.types
    zero = t["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0)
    msg = t[msgtype](
        header=t["std_msgs/msg/Header"](
            stamp=t["builtin_interfaces/msg/Time"](sec=0, nanosec=0), frame_id="map_ned"
        ),
        child_frame_id="base_link_fsd",
        pose=t["geometry_msgs/msg/PoseWithCovariance"](
            pose=t["geometry_msgs/msg/Pose"](
                position=t["geometry_msgs/msg/Point"](x=0.0, y=0.0, z=0.0),
                orientation=t["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0),
            ),
            covariance=np.zeros(36),
        ),
        twist=t["geometry_msgs/msg/TwistWithCovariance"](
            twist=t["geometry_msgs/msg/Twist"](linear=zero, angular=zero),
            covariance=np.zeros(36),
        ),
    )
    writer = Writer(path, version=9, storage_plugin=StoragePlugin.MCAP)
    writer.open()
    connection = writer.add_connection("/odometry", msgtype, typestore=TYPESTORE)
    writer.write(connection, 0, bytes(TYPESTORE.serialize_cdr(msg, msgtype)))
    writer.close()
    return path


@pytest.mark.parametrize(
    ("case", "arguments", "code", "message"),
    [
        ("missing path", ["{tmp}/no_such_bag"], 1, "not a bag folder"),
        ("folder, no bag", ["{tmp}/plain"], 1, "no metadata.yaml"),
        ("zero rate", ["{tmp}/small", "--rate", "0"], 2, "--rate must be finite and > 0"),
        ("infinite rate", ["{tmp}/small", "--rate", "inf"], 2, "--rate must be finite and > 0"),
        ("unknown topic", ["{tmp}/small", "--topics", "odom"], 2, "not a topic of the contract"),
        ("topic not in bag", ["{tmp}/small", "--topics", "joint_states"], 1, "joint_states"),
        ("offline, no bag", ["{tmp}/no_such_bag", "--offline"], 1, "not a bag folder"),
        ("offline, no scenario", ["{tmp}/small", "--offline"], 1, "no scenario stored"),
        ("offline with --rate", ["{tmp}/small", "--offline", "--rate", "2"], 2, "--rate"),
    ],
)
def test_bad_input_is_refused_with_one_line_and_a_nonzero_exit_code(
    case: str,
    arguments: list[str],
    code: int,
    message: str,
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
) -> None:
    (tmp_path / "plain").mkdir()
    (tmp_path / "plain" / "notes.txt").write_text("not a bag\n")
    write_odometry_only_bag(tmp_path / "small")

    assert cli.main(["replay", *(a.format(tmp=tmp_path) for a in arguments)]) == code

    err = capsys.readouterr().err.strip()
    assert message in err, case
    assert err.startswith("uvms replay: ")
    assert "\n" not in err
