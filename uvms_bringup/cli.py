"""The `uvms` command line: run the graph, analyse or replay a bag, run the benchmarks.

``uvms run`` starts the node graph for a scenario and a case (uvms_bringup.runner) and leaves the
bag, the logs and metrics.json; ``uvms analyse`` computes metrics and figures from bags
(uvms_analysis.analyse); ``uvms replay`` publishes a bag again with /clock (uvms_bringup.replay)
or re-runs the planner and controller on it offline (uvms_analysis.offline); ``uvms bench`` runs
every ``bench/bench_*.py`` script of a source checkout with the current interpreter. Started as
``uvms ...`` (pip), ``ros2 run uvms uvms ...`` (colcon) or ``python -m uvms_bringup.cli ...``.
"""

import argparse
import json
import math
import os
import subprocess
import sys
import time
from collections.abc import Sequence
from pathlib import Path

from uvms_bringup import isolation
from uvms_bringup.arm import NODES

USAGE_EXIT_CODE = 2  # as argparse
OFFLINE_DIFFERS_EXIT_CODE = 3  # replay --offline: outputs differ beyond the tolerance, or none

CASES = ("pse_c1", "wpse_c1", "proposed_c1", "proposed_c2", "all")

# The bench/ folder of a source checkout (or editable install): next to the python packages.
BENCH_DIR = Path(__file__).resolve().parent.parent / "bench"


