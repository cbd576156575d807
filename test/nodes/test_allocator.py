"""uvms_allocator: controller/wrench (here REP-103, FLU) -> controller/thrusters (T200 PWM) in
the description's order, neutral when the wrenches stop, a bad wrench refused."""

from __future__ import annotations

from typing import Any

import numpy as np
from rclpy.node import Node
from rclpy.parameter import Parameter

from msg_defs.convert import WireFrames, array_from_msg, nanoseconds_to_stamp, tau_to_messages
from msg_defs.topics import THRUSTER_COMMAND, WRENCH_COMMAND
from uvms_controller.allocator import AllocatorNode
from uvms_model.scenario import load_scenario, scenario_path
from uvms_model.thrust_curve import default_thrust_curve
from uvms_ros import diagnostics as diag
from uvms_ros.endpoints import publisher, subscription

SCENARIO = load_scenario(scenario_path("paper_arc"))
K = len(SCENARIO.description.thrusters)
ENU = WireFrames("enu", "odom", "base_link")
TAU_V = np.array([30.0, -10.0, 40.0, 1.0, -2.0, 3.0])  # FSD: forward, to port, down


class WrenchSource(Node):
    """controller/wrench of TAU_V in FLU at 50 Hz while ``on``."""

    def __init__(self, **kwargs: Any):
        super().__init__("test_wrench_source", **kwargs)
        self.on, self.frames, self.stamp_offset_ns = True, ENU, 0
        self._pub = publisher(self, WRENCH_COMMAND)
        self.create_timer(0.02, self._send)

    def _send(self) -> None:
        if self.on:
            tau = np.r_[TAU_V, np.zeros(SCENARIO.description.n_joints)]
            now = self.get_clock().now().nanoseconds + self.stamp_offset_ns
            stamp = nanoseconds_to_stamp(now)
            wrench, _ = tau_to_messages(tau, SCENARIO.description.arm_joints, stamp, self.frames)
            self._pub.publish(wrench)


def test_the_allocator_turns_wrenches_into_pwm_and_falls_back_to_neutral(ros: Any) -> None:
    source = ros.add(WrenchSource(context=ros.context))
    listener = ros.listen()
    received: list[np.ndarray] = []
    subscription(listener, THRUSTER_COMMAND, lambda m: received.append(array_from_msg(m, K, "")))
    ros.add(
        AllocatorNode(
            context=ros.context,
            parameter_overrides=[
                Parameter("frame_convention", value="enu"),
                Parameter("world_frame_id", value="odom"),
                Parameter("body_frame_id", value="base_link"),
            ],
        )
    )
    ros.spin_until(lambda: len(received) >= 10, 20.0, "thruster commands")
    # back through the curve and the description's thrusters: the FSD wrench sent as FLU
    u = default_thrust_curve().thrust(received[-1])
    np.testing.assert_allclose(SCENARIO.description.thruster_matrix @ u, TAU_V, atol=1e-6)
    assert np.all(received[-1] != 1500.0)

    source.on = False
    ros.spin_until(lambda: np.all(received[-1] == 1500.0), 5.0, "the neutral command")
    ros.spin_until(
        lambda: listener.has_status(
            "uvms_allocator", lambda s: diag.status_level(s) == diag.Level.STALE
        ),
        5.0,
        "STALE on /diagnostics",
    )

    refused = 0
    # not the allocator's frame; then a late (or replayed) and a forged far-ahead stamp
    for frames, offset_s in ((WireFrames("ned", "map_ned", "base_link_fsd"), 0.0), (ENU, -5.0),
                             (ENU, 1000.0)):  # fmt: skip
        source.frames, source.stamp_offset_ns = frames, round(offset_s * 1e9)
        source.on = True
        ros.spin_until(lambda n=refused: _rejected(listener) > n, 10.0, "the refused wrenches")
        ros.spin_for(0.3)
        assert np.all(received[-1] == 1500.0), f"a refused wrench was allocated ({offset_s} s)"
        refused = _rejected(listener)


def _rejected(listener: Any) -> int:
    statuses = listener.statuses.get("uvms_allocator", [])
    return max((int(diag.status_values(s).get(diag.REJECTED, "0")) for s in statuses), default=0)
