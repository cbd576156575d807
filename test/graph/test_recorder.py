"""uvms_recorder as a process, fed by publishers of the test on a private domain.

Checked: SIGINT and SIGTERM close the bag (exit 0, no traceback) with every message published,
a repeated message is stored once, the run's metadata reads back, a killed recorder loses at most
its open chunk, and a bad parameter is a one-line error.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys

import numpy as np
import pytest
import yaml
from rosbags.rosbag2 import Reader

from msg_defs import convert
from msg_defs.topics import CLOCK, DIAGNOSTICS, JOINT_STATES, ODOMETRY, TOPICS
from uvms_analysis.bag import custom_data
from uvms_analysis.salvage import recover_bag
from uvms_bringup.domains import DomainLease
from uvms_model.state import UvmsState

pytestmark = [pytest.mark.graph, pytest.mark.slow]

JOINTS = ("joint1", "joint2", "joint3")


class Publishers:
    """/clock, odometry and joint_states publishers of the test on one domain.

    Ready to publish once both ends are matched: the publishers see the recorder's subscriptions
    and the recorder reports (on /diagnostics) its subscriptions matched with the publishers. A
    volatile reader that matches a writer late skips what the writer sent before.
    """

    def __init__(self, domain_id: int):
        import rclpy
        from rclpy.context import Context
        from rclpy.node import Node
        from rclpy.signals import SignalHandlerOptions

        self.context = Context()  # this host only: test/conftest.py applied the isolation
        rclpy.init(
            context=self.context,
            domain_id=domain_id,
            signal_handler_options=SignalHandlerOptions.NO,
        )
        self.node = Node("recorder_test_publisher", context=self.context)
        from rclpy.executors import SingleThreadedExecutor

        self.publishers = {
            topic.name: self.node.create_publisher(topic.msg_type, topic.name, topic.qos)
            for topic in (CLOCK, ODOMETRY, JOINT_STATES)
        }
        self.recorder_matched: dict[str, str] = {}
        self.node.create_subscription(
            DIAGNOSTICS.msg_type, DIAGNOSTICS.name, self._on_diagnostics, DIAGNOSTICS.qos
        )
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)

    def _on_diagnostics(self, msg) -> None:
        for status in msg.status:
            if status.name == "uvms_recorder":
                self.recorder_matched = {kv.key: kv.value for kv in status.values}

    def matched(self) -> bool:
        self.executor.spin_once(timeout_sec=0.05)
        heard = all(
            int(self.recorder_matched.get(f"matched {name if name[0] == '/' else '/' + name}", 0))
            for name in self.publishers
        )
        return heard and all(p.get_subscription_count() >= 1 for p in self.publishers.values())

    def recorder_value(self, key: str) -> str | None:
        """The value of ``key`` in the recorder's latest /diagnostics status (after a spin)."""
        self.executor.spin_once(timeout_sec=0.05)
        return self.recorder_matched.get(key)

    def publish_steps(self, steps: range) -> None:
        for k in steps:
            t = k * 0.01
            state = UvmsState.from_eta(np.r_[0.01 * k, 0.0, 0.0, 0.0, 0.0, 0.0], np.zeros(3))
            odometry, joints = convert.state_to_messages(state, JOINTS, t)
            self.publishers["/clock"].publish(convert.clock_msg(t))
            self.publishers["odometry"].publish(odometry)
            self.publishers["joint_states"].publish(joints)

    def flush(self) -> None:
        from rclpy.duration import Duration

        for publisher in self.publishers.values():
            assert publisher.wait_for_all_acked(Duration(seconds=10))

    def close(self) -> None:
        import rclpy

        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)


@pytest.fixture
def domain():
    with DomainLease() as domain_id:
        yield domain_id


@pytest.fixture
def publishers(domain):
    publishers = Publishers(domain)
    yield publishers
    publishers.close()


def start_recorder(domain: int, *parameters: str) -> subprocess.Popen[str]:
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain))  # isolated by test/conftest.py
    command = [sys.executable, "-m", "uvms_bringup.recorder", "--ros-args"]
    for parameter in parameters:
        command += ["-p", parameter]
    return subprocess.Popen(
        command, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )


def finish(recorder: subprocess.Popen[str], signum: int) -> tuple[int, str]:
    recorder.send_signal(signum)
    try:
        out, err = recorder.communicate(timeout=30)
    except subprocess.TimeoutExpired:
        recorder.kill()
        out, err = recorder.communicate()
    return recorder.returncode, out + err


