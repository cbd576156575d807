"""A node process that does not outlive its runner: ``python -m uvms_bringup.guard <module> ...``.

The runner starts every node through this module (uvms_bringup.processes.node_command). Before
the node's own module runs (as ``python -m <module>`` would run it, the rest of the command line
its arguments), two things tie the process to the runner whose pid is in UVMS_PARENT_PID:

* Linux's PR_SET_PDEATHSIG (prctl through ctypes): the kernel sends the death signal when the
  runner dies, SIGKILL included;
* a parent watch, a daemon thread that sends the same signal when ``os.getppid()`` is no longer
  the runner (a runner that died before the prctl, a system without it), and ends the process
  EXIT_GRACE_S later if it is still there, with a line on stderr (the node's log) saying so.

The guard also enables faulthandler, so that a node ended by a fault (SIGSEGV, SIGABRT, ...)
leaves its Python stacks in its log: no node ends without its log telling why.

The death signal is UVMS_DEATH_SIGNAL (a name, default SIGTERM): SIGTERM lets a node stop as it
does when asked (the recorder closes its bag); the runner gives SIGKILL to a node it may hold
stopped (SIGSTOP), which no other signal would end.
"""

from __future__ import annotations

import contextlib
import ctypes
import faulthandler
import os
import runpy
import signal
import sys
import threading
import time
from typing import Final

PARENT_ENV: Final = "UVMS_PARENT_PID"
SIGNAL_ENV: Final = "UVMS_DEATH_SIGNAL"
WATCH_PERIOD_S: Final = 0.2
EXIT_GRACE_S: Final = 30.0  # after the death signal, the watch ends the process [s]
EXIT_ORPHANED: Final = 3
_PR_SET_PDEATHSIG: Final = 1


def die_with_parent(parent: int, signum: int = signal.SIGTERM) -> None:
    """Have ``signum`` sent to this process when the process ``parent`` (its parent) dies."""
    if sys.platform.startswith("linux"):
        with contextlib.suppress(OSError, AttributeError):
            ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, int(signum), 0, 0, 0)
    threading.Thread(
        target=_watch, args=(parent, signal.Signals(signum)), name="uvms-parent-watch", daemon=True
    ).start()


def _watch(parent: int, signum: signal.Signals) -> None:
    while os.getppid() == parent:
        time.sleep(WATCH_PERIOD_S)
    os.kill(os.getpid(), signum)
    time.sleep(EXIT_GRACE_S)
    with contextlib.suppress(OSError, ValueError):
        print(
            f"uvms guard: still running {EXIT_GRACE_S:g} s after {signum.name} (the runner "
            f"{parent} is gone): ended with exit code {EXIT_ORPHANED}",
            file=sys.stderr,
            flush=True,
        )
    os._exit(EXIT_ORPHANED)


def main() -> None:
    if len(sys.argv) < 2:
        sys.exit("usage: python -m uvms_bringup.guard <module> [arguments...]")
    module, arguments = sys.argv[1], sys.argv[2:]
    faulthandler.enable()  # a fault's Python stacks go to stderr, the node's log
    parent = int(os.environ.get(PARENT_ENV, os.getppid()))
    die_with_parent(parent, signal.Signals[os.environ.get(SIGNAL_ENV, "SIGTERM")])
    sys.argv = [module, *arguments]
    runpy.run_module(module, run_name="__main__", alter_sys=True)


if __name__ == "__main__":
    main()
