"""Real-time scheduling of a node's threads: SCHED_FIFO priority and CPU affinity (Linux).

``realtime_priority`` > 0 asks for SCHED_FIFO at that priority (1-99) for the calling thread and
for the middleware's threads of the process (Fast DDS names them ``dds.*``: the receive threads
that deliver the node's inputs; at normal priority a CPU-bound process delays every message
however high the executor's priority: against the bridge double with two CPU hogs on 2 cores
the controller's odometry age p99 was 84-94 ms with the executor alone at SCHED_FIFO, 33-41 ms
with these threads too); without the right (no CAP_SYS_NICE, no
RLIMIT_RTPRIO) the threads stay at normal priority and the node logs one warning. Other threads
(numpy's OpenBLAS workers, which spin while they wait) keep their policy. ``cpu_affinity`` (CPU
indices; empty: all) pins the same threads (and the threads they start afterwards). Both return
what was refused, so the node reports it.
"""

from __future__ import annotations

import os
from collections.abc import Iterator, Sequence
from pathlib import Path

MIDDLEWARE_THREADS = ("dds.",)
"""Name prefixes of the middleware's threads given the node's scheduling (Fast DDS's)."""


def middleware_threads() -> Iterator[int]:
    """The thread ids of this process whose name starts with a MIDDLEWARE_THREADS prefix."""
    for task in Path("/proc/self/task").glob("*"):
        try:
            name = (task / "comm").read_text().strip()
        except OSError:  # the thread ended meanwhile
            continue
        if name.startswith(MIDDLEWARE_THREADS):
            yield int(task.name)


def apply_scheduling(priority: int, cpus: Sequence[int]) -> list[str]:
    """Set the policy and affinity of the calling thread and of the middleware's threads; the
    refusals as one-line reasons."""
    refused = []
    threads = (0, *middleware_threads())
    if priority:
        try:
            for tid in threads:
                os.sched_setscheduler(tid, os.SCHED_FIFO, os.sched_param(priority))
        except (OSError, AttributeError) as error:
            refused.append(
                f"realtime_priority {priority}: SCHED_FIFO refused ({error}); "
                "running at normal priority"
            )
    if cpus:
        try:
            for tid in threads:
                os.sched_setaffinity(tid, {int(cpu) for cpu in cpus})
        except (OSError, ValueError, AttributeError) as error:
            refused.append(f"cpu_affinity {list(cpus)}: refused ({error}); all CPUs used")
    return refused
