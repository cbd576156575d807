"""``uvms arm``: arm or disarm the planner or the controller (their std_srvs/SetBool ``~/arm``).

What ``ros2 service call /uvms_controller/arm std_srvs/srv/SetBool "{data: true}"`` does, for a
machine with this project's venv and no ROS 2 command-line tools (ros2cli is not on PyPI). On the
ROS domain and DDS settings of the environment (ROS_DOMAIN_ID, a tether profile from
``uvms tether``), like any node of the run: the service is found
through discovery, so the node may run on the other computer.
"""

from __future__ import annotations

import sys
import time
from typing import IO, Final

NODES: Final = ("controller", "planner")
EXIT_FAILED: Final = 1


def arm(
    node: str,
    on: bool,
    timeout_s: float = 10.0,
    namespace: str = "",
    stream: IO[str] = sys.stderr,
) -> int:
    """Call ``/<namespace>/uvms_<node>/arm`` with ``data = on``; 0 when the node answered success.

    ``timeout_s`` bounds the wait for the service to appear and for the answer [s]. One line on
    ``stream`` either way: the node's answer, or why there was none.
    """
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.signals import SignalHandlerOptions
    from std_srvs.srv import SetBool

    service = f"{namespace.rstrip('/')}/uvms_{node}/arm"
    context = rclpy.Context()
    rclpy.init(context=context, signal_handler_options=SignalHandlerOptions.NO)
    try:
        caller = rclpy.create_node("uvms_arm", context=context, start_parameter_services=False)
        client = caller.create_client(SetBool, service)
        if not client.wait_for_service(timeout_sec=timeout_s):
            why = "is the node up, on this ROS_DOMAIN_ID and network?"
            print(f"uvms arm: no {service} service within {timeout_s:g} s ({why})", file=stream)
            return EXIT_FAILED
        future = client.call_async(SetBool.Request(data=on))
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(caller)
        deadline = time.monotonic() + timeout_s
        while not future.done() and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
        if not future.done():
            print(f"uvms arm: {service} did not answer within {timeout_s:g} s", file=stream)
            return EXIT_FAILED
        answer = future.result()
        said = answer.message or ("ok" if answer.success else "refused")
        print(f"uvms arm: {service}: {said}", file=stream)
        return 0 if answer.success else EXIT_FAILED
    finally:
        rclpy.try_shutdown(context=context)
