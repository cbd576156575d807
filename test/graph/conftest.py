"""Helpers of the multi-process graph tests: `uvms run` as a subprocess, a probe node, bags.

Every test waits on a condition with a timeout (a topic value, a log line, a process exit); none
sleeps for a fixed time hoping something happened.
"""

from __future__ import annotations

import os
import re
import shutil
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
from rosbags.rosbag2 import Reader

from uvms_bringup import isolation
from uvms_model.paths import config_dir

REPO = Path(__file__).resolve().parents[2]


def graph_env() -> dict[str, str]:
    """The environment of a `uvms run` under test: this host only, no leaked ROS settings."""
    env = dict(os.environ)
    for leaked in ("ROS_DOMAIN_ID", "ROS_LOCALHOST_ONLY", "ROS_STATIC_PEERS", "ROS_NAMESPACE"):
        env.pop(leaked, None)
    isolation.apply(env, isolation.HOST)
    env["PYTHONUNBUFFERED"] = "1"
    return env


def short_scenario(
    folder: Path, duration_s: float, name: str = "short_arc", extra: str = ""
) -> Path:
    """A scenario file ``extends: paper_arc`` with another duration (and the YAML lines
    ``extra``, e.g. a disturbance), in ``folder``.

    ``extends`` resolves in the file's own folder, so paper_arc.yaml is copied next to it.
    """
    folder.mkdir(parents=True, exist_ok=True)
    shutil.copy(config_dir() / "scenarios" / "paper_arc.yaml", folder / "paper_arc.yaml")
    path = folder / f"{name}.yaml"
    path.write_text(f"extends: paper_arc\nname: {name}\nduration_s: {duration_s}\n{extra}")
    return path


def start_run(*args: str, stderr_path: Path | None = None) -> subprocess.Popen[str]:
    """`uvms run ...` in the background (stdout and stderr to files or pipes)."""
    command = [sys.executable, "-m", "uvms_bringup.cli", "run", *args]
    stderr: Any = subprocess.PIPE if stderr_path is None else stderr_path.open("w")
    return subprocess.Popen(
        command,
        cwd=REPO,
        env=graph_env(),
        stdout=subprocess.PIPE,
        stderr=stderr,
        text=True,
    )


def uvms_run(*args: str, timeout: float = 300.0) -> subprocess.CompletedProcess[str]:
    """`uvms run ...` to its end: exit code, stdout, stderr."""
    return subprocess.run(
        [sys.executable, "-m", "uvms_bringup.cli", "run", *args],
        cwd=REPO,
        env=graph_env(),
        capture_output=True,
        text=True,
        timeout=timeout,
        check=False,
    )


def wait_for(condition: Callable[[], Any], timeout: float, what: str, poll: float = 0.02) -> Any:
    """The first truthy value of ``condition()``; fails the test after ``timeout`` seconds."""
    deadline = time.monotonic() + timeout
    while True:
        value = condition()
        if value:
            return value
        if time.monotonic() > deadline:
            pytest.fail(f"timed out after {timeout} s waiting for {what}")
        time.sleep(poll)


def runner_log_value(run_dir: Path, pattern: str) -> str | None:
    """The first group of ``pattern`` in ``<run_dir>/logs/runner.log``, None if not there yet."""
    log = run_dir / "logs" / "runner.log"
    if not log.is_file():
        return None
    match = re.search(pattern, log.read_text())
    return match.group(1) if match else None


def node_pid(run_dir: Path, role: str) -> int | None:
    value = runner_log_value(run_dir, rf"started the {role} \(pid (\d+)\)")
    return int(value) if value else None


def domain_of(run_dir: Path) -> int | None:
    value = runner_log_value(run_dir, r"ROS domain (\d+)")
    return int(value) if value else None


def stop_process(process: subprocess.Popen[str]) -> None:
    """Stop a `uvms run` left running by a failed test (SIGINT, then SIGKILL)."""
    if process.poll() is None:
        process.send_signal(signal.SIGINT)
        try:
            process.wait(30)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()


class Probe:
    """A node of the test on a run's domain: the latest /clock and every /diagnostics status."""

    def __init__(self, domain_id: int):
        import rclpy
        from rclpy.context import Context
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.node import Node
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        from rclpy.signals import SignalHandlerOptions

        from msg_defs.topics import CLOCK, DIAGNOSTICS

        isolation.apply(os.environ, isolation.HOST)  # before this process's first rclpy.init
        self._context = Context()
        rclpy.init(
            context=self._context,
            domain_id=domain_id,
            signal_handler_options=SignalHandlerOptions.NO,
        )
        self._node = Node("graph_test_probe", context=self._context)
        self.sim_time = 0.0
        self.statuses: list[tuple[float, str, int, str]] = []  # (sim time, name, level, message)
        best_effort = QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT)
        self._node.create_subscription(CLOCK.msg_type, CLOCK.name, self._on_clock, best_effort)
        self._node.create_subscription(
            DIAGNOSTICS.msg_type, DIAGNOSTICS.name, self._on_diagnostics, DIAGNOSTICS.qos
        )
        self._executor = SingleThreadedExecutor(context=self._context)
        self._executor.add_node(self._node)
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _spin(self) -> None:
        try:
            while self._context.ok():
                self._executor.spin_once(timeout_sec=0.05)
        except Exception:  # the context shut down under the executor
            pass

    def _on_clock(self, msg: Any) -> None:
        self.sim_time = msg.clock.sec + msg.clock.nanosec * 1e-9

    def _on_diagnostics(self, msg: Any) -> None:
        for status in msg.status:
            level = status.level[0] if isinstance(status.level, bytes) else int(status.level)
            self.statuses.append((self.sim_time, status.name, level, status.message))

    def close(self) -> None:
        import rclpy

        rclpy.try_shutdown(context=self._context)
        self._thread.join(5.0)


def finish_runs(runs: dict[str, subprocess.Popen[str]], timeout: float = 300.0) -> dict[str, str]:
    """Wait for the background runs of start_run (each stopped if the wait fails), check that
    each exited 0; {name: its stderr}."""
    try:
        results = {name: run.communicate(timeout=timeout) for name, run in runs.items()}
    finally:
        for run in runs.values():
            stop_process(run)
    for name, run in runs.items():
        assert run.returncode == 0, results[name][1]
    return {name: result[1] for name, result in results.items()}


def topic_bytes(bag: Path, exclude: tuple[str, ...] = ()) -> list[tuple[str, int, bytes]]:
    """(topic, timestamp, serialized bytes) of every message, in a canonical order."""
    with Reader(bag) as reader:
        items = [
            (connection.topic, timestamp, bytes(raw))
            for connection, timestamp, raw in reader.messages()
            if connection.topic not in exclude
        ]
    return sorted(items, key=lambda item: (item[1], item[0]))


class GraphTools:
    """The helpers above, for the test modules (test folders are not packages here)."""

    graph_env = staticmethod(graph_env)
    short_scenario = staticmethod(short_scenario)
    start_run = staticmethod(start_run)
    uvms_run = staticmethod(uvms_run)
    wait_for = staticmethod(wait_for)
    runner_log_value = staticmethod(runner_log_value)
    node_pid = staticmethod(node_pid)
    domain_of = staticmethod(domain_of)
    stop_process = staticmethod(stop_process)
    topic_bytes = staticmethod(topic_bytes)
    finish_runs = staticmethod(finish_runs)
    Probe = Probe


@pytest.fixture(scope="session")
def graph_tools() -> type[GraphTools]:
    return GraphTools