@pytest.mark.parametrize(
    "signum",
    # Ctrl-C, kill, a closed terminal, and two of the other signals that would end the process
    [signal.SIGINT, signal.SIGTERM, signal.SIGHUP, signal.SIGQUIT, signal.SIGUSR1],
    ids=lambda signum: signal.Signals(signum).name,
)
def test_a_signal_closes_the_bag_with_every_message_and_the_run_metadata(
    tmp_path, domain, publishers, graph_tools, signum
):
    parameters_file = tmp_path / "parameters.yaml"
    parameters_file.write_text("uvms_plant:\n  ros__parameters:\n    mode: lockstep\n")
    bag = tmp_path / "bag"
    recorder = start_recorder(
        domain,
        f"output:={bag}",
        "scenario:=paper_arc",
        f"parameters_file:={parameters_file}",
        "git_revision:=abc123",
    )
    try:
        graph_tools.wait_for(publishers.matched, 60, "the recorder to subscribe")
        publishers.publish_steps(range(200))
        publishers.publish_steps(range(199, 200))  # a repeat of the last step
        publishers.flush()
        # the newest stamp received, per topic (the runner waits for the last step on it)
        graph_tools.wait_for(
            lambda: publishers.recorder_value("last_stamp /odometry") == str(1_990_000_000),
            30,
            "the recorder to report the last stamp of /odometry",
        )
    finally:
        code, output = finish(recorder, signum)
    assert code == 0, output
    assert "Traceback" not in output
    assert f"stopping on {signal.Signals(signum).name}" in output

    with Reader(bag) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
        qos = {c.topic: c.ext.offered_qos_profiles for c in reader.connections}
        stamps = sorted(t for c, t, _ in reader.messages() if c.topic == "/odometry")
    assert counts["/odometry"] == counts["/joint_states"] == counts["/clock"] == 200
    assert stamps == [round(k * 0.01 * 1e9) for k in range(200)]
    assert qos["/odometry"][0].depth in (0, TOPICS["odometry"].qos.depth)  # as the graph reports
    custom = custom_data(bag)
    assert yaml.safe_load(custom["scenario"])["name"] == "paper_arc"
    assert custom["scenario_name"] == "paper_arc"
    assert custom["scenario_file"].startswith("# The article's reference scenario")
    assert custom["parameters"] == parameters_file.read_text()
    assert custom["git_revision"] == "abc123"
    recorder_info = yaml.safe_load(custom["recorder"])
    assert recorder_info["repeats_dropped"]["/odometry"] == 1
    assert recorder_info["namespace"] == "/"


def test_a_killed_recorder_loses_at_most_its_open_chunk(tmp_path, domain, publishers, graph_tools):
    from mcap.stream_reader import StreamReader

    bag = tmp_path / "bag"
    recorder = start_recorder(domain, f"output:={bag}", "chunk_interval_s:=0.2")

    def complete_messages() -> int:
        files = list(bag.glob("*.mcap"))
        if not files:
            return 0
        count = 0
        with files[0].open("rb") as stream:
            try:
                for record in StreamReader(stream).records:
                    count += type(record).__name__ == "Message"
            except Exception:  # the torn tail of a file being written
                pass
        return count

    try:
        graph_tools.wait_for(publishers.matched, 60, "the recorder to subscribe")
        publishers.publish_steps(range(100))
        publishers.flush()
        graph_tools.wait_for(lambda: complete_messages() >= 300, 30, "a flushed chunk")
        publishers.publish_steps(range(100, 110))
    finally:
        recorder.kill()
        recorder.communicate()
    assert not (bag / "metadata.yaml").exists()
    _, kept = recover_bag(bag)
    assert kept >= 300
    with Reader(bag) as reader:
        assert reader.message_count == kept


@pytest.mark.parametrize(
    ("parameters", "message"),
    [
        ((), "parameter 'output' (the bag folder) is required"),
        (("output:={tmp}",), "exists already"),
        (("output:={tmp}/bag", "topics:=[odometry, nope]"), "not in the contract"),
        (("output:={tmp}/bag", "scenario:=no_such_scenario"), "parameter 'scenario'"),
    ],
    ids=["no-output", "existing-output", "unknown-topic", "unknown-scenario"],
)
def test_a_bad_parameter_is_a_one_line_error(tmp_path, domain, parameters, message):
    recorder = start_recorder(domain, *(p.format(tmp=tmp_path) for p in parameters))
    _, err = recorder.communicate(timeout=60)
    assert recorder.returncode == 1
    assert message in err and "Traceback" not in err
    assert not (tmp_path / "bag").exists()


def test_a_full_disk_stops_the_recorder_with_one_line_and_keeps_the_complete_chunks(
    domain, publishers, graph_tools, small_disk
):
    """Issue 11 item 6: no traceback, exit 1, what was flushed stays readable."""
    from uvms_analysis.salvage import readable_bag

    bag = small_disk(256) / "bag"
    recorder = start_recorder(
        domain, f"output:={bag}", "compression:=none", "chunk_interval_s:=0.05"
    )
    try:
        graph_tools.wait_for(publishers.matched, 60, "the recorder to subscribe")
        steps = iter(range(0, 100_000, 50))

        def stopped() -> bool:
            start = next(steps)
            publishers.publish_steps(range(start, start + 50))
            return recorder.poll() is not None

        graph_tools.wait_for(stopped, 120, "the recorder to stop on the full disk", poll=0.05)
        _, err = recorder.communicate(timeout=30)
    finally:
        if recorder.poll() is None:
            recorder.kill()
            recorder.communicate()
    assert recorder.returncode == 1, err
    assert "Traceback" not in err
    lines = [line for line in err.splitlines() if line.startswith("uvms_recorder:")]
    assert len(lines) == 1 and "No space left on device" in lines[0], err
    assert "complete chunks are kept" in lines[0]
    assert not (bag / "metadata.yaml").exists()
    with readable_bag(bag) as (path, recovery):
        assert recovery is not None and recovery.messages > 0
        with Reader(path) as reader:
            assert reader.message_count == recovery.messages
