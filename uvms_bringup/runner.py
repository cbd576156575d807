"""The graph runner (ARCHITECTURE.md 6): plant, planner, controller and recorder as processes.

``uvms run --scenario paper_arc --case proposed_c1 --out out/arc`` calls :func:`run_cases`. One
case runs in ``<out>/<case>/``:

* ``bag/``: the rosbag2 MCAP bag of uvms_recorder (every contract topic, the scenario, the nodes'
  parameters, the git revision);
* ``logs/<node>.log``: each node's stdout and stderr; ``logs/ros/``: the ROS log files
  (ROS_LOG_DIR);
* ``parameters.yaml``: every parameter of the three nodes as they reported them at start-up
  (also stored in the bag);
* ``metrics.json``: what `uvms analyse` writes of the bag (uvms_analysis.run_record.report_of_run:
  the metrics of metrics_from_bag and ``contract``, whose problems are warnings), plus
  ``real_time_factor`` (simulated over wall time, measured on /clock from the first step to the
  end of the run),
  ``wall_time_s`` (the simulated time run, the plant's ``run_steps`` x dt, else the scenario's
  duration, over it: the stepping, without the start-up),
  ``mode``, ``domain_id``.

A lighter step (RunSpec.ground_truth_every, internals_every; `uvms run --ground-truth-every N
--internals-every N`, for campaigns): the plant's ground truth and the planner's and controller's
internals (msg_defs.topics.OPTIONAL) every N control steps, or never (0: no publishers, and the
recorder does not subscribe to them); the defaults, 1, are the article's runs. The start-up waits
only for what is published (a decimated topic has step 0), and after the plant's exit the runner
waits for each topic's own last step (msg_defs.topics.last_published_step). The metrics take the
EE pose of a step without ``plant/ee_pose`` from the recorded state (uvms_analysis.run_record).

The modules of the runner: uvms_bringup.domains (the run's private ROS domain, DomainLease, and
the nodes' environment, graph_environment), uvms_bringup.processes (a node process: start, stop,
exit description), uvms_bringup.guard (no node outlives its runner), uvms_bringup.monitor (the
runner's own node on the run's domain: /clock, /diagnostics, the nodes' parameters),
uvms_bringup.progress (the progress line) and this one (what to run, the sequence of a run, the
command). The nodes inherit the domain lease: the domain stays leased while any of them lives.
SIGINT, SIGTERM and SIGHUP (a closed terminal) stop the runs in order (stop_on_signals).

Start-up order, so that the bag misses nothing of step 0 although every publisher is volatile
(a reader matched late skips what was sent before): recorder, planner and controller start
first; once the recorder's subscriptions are matched with every planner and controller publisher
(the recorder reports its matches on /diagnostics) and the two nodes answered the parameter
query, the controller is paused (SIGSTOP, lockstep only), the plant starts, and once the
recorder has received step 0 from the plant (re-published until the first command) and the
planner's answer to it, the controller continues (SIGCONT). A message received proves the path
from its publisher; a matched subscription does not (DDS matches the two ends separately, and
under load one end can lag seconds behind). In lockstep the plant cannot take a step without the
controller, so nothing is published before the recorder hears it (the controller's publishers
and ``plant/thrusters`` are the only paths not proven by a message: for them the runner waits
until the writers report a matched reader, ``command_readers`` and ``thruster_readers`` on
/diagnostics; a lockstep bag missing part of a step is reported as a warning). In real time the
controller is not paused: the plant holds its clock at 0 (re-publishing /clock 0 and the initial
state every control period, integrating nothing) until the graph hears it (``start_when_heard``,
uvms_plant.node: the controller's command publishers matched with its subscriptions, and its
/clock, odometry and joint_states publishers with every subscription the graph lists, the
planner's, controller's, recorder's and monitor's once discovered) and until the runner sends it
START_SIGNAL (SIGUSR1, ``start_on_signal``), once the recorder reports every recorded plant
topic matched, the held step 0 received and the plant ``thruster_readers``, and planner and
controller report ``input_publishers`` (their /clock, state and reference subscriptions each
matched): the plant's own check sees its writers matched, not the readers (one run's bag held
the plant's topics only from t = 2.88 s; in another the planner heard the plant 1.07 s into
its clock). A graph that does not hear the plant within STARTUP_TIMEOUT_S fails the run (one
line naming what it lacked) before anything is run. Planner and controller, stepping on
timers of that clock, stay idle until it starts; so the run is controlled and recorded from its
first control periods, and ``realtime.first_answer_s`` of metrics.json says when. Composed (one
process, one DDS participant) needs no signal: the recorder's readers match the plant's writers
of the same participant as they are created.

End: the plant exits 0 after reporting "finished" (exit_on_finish) once its subscribers have
acknowledged every message; in lockstep the runner then waits until the recorder reports the last
step's stamp on every recorded topic (``last_stamp``), so that planner and controller are not
stopped while the recorder still lacks some of their messages: a reliable reader that is behind
(starved of CPU: a shared-memory queue overflowed) gets what it lost only when the writer's next
heartbeat brings a repair (every 100 ms with config/dds/host_only.xml, 3 s by Fast DDS's default),
and a writer that leaves first takes it along (the reader also drops what it holds beyond the
gap: a 1 s run of two at a time on 2 busy cores kept 42 and 17 of its 101 steps). Then planner
and controller get SIGINT, then the recorder (which drains its queues and closes the bag); a
process still alive after the grace period gets SIGTERM, then SIGKILL. A node that exits
earlier, a plant that aborts, a timeout or Ctrl-C stops everything the same way, and the run
fails with the node's name and its last ERROR (a plant's "aborted: diverged: ...") on one line,
then its last log lines; the bag stays readable (a killed recorder's bag is rebuilt from its
complete chunks, uvms_analysis.salvage.recover_bag).

A stop request (SIGINT, SIGTERM, SIGHUP) while a run steps (processes or composed, lockstep or
real time) ends it the same way as its end, so that the bag holds every step up to the last: the
runner sends END_SIGNAL (SIGUSR2, uvms_ros.process) to the plant (or the composed process),
which ends the run at its current step as if it had finished (uvms_plant.node: in lockstep the
step's commands awaited, in real time at its next control instant; "finished", ``run_steps`` the
steps run, the acknowledgements awaited, exit 0); in lockstep the runner then waits for the
recorder's last step (INTERRUPTED_LAST_STEP_TIMEOUT_S at most, else a warning), and stops the
others in order. The run is still "interrupted at t = ..." (exit 130), t the plant's last step,
and leaves no metrics.json, as any interrupted run (a campaign reruns it; `uvms analyse` of its
bag gives the metrics of what ran): a stop is not judged against the real-time limits either.
A second stop request (StopRequests counts them), or a plant that has not ended within
PLANT_END_TIMEOUT_S, stops everything at once as above; so does a request during the start-up.
A plant ended by END_SIGNAL from elsewhere finishes a shorter run: its metrics, the real-time
limits included (their periods count to the controller's last report), are those of what ran.

The runner's own files (logs/runner.log, parameters.yaml, metrics.json, comparison.json) on a
full disk or a lost folder: the run fails (exit 1) with one line naming the file, after the nodes
are stopped in order; what was recorded is kept and a second line says where (a complete bag
whose metrics.json could not be written is named on the same line, for `uvms analyse`). A
half-written file is removed, and a run that fails before any node started leaves no run folder
to block its rerun.
"""

