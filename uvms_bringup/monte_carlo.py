"""Monte Carlo runs: one case over N seeded variations of a scenario, and their summary.

``uvms run --scenario paper_arc --case proposed_c1 --seeds 20 --jobs 2 --out out/mc`` calls
:func:`run_monte_carlo`. Seed s (s = S .. S + N - 1, S = ``--seed-base``, default 0) is the
variation s of uvms_model.variations (ocean current speed and direction, payload mass, the
controller's model error x (1 ± 0.1)); every seed runs through the graph runner
(``via="graph"``, the default: uvms_bringup.runner.run_one, its own private ROS domain, its own
processes) or through the one-process library loop (``via="library"``:
uvms_bringup.closed_loop.run_case, :func:`run_library`, no ROS, no bag), ``jobs`` at a time in
threads of this process, or on a Dask cluster (``cluster``: uvms_bringup.cluster). The outputs, in
``<out>/``:

* ``variations/<scenario>_mc<s>.yaml``: the scenario of seed s (``extends`` a copy of the base
  scenario beside it), so ``uvms run --scenario <that file> --case <case>`` repeats one seed;
* ``seed_<s>/``: the run of seed s as ``uvms run`` leaves it: ``bag/``, ``logs/``,
  ``parameters.yaml``, ``metrics.json`` (the library loop: ``metrics.json`` only);
* ``summary.json``: per metric the statistics of uvms_analysis.summary.summarize (n, mean, std,
  worst, best, p50, p90, p95) over the seeds that succeeded, plus ``worst_seed``; every seed
  with its variation (current, payload, model error), its metrics or its error; the seeds that
  failed, were interrupted or did not run;
* ``summary.md``: the same as tables; ``histograms.png``: uvms_analysis.summary.plot_histograms.

A seed's metrics do not depend on where it ran: the library loop gives the same numbers in a
thread, a process or on another machine with the same packages, except the wall-clock ones
(WALL_CLOCK_METRICS). A failed seed does not stop the others: it is reported (seed and error)
and counted in the summary, and the exit code is 1. Ctrl-C stops the running seeds' nodes in
order (as ``uvms run`` does), starts no more seeds, writes the summary of the finished ones and
exits with 130. A summary file that cannot be written (a full disk) fails the campaign (exit 1)
with one line naming it (uvms_bringup.runner.write_file: no half-written file is left); the
seeds' folders are kept and said so.
"""

from __future__ import annotations

import math
import sys
import threading
import time
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import ThreadPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any, Final

from uvms_bringup.progress import PROGRESS_PERIOD_LOG_S, PROGRESS_PERIOD_TTY_S
from uvms_bringup.realtime_limits import RealtimeLimits
from uvms_bringup.runner import (
    EXIT_FAILED,
    EXIT_INTERRUPTED,
    RunOutcome,
    RunSpec,
    StopRequests,
    checked_scenario,
    os_problem,
    run_one,
    stop_on_signals,
    to_json,
    write_file,
)

VARIATIONS_DIR: Final = "variations"
NOT_SUMMARIZED: Final = ("domain_id",)  # numbers in metrics.json that are not a result
# Numbers in metrics.json that the wall clock (or the lease) sets, not the seed: they differ
# between two runs of the same seed.
WALL_CLOCK_METRICS: Final = ("wall_time_s", "real_time_factor", *NOT_SUMMARIZED)
VIAS: Final = ("graph", "library")  # how a seed runs: the node graph, or the library loop
TABLE_METRICS: Final = (
    "ee_position_error_rms_m",
    "ee_position_error_final_m",
    "vehicle_pitch_max_abs_deg",
    "energy_J",
)


def seed_folder(out: Path, seed: int) -> Path:
    """``<out>/seed_<s>/``, the run folder of one seed."""
    return out / f"seed_{seed:03d}"


