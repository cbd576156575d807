"""Planner and controller in real time against the bridge double, recorded (tests, bench).

:func:`run_against_double` starts, on a private ROS domain (runner.DomainLease), the recorder
(with a receive_times file), the planner and the controller (mode realtime, use_sim_time false,
the case's method and controller), waits until the recorder hears the planner and the controller,
then starts the bridge double (python -m uvms_bringup.bridge_double with the given options,
``--duration-s`` and ``--start-on-signal``), releases it with START_SIGNAL once the recorder
reports its topics matched and planner and controller their inputs (``input_publishers``: what
it published before would be lost for them; they heard an unheld double 0 to 3.0 s late;
runner.startup_lacks, on timeout one line naming what is missing),
optionally with CPU-bound background processes, waits for the double to end,
stops the nodes with SIGINT (SIGTERM, SIGKILL after a grace period) and returns the metrics of
uvms_analysis.realtime computed from the bag, with the controller's last /diagnostics values.

A node may run elsewhere (the two-computer test: the planner in another network namespace):
``RigSpec.wrappers`` prefixes its command (``ip netns exec <name>``), ``RigSpec.environments``
sets variables of its environment over the rig's (its DDS profile).
"""

from __future__ import annotations

import contextlib
import signal
import subprocess
import sys
import time
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Final

from uvms_bringup.bridge_double import PUBLISHED
from uvms_bringup.closed_loop import CASES
from uvms_bringup.domains import DomainLease, graph_environment
from uvms_bringup.monitor import GraphMonitor
from uvms_bringup.processes import NODE_NAMES, STOP_GRACE_S, NodeProcess, node_command
from uvms_bringup.runner import (
    PUBLISHES,
    STARTUP_TIMEOUT_S,
    RunError,
    resolve_scenario,
    startup_lacks,
)
from uvms_model.paths import config_dir, ros_parameters
from uvms_ros.process import START_SIGNAL

BACKGROUND_LOAD: Final = (sys.executable, "-c", "while True: pass")
EXTRA_WALL_S: Final = 60.0  # wall time beyond the double's duration before giving up [s]


def delay_aware_c1_gains() -> dict[str, object]:
    """The c1 gains of the real-time profile config/params/vehicle/controller.yaml (the file
    says why: the defaults' sliding-loop bandwidth loses its phase margin at 20 ms of delay), as
    the controller's c1.* parameters; the rest of that file is for a vehicle (ENU, PWM), not the
    double's NED wrench loop."""
    vehicle = config_dir() / "params" / "vehicle" / "controller.yaml"
    return {
        f"c1.{key}": value
        for key, value in ros_parameters("uvms_controller", vehicle)["c1"].items()
    }


@dataclass(frozen=True)
class RigSpec:
    """One run: the output folder (must not exist), the double's duration and options, the
    nodes' extra parameters, background CPU hogs, and per node ("recorder", "planner",
    "controller") a command prefix and environment variables."""

    out: Path
    duration_s: float
    double_options: Sequence[str] = ()
    planner: Mapping[str, Any] = field(default_factory=dict)
    controller: Mapping[str, Any] = field(default_factory=dict)
    scenario: str = "paper_arc"
    case: str = "proposed_c1"
    background: int = 0
    wrappers: Mapping[str, Sequence[str]] = field(default_factory=dict)
    environments: Mapping[str, Mapping[str, str]] = field(default_factory=dict)


@dataclass
class RigResult:
    """What a run left: the bag, the receive times, the metrics and the controller's report."""

    bag: Path
    receive_times: Path
    metrics: dict[str, Any]
    controller_status: dict[str, str]
    double_output: str


def _overrides(spec: RigSpec, scenario: Path) -> dict[str, dict[str, Any]]:
    case = CASES[spec.case]
    common = {"scenario": str(scenario), "use_sim_time": False}
    return {
        "recorder": {
            **common,
            "output": str(spec.out / "bag"),
            "receive_times": str(spec.out / "receive_times.csv"),
        },
        "planner": {
            **common,
            "method": case.method,
            "feedback": case.feedback,
            "mode": "realtime",
            **spec.planner,
        },
        "controller": {
            **common,
            "controller": case.controller,
            "mode": "realtime",
            "auto_arm": True,  # the double stands in for a vehicle armed by hand
            **spec.controller,
        },
    }


@contextlib.contextmanager
def _background(count: int) -> Iterator[None]:
    hogs = [subprocess.Popen(BACKGROUND_LOAD) for _ in range(count)]
    try:
        yield
    finally:
        for hog in hogs:
            hog.kill()
            hog.wait()