from __future__ import annotations

import contextlib
import json
import math
import shutil
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any, Final

import yaml

from msg_defs.topics import (
    CLOCK,
    CONTROLLER_INTERNALS,
    DISTURBANCE,
    EE_POSE,
    EE_REFERENCE,
    GROUND_TRUTH,
    INTERNALS,
    JOINT_EFFORT_COMMAND,
    JOINT_REFERENCE,
    JOINT_STATES,
    ODOMETRY,
    OPTIONAL,
    PLANNER_INTERNALS,
    THRUSTERS,
    TOPICS,
    VEHICLE_REFERENCE,
    WRENCH_COMMAND,
    Topic,
    last_published_step,
)
from uvms_analysis.bag import BagError
from uvms_analysis.compare import side_by_side
from uvms_bringup import preflight
from uvms_bringup.closed_loop import CASES
from uvms_bringup.composed import RELEASE_SIGNAL
from uvms_bringup.domains import DomainError, DomainLease, graph_environment
from uvms_bringup.monitor import GraphMonitor, ParameterRead, nested_parameters
from uvms_bringup.processes import MODULES, NODE_NAMES, NodeProcess, describe_exit, node_command
from uvms_bringup.progress import Progress
from uvms_bringup.realtime_limits import RealtimeLimits, realtime_failure, realtime_report
from uvms_ros import diagnostics as diag
from uvms_ros.process import END_SIGNAL, START_SIGNAL
from uvms_ros.realtime import MODES

# What each node publishes (msg_defs.topics): the recorder must be matched with all of it before
# the step-0 messages flow.
PUBLISHES: Final[Mapping[str, tuple[Topic, ...]]] = {
    "planner": (VEHICLE_REFERENCE, JOINT_REFERENCE, EE_REFERENCE, PLANNER_INTERNALS),
    "controller": (WRENCH_COMMAND, JOINT_EFFORT_COMMAND, CONTROLLER_INTERNALS),
    "plant": (CLOCK, ODOMETRY, JOINT_STATES, EE_POSE, DISTURBANCE, THRUSTERS),
}
# What the plant re-publishes before its first step (lockstep: until the first command; real
# time: while its clock is held at 0): all of its topics but plant/thrusters, which comes with
# the first command.
PLANT_STEP_0: Final = (CLOCK, ODOMETRY, JOINT_STATES, EE_POSE, DISTURBANCE)
# What reaches the recorder before the first step (lockstep, controller paused): the plant's
# step 0 and the planner's answer to it. A message received proves that its publisher sends to
# the recorder; a matched subscription alone does not (DDS matches each end on its own).
BEFORE_FIRST_STEP: Final = (*PLANT_STEP_0, *PUBLISHES["planner"])

STARTUP_TIMEOUT_S: Final = 60.0  # each start-up stage [s of wall time]
# Lockstep, after the plant's exit: how long to wait for the recorder to report the last step of
# every topic before stopping planner and controller anyway (a warning) [s of wall time].
LAST_STEP_TIMEOUT_S: Final = 30.0
# A stop request while stepping: how long the plant may take to end the run at its step
# (END_SIGNAL), then how long to wait for the recorder's last step, before the immediate stop.
PLANT_END_TIMEOUT_S: Final = 10.0
INTERRUPTED_LAST_STEP_TIMEOUT_S: Final = 10.0
EXIT_FAILED: Final = 1
EXIT_INTERRUPTED: Final = 130
# What the runner takes as a request to stop its runs (in order): Ctrl-C, kill, a closed terminal.
STOP_SIGNALS: Final = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)


class RunError(RuntimeError):
    """A run failed; the text is the whole message for the user (no traceback)."""


class StopRequests(threading.Event):
    """The stop event of stop_on_signals, counting the requests (a second one stops at once)."""

    def __init__(self) -> None:
        super().__init__()
        self.count = 0

    def set(self) -> None:
        self.count += 1
        super().set()


