"""The planner's arming and the path placed where the EE is (trajectory_anchor: ee_at_arming):
disarmed, no reference; armed, the path starts at the EE of the state after arming, turned by the
vehicle's heading; armed again elsewhere, it starts there."""

from __future__ import annotations

from typing import Any

import numpy as np
from rclpy.node import Node
from rclpy.parameter import Parameter

from msg_defs.convert import state_to_messages
from msg_defs.topics import EE_REFERENCE, JOINT_STATES, ODOMETRY
from uvms_model.kinematics import Kinematics
from uvms_model.scenario import load_scenario, scenario_path
from uvms_model.state import UvmsState
from uvms_planner.node import PlannerNode
from uvms_ros import diagnostics as diag
from uvms_ros.endpoints import publisher
from uvms_ros.matching import stamp_key

SCENARIO = load_scenario(scenario_path("paper_arc"))
JOINTS = SCENARIO.description.arm_joints
KINEMATICS = Kinematics(SCENARIO.description)
POINT_A = np.array(SCENARIO.trajectory["start_m"], dtype=float)


def _away(offset: list[float], yaw_deg: float) -> UvmsState:
    start = SCENARIO.initial_state
    return UvmsState.from_eta(start.eta + np.r_[offset, 0, 0, np.radians(yaw_deg)], start.q)


class StillVehicle(Node):
    """Drivers of a vehicle at rest at ``state`` (odometry 50 Hz, joint states 100 Hz)."""

    def __init__(self, state: UvmsState, **kwargs: Any):
        super().__init__("test_still_vehicle", **kwargs)
        self.state = state
        self._odometry = publisher(self, ODOMETRY)
        self._joints = publisher(self, JOINT_STATES)
        self.create_timer(0.02, lambda: self._send(0))
        self.create_timer(0.01, lambda: self._send(1))

    def _send(self, which: int) -> None:
        messages = state_to_messages(self.state, JOINTS, self.get_clock().now().to_msg())
        (self._odometry, self._joints)[which].publish(messages[which])


def _holds(planner: PlannerNode, state: UvmsState) -> bool:
    """Whether the real-time planner's latest odometry is that of ``state`` (its position)."""
    latest = planner._odometry.latest
    return latest is not None and np.allclose(latest.value[0], state.p)


def _position(msg: Any) -> np.ndarray:
    p = msg.pose.pose.position
    return np.array([p.x, p.y, p.z])


def test_the_path_starts_at_the_ee_when_the_planner_is_armed(ros: Any) -> None:
    vehicle = ros.add(StillVehicle(_away([2.0, -3.0, 1.0], 60.0), context=ros.context))
    listener = ros.listen(EE_REFERENCE.name)
    references = listener.messages[EE_REFERENCE.name]
    planner = ros.add(
        PlannerNode(
            context=ros.context,
            parameter_overrides=[
                Parameter("mode", value="realtime"),
                Parameter("realtime_priority", value=0),
                Parameter("odometry_timeout_s", value=1.0),
                Parameter("joint_states_timeout_s", value=1.0),
                Parameter("auto_arm", value=False),
                Parameter("trajectory_anchor", value="ee_at_arming"),
            ],
        )
    )
    ros.spin_until(
        lambda: listener.has_status("uvms_planner", lambda s: "armed" in diag.status_values(s)),
        20.0,
        "the planner's report",
    )
    assert diag.status_values(listener.last_status("uvms_planner"))["armed"] == "false"
    ros.spin_for(0.5)
    assert references == [], "a disarmed planner published references"

    for offset, yaw in (([2.0, -3.0, 1.0], 60.0), ([-1.0, 4.0, 0.5], -120.0)):
        vehicle.state = _away(offset, yaw)
        ros.spin_until(  # no odometry of the old state is left on its way to the planner
            lambda: _holds(planner, vehicle.state), 10.0, "the planner to hold the new state"
        )
        ros.arm(True, "uvms_planner")
        first = len(references)
        ros.spin_until(lambda first=first: len(references) > first + 5, 20.0, "references")
        p_ee, _ = KINEMATICS.ee_pose(vehicle.state.q_pin)
        start = _position(references[first])
        np.testing.assert_allclose(start, p_ee, atol=1e-4)
        assert np.linalg.norm(start - POINT_A) > 1.0
        ros.arm(False, "uvms_planner")
        ros.spin_until(  # what it published before it was disarmed has arrived
            lambda: stamp_key(references[-1].header.stamp) == planner._last_t_ns,
            10.0,
            "the planner's last reference",
        )
        stopped = len(references)
        ros.spin_for(0.5)
        assert len(references) == stopped, "references after disarming"
