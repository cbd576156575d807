"""Fixtures of the in-process node tests: a private ROS context per test, waiting on conditions.

Each test gets its own rclpy.Context on a domain id leased for the test (uvms_bringup.domains'
DomainLease: a lock file per id), so tests running at the same time on this machine (other
pytest sessions, the graph tests, runs) never hear each other; DDS stays on this machine
(test/conftest.py applies uvms_bringup.isolation).
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Iterator
from typing import Any

import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from std_srvs.srv import SetBool

from msg_defs.topics import DIAGNOSTICS, TOPICS, Topic
from uvms_bringup.domains import DomainLease
from uvms_ros.endpoints import subscription
from uvms_ros.matching import stamp_key


class Ros:
    """A private context, its executor, and the nodes added to it (destroyed at the end)."""

    def __init__(self, domain_id: int):
        self.domain_id = domain_id
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain_id)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.nodes: list[Node] = []

    def listen(self, *topic_names: str) -> Listener:
        """A Listener of these contract topics (and /diagnostics) on this context."""
        return self.add(Listener([TOPICS[name] for name in topic_names], context=self.context))

    def arm(self, data: bool, node: str = "uvms_controller") -> int:
        """Call the ~/arm service of ``node``; the clock [ns] once it answered."""
        client_node = self.add(Node(f"test_arm_{len(self.nodes)}", context=self.context))
        client = client_node.create_client(SetBool, f"{node}/arm")
        self.spin_until(lambda: client.service_is_ready(), 10.0, "the ~/arm service")
        future = client.call_async(SetBool.Request(data=data))
        self.spin_until(future.done, 10.0, "the ~/arm answer")
        assert future.result().success
        return client_node.get_clock().now().nanoseconds

    def restart(self) -> None:
        """Close everything and start again with a fresh context on the same domain."""
        self.close()
        self.__init__(self.domain_id)

    def add(self, node: Node) -> Any:
        self.executor.add_node(node)
        self.nodes.append(node)
        return node

    def spin_until(self, condition: Callable[[], bool], timeout: float, what: str = "") -> None:
        """Spin until ``condition()`` holds; fail after ``timeout`` seconds of wall time."""
        deadline = time.monotonic() + timeout
        while not condition():
            if time.monotonic() > deadline:
                pytest.fail(f"timed out after {timeout} s waiting for {what or condition}")
            self.executor.spin_once(timeout_sec=0.02)

    def spin_for(self, seconds: float) -> None:
        """Spin for a while (to show that something does NOT happen)."""
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            self.executor.spin_once(timeout_sec=0.02)

    def close(self) -> None:
        for node in self.nodes:
            self.executor.remove_node(node)
            node.destroy_node()
        self.executor.shutdown()
        rclpy.try_shutdown(context=self.context)


@pytest.fixture(autouse=True)
def normal_scheduling() -> Iterator[None]:
    """Every test leaves the process's main thread as it found it: a real-time node built here
    with a realtime_priority (or cpu_affinity) sets them on the calling thread, the test's, and a
    SCHED_FIFO main thread later spin-waited forever on OpenBLAS's normal-priority workers."""
    policy, affinity = os.sched_getscheduler(0), os.sched_getaffinity(0)
    yield
    changed = os.sched_getscheduler(0) != policy or os.sched_getaffinity(0) != affinity
    os.sched_setscheduler(0, policy, os.sched_param(0))
    os.sched_setaffinity(0, affinity)
    assert not changed, "the test left the main thread's scheduling changed (realtime_priority 0)"


@pytest.fixture
def ros() -> Iterator[Ros]:
    with DomainLease() as domain_id:
        session = Ros(domain_id)
        try:
            yield session
        finally:
            session.close()


class Listener(Node):
    """Records every message of the contract topics it is given, and every diagnostic status."""

    def __init__(self, topics: list[Topic], **kwargs: Any):
        super().__init__("test_listener", **kwargs)
        self.messages: dict[str, list[Any]] = {topic.name: [] for topic in topics}
        self.statuses: dict[str, list[Any]] = {}
        for topic in topics:
            subscription(self, topic, self.messages[topic.name].append)
        subscription(self, DIAGNOSTICS, self._on_diagnostics)

    def _on_diagnostics(self, msg: Any) -> None:
        for status in msg.status:
            self.statuses.setdefault(status.name, []).append(status)

    def by_stamp(self, topic: str) -> dict[int, Any]:
        """The first message of each stamp (repeated stamps are the start-up re-publications)."""
        result: dict[int, Any] = {}
        for msg in self.messages[topic]:
            result.setdefault(stamp_key(msg.header.stamp), msg)
        return result

    def last_status(self, node_name: str) -> Any | None:
        statuses = self.statuses.get(node_name)
        return statuses[-1] if statuses else None

    def has_status(self, node_name: str, predicate: Callable[[Any], bool]) -> bool:
        return any(predicate(status) for status in self.statuses.get(node_name, []))


def numbers(msg: Any) -> list[float]:
    """Every float field of a message, nested (to look for NaN)."""
    found: list[float] = []
    for name in msg.get_fields_and_field_types():
        value = getattr(msg, name)
        if isinstance(value, float):
            found.append(value)
        elif hasattr(value, "get_fields_and_field_types"):
            found.extend(numbers(value))
        elif hasattr(value, "__len__") and not isinstance(value, str | bytes):
            found.extend(float(v) for v in value if isinstance(v, float))
    return found


@pytest.fixture
def message_numbers() -> Callable[[Any], list[float]]:
    """:func:`numbers` for the test modules (a conftest is not importable in importlib mode)."""
    return numbers
