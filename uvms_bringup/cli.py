"""The `uvms` command line: run the graph, analyse or replay a bag, run the benchmarks.

``uvms run``, ``uvms analyse`` and ``uvms replay`` are placeholders until the runner, recorder and
analysis exist; ``uvms bench`` runs every ``bench/bench_*.py`` script of a source checkout with
the current interpreter. Started as ``uvms ...`` (pip), ``ros2 run uvms uvms ...`` (colcon) or
``python -m uvms_bringup.cli ...``.
"""

import argparse
import os
import subprocess
import sys
import time
from collections.abc import Sequence
from pathlib import Path

NOT_IMPLEMENTED_EXIT_CODE = 2

CASES = ("pse_c1", "wpse_c1", "proposed_c1", "proposed_c2", "all")

# Sub-commands still waiting for their issue: name -> where the work is tracked.
PENDING = {
    "run": "issue 4: the node graph and the runner",
    "analyse": "issue 5: bag analysis and replay",
    "replay": "issue 5: bag analysis and replay",
}

# The bench/ folder of a source checkout (or editable install): next to the python packages.
BENCH_DIR = Path(__file__).resolve().parent.parent / "bench"


def build_parser() -> argparse.ArgumentParser:
    """Build the `uvms` argument parser with its four sub-commands."""
    parser = argparse.ArgumentParser(
        prog="uvms",
        description=(
            "Underwater vehicle-manipulator system (UVMS) on ROS 2: a networked-fuzzy\n"
            "task-priority planner and a task-space outer-loop sliding-mode controller\n"
            "(IJARS 2021, doi 10.1177/17298814211012229)."
        ),
        epilog=(
            "examples:\n"
            "  uvms run --scenario config/scenarios/arc.yaml --case all --out out/arc\n"
            "  uvms analyse out/arc/proposed_c1/bag --out out/arc/proposed_c1\n"
            "  uvms bench"
        ),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    commands = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)

    run = commands.add_parser(
        "run",
        help="run a scenario: plant, planner, controller and recorder as separate processes",
        description=(
            "Start plant, planner, controller and MCAP recorder as separate processes on a "
            "private ROS domain, run the scenario to its end, stop them, then analyse the bag "
            "into <out>/metrics.json and figures. --case all runs the article's four cases "
            f"side by side and writes a comparison. (Not implemented yet: {PENDING['run']}.)"
        ),
    )
    run.add_argument("--scenario", type=Path, help="scenario YAML, e.g. config/scenarios/arc.yaml")
    run.add_argument("--case", choices=CASES, help="planner/controller case, or all four")
    run.add_argument("--out", type=Path, help="output folder for the bag, metrics and figures")

    analyse = commands.add_parser(
        "analyse",
        help="compute metrics.json and figures from a recorded MCAP bag",
        description=(
            "Read a bag recorded by the graph and write metrics.json (EE error, vehicle attitude, "
            "joint-limit margins, energy, chattering, saturation, timing) and figures. "
            f"(Not implemented yet: {PENDING['analyse']}.)"
        ),
    )
    analyse.add_argument("bag", nargs="?", type=Path, help="bag folder written by `uvms run`")
    analyse.add_argument("--out", type=Path, help="output folder (default: next to the bag)")

    replay = commands.add_parser(
        "replay",
        help="replay a recorded MCAP bag on the ROS graph",
        description=(
            "Publish the messages of a recorded bag again, with their recorded timing, so that "
            "other tools can look at a past run. "
            f"(Not implemented yet: {PENDING['replay']}.)"
        ),
    )
    replay.add_argument("bag", nargs="?", type=Path, help="bag folder written by `uvms run`")

    bench = commands.add_parser(
        "bench",
        help="run every bench/bench_*.py script of the source checkout and print its output",
        description=(
            "Run each bench/bench_*.py script of the repository with the current Python "
            "interpreter, one after the other, and print its output. Needs a source checkout "
            "(or an editable install); a colcon or wheel install has no bench/ folder."
        ),
    )
    bench.add_argument(
        "names",
        nargs="*",
        metavar="NAME",
        help="run only the scripts whose file name contains one of these words",
    )
    return parser


def bench_scripts(bench_dir: Path, names: Sequence[str] = ()) -> list[Path]:
    """Return the sorted ``bench_*.py`` scripts in ``bench_dir`` matching any of ``names``."""
    scripts = sorted(bench_dir.glob("bench_*.py"))
    if names:
        scripts = [script for script in scripts if any(name in script.name for name in names)]
    return scripts


def run_bench(names: Sequence[str] = (), bench_dir: Path = BENCH_DIR) -> int:
    """Run the benchmark scripts one by one; return 0 when all of them exit 0, else 1."""
    if not bench_dir.is_dir():
        print(
            f"uvms bench: no benchmarks here: {bench_dir} does not exist (this is an installed "
            "package; run `make bench` from a source checkout)"
        )
        return 0
    scripts = bench_scripts(bench_dir, names)
    if not scripts:
        wanted = f" matching {', '.join(names)}" if names else ""
        print(f"uvms bench: no bench_*.py scripts{wanted} in {bench_dir}")
        return 0
    # The scripts measure the source tree they belong to, installed or not.
    source_root = str(bench_dir.parent)
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (source_root, env.get("PYTHONPATH")) if p)
    failed: list[str] = []
    for script in scripts:
        print(f"== {script.name} ==", flush=True)
        start = time.perf_counter()
        result = subprocess.run(
            [sys.executable, str(script)], cwd=source_root, env=env, check=False
        )
        elapsed = time.perf_counter() - start
        print(f"== {script.name}: exit code {result.returncode}, {elapsed:.1f} s ==", flush=True)
        if result.returncode != 0:
            failed.append(script.name)
    if failed:
        print(f"uvms bench: {len(failed)} of {len(scripts)} failed: {', '.join(failed)}")
        return 1
    print(f"uvms bench: {len(scripts)} benchmark(s) ran")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Parse ``argv`` (default: the process arguments) and run the sub-command; return its code."""
    args = build_parser().parse_args(argv)
    if args.command == "bench":
        return run_bench(args.names)
    print(f"uvms {args.command}: not implemented yet ({PENDING[args.command]})", file=sys.stderr)
    return NOT_IMPLEMENTED_EXIT_CODE


if __name__ == "__main__":
    sys.exit(main())
