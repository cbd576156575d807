"""The runner's own view of a run's graph: a monitor node on the run's domain (ARCHITECTURE.md 6).

:class:`GraphMonitor` joins the domain with a small node spun in a thread: /clock for the progress
line and the real-time factor, /diagnostics for the recorder's matched subscriptions, received
messages and newest stamps and the plant's reports, and the nodes' parameter services
(:class:`ParameterRead`). It applies the run's DDS isolation (uvms_bringup.isolation) to the
runner's own environment.
"""

from __future__ import annotations

import contextlib
import os
import threading
import time
from collections.abc import Mapping, Sequence
from typing import Any

from msg_defs.topics import Topic
from uvms_bringup import isolation
from uvms_bringup.processes import NODE_NAMES


class GraphMonitor:
    """A node of the runner on the run's domain, spun in a thread: sim time, statuses, params."""

    def __init__(self, domain_id: int):
        isolation.apply(os.environ)  # before the first participant of this process
        import rclpy
        from rclpy.context import Context
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.node import Node
        from rclpy.qos import QoSProfile, ReliabilityPolicy

        from msg_defs.topics import CLOCK, DIAGNOSTICS

        self._lock = threading.Lock()
        self.sim_time = 0.0
        self.first_clock: tuple[float, float] | None = None  # (wall, t) of the first t > 0
        self.last_clock: tuple[float, float] | None = None
        self.finished_wall: float | None = None  # the plant reported "finished"
        self.statuses: dict[str, Any] = {}
        self._context = Context()
        rclpy.init(
            context=self._context, domain_id=domain_id, signal_handler_options=_no_signals()
        )
        self.node = Node(f"uvms_runner_{os.getpid()}_{domain_id}", context=self._context)
        best_effort = QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT)
        self.node.create_subscription(CLOCK.msg_type, CLOCK.name, self._on_clock, best_effort)
        self.node.create_subscription(
            DIAGNOSTICS.msg_type, DIAGNOSTICS.name, self._on_diagnostics, DIAGNOSTICS.qos
        )
        self._executor = SingleThreadedExecutor(context=self._context)
        self._executor.add_node(self.node)
        self._thread = threading.Thread(target=self._spin, name="uvms-monitor", daemon=True)
        self._thread.start()

    def _spin(self) -> None:
        from rclpy.executors import ExternalShutdownException

        with contextlib.suppress(ExternalShutdownException, Exception):
            while self._context.ok():
                self._executor.spin_once(timeout_sec=0.1)

    def _on_clock(self, msg: Any) -> None:
        t = msg.clock.sec + msg.clock.nanosec * 1e-9
        now = time.monotonic()
        with self._lock:
            if t > 0 and self.first_clock is None:
                self.first_clock = (now, t)
            if t > self.sim_time:
                self.sim_time = t
                self.last_clock = (now, t)

    def real_time_factor(self) -> float | None:
        """Simulated over wall time between the first and the last /clock heard (None: too few).

        The first /clock past 0 may come late (discovery; the plant holds /clock at 0 until
        the graph hears it), so the rate is measured, not the time since the start.
        """
        with self._lock:
            first, last = self.first_clock, self.last_clock
        if first is None or last is None or last[0] - first[0] < 0.05:
            return None
        return (last[1] - first[1]) / (last[0] - first[0])

    def _on_diagnostics(self, msg: Any) -> None:
        from uvms_ros.diagnostics import run_finished

        with self._lock:
            for status in msg.status:
                if status.name == NODE_NAMES["plant"] and self.finished_wall is None:
                    if run_finished(status):
                        self.finished_wall = time.monotonic()
                self.statuses[status.name] = (
                    time.monotonic(),
                    _level(status.level),
                    status.message,
                    {kv.key: kv.value for kv in status.values},
                )

    def status(self, name: str) -> tuple[float, int, str, dict[str, str]] | None:
        with self._lock:
            return self.statuses.get(name)

    def reports_at_least(self, node: str, key: str, value: int) -> bool:
        """Whether ``node``'s last /diagnostics report has the integer ``key`` >= ``value``."""
        status = self.status(node)
        if status is None:
            return False
        reported = status[3].get(key)
        return reported is not None and reported.isdigit() and int(reported) >= value

    def recorder_reports(self, what: str, topics: Sequence[Topic], at_least: int = 1) -> bool:
        """Whether the recorder reports ``what`` >= ``at_least`` for each of ``topics``
        (``matched``: matched publishers, ``received``: messages, ``last_stamp``: the newest
        stamp received [ns])."""
        return not self.recorder_lacks(what, topics, at_least)

    def recorder_lacks(self, what: str, topics: Sequence[Topic], at_least: int = 1) -> list[str]:
        """The topics (absolute names) of ``topics`` for which the recorder does not report
        ``what`` >= ``at_least`` (see :meth:`recorder_reports`): all of them before its first
        report."""
        status = self.status(NODE_NAMES["recorder"])
        values = status[3] if status is not None else {}
        lacking = []
        for topic in topics:
            absolute = topic.name if topic.name.startswith("/") else f"/{topic.name}"
            count = values.get(f"{what} {absolute}")
            if count is None or int(count) < at_least:
                lacking.append(absolute)
        return lacking

    def read_parameters(self, node_name: str, timeout_s: float = 30.0) -> ParameterRead:
        """Start reading every parameter of a node (its parameter services); poll the result."""
        return ParameterRead(self.node, node_name, timeout_s)

    def close(self) -> None:
        import rclpy

        rclpy.try_shutdown(context=self._context)
        self._thread.join(timeout=5.0)
        with contextlib.suppress(Exception):
            self.node.destroy_node()


