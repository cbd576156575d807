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
The graph also runs with the lighter step of campaigns (`--ground-truth-every 0
--internals-every 0`, msg_defs.topics.OPTIONAL) at `--jobs 2` and on the LocalCluster; their
metrics are compared with those of every step (the EE pose then comes from the recorded state:
the largest relative difference is printed). Each row also gives the wall time of 200 seeds at
its rate (an extrapolation when fewer were run), and the load average before and after says how
busy the machine was (figures of one run are comparable, absolute ones only on a quiet machine).
Prints figures, asserts nothing.
"""

from __future__ import annotations

import argparse
import io
import json
import os
import tempfile
import time
from pathlib import Path

from timing import bench_arc

from uvms_bringup.monte_carlo import WALL_CLOCK_METRICS, run_monte_carlo

CASE = "proposed_c1"
TARGET_SEEDS = 200
LIGHTER = {"ground_truth_every": 0, "internals_every": 0}
# (label, jobs, cluster, lighter step, graph only)
ROWS = (
    ("--jobs 1", 1, None, False, False),
    ("--jobs 2 (threads)", 2, None, False, False),
    ("LocalCluster, 2 workers", 2, "local", False, False),
    ("--jobs 2, lighter step", 2, None, True, True),
    ("LocalCluster 2, lighter", 2, "local", True, True),
)
SAME_AS = {"LocalCluster, 2 workers": "--jobs 2 (threads)"}
LIGHTER_OF = {"--jobs 2, lighter step": "--jobs 2 (threads)"}
SAME_AS_LIGHTER = {"LocalCluster 2, lighter": "--jobs 2, lighter step"}


def per_seed(out: Path) -> dict[int, dict]:
    """{seed: its metrics without the wall-clock ones} of a finished campaign folder."""
    summary = json.loads((out / "summary.json").read_text())
    return {
        run["seed"]: {
            k: v for k, v in (run["metrics"] or {}).items() if k not in WALL_CLOCK_METRICS
        }
        for run in summary["runs"]
    }


def largest_difference(lighter: dict[int, dict], full: dict[int, dict]) -> str:
    """The largest relative difference of a number between the two campaigns' seeds, and the
    keys that differ otherwise (ee_pose_source aside)."""
    worst, other = 0.0, set()
    for seed, metrics in full.items():
        for key, value in metrics.items():
            mine = lighter.get(seed, {}).get(key)
            if isinstance(value, float) and isinstance(mine, float):
                worst = max(worst, abs(mine - value) / max(abs(value), 1e-300))
            elif mine != value and key != "ee_pose_source":
                other.add(key)
    differs = f", other differences: {sorted(other)}" if other else ""
    return f"   vs every step: largest relative difference {worst:.1e}{differs}"


def load() -> str:
    return "load average " + " ".join(f"{x:.1f}" for x in os.getloadavg())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seeds", type=int, default=200, help="library-loop seeds (200)")
    parser.add_argument("--graph-seeds", type=int, default=20, help="graph seeds (20; 0: none)")
    parser.add_argument("--duration", type=float, default=30.0, help="simulated time [s]")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        scenario_file, name = bench_arc(Path(tmp), args.duration)
        print(f"monte carlo {CASE} on {name}, {args.duration:g} s simulated per seed, {load()}")
        for via, seeds in (("library", args.seeds), ("graph", args.graph_seeds)):
            if seeds < 1:
                continue
            outs: dict[str, Path] = {}
            for label, jobs, cluster, lighter, graph_only in ROWS:
                if graph_only and via != "graph":
                    continue
                out = Path(tmp) / f"{via}-{jobs}-{cluster}-{lighter}"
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
                    **(LIGHTER if lighter else {}),
                )
                wall = time.perf_counter() - t0
                row = f"  {via:7s} {label:24s} {seeds:4d} seeds {wall:8.1f} s"
                if code != 0:
                    last = stream.getvalue().strip().splitlines()[-1:]
                    print(f"{row}   exit code {code}: {' '.join(last)}")
                    continue
                outs[label] = out
                note = ""
                reference = SAME_AS.get(label) or SAME_AS_LIGHTER.get(label)
                if reference in outs:
                    equal = per_seed(out) == per_seed(outs[reference])
                    note = f"   {'same metrics as' if equal else 'DIFFERS from'} {reference}"
                if LIGHTER_OF.get(label) in outs:
                    note = largest_difference(per_seed(out), per_seed(outs[LIGHTER_OF[label]]))
                rate = 60 * seeds / wall
                guess = "" if seeds >= TARGET_SEEDS else " (extrapolated)"
                print(
                    f"{row} {rate:7.2f} seeds/min, {TARGET_SEEDS} seeds in "
                    f"{TARGET_SEEDS / rate:6.1f} min{guess}{note}",
                    flush=True,
                )
        print(f"  {load()} after")


if __name__ == "__main__":
    main()