def _requests(stop: threading.Event) -> int:
    """How many stop requests ``stop`` has had (a plain event: at most one)."""
    return stop.count if isinstance(stop, StopRequests) else int(stop.is_set())


# --- one case ------------------------------------------------------------------------------------


@dataclass(frozen=True)
class RunSpec:
    """What to run: the scenario file (absolute), the case, the output folder, the stepping."""

    scenario_path: Path
    scenario_name: str
    duration_s: float
    case: str
    out: Path
    mode: str = "lockstep"
    timeout_s: float | None = None
    composed: bool = False
    """The four nodes in one process on one executor (uvms_bringup.composed), not four."""
    extra_parameters: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)
    """More ``-p`` parameters by role (``{"recorder": {"receive_times": "..."}}``)."""
    realtime_limits: RealtimeLimits = field(default_factory=RealtimeLimits)
    """Real time: the least answered fraction and the most failsafe time of a run that passes."""
    ground_truth_every: int = 1
    """The plant's ground truth every N control steps (0: none; msg_defs.topics.OPTIONAL)."""
    internals_every: int = 1
    """The planner's and the controller's internals every N control steps (0: none)."""

    def every(self, topic: Topic) -> int:
        """Every how many control steps ``topic`` is published (1 but for OPTIONAL ones)."""
        if topic in GROUND_TRUTH:
            return self.ground_truth_every
        return self.internals_every if topic in INTERNALS else 1

    @property
    def run_dir(self) -> Path:
        return self.out / self.case

    def timeout(self) -> float:
        """The wall-time limit of the run [s] (default: start-up + 10 x the simulated time)."""
        if self.timeout_s is not None:
            return self.timeout_s
        slack = 10.0 if self.mode == "lockstep" else 1.5
        return 2 * STARTUP_TIMEOUT_S + slack * self.duration_s


def node_overrides(spec: RunSpec) -> dict[str, dict[str, Any]]:
    """The ``-p`` parameters of each node for a case (the rest are the nodes' defaults)."""
    case = CASES[spec.case]
    scenario = str(spec.scenario_path)
    overrides: dict[str, dict[str, Any]] = {
        "recorder": {
            "output": str(spec.run_dir / "bag"),
            "scenario": scenario,
            "parameters_file": str(spec.run_dir / "parameters.yaml"),
            "use_sim_time": True,
        },
        "planner": {
            "scenario": scenario,
            "method": case.method,
            "feedback": case.feedback,
            "mode": spec.mode,
            "use_sim_time": True,
        },
        "controller": {
            "scenario": scenario,
            "controller": case.controller,
            "mode": spec.mode,
            "auto_arm": True,  # a simulation: armed from the start
            "use_sim_time": True,
        },
        "plant": {"scenario": scenario, "mode": spec.mode, "exit_on_finish": True},
    }
    if spec.mode == "realtime" and not spec.composed:  # its clock waits for the recorder
        overrides["plant"]["start_on_signal"] = True
    # A lighter step (msg_defs.topics.OPTIONAL): only what differs from the nodes' defaults, and
    # the recorder does not subscribe to a topic that has no publisher.
    if spec.ground_truth_every != 1:
        overrides["plant"]["ground_truth_every"] = spec.ground_truth_every
    if spec.internals_every != 1:
        for role in ("planner", "controller"):
            overrides[role]["internals_every"] = spec.internals_every
    if any(spec.every(TOPICS[name]) == 0 for name in OPTIONAL):
        overrides["recorder"]["topics"] = [
            name for name, topic in TOPICS.items() if spec.every(topic) != 0
        ]
    for role, extra in spec.extra_parameters.items():
        overrides[role].update(extra)
    return overrides


@dataclass
class RunOutcome:
    """What one case left behind: its metrics, or the reason it failed."""

    case: str
    run_dir: Path
    metrics: dict[str, Any] | None = None
    error: str | None = None
    interrupted: bool = False
    warnings: list[str] = field(default_factory=list)


