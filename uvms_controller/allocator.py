"""ROS 2 node ``uvms_allocator``: a small allocator between the controller and a thruster driver.

For a vehicle whose drivers take per-thruster commands while the controller publishes only
``controller/wrench`` (``thruster_output: none``), or to allocate on another computer than the
controller's. In: ``controller/wrench`` (the body wrench in ``body_frame_id`` of
``frame_convention``, converted at the message boundary, msg_defs.convert). Out:
``controller/thrusters`` (std_msgs/Float64MultiArray, the description's thruster order): for
every wrench, the allocation with saturation and, for ``thruster_output: pwm``, the T200 PWM
of the controller's own code (uvms_controller.outputs.ThrusterCommands), so the two ways give
the same commands.

Watchdog (wall clock): when no valid wrench came for ``wrench_timeout_s`` (the controller stopped,
the link dropped), the neutral command (0 N / 1500 us) goes out every ``wrench_timeout_s`` until
wrenches come again, and /diagnostics reports STALE. A wrench that breaks the contract (frame,
NaN), or whose stamp is more than ``wrench_timeout_s`` old or ahead on the node's clock or older
than the last one (a late, replayed or forged command: uvms_ros.inputs.LatestInput.offer_fresh),
is refused, counted and reported (WARN); nothing is published for it.
"""

from __future__ import annotations

import time
from functools import partial
from typing import Any, Final

import numpy as np
from rclpy.clock import Clock, ClockType
from rclpy.node import Node

from msg_defs.convert import (
    MessageError,
    array_to_msg,
    stamp_to_nanoseconds,
    wrench_command_from_msg,
)
from msg_defs.topics import DIAGNOSTICS, THRUSTER_COMMAND, WRENCH_COMMAND
from uvms_model.config_reader import choice, positive, text
from uvms_ros import diagnostics as diag
from uvms_ros.clock import now_stamp
from uvms_ros.endpoints import publisher, subscription
from uvms_ros.inputs import LatestInput
from uvms_ros.parameters import ParameterError, declare_node_parameters, load_scenario_parameter
from uvms_ros.realtime import FRAME_PARAMETERS, wire_frames
from uvms_ros.spin import run_node

from .outputs import ThrusterCommands, thruster_commands_from_parameters
from .parameters import SHELL_PARAMETERS as CONTROLLER_PARAMETERS

NODE_NAME: Final = "uvms_allocator"

PARAMETERS: Final = {
    "scenario": text(
        "scenario YAML file, or a scenario name in config/scenarios: the description's "
        "thrusters (order, geometry, limits)",
        read_only=True,
    ),
    "thruster_output": choice(
        ("force", "pwm"),
        "controller/thrusters as forces [N] or as ESC PWM [us] through thrust_curve",
        read_only=True,
    ),
    "thrust_curve": CONTROLLER_PARAMETERS["thrust_curve"],
    "wrench_timeout_s": positive(
        "wall time without a valid controller/wrench before the neutral command goes out (also "
        "the period of the neutral command)",
        "s",
        read_only=True,
    ),
    **FRAME_PARAMETERS,
    "diagnostics_period_s": CONTROLLER_PARAMETERS["diagnostics_period_s"],
}
"""The allocator's parameters (defaults: config/params/allocator.yaml)."""


class AllocatorNode(Node):
    """controller/wrench -> controller/thrusters (module docstring)."""

    def __init__(self, **kwargs: Any):
        super().__init__(NODE_NAME, **kwargs)  # kwargs: context, parameter_overrides (tests)
        self._params = declare_node_parameters(self, NODE_NAME, PARAMETERS)
        p = self._params
        scenario = load_scenario_parameter(p["scenario"])
        try:
            commands = thruster_commands_from_parameters(scenario, p.values)
        except ValueError as error:
            raise ParameterError("thrust_curve", str(error)) from None
        assert commands is not None  # thruster_output is force or pwm
        self._commands: ThrusterCommands = commands
        self._frames = wire_frames(p.values)
        self._neutral = self._message(np.zeros(6))
        self._allocated = self._neutral_sent = 0
        timeout_ns = round(p["wrench_timeout_s"] * 1e9)
        # the wrench as a command input: refused when too old, ahead or out of order
        self._wrench: LatestInput[np.ndarray] = LatestInput(
            WRENCH_COMMAND.name, timeout_ns, timeout_ns
        )
        self._last_wrench = time.monotonic()
        self._stale = False
        self._pub = publisher(self, THRUSTER_COMMAND)
        subscription(self, WRENCH_COMMAND, self._on_wrench, latest=True)
        self._health = diag.Health(
            self.get_name(),
            publisher(self, DIAGNOSTICS).publish,
            partial(now_stamp, self),
            self._values,
        )
        self._health.set_condition(diag.Level.OK, "waiting for controller/wrench")
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(p["wrench_timeout_s"], self._watchdog, clock=steady)
        self.create_timer(p["diagnostics_period_s"], self._health.report_period, clock=steady)
        self.get_logger().info(
            f"allocating controller/wrench to {commands.allocation.n_thrusters} thrusters "
            f"({p['thruster_output']}) on '{scenario.name}'"
        )

    def _message(self, tau_v: np.ndarray) -> Any:
        return array_to_msg(self._commands.commands(tau_v), "thrusters", THRUSTER_COMMAND.name)

    def _on_wrench(self, msg: Any) -> None:
        try:
            tau_v = wrench_command_from_msg(msg, self._frames)
        except MessageError as error:
            self._wrench.reject("contract", str(error))
        else:
            stamp_ns = stamp_to_nanoseconds(msg.header.stamp)
            if self._wrench.offer_fresh(tau_v, stamp_ns, self.get_clock().now().nanoseconds):
                self._allocate(tau_v)
                return
        self._health.event(diag.Level.WARN, f"rejected: {self._wrench.last_refusal}")

    def _allocate(self, tau_v: np.ndarray) -> None:
        self._pub.publish(self._message(tau_v))
        self._allocated += 1
        self._last_wrench = time.monotonic()
        if self._stale or self._allocated == 1:
            self._stale = False
            self._health.set_condition(diag.Level.OK, "allocating")

    def _watchdog(self) -> None:
        if time.monotonic() - self._last_wrench < self._params["wrench_timeout_s"]:
            return
        if not self._stale:
            self._stale = True
            reason = f"no controller/wrench for {self._params['wrench_timeout_s']} s: neutral"
            self.get_logger().warning(reason)
            self._health.set_condition(diag.Level.STALE, reason)
        self._pub.publish(self._neutral)
        self._neutral_sent += 1

    def _values(self) -> dict[str, object]:
        return {
            "allocated": self._allocated,
            diag.REJECTED: self._wrench.refused_total,
            "neutral_sent": self._neutral_sent,
            "thruster_output": self._params["thruster_output"],
        }


def main(args: list[str] | None = None) -> None:
    """Run the allocator until SIGINT or SIGTERM (``--help``: its parameters)."""
    run_node(AllocatorNode, NODE_NAME, PARAMETERS, args, summary=__doc__.split("\n\n")[0])


if __name__ == "__main__":
    main()
