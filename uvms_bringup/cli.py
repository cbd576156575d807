"""The `uvms` command line: run the graph, analyse or replay a bag, run the benchmarks.

``uvms run`` starts the node graph for a scenario and a case (uvms_bringup.runner) and leaves the
bag, the logs and metrics.json; ``uvms analyse`` computes metrics and figures from bags
(uvms_analysis.analyse); ``uvms replay`` is a placeholder until issue 5; ``uvms bench`` runs
every ``bench/bench_*.py`` script of a source checkout with the current interpreter. Started as
``uvms ...`` (pip), ``ros2 run uvms uvms ...`` (colcon) or ``python -m uvms_bringup.cli ...``.
"""

import argparse
import os
import subprocess
import sys
import time
from collections.abc import Sequence
from pathlib import Path

NOT_IMPLEMENTED_EXIT_CODE = 2
USAGE_EXIT_CODE = 2  # as argparse

CASES = ("pse_c1", "wpse_c1", "proposed_c1", "proposed_c2", "all")

# Sub-commands still waiting for their issue: name -> where the work is tracked.
PENDING = {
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
            "  uvms run --scenario paper_arc --case all --out out/arc\n"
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
            "private ROS domain, run the scenario to its end, stop them, then compute "
            "<out>/<case>/metrics.json from the bag. <out>/<case>/ holds the bag folder, the "
            "nodes' logs and parameters.yaml. --case all runs the article's four cases and "
            "writes <out>/comparison.json. Exit code 0 on success, 1 when a run failed (a node "
            "died, a timeout, an unreadable bag), 130 after Ctrl-C."
        ),
    )
    run.add_argument(
        "--scenario",
        required=True,
        help="scenario YAML file, or a name in config/scenarios (e.g. paper_arc)",
    )
    run.add_argument(
        "--case", required=True, choices=CASES, help="planner/controller case, or all four"
    )
    run.add_argument(
        "--out", required=True, type=Path, help="output folder (one sub-folder per case)"
    )
    run.add_argument(
        "--mode",
        choices=("lockstep", "realtime"),
        default="lockstep",
        help="lockstep: the plant waits for each step's commands (default, reproducible); "
        "realtime: the plant integrates on the wall clock",
    )
    run.add_argument(
        "--timeout",
        type=float,
        metavar="S",
        help="wall-time limit of each run [s] (default: 120 s + 10 x the simulated time in "
        "lockstep, 1.5 x in real time)",
    )
    run.add_argument(
        "--jobs",
        type=int,
        default=1,
        metavar="N",
        help="with --case all: run N cases at a time (default 1; 2 suits two cores in lockstep)",
    )

    analyse = commands.add_parser(
        "analyse",
        help="compute metrics.json and figures from a recorded MCAP bag",
        description=(
            "Read a bag recorded by the graph and write metrics.json (EE error, vehicle attitude, "
            "joint-limit margins, energy, chattering, saturation) and figures per bag; several "
            "bags also give a comparison table with the article's numbers."
        ),
    )
    analyse.add_argument("bags", nargs="+", type=Path, help="bag folders (`uvms run` writes them)")
    analyse.add_argument(
        "--out", type=Path, help="output folder, one sub-folder per run (default: beside each bag)"
    )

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


def run_graph(args: argparse.Namespace) -> int:
    """`uvms run`: the runner for one case or all four; its exit code."""
    from uvms_bringup.runner import EXIT_INTERRUPTED, run_cases

    cases = [case for case in CASES if case != "all"] if args.case == "all" else [args.case]
    if args.timeout is not None and args.timeout <= 0:
        print("uvms run: --timeout must be positive", file=sys.stderr)
        return USAGE_EXIT_CODE
    try:
        return run_cases(
            args.scenario,
            cases,
            args.out,
            mode=args.mode,
            timeout_s=args.timeout,
            jobs=max(1, args.jobs),
        )
    except KeyboardInterrupt:
        print("uvms run: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED


def main(argv: Sequence[str] | None = None) -> int:
    """Parse ``argv`` (default: the process arguments) and run the sub-command; return its code."""
    args = build_parser().parse_args(argv)
    if args.command == "bench":
        return run_bench(args.names)
    if args.command == "run":
        return run_graph(args)
    if args.command == "analyse":
        from uvms_analysis.analyse import analyse

        return analyse(args.bags, args.out)
    print(f"uvms {args.command}: not implemented yet ({PENDING[args.command]})", file=sys.stderr)
    return NOT_IMPLEMENTED_EXIT_CODE


if __name__ == "__main__":
    sys.exit(main())