class ParameterRead:
    """Every parameter of one node through its parameter services, without blocking.

    :meth:`poll` advances (services ready -> list -> get) and returns True once ``values`` holds
    ``{name: value}`` or ``failed`` is set (no answer within the timeout).
    """

    def __init__(self, node: Any, node_name: str, timeout_s: float):
        from rclpy.parameter_client import AsyncParameterClient

        self.node_name = node_name
        self._client = AsyncParameterClient(node, node_name)
        self._deadline = time.monotonic() + timeout_s
        self._listing: Any = None
        self._getting: Any = None
        self._names: list[str] = []
        self.values: dict[str, Any] | None = None
        self.failed = False

    def give_up(self) -> None:
        if self.values is None:
            self.failed = True

    def poll(self) -> bool:
        from rclpy.parameter import parameter_value_to_python

        if self.values is not None or self.failed:
            return True
        if time.monotonic() > self._deadline:
            self.failed = True
            return True
        if self._listing is None:
            if self._client.services_are_ready():
                self._listing = self._client.list_parameters()
            return False
        if self._getting is None:
            if not self._listing.done():
                return False
            self._names = sorted(self._listing.result().result.names)
            self._getting = self._client.get_parameters(self._names)
            return False
        if not self._getting.done():
            return False
        values = self._getting.result().values
        self.values = {
            name: parameter_value_to_python(value)
            for name, value in zip(self._names, values, strict=True)
        }
        return True


def _no_signals() -> Any:
    from rclpy.signals import SignalHandlerOptions

    return SignalHandlerOptions.NO


def _level(raw: Any) -> int:
    return raw[0] if isinstance(raw, bytes | bytearray) else int(raw)


def nested_parameters(values: Mapping[str, Any]) -> dict[str, Any]:
    """``{"a.b": v}`` -> ``{"a": {"b": v}}``: parameters as a ROS parameter YAML nests them."""
    tree: dict[str, Any] = {}
    for name, value in sorted(values.items()):
        *parents, leaf = name.split(".")
        node = tree
        for parent in parents:
            node = node.setdefault(parent, {})
        node[leaf] = list(value) if isinstance(value, tuple) else value
    return tree