def run_against_double(spec: RigSpec) -> RigResult:
    """Run one spec (module docstring); RunError with the reason and the logs' place on failure."""
    from uvms_analysis.bag import read_messages
    from uvms_analysis.realtime import read_receive_times, realtime_metrics

    scenario, _, _ = resolve_scenario(spec.scenario)
    logs = spec.out / "logs"
    logs.mkdir(parents=True)
    overrides = _overrides(spec, scenario)
    processes: dict[str, NodeProcess] = {}
    double: subprocess.Popen[bytes] | None = None
    double_log = logs / "double.log"
    with DomainLease() as domain:
        env = graph_environment(domain, logs)
        monitor = GraphMonitor(domain)
        try:
            for role in ("recorder", "planner", "controller"):
                command = [*spec.wrappers.get(role, ()), *node_command(role, overrides[role])]
                role_env = {**env, **spec.environments.get(role, {})}
                processes[role] = NodeProcess(role, command, logs / f"{role}.log", role_env)
            _wait(
                lambda: monitor.recorder_reports(
                    "matched", PUBLISHES["planner"] + PUBLISHES["controller"]
                ),
                processes,
                "the recorder to hear the planner and the controller",
            )
            command = [
                sys.executable,
                "-m",
                "uvms_bringup.bridge_double",
                "--scenario",
                str(scenario),
                "--duration-s",
                str(spec.duration_s),
                "--start-on-signal",
                *spec.double_options,
            ]
            with _background(spec.background), double_log.open("wb") as log:
                double = subprocess.Popen(command, stdout=log, stderr=subprocess.STDOUT, env=env)
                _wait(
                    lambda: _double_unheard(monitor, double, double_log) is None,
                    processes,
                    "the recorder, planner and controller to hear the double",
                    lacking=lambda: _double_unheard(monitor, double, double_log),
                )
                double.send_signal(START_SIGNAL)
                try:
                    double.wait(timeout=spec.duration_s + EXTRA_WALL_S)
                except subprocess.TimeoutExpired:
                    raise RunError(f"the bridge double did not end; see {double_log}") from None
            if double.returncode != 0:
                raise RunError(f"the bridge double exited with {double.returncode}: {double_log}")
            for role in ("planner", "controller"):
                if not processes[role].alive():
                    raise RunError(f"the {role} ended during the run: {processes[role].log_path}")
            status = monitor.status(NODE_NAMES["controller"])
        finally:
            if double is not None and double.poll() is None:  # its summary line, then kill
                double.send_signal(signal.SIGINT)
                with contextlib.suppress(subprocess.TimeoutExpired):
                    double.wait(STOP_GRACE_S)
                double.kill()
                double.wait()
            for group in (("planner", "controller"), ("recorder",)):
                for role in group:
                    if role in processes:
                        processes[role].request_stop()
                for role in group:
                    if role in processes:
                        processes[role].wait_stopped()
            monitor.close()
    bag = spec.out / "bag"
    messages = read_messages(bag)
    rate = float(_control_rate(scenario))
    receive = read_receive_times(spec.out / "receive_times.csv")
    return RigResult(
        bag=bag,
        receive_times=spec.out / "receive_times.csv",
        metrics=realtime_metrics(messages.by_topic, rate, receive_times=receive),
        controller_status=dict(status[3]) if status is not None else {},
        double_output=double_log.read_text(errors="replace"),
    )


def _double_unheard(
    monitor: GraphMonitor, double: subprocess.Popen[bytes], log: Path
) -> str | None:
    """What the recorder has not reported matched of the double's topics and which of planner
    and controller report an input unmatched (the readers' end; the double waits for its
    writers' end itself), one line; None: nothing. RunError if the double has ended."""
    if double.poll() is not None:
        raise RunError(f"the bridge double exited with {double.returncode}: {log}")
    return startup_lacks(monitor, PUBLISHED, (), ("planner", "controller"))


def _control_rate(scenario: Path) -> float:
    from uvms_model.scenario import load_scenario

    return load_scenario(scenario).control_rate_hz


def _wait(
    condition: Any, processes: Mapping[str, NodeProcess], what: str, lacking: Any = None
) -> None:
    """Poll ``condition`` until true; RunError when a node ends first, or after
    STARTUP_TIMEOUT_S (one line, with what ``lacking()`` then names)."""
    deadline = time.monotonic() + STARTUP_TIMEOUT_S
    while not condition():
        for process in processes.values():
            if not process.alive():
                tail = "\n".join(process.tail())
                raise RunError(f"the {process.role} ended while waiting for {what}:\n{tail}")
        if time.monotonic() > deadline:
            detail = lacking() if lacking is not None else None
            raise RunError(f"timed out waiting for {what}" + (f": {detail}" if detail else ""))
        time.sleep(0.05)
