"""Wall time of one lockstep run eight ways, in one session: library loop, composed,
multi-process, on either executor, with every step's messages and with a lighter step.

paper_arc, proposed_c1 (30 s simulated by default): uvms_bringup.closed_loop.run_case (the
one-process library loop, no ROS), `uvms run --composed` (the four nodes in one process on one
executor: rclpy's SingleThreadedExecutor, then its experimental EventsExecutor through
uvms_ros.spin.EXECUTOR_VARIABLE) and `uvms run` (four processes, the reference; then with the
EventsExecutor in each node process); then the multi-process rows and the composed
EventsExecutor row again with the lighter step of campaigns
(`--ground-truth-every 0 --internals-every 0`: 9 topics a step instead of 13, msg_defs.topics
.OPTIONAL). The graph figures are the stepping's wall time from `uvms run`'s metrics (without the
start-up) and the real-time factor (simulated over that wall time); each is printed as a ratio
to the library loop's wall time. The load average before and after says how busy the machine
was: the ratios of one run are comparable, the absolute figures only on a quiet machine.
Targets (issue 13): composed <= 1.3x, multi-process <= 2x the library loop, multi-process RTF
>= 5 on a quiet 2-core machine. Prints figures, asserts nothing.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

from timing import bench_arc

from uvms_bringup.closed_loop import run_case
from uvms_bringup.runner import RunSpec, run_one
from uvms_model.scenario import load_scenario
from uvms_ros.spin import EXECUTOR_VARIABLE

CASE = "proposed_c1"
LIGHTER = {"ground_truth_every": 0, "internals_every": 0}
# (label, composed, the composed process's executor, RunSpec's lighter-step fields)
ROWS = (
    ("composed (one process)", True, "single", {}),
    ("composed, EventsExecutor", True, "events", {}),
    ("multi-process", False, "single", {}),
    ("multi-process, EventsExecutor", False, "events", {}),
    ("multi-process, lighter step", False, "single", LIGHTER),
    ("multi-process, Events, lighter", False, "events", LIGHTER),
    ("composed, Events, lighter", True, "events", LIGHTER),
)


def load() -> str:
    return "load average " + " ".join(f"{x:.1f}" for x in os.getloadavg())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--duration", type=float, default=30.0, help="simulated time [s]")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        scenario_file, name = bench_arc(Path(tmp), args.duration)
        print(f"lockstep {CASE} on {name}, {args.duration:.0f} s simulated (stepping wall time)")
        print(f"  {load()} before")
        t0 = time.perf_counter()
        run_case(load_scenario(scenario_file), CASE)
        library = time.perf_counter() - t0
        rtf = args.duration / library
        print(f"  library loop (run_case)        {library:7.2f} s   1.00x   RTF {rtf:5.2f}")
        for index, (label, composed, executor, lighter) in enumerate(ROWS):
            spec = RunSpec(
                scenario_file,
                "bench_arc",
                args.duration,
                CASE,
                Path(tmp) / f"row{index}",
                composed=composed,
                **lighter,
            )
            os.environ[EXECUTOR_VARIABLE] = executor  # read by the node or composed processes
            outcome = run_one(spec)
            if outcome.metrics is None:
                print(f"  {label:30s} failed: {outcome.error}")
                continue
            wall = outcome.metrics["wall_time_s"]
            rtf = outcome.metrics["real_time_factor"]
            print(f"  {label:30s} {wall:7.2f} s   {wall / library:4.2f}x   RTF {rtf:5.2f}")
        print(f"  {load()} after")


if __name__ == "__main__":
    main()