@dataclass(frozen=True)
class SeedRunSpec(RunSpec):
    """A RunSpec whose run folder is ``out`` itself (``<out>/seed_<s>/``), not ``out/<case>``."""

    @property
    def run_dir(self) -> Path:
        return self.out


def write_variations(base_path: Path, seeds: Sequence[int], folder: Path) -> dict[int, Path]:
    """Write the scenario file of each seed into ``folder``: {seed: file}.

    Seed s is variation s of uvms_model.variations (its random draws from
    ``default_rng(s)``), so the same seed gives the same file whatever the other seeds are.
    """
    from uvms_model.scenario import load_scenario
    from uvms_model.variations import write_variation

    base = load_scenario(base_path)
    return {seed: write_variation(base, seed, 0, folder) for seed in seeds}


def variation_parameters(scenario_file: Path) -> dict[str, Any]:
    """What a seed varies, read back from its scenario file: current, payload, model error."""
    from uvms_model.scenario import load_scenario

    scenario = load_scenario(scenario_file)
    v = [float(x) for x in scenario.current["velocity_ned_m_s"]]
    return {
        "current_velocity_ned_m_s": v,
        "current_speed_m_s": math.hypot(v[0], v[1], v[2]),
        "current_direction_deg": math.degrees(math.atan2(v[1], v[0])),  # from north, to east
        "payload_mass_kg": scenario.payload.mass_kg,
        "payload_volume_m3": scenario.payload.volume_m3,
        "model_error": dict(scenario.model_error),
    }


@dataclass
class SeedResult:
    """One seed: its scenario, its variation, and what its run left (None: not run)."""

    seed: int
    scenario_file: Path
    variation: dict[str, Any]
    outcome: RunOutcome | None = None

    @property
    def failed(self) -> bool:
        return self.outcome is not None and seed_failed(self.outcome)

    @property
    def interrupted(self) -> bool:
        return self.outcome is not None and self.outcome.interrupted

    @property
    def status(self) -> str:
        if self.outcome is None:
            return "not run"
        if self.outcome.interrupted:
            return "interrupted"
        return "failed" if self.outcome.error is not None else "ok"

    def record(self) -> dict[str, Any]:
        outcome = self.outcome
        return {
            "seed": self.seed,
            "status": self.status,
            "scenario_file": str(self.scenario_file),
            "run_dir": str(outcome.run_dir) if outcome else None,
            "variation": self.variation,
            "metrics": outcome.metrics if outcome else None,
            "error": outcome.error if outcome else None,
        }


# --- one seed ----------------------------------------------------------------------------------

SeedProgress = Callable[[str, float, float, float | None], None]  # (case, t, duration, rtf)


class _Stopped(Exception):
    """Raised from the library loop's progress callback once the campaign is stopped."""


def run_library(
    spec: RunSpec, stop: threading.Event, progress: SeedProgress | None = None
) -> RunOutcome:
    """One seed in the library loop (uvms_bringup.closed_loop.run_case): ``metrics.json`` only.

    The same signature and outcome as runner.run_one; ``stop`` is looked at once per simulated
    second (an interrupted seed leaves no metrics).
    """
    from uvms_bringup.closed_loop import run_case
    from uvms_model.scenario import load_scenario

    scenario = load_scenario(spec.scenario_path)

    def step(t: float, duration: float) -> None:
        if stop.is_set():
            raise _Stopped(f"interrupted at t = {t:.2f} s")
        if progress is not None:
            progress(spec.case, t, duration, None)

    try:
        result = run_case(scenario, spec.case, progress=step)
    except _Stopped as stopped:
        return RunOutcome(spec.case, spec.run_dir, error=str(stopped), interrupted=True)
    metrics = {k: v for k, v in result.metrics.items() if k != "internals_names"}
    metrics["mode"] = "library"
    spec.run_dir.mkdir(parents=True, exist_ok=True)
    write_file(spec.run_dir / "metrics.json", to_json(metrics))
    return RunOutcome(spec.case, spec.run_dir, metrics=metrics)


