"""`uvms run` writing its own files on a full disk (uvms_bringup.runner; issue 11).

runner.log, parameters.yaml, metrics.json and comparison.json refused with ENOSPC: the run fails
with one line naming the file and a non-zero exit, what was recorded is kept and said so, no
half-written file is left, and a run that failed before any node started leaves no folder that
blocks its rerun. And the wall time in metrics.json of a run the plant ended early (END_SIGNAL):
that of the steps it ran, not of the duration asked for. Unit level: no node is started; the
runner's ROS monitor is a stand-in, and where a run needs a bag, its "recorder" is a copy of a
reference bag (bags/).
"""

from __future__ import annotations

import errno
import io
import os
import shutil
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

from uvms_bringup import runner
from uvms_bringup.runner import RunSpec, run_cases, run_one
from uvms_model.scenario import scenario_path

REPO = Path(__file__).resolve().parents[2]
CASE = "proposed_c1"
REFERENCE_BAG = REPO / "bags" / CASE
NO_SPACE = os.strerror(errno.ENOSPC)  # "No space left on device"


class FakeMonitor:
    """The runner's GraphMonitor, without ROS."""

    sim_time = 0.0
    finished_wall = None

    def __init__(self, domain_id: int):
        self.domain_id = domain_id

    def close(self) -> None:
        pass

    def real_time_factor(self) -> float | None:
        return None


class FinishedRecorder:
    """A node process that has already stopped (exit 0), as the runner sees it."""

    role, name, escalated = "recorder", "uvms_recorder", None

    def alive(self) -> bool:
        return False

    def request_stop(self) -> None:
        pass

    def wait_stopped(self) -> int:
        return 0


