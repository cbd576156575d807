"""The real-time start-up of `uvms run` with processes (uvms_bringup.runner; issue 9).

The plant holds its clock at 0 until the runner's START_SIGNAL, which the runner sends once the
recorder reports it heard every recorded plant topic and planner and controller report every
input matched; a graph that never does fails the run in one line naming what it lacked, and the
clock is never released. Unit level: no node is started;
the runner's monitor and node processes are stand-ins.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

from msg_defs.topics import Topic
from uvms_bringup import runner
from uvms_bringup.processes import NODE_NAMES
from uvms_bringup.runner import PUBLISHES, RunSpec, run_one
from uvms_model.scenario import scenario_path
from uvms_ros import diagnostics as diag
from uvms_ros.process import START_SIGNAL

CASE = "proposed_c1"


def _absolute(topic: Topic) -> str:
    return topic.name if topic.name.startswith("/") else f"/{topic.name}"


class FakeRead:
    """A parameter read that has completed."""

    def __init__(self) -> None:
        self.values: dict[str, Any] = {}

    def poll(self) -> bool:
        return True

    def give_up(self) -> None:
        pass


class FakeProcess:
    """A node process as the runner sees it; the plant ends once its clock is released."""

    escalated = None

    def __init__(self, role: str):
        self.role, self.name = role, NODE_NAMES[role]
        self.signals: list[int] = []
        self.returncode: int | None = None

    def alive(self) -> bool:
        return self.returncode is None

    def send(self, signum: int) -> None:
        self.signals.append(signum)
        if self.role == "plant" and signum == START_SIGNAL:
            self.returncode = 0  # the run, over at once

    def request_stop(self) -> None:
        if self.returncode is None:
            self.returncode = 0

    def wait_stopped(self) -> int:
        return 0

    def tail(self) -> list[str]:
        return []


class FakeMonitor:
    """The runner's GraphMonitor, without ROS: the recorder hears the planner and the controller;
    the plant is heard (by the recorder, and on the inputs of planner and controller) only once
    ``hears_plant`` is set."""

    sim_time = 0.0
    finished_wall = None
    hears_plant = False

    def __init__(self, domain_id: int):
        self.domain_id = domain_id

    def status(self, name: str) -> tuple[float, int, str, dict[str, str]] | None:
        values: dict[str, str] = {}
        if name == NODE_NAMES["recorder"]:
            heard = [*PUBLISHES["planner"], *PUBLISHES["controller"]]
            heard += list(PUBLISHES["plant"]) if self.hears_plant else []
            for topic in heard:
                values[f"matched {_absolute(topic)}"] = "1"
                values[f"received {_absolute(topic)}"] = "1"
        elif name == NODE_NAMES["controller"]:
            values[diag.COMMAND_READERS] = "1"
        if name == NODE_NAMES["plant"] and self.hears_plant:
            values[diag.THRUSTER_READERS] = "1"
        if name in (NODE_NAMES["planner"], NODE_NAMES["controller"]) and self.hears_plant:
            values[diag.INPUT_PUBLISHERS] = "1"
        return (0.0, 0, "", values)

    recorder_reports = runner.GraphMonitor.recorder_reports
    recorder_lacks = runner.GraphMonitor.recorder_lacks
    reports_at_least = runner.GraphMonitor.reports_at_least

    def read_parameters(self, node_name: str) -> FakeRead:
        return FakeRead()

    def close(self) -> None:
        pass

    def real_time_factor(self) -> float | None:
        return None


@pytest.fixture
def started(monkeypatch: pytest.MonkeyPatch) -> dict[str, FakeProcess]:
    """No ROS, no node process: the stand-ins, by role, as the runner starts them."""
    processes: dict[str, FakeProcess] = {}

    def start(run: Any, role: str) -> FakeProcess:
        process = processes[role] = run.processes[role] = FakeProcess(role)
        return process

    monkeypatch.setattr(runner, "GraphMonitor", FakeMonitor)
    monkeypatch.setattr(runner._Run, "start", start)
    monkeypatch.setattr(runner, "STARTUP_TIMEOUT_S", 1.0)
    return processes


@pytest.fixture
def spec(tmp_path: Path) -> RunSpec:
    path = Path(scenario_path("paper_arc")).resolve()
    return RunSpec(path, "paper_arc", 30.0, CASE, tmp_path / "out", mode="realtime")


def test_a_recorder_that_never_hears_the_plant_fails_the_run_in_one_line_its_clock_held(
    started: dict[str, FakeProcess], spec: RunSpec
) -> None:
    outcome = run_one(spec)

    assert outcome.error is not None and "\n" not in outcome.error, outcome.error
    step_0 = "/clock, /odometry, /joint_states, /plant/ee_pose, /plant/disturbance"
    assert outcome.error.endswith(
        "waiting until the recorder, planner and controller hear the plant (its clock held at "
        f"0): not matched {step_0}, /plant/thrusters; nothing received on {step_0}; the plant "
        "reports no reader of plant/thrusters; the planner and the controller report an input "
        "without a publisher"
    )
    assert START_SIGNAL not in started["plant"].signals  # never released: nothing ran


def test_the_plants_clock_is_released_once_the_recorder_hears_the_plant(
    started: dict[str, FakeProcess], spec: RunSpec, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(FakeMonitor, "hears_plant", True)

    outcome = run_one(spec)

    assert started["plant"].signals == [START_SIGNAL]
    assert runner.node_overrides(spec)["plant"]["start_on_signal"] is True
    assert outcome.error == f"{CASE}: the recorder left no bag in {spec.run_dir / 'bag'}"