def build_parser() -> argparse.ArgumentParser:
    from uvms_bringup.realtime_limits import DEFAULT_MAX_FAILSAFE_S, DEFAULT_MIN_ANSWERED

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
            "  uvms run --scenario paper_arc --case proposed_c1 --seeds 20 --jobs 2 --out out/mc\n"
            "  uvms run --scenario paper_arc --case proposed_c1 --seeds 200 --via library "
            "--cluster local --jobs 2 --out out/mc200\n"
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
            "writes <out>/comparison.json. --seeds N runs one case over N seeded variations "
            "of the scenario (current, payload, the controller's model +-10 %), --jobs at a "
            "time (or on a Dask cluster, --cluster), each through the graph or the library "
            "loop (--via): <out>/variations/ holds their scenario files, <out>/seed_<s>/ each "
            "run, <out>/summary.json and summary.md the mean, std, worst, best and percentiles of "
            "each metric, <out>/histograms.png their histograms. Exit code 0 on success, 1 "
            "when a run failed (a node died, a timeout, an unreadable bag), 130 after Ctrl-C."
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
        "--out",
        required=True,
        type=Path,
        help="output folder (one sub-folder per case, or per seed with --seeds)",
    )
    run.add_argument(
        "--mode",
        choices=("lockstep", "realtime"),
        default="lockstep",
        help="lockstep: the plant waits for each step's commands (default, reproducible); "
        "realtime: the plant integrates on the wall clock",
    )
    run.add_argument(
        "--composed",
        action="store_true",
        help="the four nodes in one process on one executor (uvms_bringup.composed) instead of "
        "one process each (the reference and the default)",
    )
    run.add_argument(
        "--ground-truth-every",
        type=int,
        default=1,
        metavar="N",
        help="a lighter step (campaigns): the plant publishes its ground truth (plant/ee_pose, "
        "plant/disturbance) every N control steps, 0 never (default 1: every step, the "
        "article's runs); the metrics then take the EE pose of the other steps from the "
        "recorded state (the same without sensor noise); lockstep only",
    )
    run.add_argument(
        "--internals-every",
        type=int,
        default=1,
        metavar="N",
        help="a lighter step: planner/internals and controller/internals every N control steps, "
        "0 never (default 1); the figures of the fuzzy gains and sliding variables need them",
    )
    run.add_argument(
        "--network",
        choices=("host", "external"),
        default="host",
        help="host: DDS traffic stays on this machine (shared memory and UDP on 127.0.0.1, "
        "config/dds/host_only.xml; default); external: Fast DDS's default transports on every "
        "interface, for a graph spread over several computers",
    )
    run.add_argument(
        "--timeout",
        type=float,
        metavar="S",
        help="wall-time limit of each run [s] (default: 120 s + 10 x the simulated time in "
        "lockstep, 1.5 x in real time)",
    )
    run.add_argument(
        "--min-answered",
        type=float,
        default=DEFAULT_MIN_ANSWERED,
        metavar="F",
        help="realtime: a run fails (exit 1, one-line reason) when the controller's law answered "
        f"less than this fraction of its control periods (default {DEFAULT_MIN_ANSWERED})",
    )
    run.add_argument(
        "--max-failsafe",
        type=float,
        default=DEFAULT_MAX_FAILSAFE_S,
        metavar="S",
        help="realtime: a run fails when the plant's and the controller's failsafes were out "
        f"longer than this in total [s] (default {DEFAULT_MAX_FAILSAFE_S})",
    )
    run.add_argument(
        "--jobs",
        type=int,
        default=1,
        metavar="J",
        help="with --case all or --seeds: run J cases or seeds at a time, each on its own ROS "
        "domain (default 1; 2 suits two cores in lockstep)",
    )
    run.add_argument(
        "--seeds",
        type=int,
        metavar="N",
        help="Monte Carlo: run the case (one, not all) over N >= 1 seeded variations of the "
        "scenario and summarize them",
    )
    run.add_argument(
        "--seed-base",
        type=int,
        metavar="S",
        help="with --seeds: the first seed (default 0): seeds S .. S+N-1",
    )
    run.add_argument(
        "--via",
        choices=("graph", "library"),
        help="with --seeds: run each seed through the node graph (default; bag, logs, "
        "metrics.json) or through the one-process library loop (no ROS; metrics.json only; "
        "lockstep)",
    )
    run.add_argument(
        "--cluster",
        metavar="ADDRESS",
        help="with --seeds: run the seeds on Dask distributed: 'local' starts an embedded "
        "LocalCluster of --jobs worker processes on 127.0.0.1; tcp://HOST:PORT uses the "
        "scheduler there and its workers (`dask scheduler`, `dask worker tcp://HOST:PORT`; "
        "--out must be a folder every worker reaches at the same path). Default: --jobs "
        "threads of this process",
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
        help="replay a bag on the ROS graph with /clock, or re-run planner and controller offline",
        description=(
            "Live (default): publish the recorded messages again on their topics, with the\n"
            "contract's QoS, and /clock at each recorded stamp (like `ros2 bag play --clock`;\n"
            "the recorded /clock itself is not replayed), paced by the stamps and --rate, so\n"
            "that a planner or controller with use_sim_time runs live against the recorded\n"
            "state. On the ROS domain of the environment (ROS_DOMAIN_ID); Ctrl-C stops it.\n"
            "\n"
            "Offline (--offline, no ROS graph): rebuild the planner and controller cores from\n"
            "the scenario and parameters stored in the bag, step them on the recorded odometry\n"
            "and joint_states in stamp order (the controller on the recorded references, or on\n"
            "the re-run planner's where the bag lacks them), and print per output (vehicle,\n"
            "joint and EE reference, wrench, joint effort) the steps compared, the max absolute\n"
            "difference and the RMS against the recorded messages. A lockstep bag of this code\n"
            "with its parameters gives 0 (round-off at most).\n"
            "\n"
            "Exit code 0 on success (also after Ctrl-C; offline: every compared output within\n"
            "--tolerance), 1 when the bag cannot be replayed (missing, not a bag, a topic not in\n"
            "it), 2 on a usage error, 3 offline when an output differs beyond the tolerance or\n"
            "none could be compared."
        ),
        epilog=(
            "examples:\n"
            "  uvms replay out/arc/proposed_c1/bag --rate 5\n"
            "  uvms replay out/arc/proposed_c1/bag --topics odometry joint_states --wait 10\n"
            "  uvms replay out/arc/proposed_c1/bag --offline --out offline.json"
        ),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    replay.add_argument("bag", type=Path, help="bag folder (`uvms run` writes <out>/<case>/bag)")
    replay.add_argument(
        "--rate",
        type=float,
        metavar="R",
        help="live: speed factor, finite and > 0: R simulated seconds per wall second "
        "(default 1.0)",
    )
    replay.add_argument(
        "--topics",
        nargs="+",
        metavar="TOPIC",
        help="live: replay only these contract topics, e.g. `odometry joint_states` so that a "
        "live planner and controller answer (default: every contract topic in the bag)",
    )
    replay.add_argument(
        "--wait",
        type=float,
        default=0.0,
        metavar="S",
        help="live: before the first message, wait up to S seconds of wall time for a "
        "subscriber on every replayed topic and /clock (default 0: start at once)",
    )
    replay.add_argument(
        "--offline",
        action="store_true",
        help="re-run the planner and controller cores on the recorded state and compare their "
        "outputs with the recorded ones, without ROS",
    )
    replay.add_argument(
        "--tolerance",
        type=float,
        metavar="TOL",
        help="offline: the largest max |diff| counted as equal (default 1e-9, SI units)",
    )
    replay.add_argument(
        "--out", type=Path, metavar="FILE", help="offline: also write the comparison as JSON"
    )

    arm = commands.add_parser(
        "arm",
        help="arm or disarm the planner or the controller (their ~/arm service)",
        description=(
            "Call the node's std_srvs/SetBool ~/arm service, as `ros2 service call "
            '/uvms_controller/arm std_srvs/srv/SetBool "{data: true}"` does, on the ROS '
            "domain and DDS settings of the environment (the node may run on another computer). "
            "On a vehicle: arm the controller first, then the planner (its path starts then). "
            "Exit code 0 when the node answered success, 1 otherwise (no service, no answer)."
        ),
    )
    arm.add_argument("node", choices=NODES, help="which node")
    arm.add_argument("state", choices=("on", "off"), help="on: arm; off: disarm (zero commands)")
    arm.add_argument(
        "--timeout",
        type=float,
        default=10.0,
        metavar="S",
        help="wait this long for the service and for its answer (default 10 s)",
    )
    arm.add_argument(
        "--namespace", default="", help="the nodes' ROS namespace, if they were started in one"
    )

    tether = commands.add_parser(
        "tether",
        help="write the DDS profile of one computer of a tether (two computers)",
        description=isolation.TETHER_HELP,
    )
    isolation.add_tether_arguments(tether)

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
    """`uvms run`: the runner for one case or all four, or Monte Carlo seeds; its exit code."""
    from uvms_bringup import preflight
    from uvms_bringup.realtime_limits import RealtimeLimits
    from uvms_bringup.runner import EXIT_INTERRUPTED, run_cases

    cases = [case for case in CASES if case != "all"] if args.case == "all" else [args.case]
    try:
        limits = RealtimeLimits(args.min_answered, args.max_failsafe)
    except ValueError as error:
        given = f"--min-answered {args.min_answered} --max-failsafe {args.max_failsafe}"
        print(f"uvms run: {given}: {error}", file=sys.stderr)
        return USAGE_EXIT_CODE
    try:
        preflight.check_numbers(args.jobs, args.timeout)
        preflight.check_output_folder(args.out)
    except preflight.PreflightError as error:
        print(f"uvms run: {error}", file=sys.stderr)
        return USAGE_EXIT_CODE
    given = [
        f"--{name.replace('_', '-')}"
        for name in ("seed_base", "via", "cluster")
        if getattr(args, name) is not None
    ]
    if args.seeds is None and given:
        print(f"uvms run: {', '.join(given)} needs --seeds", file=sys.stderr)
        return USAGE_EXIT_CODE
    lighter = {"ground_truth_every": args.ground_truth_every}
    lighter["internals_every"] = args.internals_every
    for name, every in lighter.items():
        if every < 0:
            option = f"--{name.replace('_', '-')} {every}"
            print(f"uvms run: {option}: expected 0 (never) or N >= 1", file=sys.stderr)
            return USAGE_EXIT_CODE
    if args.ground_truth_every != 1 and args.mode != "lockstep":
        print(
            f"uvms run: --ground-truth-every {args.ground_truth_every}: lockstep only (the "
            "real-time EE error needs plant/ee_pose at every step)",
            file=sys.stderr,
        )
        return USAGE_EXIT_CODE
    if args.via == "library" and args.mode != "lockstep":
        print("uvms run: --via library runs in lockstep only, not in realtime", file=sys.stderr)
        return USAGE_EXIT_CODE
    if args.cluster is not None:
        from uvms_bringup.cluster import ClusterError, check_address, check_network

        try:
            check_address(args.cluster)
            check_network(args.via or "graph", args.network)
        except ClusterError as error:
            print(f"uvms run: --cluster {args.cluster}: {error}", file=sys.stderr)
            return USAGE_EXIT_CODE
    if args.seeds is not None and (args.seeds < 1 or args.case == "all"):
        problem = "at least 1" if args.seeds < 1 else "a single --case, not all"
        print(f"uvms run: --seeds {args.seeds}: expected {problem}", file=sys.stderr)
        return USAGE_EXIT_CODE
    try:
        if args.seeds is not None:
            from uvms_bringup.monte_carlo import run_monte_carlo

            return run_monte_carlo(
                args.scenario,
                args.case,
                args.seeds,
                args.out,
                seed_base=args.seed_base or 0,
                mode=args.mode,
                timeout_s=args.timeout,
                jobs=args.jobs,
                realtime_limits=limits,
                via=args.via or "graph",
                cluster=args.cluster,
                **lighter,
            )
        return run_cases(
            args.scenario,
            cases,
            args.out,
            mode=args.mode,
            timeout_s=args.timeout,
            jobs=args.jobs,
            composed=args.composed,
            realtime_limits=limits,
            **lighter,
        )
    except KeyboardInterrupt:
        print("uvms run: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED


def run_replay(args: argparse.Namespace) -> int:
    """`uvms replay`: live on the ROS graph, or --offline; its exit code."""
    live_only = [f"--{n}" for n in ("rate", "topics") if getattr(args, n) is not None]
    live_only += ["--wait"] if args.wait != 0.0 else []
    offline_only = [f"--{n}" for n in ("tolerance", "out") if getattr(args, n) is not None]
    if args.offline and live_only:
        return _replay_usage(f"{', '.join(live_only)}: for the live replay, not with --offline")
    if not args.offline and offline_only:
        return _replay_usage(f"{', '.join(offline_only)}: only with --offline")
    try:
        if args.offline:
            return _replay_offline(args)
        rate = 1.0 if args.rate is None else args.rate
        if not (math.isfinite(rate) and rate > 0):
            return _replay_usage(f"--rate must be finite and > 0, got {rate:g}")
        if not (math.isfinite(args.wait) and args.wait >= 0):
            return _replay_usage(f"--wait must be finite and >= 0, got {args.wait:g}")
        from uvms_bringup.replay import ReplayError, contract_topics, replay

        try:
            topics = contract_topics(args.topics) if args.topics else None
        except ReplayError as error:
            return _replay_usage(str(error))
        return replay(args.bag, rate=rate, topics=topics, wait_s=args.wait)
    except KeyboardInterrupt:  # before the ROS context took over the signals
        return 0


def _replay_usage(message: str) -> int:
    print(f"uvms replay: {message}", file=sys.stderr)
    return USAGE_EXIT_CODE


def _replay_offline(args: argparse.Namespace) -> int:
    from uvms_analysis.bag import BagError
    from uvms_analysis.offline import DEFAULT_TOLERANCE, compare_offline

    tolerance = DEFAULT_TOLERANCE if args.tolerance is None else args.tolerance
    if not (math.isfinite(tolerance) and tolerance >= 0):
        return _replay_usage(f"--tolerance must be finite and >= 0, got {tolerance:g}")
    try:
        report = compare_offline(args.bag, tolerance)
    except BagError as error:
        print(f"uvms replay: {error}", file=sys.stderr)
        return 1
    print(report.table())
    if args.out is not None:
        try:
            args.out.parent.mkdir(parents=True, exist_ok=True)
            args.out.write_text(json.dumps(report.as_dict(), indent=2) + "\n")
        except OSError as error:
            print(f"uvms replay: cannot write {args.out}: {error}", file=sys.stderr)
            return 1
    return 0 if report.within_tolerance() else OFFLINE_DIFFERS_EXIT_CODE


def main(argv: Sequence[str] | None = None) -> int:
    """Parse ``argv`` (default: the process arguments) and run the sub-command; return its code."""
    args = build_parser().parse_args(argv)
    if args.command == "bench":
        return run_bench(args.names)
    if args.command in ("run", "replay", "arm"):
        from uvms_ros.security import SECURITY_EXIT_CODE, security_refusal

        refusal = security_refusal()
        if refusal is not None:
            print(f"uvms {args.command}: {refusal}", file=sys.stderr)
            return SECURITY_EXIT_CODE
    if args.command == "tether":
        return isolation.write_tether(args.interface, args.peer, args.out)
    if args.command == "run":
        os.environ[isolation.NETWORK_VARIABLE] = args.network  # read by graph_environment
        return run_graph(args)
    if args.command == "arm":
        if not (math.isfinite(args.timeout) and args.timeout > 0):
            message = f"--timeout must be finite and > 0, got {args.timeout:g}"
            print(f"uvms arm: {message}", file=sys.stderr)
            return USAGE_EXIT_CODE
        from uvms_bringup.arm import arm

        return arm(args.node, args.state == "on", args.timeout, args.namespace)
    if args.command == "analyse":
        from uvms_analysis.analyse import analyse

        return analyse(args.bags, args.out)
    return run_replay(args)


if __name__ == "__main__":
    sys.exit(main())
