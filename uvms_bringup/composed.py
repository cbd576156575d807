"""The composed graph: recorder, planner, controller and plant nodes in one process, one executor.

``python -m uvms_bringup.guard uvms_bringup.composed <overrides.json>`` (the runner's
``uvms run --composed``; the ROS 2 composition idea in rclpy). The JSON file holds each role's
parameter overrides (uvms_bringup.runner.node_overrides), given to the nodes as
``parameter_overrides``; the node classes are the same as in the multi-process graph, built from
outside (no node file knows it is composed).

The start-up keeps the multi-process order: in lockstep the controller is built with the others
but not added to the executor (it takes no callback: the in-process form of the runner's
SIGSTOP) until SIGUSR1, which the runner sends once the recorder has heard step 0 of the plant
and the planner. In real time it is not held (as the runner does not pause it there): the
plant's clock waits at 0 until the graph hears it, and a controller outside the executor would
leave the first seconds of that clock on the plant's failsafe (the planner's step 0, which the
runner waits for, comes only once the clock runs).
End: the plant's ``done`` (exit_on_finish) or SIGINT/SIGTERM; then the recorder drains its queues
and closes the bag, as its own main() does. Exit code: the plant's.

The executor is rclpy's SingleThreadedExecutor; ``UVMS_EXECUTOR=events`` in the environment
(uvms_ros.spin.EXECUTOR_VARIABLE, which the node processes of the multi-process graph read too:
an evaluation knob of bench/bench_composed.py, not an option of ``uvms run``) takes
rclpy.experimental.EventsExecutor instead, the C++ events executor of the Jazzy wheels.
"""

from __future__ import annotations

import json
import signal
import sys
import threading
import time
from pathlib import Path
from typing import Any

from uvms_ros.parameters import ParameterError
from uvms_ros.spin import executor_choice

RELEASE_SIGNAL = signal.SIGUSR1
"""The runner's signal to add the controller to the executor (start stepping)."""


def main(args: list[str] | None = None) -> None:
    """Run the four nodes of one case until the plant is done or a stop signal; exit code."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.experimental import EventsExecutor
    from rclpy.signals import SignalHandlerOptions

    from uvms_bringup.recorder import DRAIN_MAX_S, QUIET_S, RecorderNode
    from uvms_controller.node import ControllerNode
    from uvms_planner.node import PlannerNode
    from uvms_plant.node import PlantNode

    argv = list(sys.argv[1:] if args is None else args)
    if len(argv) != 1:
        print("usage: python -m uvms_bringup.composed <overrides.json>", file=sys.stderr)
        sys.exit(2)
    overrides: dict[str, dict[str, Any]] = json.loads(Path(argv[0]).read_text())
    try:
        choice = executor_choice()
    except ParameterError as error:
        print(error, file=sys.stderr)
        sys.exit(2)
    stop, release = threading.Event(), threading.Event()
    for signum in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
        signal.signal(signum, lambda *_: stop.set())
    signal.signal(RELEASE_SIGNAL, lambda *_: release.set())
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    nodes: dict[str, Any] = {}
    code = 0
    try:
        classes = {
            "recorder": RecorderNode,
            "planner": PlannerNode,
            "controller": ControllerNode,
            "plant": PlantNode,
        }
        for role, cls in classes.items():
            nodes[role] = cls(parameter_overrides=_parameters(overrides[role]))
        executor = EventsExecutor() if choice == "events" else SingleThreadedExecutor()
        for role in ("recorder", "planner", "plant"):
            executor.add_node(nodes[role])
        plant, recorder = nodes["plant"], nodes["recorder"]
        if overrides["controller"].get("mode") == "realtime":
            release.set()  # not held: see the module docstring
        released = False
        while not stop.is_set() and not plant.done.done():
            if release.is_set() and not released:
                executor.add_node(nodes["controller"])
                released = True
            executor.spin_once(timeout_sec=0.1)
            recorder.drain()
        if plant.done.done():
            plant.flush()
            code = plant.done.result()
        for role in ("planner", "controller", "plant"):
            executor.remove_node(nodes[role])
        stopped = time.monotonic()
        while time.monotonic() - stopped < DRAIN_MAX_S:
            executor.spin_once(timeout_sec=0.05)
            recorder.drain()
            if time.monotonic() - max(stopped, recorder.last_message_monotonic) >= QUIET_S:
                break
        recorder.close()
    finally:
        for node in nodes.values():
            node.destroy_node()
        rclpy.try_shutdown()
    sys.exit(code)


def _parameters(values: dict[str, Any]) -> list[Any]:
    from rclpy.parameter import Parameter

    return [Parameter(name, value=value) for name, value in values.items()]


if __name__ == "__main__":
    main()
