"""Wall time of one lockstep run four ways, in one session: library loop, composed, multi-process.

paper_arc, proposed_c1 (30 s simulated by default): uvms_bringup.closed_loop.run_case (the
one-process library loop, no ROS), `uvms run --composed` (the four nodes in one process on one
executor: rclpy's SingleThreadedExecutor, then its experimental EventsExecutor through
uvms_bringup.composed.EXECUTOR_VARIABLE) and `uvms run` (four processes, the reference). The
graph figures are the stepping's wall time from `uvms run`'s metrics (without the start-up);
each is printed as a ratio to the library loop's. Targets (issue 13): composed <= 1.3x,
multi-process <= 2x the library loop. Prints figures, asserts nothing.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

from timing import bench_arc

from uvms_bringup.closed_loop import run_case
from uvms_bringup.composed import EXECUTOR_VARIABLE
from uvms_bringup.runner import RunSpec, run_one
from uvms_model.scenario import load_scenario

CASE = "proposed_c1"
# (label, composed, the composed process's executor)
ROWS = (
    ("composed (one process)", True, "single"),
    ("composed, EventsExecutor", True, "events"),
    ("multi-process", False, "single"),
)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--duration", type=float, default=30.0, help="simulated time [s]")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        scenario_file, name = bench_arc(Path(tmp), args.duration)
        t0 = time.perf_counter()
        run_case(load_scenario(scenario_file), CASE)
        library = time.perf_counter() - t0
        print(f"lockstep {CASE} on {name}, {args.duration:.0f} s simulated (stepping wall time)")
        print(f"  library loop (run_case)      {library:7.2f} s   1.00x")
        for index, (label, composed, executor) in enumerate(ROWS):
            spec = RunSpec(
                scenario_file,
                "bench_arc",
                args.duration,
                CASE,
                Path(tmp) / f"row{index}",
                composed=composed,
            )
            os.environ[EXECUTOR_VARIABLE] = executor  # read by the composed process
            outcome = run_one(spec)
            if outcome.metrics is None:
                print(f"  {label:28s} failed: {outcome.error}")
                continue
            wall = outcome.metrics["wall_time_s"]
            print(f"  {label:28s} {wall:7.2f} s   {wall / library:4.2f}x")


if __name__ == "__main__":
    main()