def execute_seed(
    spec: RunSpec, via: str, stop: threading.Event, progress: SeedProgress
) -> RunOutcome:
    """Run one seed ``via`` the graph or the library loop; an exception becomes its error."""
    runner = run_one if via == "graph" else run_library
    try:
        return runner(spec, stop, progress)
    except Exception as error:  # e.g. no free ROS domain: this seed fails, not the others
        return RunOutcome(spec.case, spec.run_dir, error=f"{type(error).__name__}: {error}")


# --- the progress line -------------------------------------------------------------------------


class MonteCarloProgress:
    """One line on stderr for all seeds: in place on a terminal, else a line now and then.

    ``seeds 3/10 finished, 2 running, 1 failed, elapsed 00:42, ETA 01:10``; the ETA assumes the
    remaining work (unfinished seeds minus the simulated fraction of the running ones) goes at
    the rate so far.
    """

    def __init__(self, total: int, stream: IO[str] = sys.stderr):
        self.total = total
        self._stream = stream
        self._tty = stream.isatty()
        self._period = PROGRESS_PERIOD_TTY_S if self._tty else PROGRESS_PERIOD_LOG_S
        self._lock = threading.Lock()
        self._started = time.monotonic()
        self._last = 0.0
        self._running: dict[int, float] = {}  # seed -> simulated fraction [0, 1]
        self.finished = 0
        self.failed = 0

    def line(self) -> str:
        elapsed = time.monotonic() - self._started
        work = self.finished + sum(self._running.values())
        eta = elapsed * (self.total - work) / work if work > 0 else None
        width = 20
        filled = round(width * work / self.total) if self.total else width
        return (
            f"[{'#' * filled}{'.' * (width - filled)}] seeds {self.finished}/{self.total} "
            f"finished, {len(self._running)} running, {self.failed} failed, elapsed "
            f"{_clock(elapsed)}, ETA {_clock(eta) if eta is not None else '?'}"
        )

    def _draw(self, force: bool = False) -> None:
        now = time.monotonic()
        if not force and now - self._last < self._period:
            return
        self._last = now
        if self._tty:
            self._stream.write("\r\x1b[K" + self.line())
        else:
            self._stream.write(self.line() + "\n")
        self._stream.flush()

    def started(self, seed: int) -> None:
        with self._lock:
            self._running[seed] = 0.0
            self._draw()

    def step(self, seed: int, t: float, duration: float) -> None:
        """The runner's progress callback of one seed (simulated time t of duration)."""
        with self._lock:
            if seed in self._running and duration > 0:
                self._running[seed] = min(1.0, max(0.0, t / duration))
            self._draw()

    def ended(self, seed: int, failed: bool, message: str) -> None:
        """A seed ended: print its one-line report (above the progress line), redraw."""
        with self._lock:
            self._running.pop(seed, None)
            self.finished += 1
            self.failed += int(failed)
            if self._tty:
                self._stream.write("\r\x1b[K")
            self._stream.write(message + "\n")
            self._draw(force=True)

    def note(self, message: str) -> None:
        with self._lock:
            if self._tty:
                self._stream.write("\r\x1b[K")
            self._stream.write(message + "\n")
            self._stream.flush()

    def close(self) -> None:
        with self._lock:
            if self._tty:
                self._stream.write("\r\x1b[K" + self.line() + "\n")
                self._stream.flush()


def _clock(seconds: float) -> str:
    seconds = max(0, round(seconds))
    hours, rest = divmod(seconds, 3600)
    return (f"{hours}:" if hours else "") + f"{rest // 60:02d}:{rest % 60:02d}"


# --- the command -------------------------------------------------------------------------------


