"""Seeds per minute of a Monte Carlo campaign (`uvms run --seeds N`), in one session.

paper_arc, proposed_c1 (30 s simulated by default), seeds 0..N-1, each through the library loop
(`--via library`) and through the node graph (`--via graph`, the default): one at a time, two at
a time in threads of one process (`--jobs 2`) and on an embedded Dask LocalCluster of two worker
processes on 127.0.0.1 (`--cluster local --jobs 2`). The wall time is the whole command's
(variations, cluster start-up, every seed, the summary). The cluster rows also say whether every
seed's metrics equal those of the `--jobs 2` row, the wall-clock ones
(monte_carlo.WALL_CLOCK_METRICS) left out. Target (issue 13): a 200-seed campaign, with two
LocalCluster workers the same results as `--jobs 2`. The defaults (200 library seeds, 20 graph
seeds) take about an hour on two cores; `--seeds 4 --graph-seeds 2 --duration 2` shows it works.
Prints figures, asserts nothing.
"""

from __future__ import annotations

import argparse
import io
import json
import tempfile
import time
from pathlib import Path

from timing import bench_arc

from uvms_bringup.monte_carlo import WALL_CLOCK_METRICS, run_monte_carlo

CASE = "proposed_c1"
# (label, jobs, cluster)
ROWS = (
    ("--jobs 1", 1, None),
    ("--jobs 2 (threads)", 2, None),
    ("LocalCluster, 2 workers", 2, "local"),
)


def per_seed(out: Path) -> dict[int, dict]:
    """{seed: its metrics without the wall-clock ones} of a finished campaign folder."""
    summary = json.loads((out / "summary.json").read_text())
    return {
        run["seed"]: {
            k: v for k, v in (run["metrics"] or {}).items() if k not in WALL_CLOCK_METRICS
        }
        for run in summary["runs"]
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seeds", type=int, default=200, help="library-loop seeds (200)")
    parser.add_argument("--graph-seeds", type=int, default=20, help="graph seeds (20; 0: none)")
    parser.add_argument("--duration", type=float, default=30.0, help="simulated time [s]")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        scenario_file, name = bench_arc(Path(tmp), args.duration)
        print(f"monte carlo {CASE} on {name}, {args.duration:g} s simulated per seed")
        for via, seeds in (("library", args.seeds), ("graph", args.graph_seeds)):
            if seeds < 1:
                continue
            outs: dict[str, Path] = {}
            for label, jobs, cluster in ROWS:
                out = Path(tmp) / f"{via}-{jobs}-{cluster}"
                stream = io.StringIO()
                t0 = time.perf_counter()
                code = run_monte_carlo(
                    str(scenario_file),
                    CASE,
                    seeds,
                    out,
                    jobs=jobs,
                    via=via,
                    cluster=cluster,
                    stream=stream,
                )
                wall = time.perf_counter() - t0
                row = f"  {via:7s} {label:24s} {seeds:4d} seeds {wall:8.1f} s"
                if code != 0:
                    last = stream.getvalue().strip().splitlines()[-1:]
                    print(f"{row}   exit code {code}: {' '.join(last)}")
                    continue
                outs[label] = out
                same = ""
                if cluster is not None and ROWS[1][0] in outs:
                    equal = per_seed(out) == per_seed(outs[ROWS[1][0]])
                    same = "   same metrics as --jobs 2" if equal else "   DIFFERS from --jobs 2"
                print(f"{row} {60 * seeds / wall:7.2f} seeds/min{same}", flush=True)


if __name__ == "__main__":
    main()