@pytest.fixture(autouse=True)
def no_ros(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(runner, "GraphMonitor", FakeMonitor)


@pytest.fixture
def spec(tmp_path: Path) -> RunSpec:
    path = Path(scenario_path("paper_arc")).resolve()
    return RunSpec(path, "paper_arc", 30.0, CASE, tmp_path / "out")


def full_disk(monkeypatch: pytest.MonkeyPatch, *names: str) -> None:
    """Writes of the files named ``names`` fail as on a full disk: Path.write_text after half of
    the text is written, Path.open for appending at once."""
    write_text, open_path = Path.write_text, Path.open

    def write_half(self: Path, text: str, *args: Any, **kwargs: Any) -> int:
        if self.name not in names:
            return write_text(self, text, *args, **kwargs)
        write_text(self, text[: len(text) // 2])
        raise OSError(errno.ENOSPC, NO_SPACE)

    def open_refusing(self: Path, mode: str = "r", *args: Any, **kwargs: Any) -> Any:
        if self.name in names and "a" in mode:
            raise OSError(errno.ENOSPC, NO_SPACE)
        return open_path(self, mode, *args, **kwargs)

    monkeypatch.setattr(Path, "write_text", write_half)
    monkeypatch.setattr(Path, "open", open_refusing)


def recorded_run(monkeypatch: pytest.MonkeyPatch, then: Callable[[Any], None]) -> None:
    """The graph of a run replaced: a recorder that left a whole bag, then ``then(run)``."""

    def run_graph(run: Any) -> None:
        run.processes["recorder"] = FinishedRecorder()
        shutil.copytree(REFERENCE_BAG, run.spec.run_dir / "bag")
        then(run)

    monkeypatch.setattr(runner._Run, "_run_graph", run_graph)


def test_parameters_yaml_on_a_full_disk_fails_in_one_line_and_leaves_no_run_folder(
    monkeypatch: pytest.MonkeyPatch, spec: RunSpec
) -> None:
    """parameters.yaml is written before any node starts: nothing to keep, nothing left."""
    full_disk(monkeypatch, "parameters.yaml")
    outcome = run_one(spec)
    assert outcome.error is not None and "\n" not in outcome.error
    assert f"cannot write {spec.run_dir / 'parameters.yaml'}: {NO_SPACE}" in outcome.error
    assert "nothing kept" in outcome.error
    assert not spec.run_dir.exists()  # the rerun is not refused as "not empty"


def test_runner_log_on_a_full_disk_fails_the_run_and_keeps_the_bag(
    monkeypatch: pytest.MonkeyPatch, spec: RunSpec
) -> None:
    """A failed runner.log line mid-run fails the run at the next check; the nodes are still
    stopped (their notes fail too, and are not raised), and the bag is kept and named."""
    full_disk(monkeypatch, "runner.log")

    def step(run: Any) -> None:
        run.note("stepping")
        run.wait_until(lambda: False, "stepping", 30.0)

    recorded_run(monkeypatch, step)
    outcome = run_one(spec)
    assert outcome.error is not None
    first, *rest = outcome.error.splitlines()
    assert first == f"{CASE}: cannot write {spec.run_dir / 'logs' / 'runner.log'}: {NO_SPACE}"
    assert rest == [f"  the bag up to that moment: {spec.run_dir / 'bag'}"]
    assert (spec.run_dir / "bag" / "metadata.yaml").is_file()
    assert not (spec.run_dir / "metrics.json").exists()


def test_metrics_json_on_a_full_disk_exits_1_with_one_line_naming_the_whole_bag(
    monkeypatch: pytest.MonkeyPatch, spec: RunSpec
) -> None:
    full_disk(monkeypatch, "metrics.json")
    recorded_run(monkeypatch, lambda run: None)
    stream = io.StringIO()
    code = run_cases(str(spec.scenario_path), [CASE], spec.out, stream=stream)
    assert code == runner.EXIT_FAILED
    (failed,) = [line for line in stream.getvalue().splitlines() if "FAILED" in line]
    bag = spec.run_dir / "bag"
    assert failed == (
        f"uvms run: FAILED {CASE}: cannot write {spec.run_dir / 'metrics.json'}: {NO_SPACE}; "
        f"the run is complete in its bag {bag} (`uvms analyse {bag}` writes the metrics)"
    )
    assert not (spec.run_dir / "metrics.json").exists()  # not the half written
    assert (bag / "metadata.yaml").is_file() and (spec.run_dir / "logs" / "runner.log").is_file()


def test_the_wall_time_of_a_run_ended_early_is_that_of_the_steps_it_ran(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    """60 s asked for, the plant's run 3000 steps of 10 ms (the reference bag's run_steps), at a
    real-time factor of 2: 15 s of wall time, not 30."""
    monkeypatch.setattr(FakeMonitor, "real_time_factor", lambda self: 2.0)
    recorded_run(monkeypatch, lambda run: None)
    path = Path(scenario_path("paper_arc")).resolve()
    outcome = run_one(RunSpec(path, "paper_arc", 60.0, CASE, tmp_path / "out"))
    assert outcome.error is None and outcome.metrics is not None
    assert outcome.metrics["wall_time_s"] == pytest.approx(15.0)


def test_comparison_json_on_a_full_disk_exits_1_with_one_line(
    monkeypatch: pytest.MonkeyPatch, spec: RunSpec
) -> None:
    def finished(case_spec: RunSpec, *args: Any) -> runner.RunOutcome:
        return runner.RunOutcome(case_spec.case, case_spec.run_dir, metrics={"steps": 3001})

    monkeypatch.setattr(runner, "run_one", finished)
    spec.out.mkdir()  # as the runs would have made it
    full_disk(monkeypatch, "comparison.json")
    stream = io.StringIO()
    code = run_cases(str(spec.scenario_path), [CASE, "pse_c1"], spec.out, stream=stream)
    assert code == runner.EXIT_FAILED
    (failed,) = [line for line in stream.getvalue().splitlines() if "FAILED" in line]
    assert failed == f"uvms run: FAILED cannot write {spec.out / 'comparison.json'}: {NO_SPACE}"
    assert not (spec.out / "comparison.json").exists()


@pytest.mark.parametrize("name", ["summary.json", "summary.md"])
def test_a_monte_carlo_summary_on_a_full_disk_exits_1_with_one_line(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path, name: str
) -> None:
    """`uvms run --seeds`: the seeds ran (their folders are kept and named), the summary cannot
    be written: one line naming the file, exit 1, no half-written file."""
    from uvms_bringup import monte_carlo

    def finished(seed_spec: RunSpec, *args: Any) -> runner.RunOutcome:
        metrics = {"steps": 201, "ee_position_error_rms_m": 0.01}
        return runner.RunOutcome(seed_spec.case, seed_spec.run_dir, metrics=metrics)

    monkeypatch.setattr(monte_carlo, "run_one", finished)
    monkeypatch.setattr("uvms_analysis.summary.plot_histograms", lambda *args: None)
    full_disk(monkeypatch, name)
    out, stream = tmp_path / "mc", io.StringIO()
    code = monte_carlo.run_monte_carlo("paper_arc", CASE, 2, out, stream=stream)
    assert code == runner.EXIT_FAILED
    lines = stream.getvalue().splitlines()
    (failed,) = [line for line in lines if "FAILED" in line]
    assert failed == (
        f"uvms run: FAILED cannot write {out / name}: {NO_SPACE}; "
        f"each seed's results are kept in {out / 'seed_*'}"
    )
    assert not (out / name).exists()  # not the half written
    assert not any(line.startswith("monte carlo: 2 of 2") for line in lines)
