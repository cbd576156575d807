"""The main job: the article's scenario for its four cases, with metrics, figures, comparison.

``python -m uvms_bringup.demo --out out/demo`` (what ``make demo`` runs). Each case runs the
library closed loop (planner -> controller -> plant in one process, the lockstep order of the node
graph) and leaves out/demo/<case>/metrics.json and its figures; out/demo/comparison.md and .json
put the cases side by side with the article's numbers.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from uvms_analysis.compare import comparison
from uvms_analysis.figures import plot_comparison, plot_run
from uvms_bringup.closed_loop import CASES, ClosedLoopResult, run_case
from uvms_model.scenario import ScenarioError, load_scenario, scenario_path


def _gains(result: ClosedLoopResult) -> dict:
    names = result.metrics["internals_names"]
    values = result.series["internals"]
    return {n: values[:, names.index(n)] for n in ("alpha_jl", "alpha_va", "beta") if n in names}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m uvms_bringup.demo",
        description="Run the article's scenario for its four cases; write metrics and figures.",
    )
    parser.add_argument("--scenario", default="paper_arc", help="scenario name or YAML file")
    parser.add_argument(
        "--case", default="all", choices=["all", *CASES], help="one case or all four"
    )
    parser.add_argument("--out", type=Path, default=Path("out/demo"), help="output folder")
    args = parser.parse_args(argv)
    try:
        scenario = load_scenario(scenario_path(args.scenario))
    except ScenarioError as exc:
        print(f"demo: {exc}", file=sys.stderr)
        return 2
    cases = list(CASES) if args.case == "all" else [args.case]
    metrics, records = {}, {}
    for case in cases:
        print(f"[{case}] {scenario.name}: {scenario.duration_s:.0f} s simulated", file=sys.stderr)

        def progress(t: float, duration: float, case: str = case) -> None:
            if sys.stderr.isatty():
                print(f"\r[{case}] t = {t:5.1f} / {duration:.0f} s", end="", file=sys.stderr)
            elif round(t) % 10 == 0:
                print(f"[{case}] t = {t:5.1f} / {duration:.0f} s", file=sys.stderr)

        result = run_case(scenario, case, progress=progress)
        if sys.stderr.isatty():
            print(file=sys.stderr)
        out = args.out / case
        out.mkdir(parents=True, exist_ok=True)
        m = {k: v for k, v in result.metrics.items() if k != "internals_names"}
        (out / "metrics.json").write_text(json.dumps(m, indent=2) + "\n")
        record = result.record
        plot_run(
            record,
            out,
            case,
            vehicle_p=result.series["p"],
            zeta_r=result.series["zeta_r"],
            gains=_gains(result),
            sliding=result.series["sliding"],
        )
        metrics[case], records[case] = m, record
        print(
            f"[{case}] EE RMS {m['ee_position_error_rms_m'] * 1000:.1f} mm, final "
            f"{m['ee_position_error_final_m'] * 1000:.1f} mm, max |pitch| "
            f"{m['vehicle_pitch_max_abs_deg']:.1f} deg, energy {m['energy_J']:.1f} J, "
            f"{m['wall_time_s']:.1f} s wall -> {out}",
            file=sys.stderr,
        )
    table, data = comparison(metrics)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "comparison.md").write_text(table)
    (args.out / "comparison.json").write_text(json.dumps(data, indent=2) + "\n")
    plot_comparison(records, args.out)
    print(table)
    print(f"figures and metrics in {args.out}/", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