def run_monte_carlo(
    scenario: str,
    case: str,
    seeds: int,
    out: Path,
    *,
    seed_base: int = 0,
    mode: str = "lockstep",
    timeout_s: float | None = None,
    jobs: int = 1,
    via: str = "graph",
    cluster: str | None = None,
    stream: IO[str] = sys.stderr,
    realtime_limits: RealtimeLimits | None = None,
    ground_truth_every: int = 1,
    internals_every: int = 1,
) -> int:
    """``uvms run --seeds N``: seeds ``seed_base .. seed_base + N - 1`` of one case; exit code.

    via: ``graph`` (runner.run_one) or ``library`` (:func:`run_library`, lockstep only).
    cluster: None (``jobs`` threads of this process), ``local`` (an embedded Dask LocalCluster of
    ``jobs`` worker processes on 127.0.0.1) or the ``tcp://HOST:PORT`` of a Dask scheduler
    (uvms_bringup.cluster).
    realtime_limits: what each real-time seed must meet (RunSpec.realtime_limits).
    ground_truth_every, internals_every: a lighter step for the graph (RunSpec's; the library
    loop publishes nothing).
    """
    if seeds < 1:
        print(f"uvms run: --seeds {seeds}: expected at least 1", file=stream)
        return EXIT_FAILED
    if via not in VIAS or (via == "library" and mode != "lockstep"):
        wanted = "in lockstep" if via in VIAS else f"one of {', '.join(VIAS)}"
        print(f"uvms run: --via {via}: expected {wanted}", file=stream)
        return EXIT_FAILED
    resolved = checked_scenario(scenario, mode, stream)
    if resolved is None:
        return EXIT_FAILED
    path, name, duration = resolved
    out = out.resolve()
    chosen = list(range(seed_base, seed_base + seeds))
    folders = [out / VARIATIONS_DIR, *(seed_folder(out, s) for s in chosen)]
    taken = [p for p in folders if p.exists() and any(p.iterdir())]
    if taken or (out / "summary.json").exists():
        print(
            f"uvms run: {out} already holds a Monte Carlo run "
            f"({taken[0] if taken else out / 'summary.json'}); not overwriting",
            file=stream,
        )
        return EXIT_FAILED

    from uvms_model.scenario import ScenarioError

    try:
        files = write_variations(path, chosen, out / VARIATIONS_DIR)
        results = {s: SeedResult(s, files[s], variation_parameters(files[s])) for s in chosen}
    except (ScenarioError, OSError) as error:
        print(f"uvms run: cannot write the variations of {path}: {error}", file=stream)
        return EXIT_FAILED
    specs = {
        s: SeedRunSpec(
            scenario_path=files[s],
            scenario_name=files[s].stem,  # write_variation names the file after it
            duration_s=duration,
            case=case,
            out=seed_folder(out, s),
            mode=mode,
            timeout_s=timeout_s,
            realtime_limits=realtime_limits or RealtimeLimits(),
            ground_truth_every=ground_truth_every,
            internals_every=internals_every,
        )
        for s in chosen
    }
    progress = MonteCarloProgress(len(chosen), stream)
    where = f"{max(1, jobs)} at a time" if cluster is None else f"on the Dask cluster {cluster}"
    progress.note(
        f"monte carlo: {name}, {case} via the {via} loop, seeds {chosen[0]}..{chosen[-1]}, "
        f"{where} -> {out}"
    )
    stop = StopRequests()  # a second Ctrl-C stops at once (uvms_bringup.runner, End)
    with stop_on_signals(stop):
        if cluster is None:
            outcomes = _run_here(specs, via, jobs, stop, progress)
        else:
            from uvms_bringup.cluster import ClusterError, run_on_cluster

            try:
                outcomes = run_on_cluster(cluster, max(1, jobs), specs, via, stop, progress)
            except ClusterError as error:
                progress.close()
                print(f"uvms run: --cluster {cluster}: {error}", file=stream)
                return EXIT_FAILED
    progress.close()
    for seed, outcome in outcomes.items():
        results[seed].outcome = outcome

    summary = monte_carlo_summary(name, str(path), case, mode, list(results.values()), via)
    ok_metrics = [r.outcome.metrics for r in results.values() if _ok(r)]
    title = f"{name}, {case}, seeds {chosen[0]}..{chosen[-1]}"
    try:
        _write_summary(out, summary, [_summarized(m) for m in ok_metrics], title)
    except OSError as error:  # a full disk: the seeds' own folders hold what they wrote
        written = False
        print(
            f"uvms run: FAILED {os_problem(error)}; each seed's results are kept in "
            f"{out / 'seed_*'}",
            file=stream,
        )
    else:
        written = True
        print(
            f"monte carlo: {summary['completed']} of {seeds} seeds ok, "
            f"{len(summary['failed'])} failed, "
            f"{len(summary['interrupted']) + len(summary['not_run'])} interrupted or not "
            f"run -> {out / 'summary.md'}",
            file=stream,
        )
    for failure in summary["failed"]:
        first = (failure["error"] or "").splitlines()[0]
        print(f"uvms run: FAILED seed {failure['seed']}: {first}", file=stream)
    stream.flush()
    if stop.is_set() or summary["interrupted"]:
        return EXIT_INTERRUPTED
    failed = not written or summary["failed"] or summary["completed"] < seeds
    return EXIT_FAILED if failed else 0


