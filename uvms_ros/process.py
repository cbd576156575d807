"""How a node process of the graph stops on Ctrl-C: set up in main() before rclpy.init.

rclpy's SIGINT handler shuts the context down and then calls the handler that was there before
it. Python's default one raises KeyboardInterrupt wherever the main thread is at that moment, also
inside rclpy's executor while it builds a Task, which then prints "Exception ignored in
Task.__del__ ... AttributeError" on stderr at exit (seen once in the SIGINT test of the plant).
With a handler that does nothing there, the shutdown alone ends the spin with
ExternalShutdownException, which every main() catches: exit 0, nothing on stderr.

END_SIGNAL (SIGUSR2) is the runner's request to a plant to end the run at its current step (in
real time its next control instant) as if it had finished, START_SIGNAL (SIGUSR1) its release
of a real-time plant's clock held at 0 (``start_on_signal``) once the recorder has heard the
plant (uvms_plant.node):
:func:`on_request` notes either in a flag that the node reads on its executor thread (a signal
handler runs between any two bytecodes of the main thread, so it touches nothing else).
"""

from __future__ import annotations

import signal
import threading
from types import FrameType
from typing import Final

END_SIGNAL: Final = signal.SIGUSR2
"""The runner's request to a plant: finish the run at the current step (real time: the next
control instant)."""
START_SIGNAL: Final = signal.SIGUSR1
"""The runner's release of a real-time plant's held clock: the recorder hears the plant."""


def shut_down_on_sigint() -> None:
    """Let rclpy's own SIGINT handler (installed by rclpy.init after this) stop the node."""
    signal.signal(signal.SIGINT, _after_rclpy_shutdown)


def _after_rclpy_shutdown(signum: int, frame: FrameType | None) -> None:
    """Nothing to do: rclpy's handler has shut the context down already."""


def on_request(signum: signal.Signals) -> threading.Event:
    """An event set by ``signum`` (END_SIGNAL, START_SIGNAL) from now on (main thread only;
    elsewhere one never set)."""
    requested = threading.Event()
    if threading.current_thread() is threading.main_thread():
        signal.signal(signum, lambda signum, frame: requested.set())
    return requested
