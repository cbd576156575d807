"""uvms_ros.clock: the node's clock now, and the call on its backward jump (a new run)."""

from __future__ import annotations

from collections.abc import Iterator

import pytest
import rclpy
from rclpy.context import Context
from rclpy.node import Node
from rclpy.time import Time

from uvms_bringup.domains import DomainLease
from uvms_ros.clock import now_ns, now_stamp, on_backward_jump


@pytest.fixture
def node() -> Iterator[Node]:
    with DomainLease() as domain_id:
        context = Context()
        rclpy.init(context=context, domain_id=domain_id)
        node = Node("test_clock", context=context)
        node.get_clock()._set_ros_time_is_active(True)  # what use_sim_time does on /clock
        try:
            yield node
        finally:
            node.destroy_node()
            rclpy.try_shutdown(context=context)


def _set(node: Node, seconds: float) -> None:
    node.get_clock().set_ros_time_override(Time(nanoseconds=round(seconds * 1e9)))


def test_now_is_the_nodes_clock_in_nanoseconds_and_as_a_stamp(node: Node) -> None:
    _set(node, 12.5)
    assert now_ns(node) == 12_500_000_000
    stamp = now_stamp(node)
    assert (stamp.sec, stamp.nanosec) == (12, 500_000_000)


def test_the_callback_runs_on_a_backward_jump_only(node: Node) -> None:
    jumps: list[int] = []
    handle = on_backward_jump(node, lambda: jumps.append(now_ns(node)))
    _set(node, 10.0)
    _set(node, 11.0)  # forward: a run going on
    _set(node, 10.9995)  # back by less than 1 ms: not a jump
    assert jumps == []
    _set(node, 2.0)  # back by 9 s: a new run
    assert jumps == [2_000_000_000]
    del handle