def _write_summary(
    out: Path, summary: dict[str, Any], ok_metrics: list[dict[str, Any]], title: str
) -> None:
    """summary.json, summary.md and (with a seed that succeeded) histograms.png; an OSError
    names the file, a half-written one removed (runner.write_file)."""
    write_file(out / "summary.json", to_json(summary))
    write_file(out / "summary.md", summary_table(summary))
    if ok_metrics:
        from uvms_analysis.summary import plot_histograms

        plot_histograms(ok_metrics, out, title)


def _run_here(
    specs: Mapping[int, RunSpec],
    via: str,
    jobs: int,
    stop: threading.Event,
    progress: MonteCarloProgress,
) -> dict[int, RunOutcome | None]:
    """The seeds in this process, ``jobs`` threads at a time; None for a seed not started."""

    def run_seed(seed: int) -> RunOutcome | None:
        if stop.is_set():
            return None  # Ctrl-C before this seed started
        progress.started(seed)
        outcome = execute_seed(
            specs[seed], via, stop, lambda _c, t, d, _r: progress.step(seed, t, d)
        )
        progress.ended(seed, seed_failed(outcome), seed_report(seed, outcome))
        return outcome

    if jobs <= 1 or len(specs) == 1:
        return {seed: run_seed(seed) for seed in specs}
    with ThreadPoolExecutor(max_workers=jobs) as pool:
        futures = {pool.submit(run_seed, seed): seed for seed in specs}
        return {futures[future]: future.result() for future in as_completed(futures)}


def seed_failed(outcome: RunOutcome) -> bool:
    """Whether a seed's outcome is a failure (an interrupted seed is not one)."""
    return outcome.error is not None and not outcome.interrupted


def _ok(result: SeedResult) -> bool:
    return (
        result.outcome is not None
        and result.outcome.error is None
        and bool(result.outcome.metrics)
    )


def _summarized(metrics: Mapping[str, Any]) -> dict[str, Any]:
    return {k: v for k, v in metrics.items() if k not in NOT_SUMMARIZED}


def seed_report(seed: int, outcome: RunOutcome) -> str:
    """The one-line report of a seed that ended (warnings first)."""
    if outcome.interrupted:
        return f"uvms run: seed {seed} interrupted: {outcome.error}"
    if outcome.error is not None:
        return f"uvms run: FAILED seed {seed}: {outcome.error}"
    m = outcome.metrics or {}
    lines = [f"uvms run: warning: seed {seed}: {warning}" for warning in outcome.warnings]
    lines.append(
        f"seed {seed}: EE RMS error {_g(m.get('ee_position_error_rms_m'))} m, max |pitch| "
        f"{_g(m.get('vehicle_pitch_max_abs_deg'))} deg, energy {_g(m.get('energy_J'))} J, "
        f"missed {m.get('missed_steps')} -> {outcome.run_dir / 'metrics.json'}"
    )
    return "\n".join(lines)


