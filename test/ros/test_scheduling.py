"""uvms_ros.scheduling: the node's priority reaches the middleware's receive threads too."""

from __future__ import annotations

import os
from collections.abc import Iterator

import pytest
import rclpy
from rclpy.node import Node

from uvms_bringup.domains import DomainLease
from uvms_ros.scheduling import apply_scheduling, middleware_threads


@pytest.fixture
def node_threads() -> Iterator[list[int]]:
    """A node in this process (so Fast DDS's threads run), and those threads' ids."""
    with DomainLease() as domain_id:
        context = rclpy.Context()
        rclpy.init(context=context, domain_id=domain_id)
        node = Node("test_scheduling", context=context)
        try:
            yield list(middleware_threads())
        finally:
            node.destroy_node()
            rclpy.try_shutdown(context=context)


def test_the_middleware_threads_are_found_and_given_the_priority(node_threads) -> None:
    assert node_threads, "no dds.* thread in a process with a node"
    assert os.getpid() not in node_threads  # the main thread is set as the caller, not by name
    main_policy = os.sched_getscheduler(0)
    try:
        refused = apply_scheduling(10, ())
        if refused:
            pytest.skip(f"SCHED_FIFO not allowed here: {refused[0]}")
        assert os.sched_getscheduler(0) == os.SCHED_FIFO
        for tid in node_threads:
            assert os.sched_getscheduler(tid) == os.SCHED_FIFO
            assert os.sched_getparam(tid).sched_priority == 10
    finally:
        for tid in (0, *node_threads):
            os.sched_setscheduler(tid, main_policy, os.sched_param(0))


def test_priority_zero_leaves_every_thread_as_it_was(node_threads) -> None:
    before = {tid: os.sched_getscheduler(tid) for tid in (0, *node_threads)}
    assert apply_scheduling(0, ()) == []
    assert {tid: os.sched_getscheduler(tid) for tid in before} == before