class _Run:
    """The processes of one case, from start-up to the metrics."""

    def __init__(
        self,
        spec: RunSpec,
        lease: DomainLease,
        stop: threading.Event,
        progress: Callable[[str, float, float, float | None], None],
    ):
        assert lease.domain_id is not None, "the lease is not held"
        self.spec, self.stop_event, self.progress = spec, stop, progress
        self.domain_id, self._lease_fd = lease.domain_id, lease.fd
        domain_id = self.domain_id
        self.logs = spec.run_dir / "logs"
        self.env = graph_environment(domain_id, self.logs)
        self.overrides = node_overrides(spec)
        self.processes: dict[str, NodeProcess] = {}
        self.monitor: GraphMonitor | None = None
        self.parameters: dict[str, dict[str, Any]] = {}
        self._reads: dict[str, ParameterRead] = {}
        self.warnings: list[str] = []
        self.started_wall = time.monotonic()
        self._runner_log = self.logs / "runner.log"
        self._log_failure: str | None = None  # the first failed write of runner.log
        # A graceful stop under way: the requests seen when the plant was asked to end.
        self._ending: int | None = None

    def note(self, text: str) -> None:
        """A line in logs/runner.log: wall seconds since the start, then the text.

        A failed write (a full disk) is kept, not raised: the run fails with it at the next check
        (:meth:`check_interrupt`), and the nodes are still stopped in order."""
        try:
            with self._runner_log.open("a") as log:
                log.write(f"{time.monotonic() - self.started_wall:8.3f} s  {text}\n")
        except OSError as error:
            if self._log_failure is None:
                self._log_failure = f"{self.spec.case}: {_cannot_write(self._runner_log, error)}"

    def recorded(self, topics: Iterable[Topic]) -> tuple[Topic, ...]:
        """Those of ``topics`` the recorder records (its ``topics`` parameter; default: all).

        The start-up waits only on these: a recorder given a subset (the reference bags) never
        reports the others."""
        chosen = self.overrides["recorder"].get("topics")
        return tuple(t for t in topics if chosen is None or t.name in chosen)

    def start(self, role: str) -> NodeProcess:
        if role == "composed":
            overrides = self.logs / "composed_overrides.json"
            write_file(overrides, json.dumps(self.overrides, indent=1))
            command = [sys.executable, "-m", "uvms_bringup.guard", MODULES[role], str(overrides)]
        else:
            command = node_command(role, self.overrides[role])
        log = self.logs / f"{role}.log"
        # The node inherits the domain lease: the domain stays leased while it lives.
        process = NodeProcess(role, command, log, self.env, pass_fds=(self._lease_fd,))
        self.processes[role] = process
        self.note(f"started the {role} (pid {process.process.pid}): {' '.join(command)}")
        return process

    def check_alive(self, roles: Sequence[str] | None = None) -> None:
        """RunError naming the first node (of ``roles``) that is no longer running."""
        for role in roles or list(self.processes):
            process = self.processes.get(role)
            if process is not None and not process.alive():
                raise RunError(self.died_message(process))

    def died_message(self, process: NodeProcess) -> str:
        """The node, how it ended and its last ERROR (the reason, as a plant's "aborted:
        diverged: ...") on the first line; then its last log lines."""
        t = self.monitor.sim_time if self.monitor is not None else 0.0
        tail = process.tail()
        errors = [line.split("]: ", 1)[-1] for line in tail if line.startswith("[ERROR]")]
        reason = f": {errors[-1]}" if errors else ""
        lines = "\n".join(f"    {line}" for line in tail) or "    (no output)"
        return (
            f"{self.spec.case}: the {process.role} ({process.name}) "
            f"{describe_exit(process.returncode)} at t = {t:.2f} s{reason}; its last log lines "
            f"({process.log_path}):\n{lines}"
        )

    def wait_until(
        self,
        condition: Callable[[], bool],
        what: str,
        timeout_s: float,
        roles: Sequence[str] | None = None,
        lacking: Callable[[], str | None] | None = None,
    ) -> None:
        """Wait (polling) until ``condition``; RunError on timeout (then ``lacking()`` says what
        was still missing, if given: runner.log has each change of it), a dead node (of
        ``roles``, default all) or Ctrl-C."""
        deadline = time.monotonic() + timeout_s
        noted = None
        while not condition():
            self.check_interrupt()
            self.check_alive(roles)
            detail = lacking() if lacking is not None else None
            if detail is not None and detail != noted:
                noted = detail
                self.note(f"{what}: {detail}")
            if time.monotonic() > deadline:
                raise RunError(
                    f"{self.spec.case}: timed out after {timeout_s:.0f} s {what}"
                    + (f": {detail}" if detail else "")
                )
            time.sleep(0.02)

    def check_interrupt(self) -> None:
        """KeyboardInterrupt on a stop request (during a graceful stop, on a second one);
        RunError once runner.log could not be written."""
        if self.stop_event.is_set() and (
            self._ending is None or _requests(self.stop_event) > self._ending
        ):
            raise KeyboardInterrupt
        if self._log_failure is not None:
            raise RunError(self._log_failure)

    def read_parameters(self, roles: Sequence[str]) -> None:
        """Start asking the nodes for their parameters (the truth, for parameters.yaml)."""
        assert self.monitor is not None
        for role in roles:
            self._reads[role] = self.monitor.read_parameters(NODE_NAMES[role])

    def poll_parameters(self) -> bool:
        """Advance the parameter reads; write parameters.yaml when one completes. All done?"""
        done = True
        for role, read in list(self._reads.items()):
            if not read.poll():
                done = False
                continue
            values = read.values
            if values is None:
                values = dict(self.overrides[role])
                values["_note"] = "the node did not answer: only the runner's overrides"
            self.parameters[NODE_NAMES[role]] = {"ros__parameters": nested_parameters(values)}
            self._write_parameters()
            self.note(f"parameters of the {role} {'read' if read.values else 'not read'}")
            del self._reads[role]
        return done

    def _write_parameters(self) -> None:
        text = yaml.safe_dump(self.parameters, sort_keys=False)
        write_file(self.spec.run_dir / "parameters.yaml", text)

    def execute(self) -> RunOutcome:
        spec = self.spec
        outcome = RunOutcome(spec.case, spec.run_dir)
        existed = spec.run_dir.exists()
        if existed and any(spec.run_dir.iterdir()):
            outcome.error = (
                f"{spec.case}: {spec.run_dir} exists and is not empty (not overwriting)"
            )
            return outcome
        try:
            self.logs.mkdir(parents=True, exist_ok=True)
            self.monitor = GraphMonitor(self.domain_id)
            if spec.composed:
                self._run_composed()
            else:
                self._run_graph()
        except KeyboardInterrupt:
            outcome.interrupted = True
            outcome.error = f"{spec.case}: interrupted at t = {self._sim_time():.2f} s"
        except RunError as error:
            outcome.error = str(error)
        except OSError as error:  # one of the runner's own files (a full disk, a lost folder)
            outcome.error = f"{spec.case}: {os_problem(error)}"
        finally:
            outcome.warnings += self.warnings + self._stop_all()
            if self.monitor is not None:
                self.monitor.close()
        outcome.error = outcome.error or self._log_failure
        bag = spec.run_dir / "bag"
        if not bag.is_dir():
            if outcome.error is None:
                outcome.error = f"{spec.case}: the recorder left no bag in {bag}"
            if not self.processes:  # nothing ran, nothing to keep: a rerun is not blocked
                shutil.rmtree(spec.run_dir, ignore_errors=True)
                if existed:  # it was empty: left as it was
                    spec.run_dir.mkdir(exist_ok=True)
                outcome.error += f" (nothing kept in {spec.run_dir})"
            return outcome
        try:
            recovered = self._make_bag_readable(bag)
        except BagError as error:  # not rebuilt in place (a full disk): what is kept, and where
            outcome.error = (outcome.error or f"{spec.case}: the bag was not closed") + (
                f"\n  {error}"
            )
            return outcome
        except Exception as error:  # a bag beyond repair: say so, never a traceback
            outcome.error = (outcome.error or f"{spec.case}: bag unreadable") + (
                f"\n  and the bag {bag} cannot be recovered: {error}"
            )
            return outcome
        if outcome.error is not None:
            outcome.error += f"\n  the bag up to that moment: {bag}"
            if recovered:
                outcome.error += " (rebuilt from the killed recorder's complete chunks)"
            return outcome
        try:
            outcome.metrics, analysis_warnings, failure = self._metrics(bag)
        except Exception as error:  # BagError, MessageError: the bag lacks what a run needs
            outcome.error = f"{spec.case}: cannot compute the metrics from {bag}: {error}"
            return outcome
        outcome.warnings += [f"{spec.case}: {warning}" for warning in analysis_warnings]
        incomplete = outcome.metrics.get("incomplete_steps")
        if spec.mode == "lockstep" and incomplete:
            outcome.warnings.append(
                f"{spec.case}: {incomplete} steps lack a recorded message and are left out of "
                "the metrics (see uvms_analysis.run_record.read_run's 'missing')"
            )
        try:
            write_file(spec.run_dir / "metrics.json", to_json(outcome.metrics))
        except OSError as error:
            outcome.error = (
                f"{spec.case}: {os_problem(error)}; the run "
                f"is complete in its bag {bag} (`uvms analyse {bag}` writes the metrics)"
            )
        if failure is not None and outcome.error is None:
            outcome.error = f"{spec.case}: {failure} -> {spec.run_dir / 'metrics.json'}"
        return outcome

    def _sim_time(self) -> float:
        return self.monitor.sim_time if self.monitor is not None else 0.0

    def _run_graph(self) -> None:
        spec, monitor = self.spec, self.monitor
        assert monitor is not None
        self.parameters = {
            NODE_NAMES[role]: {"ros__parameters": dict(self.overrides[role])}
            for role in ("planner", "controller", "plant")
        }
        self._write_parameters()
        for role in ("recorder", "planner", "controller"):
            self.start(role)
        self.note(f"ROS domain {self.domain_id}, scenario {spec.scenario_path}, mode {spec.mode}")
        self.wait_until(
            lambda: monitor.recorder_reports(
                "matched", self.recorded((*PUBLISHES["planner"], *PUBLISHES["controller"]))
            ),
            "waiting for the recorder to hear the planner and the controller",
            STARTUP_TIMEOUT_S,
        )
        self.note("the recorder hears the planner and the controller")
        # The writer's side too: DDS matches each end on its own, and a command sent before the
        # controller's publishers know the recorder is lost for the bag (seen: 3 steps of 301).
        self.wait_until(
            lambda: monitor.reports_at_least(NODE_NAMES["controller"], diag.COMMAND_READERS, 1),
            "waiting for the controller's publishers to match the recorder",
            STARTUP_TIMEOUT_S,
        )
        self.read_parameters(("planner", "controller"))
        self.wait_until(self.poll_parameters, "reading the parameters", STARTUP_TIMEOUT_S)
        # Lockstep: hold the controller while the plant starts, so that no step is taken before
        # the recorder hears the plant and the planner's answer to step 0. Real time: the plant
        # holds its clock at 0 (start_when_heard, start_on_signal) until START_SIGNAL, sent once
        # the recorder hears its step 0 (the planner answers only once the clock runs) and
        # planner and controller have matched its publishers.
        pause = spec.mode == "lockstep"
        if pause:
            self.processes["controller"].send(signal.SIGSTOP)
        plant = self.start("plant")
        received = self.recorded(BEFORE_FIRST_STEP if pause else PLANT_STEP_0)
        heard = (
            "the recorder hears the plant and the planner"
            if pause
            else "the recorder, planner and controller hear the plant (its clock held at 0)"
        )
        self.wait_until(
            lambda: self._plant_unheard(received) is None,
            f"waiting until {heard}",
            STARTUP_TIMEOUT_S,
            lacking=lambda: self._plant_unheard(received),
        )
        self.note(heard)
        if pause:
            self.processes["controller"].send(signal.SIGCONT)
            self.note("controller continued (SIGCONT)")
        else:
            plant.send(START_SIGNAL)
            self.note(f"{START_SIGNAL.name} to the plant: its clock starts")
        self.read_parameters(("plant",))  # answered between steps, polled below
        self._step_until_done("plant")

    def _plant_unheard(self, received: Sequence[Topic]) -> str | None:
        """What the recorder has not reported yet of the plant (every recorded plant topic
        matched, ``received`` received, plant/thrusters matched on the plant's side too: it is
        first sent with the first command), and in real time what planner and controller have
        not (``input_publishers``: each input subscription matched; in lockstep the planner's
        answer proves its state, and the controller is paused); None: nothing."""
        monitor = self.monitor
        assert monitor is not None
        readers = monitor.reports_at_least(NODE_NAMES["plant"], diag.THRUSTER_READERS, 1)
        no_readers = (
            [f"the plant reports no reader of {THRUSTERS.name}"]
            if self.recorded((THRUSTERS,)) and not readers
            else []
        )
        return startup_lacks(
            monitor,
            self.recorded(PUBLISHES["plant"]),
            received,
            ("planner", "controller") if self.spec.mode == "realtime" else (),
            no_readers,
        )

    def _run_composed(self) -> None:
        """The same sequence with the four nodes in one process: in lockstep the controller is
        held out of the executor (uvms_bringup.composed) until the recorder hears step 0."""
        monitor = self.monitor
        assert monitor is not None
        self.parameters = {
            NODE_NAMES[role]: {"ros__parameters": dict(self.overrides[role])}
            for role in ("planner", "controller", "plant")
        }
        self._write_parameters()
        composed = self.start("composed")
        self.note(f"ROS domain {self.domain_id}, composed, mode {self.spec.mode}")
        self.wait_until(
            lambda: (
                monitor.recorder_reports("matched", self.recorded(sum(PUBLISHES.values(), ())))
                and monitor.recorder_reports("received", self.recorded(BEFORE_FIRST_STEP))
            ),
            "waiting for the recorder to hear the plant and the planner",
            STARTUP_TIMEOUT_S,
        )
        self.note("the recorder hears the plant and the planner")
        composed.send(RELEASE_SIGNAL)
        self.note("controller added to the executor (SIGUSR1)")
        self.read_parameters(("planner", "controller", "plant"))  # polled while stepping
        self._step_until_done("composed")

    def _step_until_done(self, last: str) -> None:
        """Progress and checks until the ``last`` process (the plant, or the composed one)
        exits; RunError unless it exits 0."""
        spec, monitor = self.spec, self.monitor
        assert monitor is not None
        deadline = self.started_wall + spec.timeout()
        plant = self.processes[last]
        last_progress = 0.0
        while plant.alive():
            if self._ending is None and self.stop_event.is_set():
                self._ending = _requests(self.stop_event)
                deadline = min(deadline, time.monotonic() + PLANT_END_TIMEOUT_S)
                plant.send(END_SIGNAL)
                self.note(f"stop requested: {END_SIGNAL.name} to the {last} (end at this step)")
            self.check_interrupt()
            self.check_alive([role for role in self.processes if role != last])
            now = time.monotonic()
            if now > deadline:
                if self._ending is not None:
                    self.note(f"the {last} did not end within {PLANT_END_TIMEOUT_S:.0f} s")
                    raise KeyboardInterrupt
                raise RunError(
                    f"{spec.case}: timed out after {spec.timeout():.0f} s of wall time at "
                    f"t = {monitor.sim_time:.2f} s of {spec.duration_s:.1f} s"
                )
            if now - last_progress >= 0.1 and monitor.finished_wall is None:
                last_progress = now
                self.poll_parameters()
                self.progress(spec.case, monitor.sim_time, spec.duration_s, self._rtf())
            time.sleep(0.02)
        code = plant.returncode
        if not self.poll_parameters():
            for read in self._reads.values():
                read.give_up()  # the plant has gone: its overrides only
            self.poll_parameters()
        self.note(f"the {last} {describe_exit(code)}")
        if code != 0:
            raise RunError(self.died_message(plant))
        if last == "plant" and spec.mode == "lockstep":
            self._wait_for_the_last_step()
        if self._ending is not None:
            raise KeyboardInterrupt  # the run is complete to the plant's last step, and stopped
        self.progress(spec.case, spec.duration_s, spec.duration_s, self._rtf())

    def _wait_for_the_last_step(self) -> None:
        """Lockstep, the plant gone: wait until the recorder reports the last step's stamp on
        every recorded topic, before planner and controller are stopped (their messages that
        the recorder still lacks would go with them; see the module docstring). A warning if
        it does not come within LAST_STEP_TIMEOUT_S."""
        from uvms_model.scenario import load_scenario

        assert self.monitor is not None
        status = self.monitor.status(NODE_NAMES["plant"])
        steps = status[3].get(diag.STEPS, "") if status is not None else ""
        if not steps.isdigit():
            self.warnings.append(f"{self.spec.case}: the plant did not report its steps")
            return
        period_ns = round(load_scenario(self.spec.scenario_path).control_period_s * 1e9)
        last_ns = int(steps) * period_ns
        # {topic: the stamp of its last message}: a decimated topic's last step may be earlier.
        expected = {
            topic: step * period_ns
            for topic in self.recorded(sum(PUBLISHES.values(), ()))
            if (step := last_published_step(int(steps), self.spec.every(topic))) is not None
        }
        try:
            self.wait_until(
                lambda: (
                    self.monitor is not None
                    and all(
                        self.monitor.recorder_reports("last_stamp", (topic,), stamp)
                        for topic, stamp in expected.items()
                    )
                ),
                f"waiting for the recorder to report the last step (t = {last_ns / 1e9:.3f} s)",
                LAST_STEP_TIMEOUT_S if self._ending is None else INTERRUPTED_LAST_STEP_TIMEOUT_S,
                roles=("recorder", "planner", "controller"),
            )
        except RunError as error:
            self.warnings.append(str(error))
            return
        self.note("the recorder has the last step of every topic")

    def _rtf(self) -> float | None:
        assert self.monitor is not None
        return self.monitor.real_time_factor()

    def _stop_all(self) -> list[str]:
        """Planner and controller first, then the plant, the recorder last (it drains)."""
        warnings = []
        for group in (("planner", "controller", "plant", "composed"), ("recorder",)):
            stopping = [self.processes[role] for role in group if role in self.processes]
            if not stopping:  # composed: no recorder process of its own
                continue
            alive = {process.role: process.alive() for process in stopping}
            for process in stopping:
                process.request_stop()
            self.note(f"SIGINT to the {', '.join(p.role for p in stopping)}")
            for process in stopping:
                code = process.wait_stopped()
                case, role = self.spec.case, process.role
                if process.escalated:
                    warnings.append(f"{case}: the {role} needed {process.escalated} to stop")
                elif alive[role] and code not in (0, -signal.SIGINT):
                    warnings.append(f"{case}: the {role} exited with code {code} on SIGINT")
                self.note(f"the {role} {describe_exit(code)}")
        return warnings

    def _make_bag_readable(self, bag: Path) -> bool:
        """Rebuild the bag of a recorder that did not close it; whether it had to."""
        from uvms_analysis.salvage import recover_bag
        from uvms_bringup.recorder import git_revision, scenario_metadata

        if (bag / "metadata.yaml").is_file():
            return False
        custom = scenario_metadata(str(self.spec.scenario_path))
        custom["parameters"] = yaml.safe_dump(self.parameters, sort_keys=False)
        custom["git_revision"] = git_revision()
        recover_bag(bag, custom)
        return True

    def _metrics(self, bag: Path) -> tuple[dict[str, Any], list[str], str | None]:
        """The metrics of the bag as `uvms analyse` gives them (``contract`` included) plus the
        runner's own (in real time also ``realtime``: uvms_bringup.realtime_limits), the
        analysis' warnings, and the one-line reason a real-time run failed its limits (None:
        it did not)."""
        from uvms_analysis.run_record import read_run, report_of_run

        record, extras = read_run(bag)
        metrics, warnings = report_of_run(record, extras)
        metrics["case"] = self.spec.case
        metrics["scenario"] = metrics.get("scenario") or self.spec.scenario_name
        rtf = self.monitor.real_time_factor() if self.monitor is not None else None
        metrics["real_time_factor"] = rtf
        run_steps, dt = extras["run_steps"], extras["dt"]
        simulated = run_steps * dt if run_steps and dt else self.spec.duration_s
        metrics["wall_time_s"] = simulated / rtf if rtf else None
        metrics["mode"] = self.spec.mode
        metrics["domain_id"] = self.domain_id
        failure = self._check_realtime(metrics, extras) if self.spec.mode == "realtime" else None
        return metrics, warnings, failure

    def _check_realtime(self, metrics: dict[str, Any], extras: Mapping[str, Any]) -> str | None:
        scenario = extras["scenario"]
        dt = scenario.control_period_s if scenario is not None else extras["dt"]
        step = scenario.plant_step_s if scenario is not None else dt
        report = realtime_report(extras["diagnostics"], dt, step)
        limits = self.spec.realtime_limits
        if report is not None:
            metrics["realtime"] = {
                "control_periods": report.periods,
                "answered_periods": report.answered,
                "answered_fraction": report.answered_fraction,
                "plant_failsafe_s": report.plant_failsafe_s,
                "controller_failsafe_s": report.controller_failsafe_s,
                "first_answer_s": report.first_answer_s,
                "min_answered": limits.min_answered,
                "max_failsafe_s": limits.max_failsafe_s,
            }
        return realtime_failure(report, limits)