def _g(value: Any) -> str:
    return f"{value:.4g}" if isinstance(value, int | float) else "?"


# --- the summary -------------------------------------------------------------------------------


def monte_carlo_summary(
    scenario: str,
    scenario_file: str,
    case: str,
    mode: str,
    results: Sequence[SeedResult],
    via: str = "graph",
) -> dict[str, Any]:
    """summary.json: statistics over the seeds that succeeded, each seed, the failed ones."""
    from uvms_analysis.summary import summarize

    ok = [r for r in results if _ok(r)]
    runs = [_summarized(r.outcome.metrics) for r in ok]  # type: ignore[union-attr]
    statistics = summarize(runs) if runs else {}
    for key, stats in statistics.items():
        # The first seed with the worst value; None when all seeds agree (or for a NaN).
        seeds = (r.seed for r, m in zip(ok, runs, strict=True) if m[key] == stats["worst"])
        stats["worst_seed"] = next(seeds, None) if stats["worst"] != stats["best"] else None
    return {
        "scenario": scenario,
        "scenario_file": scenario_file,
        "case": case,
        "mode": mode,
        "via": via,
        "seeds": [r.seed for r in results],
        "completed": len(ok),
        "failed": [
            {"seed": r.seed, "error": r.outcome.error}  # type: ignore[union-attr]
            for r in results
            if r.failed
        ],
        "interrupted": [r.seed for r in results if r.interrupted],
        "not_run": [r.seed for r in results if r.outcome is None],
        "statistics": statistics,
        "runs": [r.record() for r in results],
    }


def summary_table(summary: Mapping[str, Any]) -> str:
    """summary.md: the statistics per metric, then one row per seed."""
    lines = [
        f"# Monte Carlo: {summary['scenario']}, {summary['case']} ({summary['mode']})",
        "",
        f"{summary['completed']} of {len(summary['seeds'])} seeds ok"
        + (f", {len(summary['failed'])} failed" if summary["failed"] else "")
        + (f", {len(summary['interrupted'])} interrupted" if summary["interrupted"] else "")
        + (f", {len(summary['not_run'])} not run" if summary["not_run"] else "")
        + ". Worst: the largest value, the smallest for margins and the real-time factor.",
        "",
        "| metric | n | mean | std | worst | worst seed | best | p50 | p90 | p95 |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for key, s in summary["statistics"].items():
        numbers = [s["mean"], s["std"], s["worst"]]
        lines.append(
            f"| {key} | {int(s['n'])} | "
            + " | ".join(_g(x) for x in numbers)
            + f" | {'-' if s['worst_seed'] is None else s['worst_seed']} | "
            + " | ".join(_g(s[k]) for k in ("best", "p50", "p90", "p95"))
            + " |"
        )
    lines += [
        "",
        "| seed | status | current [m/s] | direction [deg] | payload [kg] | "
        + " | ".join(TABLE_METRICS)
        + " |",
        "|---" * (5 + len(TABLE_METRICS)) + "|",
    ]
    for run in summary["runs"]:
        v, m = run["variation"], run["metrics"] or {}
        lines.append(
            f"| {run['seed']} | {run['status']} | {v['current_speed_m_s']:.3f} | "
            f"{v['current_direction_deg']:.0f} | {v['payload_mass_kg']:.3f} | "
            + " | ".join(_g(m.get(k)) for k in TABLE_METRICS)
            + " |"
        )
    for failure in summary["failed"]:
        lines += ["", f"seed {failure['seed']} failed:", "", "```", failure["error"], "```"]
    return "\n".join(lines) + "\n"
