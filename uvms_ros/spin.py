"""The one ``main()`` of every UVMS node process (STYLE.md: the shape of rclpy's examples).

:func:`run_node` builds the node, spins it until SIGINT/SIGTERM (or until the node's ``done``
future completes, for the plant's ``exit_on_finish``), and always destroys it and shuts rclpy
down. A configuration error at start-up (``ParameterError``: a refused parameter or scenario)
prints one line, ``<node>: <reason>``, and exits with CONFIG_ERROR_EXIT_CODE; ``--help`` prints
the node's parameters and exits 0 without starting ROS.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Callable, Mapping, Sequence
from typing import Any, Final, Protocol

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.task import Future

from uvms_model.config_reader import Rule

from .parameters import CONFIG_ERROR_EXIT_CODE, ParameterError, help_text
from .process import shut_down_on_sigint
from .security import refuse_security_request

EXECUTOR_VARIABLE: Final = "UVMS_EXECUTOR"
"""The environment variable of the executor of the node processes and of the composed process:
``single`` (the default, rclpy's SingleThreadedExecutor) or ``events`` (rclpy's experimental
EventsExecutor); an evaluation knob of the bench scripts, not an option of ``uvms run``."""
EXECUTORS: Final = ("single", "events")
# How long one spin of the EventsExecutor may wait before the loop looks at the stop again [s].
_EVENTS_SPIN_S: Final = 0.1


def executor_choice(environ: Mapping[str, str] = os.environ) -> str:
    """The executor EXECUTOR_VARIABLE names (default ``single``); ParameterError otherwise."""
    choice = environ.get(EXECUTOR_VARIABLE) or EXECUTORS[0]
    if choice not in EXECUTORS:
        expected = ", ".join(EXECUTORS)
        raise ParameterError("", f"{EXECUTOR_VARIABLE}={choice}: expected one of {expected}")
    return choice


def _spin_events(node: Any, finishing: bool) -> None:
    """Spin ``node`` on an EventsExecutor until rclpy shuts down (SIGINT/SIGTERM) or, for a
    finishing node, its ``done``. Spun once at a time, as uvms_bringup.composed does: with its
    spin() and spin_until_future_complete() (rclpy 7, Jazzy wheels) a trial run timed out
    waiting for the controller's periodic /diagnostics report, and the nodes did not stop on
    SIGINT or SIGTERM (not diagnosed further)."""
    from rclpy.experimental import EventsExecutor

    executor = EventsExecutor()
    executor.add_node(node)
    while rclpy.ok() and not (finishing and node.done.done()):
        executor.spin_once(timeout_sec=_EVENTS_SPIN_S)


class FinishingNode(Protocol):
    """A node that ends its own run: ``done`` completes with the exit code."""

    exit_on_finish: bool
    done: Future

    def flush(self) -> None: ...


def run_node(
    factory: Callable[[], Node],
    node_name: str,
    parameters: Mapping[str, Rule],
    args: Sequence[str] | None = None,
    *,
    summary: str = "",
) -> None:
    """Run the node made by ``factory`` until SIGINT/SIGTERM (or its ``done``), then exit."""
    argv = list(sys.argv[1:] if args is None else args)
    if "-h" in argv or "--help" in argv:
        print(help_text(node_name, parameters, summary))
        return
    refuse_security_request(node_name)  # not available in the wheels: one line, exit 2
    shut_down_on_sigint()  # no KeyboardInterrupt inside rclpy (uvms_ros.process)
    rclpy.init(args=args)
    node: Any = None
    exit_code = 0
    try:
        node = factory()
        finishing = getattr(node, "exit_on_finish", False)
        if executor_choice() == "events":
            _spin_events(node, finishing)
        elif finishing:
            rclpy.spin_until_future_complete(node, node.done)
        else:
            rclpy.spin(node)
        if finishing and node.done.done():
            node.flush()
            exit_code = node.done.result()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except ParameterError as error:
        print(f"{node_name}: {error}", file=sys.stderr)
        exit_code = CONFIG_ERROR_EXIT_CODE
    except Exception:
        if rclpy.ok():
            raise
        # SIGINT/SIGTERM shut the context down while the node was being built: a clean stop.
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    if exit_code:
        sys.exit(exit_code)
