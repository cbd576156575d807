"""Benchmark: planner and controller in real time against the bridge double (issue 9's targets).

The article's scenario (paper_arc), proposed_c1, real time on the wall clock, against the bridge
double (uvms_bringup.bridge_double: its own simulator, not the plant) with odometry at 50 Hz
published 20 ms after sampling and joint_states at 100 Hz sampled 3.7 ms apart, the controller
on the delay-aware c1 gains of config/params/vehicle/controller.yaml (delay compensation off):

* ``quiet``: nothing else running (the nodes' default real-time priorities);
* ``load+prio``: two CPU-bound background processes (``python -c 'while True: pass'``, killed
  after), the planner's, controller's and the double's SCHED_FIFO priorities on;
* ``load-noprio``: the same load, realtime_priority 0 everywhere;
* the sweep: odometry delay 0/10/20/40/80 ms x odometry rate 10/25/50/100 Hz (shorter runs),
  saved as one figure, EE RMS and max |pitch| against the delay, one line per rate, in
  ``<out>/realtime_sweep.png`` (and the figures in ``<out>/realtime.json``).

Figures per run: answered rate (controller/wrench messages over the control periods between the
first and the last), sense-to-command latency p50/p99 (the recorder's receive times: command minus
the newest odometry before it, uvms_analysis.realtime), EE RMS (ground truth plant/ee_pose vs
planner/ee_reference p_d paired by nearest stamp), max |pitch| (recorded odometry), and the
controller's own /diagnostics values whose key names an age, latency or delay.

Prints figures, asserts nothing: ``python bench/bench_realtime.py [--out out/bench]``.
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
import tempfile
from pathlib import Path
from typing import Any

from uvms_bringup.double_rig import RigSpec, delay_aware_c1_gains, run_against_double
from uvms_bringup.runner import RunError

DRIVERS = (
    "--joint-states-rate-hz", "100", "--joint-states-offset-s", "0.0037",
    "--noise-position-m", "0.0005", "--noise-attitude-rad", "0.0005",
    "--noise-velocity-m-s", "0.002", "--noise-angular-velocity-rad-s", "0.002",
    "--noise-joint-position-rad", "0.0002", "--noise-joint-velocity-rad-s", "0.001",
)  # fmt: skip
DELAYS_MS = (0, 10, 20, 40, 80)
RATES_HZ = (10, 25, 50, 100)
NO_PRIORITY = {"realtime_priority": 0}


def _one(
    work: Path,
    name: str,
    duration_s: float,
    rate_hz: float = 50.0,
    delay_ms: float = 20.0,
    background: int = 0,
    priorities: bool = True,
) -> dict[str, Any]:
    double = [
        *DRIVERS,
        "--odometry-rate-hz", str(rate_hz),
        "--odometry-delay-s", str(delay_ms / 1000.0),
        "--realtime-priority", "50" if priorities else "0",
    ]  # fmt: skip
    nodes = {} if priorities else NO_PRIORITY
    spec = RigSpec(
        out=work / name,
        duration_s=duration_s,
        double_options=double,
        planner=nodes,
        controller={**nodes, **delay_aware_c1_gains()},
        background=background,
    )
    try:
        result = run_against_double(spec)
    except RunError as error:
        print(f"{name}: failed: {error}", flush=True)
        return {"name": name, "error": str(error)}
    figures = dict(result.metrics, name=name, rate_hz=rate_hz, delay_ms=delay_ms)
    figures["controller_reports"] = {
        key: value
        for key, value in result.controller_status.items()
        if any(word in key for word in ("age", "latency", "sense", "delay", "failsafe", "steps"))
    }
    summary = result.double_output.strip().splitlines()
    figures["double"] = summary[-1] if summary else ""
    print(_line(figures), flush=True)
    return figures


def _line(f: dict[str, Any]) -> str:
    return (
        f"{f['name']:<16} answered {f['answered_rate'] * 100:6.2f} %  latency p50 "
        f"{f.get('latency_p50_s', float('nan')) * 1e3:6.2f} ms p99 "
        f"{f.get('latency_p99_s', float('nan')) * 1e3:7.2f} ms  EE RMS "
        f"{f['ee_rms_m'] * 1e3:7.2f} mm  max |pitch| {f['max_abs_pitch_deg']:6.2f} deg  "
        f"non-finite {f['non_finite_commands']}  controller {f['controller_reports']}"
    )


def _figure(sweep: list[dict[str, Any]], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (rms, pitch) = plt.subplots(1, 2, figsize=(10, 4))
    for rate in RATES_HZ:
        runs = [f for f in sweep if f.get("rate_hz") == rate and "ee_rms_m" in f]
        delays = [f["delay_ms"] for f in runs]
        rms.plot(delays, [f["ee_rms_m"] * 1e3 for f in runs], "o-", label=f"odometry {rate} Hz")
        pitch.plot(delays, [f["max_abs_pitch_deg"] for f in runs], "o-", label=f"{rate} Hz")
    rms.set(xlabel="odometry delay [ms]", ylabel="EE position RMS [mm]", yscale="log")
    pitch.set(xlabel="odometry delay [ms]", ylabel="max |pitch| [deg]")
    for axes in (rms, pitch):
        axes.grid(True, alpha=0.3)
    rms.legend()
    fig.suptitle("paper_arc, proposed_c1, real time against the bridge double")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("out/bench"))
    parser.add_argument("--duration-s", type=float, default=30.0, help="main conditions [s]")
    parser.add_argument("--sweep-duration-s", type=float, default=10.0, help="sweep runs [s]")
    parser.add_argument("--no-sweep", action="store_true")
    parser.add_argument("--only-sweep", action="store_true")
    parser.add_argument("--keep", action="store_true", help="keep the runs' bags and logs")
    options = parser.parse_args(argv)
    work = Path(tempfile.mkdtemp(prefix="bench_realtime_"))
    results: dict[str, Any] = {}
    try:
        if not options.only_sweep:
            d = options.duration_s
            print(f"# {d:g} s, odometry 50 Hz delayed 20 ms, joints 100 Hz", flush=True)
            results["quiet"] = _one(work, "quiet", d)
            results["load+prio"] = _one(work, "load+prio", d, background=2)
            results["load-noprio"] = _one(work, "load-noprio", d, background=2, priorities=False)
        if not options.no_sweep:
            print(f"# sweep, {options.sweep_duration_s:g} s each", flush=True)
            sweep = [
                _one(work, f"d{delay}_r{rate}", options.sweep_duration_s, rate, delay)
                for rate in RATES_HZ
                for delay in DELAYS_MS
            ]
            results["sweep"] = sweep
            _figure(sweep, options.out / "realtime_sweep.png")
            print(f"figure: {options.out / 'realtime_sweep.png'}")
        options.out.mkdir(parents=True, exist_ok=True)
        (options.out / "realtime.json").write_text(json.dumps(results, indent=1, default=str))
        print(f"figures: {options.out / 'realtime.json'}")
    finally:
        if options.keep:
            print(f"runs kept in {work}")
        else:
            shutil.rmtree(work, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
