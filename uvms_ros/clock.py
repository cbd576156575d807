"""A node's ROS clock: now, as nanoseconds or a header stamp, and a backward jump of it.

The clock is ROS time (/clock under ``use_sim_time``: lockstep, replay) or the system clock (real
time). Its backward jump is a new run or a replay restarted, and the nodes start again from
nothing then.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from rclpy.clock import JumpHandle, JumpThreshold
from rclpy.duration import Duration
from rclpy.node import Node

BACKWARD_JUMP_S = 1e-3  # a step back of more than this is a jump (not a stamp's rounding)


def now_ns(node: Node) -> int:
    """The node's clock now [ns]."""
    return node.get_clock().now().nanoseconds


def now_stamp(node: Node) -> Any:
    """The node's clock now, as a builtin_interfaces/Time header stamp."""
    return node.get_clock().now().to_msg()


def on_backward_jump(node: Node, callback: Callable[[], None]) -> JumpHandle:
    """Call ``callback()`` after the node's clock goes back by more than BACKWARD_JUMP_S.

    Keep the handle returned as long as the node lives: rclpy unregisters the callback when the
    handle is collected (and a collected handle left registered made the clock call into a freed
    object).
    """
    return node.get_clock().create_jump_callback(
        JumpThreshold(min_forward=None, min_backward=Duration(seconds=-BACKWARD_JUMP_S)),
        post_callback=lambda jump: callback(),
    )