def write_file(path: Path, text: str) -> None:
    """Write one of the runner's own files; an OSError (a full disk) names the file, and the
    half-written file is removed (it would pass for the whole)."""
    try:
        path.write_text(text)
    except OSError as error:
        with contextlib.suppress(OSError):
            path.unlink(missing_ok=True)
        raise OSError(error.errno, error.strerror or str(error), str(path)) from None


def _cannot_write(path: Path, error: OSError) -> str:
    return f"cannot write {path}: {error.strerror or error}"


def os_problem(error: OSError) -> str:
    """One line of an OSError of the runner's own files (the file, when it is known)."""
    return _cannot_write(Path(error.filename), error) if error.filename else str(error)


def to_json(data: Any) -> str:
    def plain(value: Any) -> Any:
        if isinstance(value, float) and not math.isfinite(value):
            return None
        if hasattr(value, "item"):
            return value.item()
        raise TypeError(f"not JSON: {value!r}")

    return json.dumps(data, indent=2, default=plain) + "\n"


# --- the command -------------------------------------------------------------------------------


@contextlib.contextmanager
def stop_on_signals(stop: threading.Event) -> Iterator[None]:
    """STOP_SIGNALS (SIGINT, SIGTERM, SIGHUP) set ``stop`` (the runs then stop their nodes in
    order) instead of raising."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {s: signal.getsignal(s) for s in STOP_SIGNALS}

    def handler(signum: int, frame: Any) -> None:
        stop.set()

    for s in previous:
        signal.signal(s, handler)
    try:
        yield
    finally:
        for s, h in previous.items():
            signal.signal(s, h)


def run_one(
    spec: RunSpec,
    stop: threading.Event | None = None,
    progress: Callable[[str, float, float, float | None], None] | None = None,
) -> RunOutcome:
    """Run one case on its own private domain."""
    stop = stop or threading.Event()
    lease = DomainLease()
    try:
        with lease:
            return _Run(spec, lease, stop, progress or (lambda *_: None)).execute()
    except DomainError as error:
        return RunOutcome(spec.case, spec.run_dir, error=f"{spec.case}: {error}")


def resolve_scenario(name_or_path: str) -> tuple[Path, str, float]:
    """(absolute file, name, duration [s]) of a scenario argument; RunError if it does not load."""
    from uvms_model.scenario import ScenarioError, load_scenario, scenario_path

    path = scenario_path(name_or_path)
    try:
        scenario = load_scenario(path)
    except (ScenarioError, OSError) as error:
        raise RunError(f"--scenario {name_or_path}: {error}") from None
    return Path(path).resolve(), scenario.name, scenario.duration_s


def checked_scenario(scenario: str, mode: str, stream: IO[str]) -> tuple[Path, str, float] | None:
    """resolve_scenario for `uvms run` after a check of the mode; None once the reason is out."""
    if mode not in MODES:
        print(f"uvms run: --mode {mode}: expected one of {', '.join(MODES)}", file=stream)
        return None
    try:
        resolved = resolve_scenario(scenario)
        preflight.check_scenario(resolved[0])  # the trajectory too, before any node starts
    except (RunError, preflight.PreflightError) as error:
        print(f"uvms run: {error}", file=stream)
        return None
    return resolved


def run_cases(
    scenario: str,
    cases: Sequence[str],
    out: Path,
    *,
    mode: str = "lockstep",
    timeout_s: float | None = None,
    jobs: int = 1,
    stream: IO[str] = sys.stderr,
    composed: bool = False,
    realtime_limits: RealtimeLimits | None = None,
    ground_truth_every: int = 1,
    internals_every: int = 1,
) -> int:
    """``uvms run``: the cases one after the other (``jobs`` at a time); the exit code.

    composed: each case's four nodes in one process (RunSpec.composed). realtime_limits: what a
    real-time run must meet (RunSpec.realtime_limits; None: the defaults). ground_truth_every,
    internals_every: a lighter step (RunSpec's).

    With more than one case, ``<out>/comparison.json`` puts their metrics side by side.
    """
    resolved = checked_scenario(scenario, mode, stream)
    if resolved is None:
        return EXIT_FAILED
    path, name, duration = resolved
    out = out.resolve()
    limits = realtime_limits or RealtimeLimits()
    specs = [
        RunSpec(
            path,
            name,
            duration,
            case,
            out,
            mode,
            timeout_s,
            composed,
            {},
            limits,
            ground_truth_every,
            internals_every,
        )
        for case in cases
    ]
    stop = StopRequests()
    progress = Progress(stream)
    outcomes: list[RunOutcome] = []
    failed = False
    with stop_on_signals(stop):
        if jobs <= 1 or len(specs) == 1:
            for spec in specs:
                if stop.is_set():
                    break
                outcomes.append(_reported(run_one(spec, stop, progress), progress, stream))
        else:
            with ThreadPoolExecutor(max_workers=jobs) as pool:
                futures = [pool.submit(run_one, spec, stop, progress) for spec in specs]
                outcomes = [_reported(f.result(), progress, stream) for f in futures]
    if len(cases) > 1:
        comparison = side_by_side(
            name,
            {o.case: o.metrics for o in outcomes if o.metrics is not None},
            {o.case: o.error for o in outcomes if o.error is not None},
        )
        target = out / "comparison.json"
        try:
            write_file(target, to_json(comparison))
        except OSError as error:
            print(f"uvms run: FAILED {os_problem(error)}", file=stream)
            failed = True
        else:
            print(f"comparison: {target}", file=stream)
    if any(outcome.interrupted for outcome in outcomes) or stop.is_set():
        return EXIT_INTERRUPTED
    failed = failed or any(o.error for o in outcomes) or len(outcomes) < len(specs)
    return EXIT_FAILED if failed else 0


def _reported(outcome: RunOutcome, progress: Progress, stream: IO[str]) -> RunOutcome:
    progress.done(outcome.case)
    for warning in outcome.warnings:
        print(f"uvms run: warning: {warning}", file=stream)
    if outcome.error is not None:
        print(f"uvms run: FAILED {outcome.error}", file=stream)
    else:
        m = outcome.metrics or {}
        print(
            f"{outcome.case}: {m.get('steps')} steps, EE RMS error "
            f"{m.get('ee_position_error_rms_m', float('nan')):.4g} m, wall "
            f"{_fmt(m.get('wall_time_s'))} s, RTF {_fmt(m.get('real_time_factor'))}, "
            f"missed {m.get('missed_steps')} -> {outcome.run_dir / 'metrics.json'}",
            file=stream,
        )
    stream.flush()
    return outcome


def _fmt(value: Any) -> str:
    return f"{value:.2f}" if isinstance(value, int | float) else "?"


def startup_lacks(
    monitor: GraphMonitor,
    matched: Sequence[Topic],
    received: Sequence[Topic],
    listening: Sequence[str],
    also: Sequence[str] = (),
) -> str | None:
    """What a real-time start still lacks, in one line (None: nothing): the recorder's
    matched subscriptions of ``matched`` and messages on ``received`` (a message proves the
    writer's side too), the further conditions ``also``, and the roles of ``listening``
    (planner, controller) that do not report ``input_publishers`` >= 1 (each of their input
    subscriptions matched). The runner waits on it before releasing the plant's clock, the
    double rig before starting the bridge double (uvms_bringup.double_rig)."""
    deaf = [
        role
        for role in listening
        if not monitor.reports_at_least(NODE_NAMES[role], diag.INPUT_PUBLISHERS, 1)
    ]
    unmatched = monitor.recorder_lacks("matched", matched)
    unreceived = monitor.recorder_lacks("received", received)
    missing = [
        f"{what} {', '.join(topics)}"
        for what, topics in (("not matched", unmatched), ("nothing received on", unreceived))
        if topics
    ]
    missing += also
    if deaf:
        verb = "report" if len(deaf) > 1 else "reports"
        missing.append(f"the {' and the '.join(deaf)} {verb} an input without a publisher")
    return "; ".join(missing) or None
