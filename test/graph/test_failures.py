"""What the graph does when something goes wrong: a stalled controller, a dead node, bad input.

* real time, controller paused (SIGSTOP) mid-run: the plant reports STALE on /diagnostics and
  applies the failsafe (every thruster force zero) until commands come again; the run, ended
  there by END_SIGNAL to the plant (a shorter run, judged on what ran), still finishes and its
  bag reads back, and `uvms run` exits 1 with a one-line reason (the time on the failsafe beyond
  --max-failsafe, uvms_bringup.realtime_limits);
* lockstep, recorder paused (SIGSTOP) mid-run, or from before the last step until after it: the
  bag still holds every step of every topic;
* lockstep, planner or recorder killed mid-run: `uvms run` exits non-zero naming the node with
  its last log lines, and the bag up to that moment reads back (a killed recorder's bag rebuilt
  from its complete chunks, with the run's metadata);
* a scenario that does not exist: a one-line error, no traceback, no node started;
* a diverging scenario (a 100 m/s current): the plant stops the run before the runaway state is
  published, ERROR "aborted: diverged: ..." on /diagnostics, `uvms run` exits 1 with the reason on
  its one FAILED line, and the bag (closed, with its metadata) reads back;
* the runner killed (SIGKILL) mid-run: no node outlives it, and its domain stays leased until the
  last node is gone; the runner hung up (SIGHUP, a closed terminal), terminated (SIGTERM, what a
  CI `timeout` sends) or interrupted (SIGINT): the run stops in order, the bag closed, exit 130,
  and the domain stays leased until every node is gone; the plant ends the run at its step
  first, so the bag holds every step to its last (also with the recorder paused at the stop,
  and composed; in real time at the plant's next control instant, its topics complete to it);
  a second SIGTERM, or a plant that cannot end (its recorder paused for good), stops everything
  at once.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import signal
import time
import warnings
from pathlib import Path

import numpy as np
import pytest
from rosbags.rosbag2 import Reader

from uvms_analysis.bag import read_messages
from uvms_analysis.run_record import read_run
from uvms_analysis.salvage import readable_bag
from uvms_bringup.domains import lock_folder
from uvms_bringup.processes import NODES
from uvms_ros.process import END_SIGNAL

pytestmark = [pytest.mark.graph, pytest.mark.slow]

ERROR = 2
STALE = 3


def _started(graph_tools, out, run):
    """Wait until the runner started every node; (domain id, run folder)."""
    run_dir = out / "proposed_c1"

    def ready():
        if run.poll() is not None:
            pytest.fail(f"`uvms run` ended early: {run.stderr.read() if run.stderr else ''}")
        return graph_tools.runner_log_value(run_dir, r"(parameters of the plant read)")

    graph_tools.wait_for(ready, 120, "the runner to start the graph")
    return graph_tools.domain_of(run_dir), run_dir


@contextlib.contextmanager
def _graph_run(graph_tools, tmp_path, duration_s, *options):
    """`uvms run` of proposed_c1 on a short arc, started and probed: yields (run, run folder,
    probe); stops the probe and the run on the way out."""
    scenario = graph_tools.short_scenario(tmp_path / "scenarios", duration_s=duration_s)
    out = tmp_path / "out"
    run = graph_tools.start_run(
        "--scenario", str(scenario), "--case", "proposed_c1", "--out", str(out), *options
    )
    probe = None
    try:
        domain, run_dir = _started(graph_tools, out, run)
        probe = graph_tools.Probe(domain)
        yield run, run_dir, probe
    finally:
        if probe is not None:
            probe.close()
        graph_tools.stop_process(run)


def test_a_stalled_controller_makes_the_plant_apply_the_failsafe_and_report_stale(
    tmp_path, graph_tools
):
    # Longer than the waits below may take under load (a 12 s run was over before they were):
    # the run is ended by END_SIGNAL to the plant once the stall was seen.
    with _graph_run(graph_tools, tmp_path, 120.0, "--mode", "realtime") as (run, run_dir, probe):
        # Wait until the controller is in charge (the plant reports "running"), then 1 s more.
        running_at = graph_tools.wait_for(
            lambda: next(
                (t for t, name, level, message in probe.statuses
                 if name == "uvms_plant" and level == 0 and message == "running"),
                None,
            ),
            60,
            "the plant to report running",
        )  # fmt: skip
        graph_tools.wait_for(lambda: probe.sim_time >= running_at + 1.0, 30, "1 s running")
        controller = graph_tools.node_pid(run_dir, "controller")
        os.kill(controller, signal.SIGSTOP)
        paused_at = probe.sim_time
        try:
            graph_tools.wait_for(
                lambda: any(
                    name == "uvms_plant" and level == STALE and t >= paused_at
                    for t, name, level, _ in probe.statuses
                ),
                30,
                "the plant to report STALE",
            )
            graph_tools.wait_for(lambda: probe.sim_time >= paused_at + 1.5, 30, "1.5 s stalled")
        finally:
            os.kill(controller, signal.SIGCONT)
        resumed_at = probe.sim_time
        os.kill(graph_tools.node_pid(run_dir, "plant"), END_SIGNAL)  # seen: the run ends here
        _, stderr = run.communicate(timeout=120)
    assert run.returncode == 1, stderr
    failed = [line for line in stderr.splitlines() if "FAILED" in line]
    assert len(failed) == 1 and "real time: " in failed[0], stderr
    assert "s on the failsafe (plant " in failed[0], failed[0]
    assert (run_dir / "metrics.json").is_file()
    assert "end requested (SIGUSR2)" in (run_dir / "logs" / "plant.log").read_text()

    bag = run_dir / "bag"
    messages = read_messages(bag, ["plant/thrusters", "/diagnostics"])
    forces = {stamp: np.asarray(msg.effort) for stamp, msg in messages.by_topic["plant/thrusters"]}
    # well inside the pause: past the command timeout (0.25 s) and before SIGCONT
    stalled = [u for s, u in forces.items() if paused_at + 0.5 <= s / 1e9 <= resumed_at - 0.1]
    assert len(stalled) >= 80  # 0.9 s at 100 Hz
    assert all(np.all(u == 0.0) for u in stalled)
    running = [u for s, u in forces.items() if running_at + 0.5 <= s / 1e9 <= paused_at - 0.1]
    assert any(np.any(u != 0.0) for u in running)
    stale_reports = [
        status
        for _, array in messages.by_topic["/diagnostics"]
        for status in array.status
        if status.name == "uvms_plant" and int(status.level) == STALE
    ]
    assert stale_reports and "failsafe" in stale_reports[-1].message
    record, _ = read_run(bag)
    assert record.t.size > 100


@pytest.mark.parametrize(
    ("role", "log_line"),
    [("planner", "proposed planner"), ("recorder", "recording 14 topics")],
)
def test_a_node_that_dies_fails_the_run_naming_it_and_the_bag_stays_readable(
    tmp_path, graph_tools, role, log_line
):
    """A killed recorder leaves no summary: the runner rebuilds the bag from its chunks."""
    with _graph_run(graph_tools, tmp_path, 20.0) as (run, run_dir, probe):
        graph_tools.wait_for(lambda: probe.sim_time >= 2.0, 60, "t >= 2 s")
        os.kill(graph_tools.node_pid(run_dir, role), signal.SIGKILL)
        _, stderr = run.communicate(timeout=120)
    assert run.returncode == 1
    assert f"the {role} (uvms_{role}) was killed by SIGKILL" in stderr
    assert "its last log lines" in stderr and log_line in stderr
    assert "Traceback" not in stderr
    bag = run_dir / "bag"
    with Reader(bag) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
    assert 20 <= counts["/odometry"] < 2001
    record, extras = read_run(bag)
    assert record.t.size >= 20
    assert extras["scenario_name"] == "short_arc" and extras["case"] == "proposed_c1"
    assert not (run_dir / "metrics.json").exists()


def test_an_unknown_scenario_is_a_one_line_error(tmp_path, graph_tools):
    result = graph_tools.uvms_run(
        "--scenario", "no_such_scenario", "--case", "pse_c1", "--out", str(tmp_path), timeout=60
    )
    assert result.returncode == 1
    assert "no_such_scenario" in result.stderr and "Traceback" not in result.stderr
    assert not any(tmp_path.iterdir())


def test_a_recorder_paused_mid_run_still_records_every_step(tmp_path, graph_tools):
    """The publishers keep PUBLISHER_DEPTH samples for a reader that has not acknowledged them:
    a recorder starved of CPU (SIGSTOP for 0.4 s, some 60 lockstep steps) catches up, and the
    bag holds every step of every topic."""
    with _graph_run(graph_tools, tmp_path, 5.0) as (run, run_dir, probe):
        graph_tools.wait_for(lambda: probe.sim_time >= 1.0, 60, "t >= 1 s")
        recorder = graph_tools.node_pid(run_dir, "recorder")
        os.kill(recorder, signal.SIGSTOP)
        paused_at = probe.sim_time
        try:
            graph_tools.wait_for(lambda: probe.sim_time >= paused_at + 0.4, 30, "0.4 s paused")
        finally:
            os.kill(recorder, signal.SIGCONT)
        skipped = probe.sim_time - paused_at
        _, stderr = run.communicate(timeout=120)
    assert run.returncode == 0, stderr
    assert skipped >= 0.4 - 1e-9  # the graph went on while the recorder was stopped
    with Reader(run_dir / "bag") as reader:
        stamps = {c.topic: set() for c in reader.connections}
        for connection, timestamp, _ in reader.messages():
            stamps[connection.topic].add(timestamp)
    # t_0 .. t_500, 5 s at 100 Hz: the probe sees t = 1 s and the 0.4 s pause well before the end
    # (the test below sees t = 2 s of a 3 s run)
    every_step = {round(k * 1e7) for k in range(501)}
    for topic in ("/odometry", "/joint_states", "/planner/ee_reference", "/controller/wrench"):
        assert stamps[topic] >= every_step, (topic, sorted(every_step - stamps[topic])[:5])


def test_a_recorder_paused_until_after_the_last_step_still_records_every_step(
    tmp_path, graph_tools
):
    """A recorder starved of CPU at the end of a run (SIGSTOP from t = 2 s of 3 s until 3 s of
    wall time after the plant reported "finished", longer than the plant's old 2 s wait for
    acknowledgements) loses part of the last hundred steps on the way (the shared-memory queue
    overflows) and gets it again only with the writers' next heartbeat: the plant waits for the
    acknowledgements and the runner for the recorder's last step before stopping planner and
    controller, so the bag holds every step of every topic (when they left first, every topic
    lost its steps from about ten after the pause to the end)."""
    with _graph_run(graph_tools, tmp_path, 3.0) as (run, run_dir, probe):
        graph_tools.wait_for(lambda: probe.sim_time >= 2.0, 60, "t >= 2 s")
        recorder = graph_tools.node_pid(run_dir, "recorder")
        os.kill(recorder, signal.SIGSTOP)
        try:
            finished = graph_tools.wait_for(
                lambda: _plant_finished(probe), 60, "the plant to report finished"
            )
            graph_tools.wait_for(
                lambda: time.monotonic() >= finished + 3.0, 10, "3 s after the last step"
            )
        finally:
            os.kill(recorder, signal.SIGCONT)
        _, stderr = run.communicate(timeout=120)
    assert run.returncode == 0, stderr
    with Reader(run_dir / "bag") as reader:
        stamps = {c.topic: set() for c in reader.connections}
        for connection, timestamp, _ in reader.messages():
            stamps[connection.topic].add(timestamp)
    every_step = {round(k * 1e7) for k in range(301)}  # t_0 .. t_300
    for topic in (
        "/odometry",
        "/plant/thrusters",
        "/planner/ee_reference",
        "/controller/wrench",
        "/controller/internals",
    ):
        assert stamps[topic] >= every_step, (topic, sorted(every_step - stamps[topic])[:5])
    assert "warning" not in stderr, stderr


def _plant_finished(probe) -> float | None:
    """The wall time [s, monotonic] once the probe has seen the plant report "finished"."""
    finished = ("uvms_plant", "finished")
    if any((name, message) == finished for _, name, _, message in probe.statuses):
        return time.monotonic()
    return None


def _every_step_recorded(bag: Path) -> dict:
    """read_run's extras of ``bag``, once asserted that it holds every step of every recorded
    topic up to the plant's last (``run_steps``)."""
    _, extras = read_run(bag)
    assert extras["incomplete_steps"] == 0, (extras["run_steps"], extras["missing"])
    return extras


def _alive(pid: int) -> bool:
    """Whether process ``pid`` runs (a zombie has exited: it holds no descriptor any more)."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (OSError, IndexError):
        return False
    return state != "Z"


def _domain_free(domain: int) -> bool:
    """Whether the lock of ``domain`` can be taken now (released at once if it can)."""
    with (lock_folder() / f"{domain}.lock").open("a") as handle:
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            return False
        fcntl.flock(handle, fcntl.LOCK_UN)
        return True


def _wait_ended_and_free(graph_tools, domain: int, pids: dict[str, int]) -> None:
    """Wait until every process of ``pids`` has ended and ``domain`` can be taken; the test fails
    if the domain is free while one of them still runs, or if none ran at the first look (then
    nothing was shown)."""
    held_while_alive = []

    def settled() -> bool:
        alive = [role for role, pid in pids.items() if _alive(pid)]
        free = _domain_free(domain)
        assert not (free and alive), f"domain {domain} free while the {alive} still run"
        held_while_alive.append(bool(alive))
        return not alive and free

    graph_tools.wait_for(settled, 60, "the processes to end and the domain to be free")
    assert held_while_alive[0], "the processes were gone before the first look: nothing was shown"


def test_a_runner_killed_by_sigkill_leaves_no_node_and_its_domain_leased_until_they_are_gone(
    tmp_path, graph_tools
):
    with _graph_run(graph_tools, tmp_path, 30.0) as (run, run_dir, probe):
        graph_tools.wait_for(lambda: probe.sim_time >= 1.0, 60, "t >= 1 s")
        domain = graph_tools.domain_of(run_dir)
        pids = {role: graph_tools.node_pid(run_dir, role) for role in NODES}
        run.kill()
        run.wait()
        _wait_ended_and_free(graph_tools, domain, pids)
    # The recorder gets SIGTERM from its guard (two or three: the parent watch's and the death
    # signal, probably once per dying runner thread that the kernel hands it to) and closes the
    # bag, 0.5 to 0.9 s after the first, in each of 34 runs under load. Seen twice in an earlier
    # session (cause not found): a bag without metadata.yaml. The bag must then still be
    # readable, rebuilt from its complete chunks as a killed recorder's is, and the recorder's
    # log (which now says when the guard ended it, or shows the stacks of a fault) is shown as a
    # warning.
    bag = run_dir / "bag"
    if not (bag / "metadata.yaml").is_file():
        log = (run_dir / "logs" / "recorder.log").read_text(errors="replace")
        warnings.warn(
            f"the recorder left {bag} without metadata.yaml; its log:\n{log}", stacklevel=1
        )
    with readable_bag(bag) as (path, _), Reader(path) as reader:
        assert reader.message_count > 0


@pytest.mark.parametrize(
    "signum", [signal.SIGHUP, signal.SIGTERM, signal.SIGINT], ids=lambda s: signal.Signals(s).name
)
def test_a_runner_stopped_by_a_signal_stops_the_run_in_order_and_closes_the_bag(
    tmp_path, graph_tools, signum
):
    """SIGHUP (a closed terminal), SIGTERM (kill, a CI `timeout`), SIGINT (Ctrl-C to the runner
    alone: the nodes are in sessions of their own): the nodes stopped, the bag closed, exit 130;
    the domain stays leased until every node is gone (the runner lets it go after closing its
    own participant, and then only writes its files)."""
    with _graph_run(graph_tools, tmp_path, 30.0) as (run, run_dir, probe):
        graph_tools.wait_for(lambda: probe.sim_time >= 1.0, 60, "t >= 1 s")
        domain = graph_tools.domain_of(run_dir)
        pids = {role: graph_tools.node_pid(run_dir, role) for role in NODES}
        run.send_signal(signum)
        _wait_ended_and_free(graph_tools, domain, pids)
        _, stderr = run.communicate(timeout=120)
    assert run.returncode == 130, stderr
    assert "interrupted at t =" in stderr and "Traceback" not in stderr
    bag = run_dir / "bag"
    assert (bag / "metadata.yaml").is_file()
    # The plant ended the run at its step (uvms_bringup.runner, End): the bag holds all of it.
    assert _every_step_recorded(bag)["run_steps"] >= 100


def test_a_composed_run_stopped_by_a_signal_records_every_step_to_the_plant_last(
    tmp_path, graph_tools
):
    """--composed (the four nodes in one process): SIGTERM to the runner ends the run at the
    plant's step too (END_SIGNAL to the composed process), exit 130, the bag complete."""
    with _graph_run(graph_tools, tmp_path, 30.0, "--composed") as (run, run_dir, probe):
        graph_tools.wait_for(lambda: probe.sim_time >= 1.0, 60, "t >= 1 s")
        run.send_signal(signal.SIGTERM)
        _, stderr = run.communicate(timeout=120)
    assert run.returncode == 130, stderr
    assert "interrupted at t =" in stderr and "Traceback" not in stderr
    log = (run_dir / "logs" / "runner.log").read_text()
    assert "stop requested: SIGUSR2 to the composed" in log and "did not end" not in log, log
    assert _every_step_recorded(run_dir / "bag")["run_steps"] >= 100


def test_a_runner_stopped_while_its_recorder_is_starved_still_records_every_step(
    tmp_path, graph_tools
):
    """SIGTERM to the runner while the recorder is paused (SIGSTOP, 0.4 s of steps behind: its
    shared-memory queue overflowed), the recorder continued once the plant has ended the run
    (reported "finished") or has gone: the plant waits for the acknowledgements and the runner
    for the recorder's last step, so the bag holds every step to the plant's last (when planner,
    controller and plant were stopped at once, the recorder lost the tail)."""
    with _graph_run(graph_tools, tmp_path, 30.0) as (run, run_dir, probe):
        graph_tools.wait_for(lambda: probe.sim_time >= 1.0, 60, "t >= 1 s")
        recorder = graph_tools.node_pid(run_dir, "recorder")
        plant = graph_tools.node_pid(run_dir, "plant")
        os.kill(recorder, signal.SIGSTOP)
        try:
            paused_at = probe.sim_time
            graph_tools.wait_for(lambda: probe.sim_time >= paused_at + 0.4, 30, "0.4 s paused")
            run.send_signal(signal.SIGTERM)
            graph_tools.wait_for(
                lambda: _plant_finished(probe) or not _alive(plant), 60, "the plant to end"
            )
        finally:
            os.kill(recorder, signal.SIGCONT)
        _, stderr = run.communicate(timeout=120)
    assert run.returncode == 130, stderr
    assert "interrupted at t =" in stderr and "Traceback" not in stderr
    assert _every_step_recorded(run_dir / "bag")["run_steps"] >= 140


PLANT_TOPICS = ["odometry", "joint_states", "plant/thrusters", "plant/ee_pose"]


@pytest.mark.parametrize("last", ["plant", "composed"])
def test_a_realtime_run_stopped_by_a_signal_ends_at_the_plants_next_control_instant(
    tmp_path, graph_tools, last
):
    """--mode realtime: SIGTERM to the runner ends the run at the plant's next control instant
    (END_SIGNAL), as at the end of its duration: "finished" with the steps run, exit 130, no
    real-time limits judged on a stop, and the bag (closed) holds every control step of the
    plant's topics from t_0 to that last one (the plant waited for the acknowledgements). In a
    graph of processes (END_SIGNAL to the plant) and composed (to the one process)."""
    options = ("--mode", "realtime", *(("--composed",) if last == "composed" else ()))
    with _graph_run(graph_tools, tmp_path, 30.0, *options) as (run, run_dir, probe):
        graph_tools.wait_for(lambda: probe.sim_time >= 1.0, 60, "t >= 1 s")
        run.send_signal(signal.SIGTERM)
        _, stderr = run.communicate(timeout=120)
    assert run.returncode == 130, stderr
    assert "interrupted at t =" in stderr and "Traceback" not in stderr
    assert "real time:" not in stderr and not (run_dir / "metrics.json").exists(), stderr
    log = (run_dir / "logs" / "runner.log").read_text()
    assert f"stop requested: SIGUSR2 to the {last}" in log and "did not end" not in log, log
    assert f"the {last} exited with code 0" in log, log
    plant_log = (run_dir / "logs" / f"{last}.log").read_text()
    assert "end requested (SIGUSR2)" in plant_log, plant_log
    bag = run_dir / "bag"
    assert (bag / "metadata.yaml").is_file()
    _, extras = read_run(bag)
    run_steps = extras["run_steps"]
    assert 100 <= run_steps < 3000, run_steps  # ended early, after t = 1 s
    # The record (the steps whose state, reference and commands are all in the bag) reaches the
    # plant's last step: in real time nothing awaits the answers to the final state (they would
    # act on nothing; composed, planner and controller leave the executor with the plant, so
    # they never come), and under load a period goes unanswered here and there.
    last_answered = extras["stamps_ns"][-1]
    assert last_answered >= (run_steps - 10) * 10_000_000, (run_steps, extras["missing"])
    assert f"finished: {run_steps} steps" in plant_log, plant_log
    every_step = {k * 10_000_000 for k in range(run_steps + 1)}  # t_0 .. t_K, dt 10 ms
    recorded = read_messages(bag, PLANT_TOPICS).by_topic
    for topic in PLANT_TOPICS:
        stamps = {m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for _, m in recorded[topic]}
        assert stamps == every_step, (topic, sorted(every_step ^ stamps)[:5])


@pytest.mark.parametrize("second_request", [True, False], ids=["second_request", "plant_stuck"])
def test_a_stop_that_cannot_end_at_the_plant_step_stops_everything_at_once(
    tmp_path, graph_tools, second_request
):
    """The recorder paused for good: the plant, asked to end the run at its step, reports
    "finished" but then waits for the recorder's acknowledgements. A second SIGTERM, or the plant
    not gone within the runner's PLANT_END_TIMEOUT_S, stops planner, controller and plant at once
    (the plant was still running: the runner saw it exit only once, when it stopped it), exit 130
    and the bag closed."""
    with _graph_run(graph_tools, tmp_path, 30.0) as (run, run_dir, probe):
        graph_tools.wait_for(lambda: probe.sim_time >= 1.0, 60, "t >= 1 s")
        os.kill(graph_tools.node_pid(run_dir, "recorder"), signal.SIGSTOP)  # SIGCONT: the runner
        run.send_signal(signal.SIGTERM)
        graph_tools.wait_for(lambda: _plant_finished(probe), 60, "the plant to report finished")
        if second_request:
            run.send_signal(signal.SIGTERM)
        _, stderr = run.communicate(timeout=120)
    assert run.returncode == 130, stderr
    assert "interrupted at t =" in stderr and "Traceback" not in stderr
    log = (run_dir / "logs" / "runner.log").read_text()
    assert "stop requested: SIGUSR2 to the plant" in log
    assert log.count("the plant exited") == 1, log
    assert ("did not end within" in log) is not second_request, log
    assert (run_dir / "bag" / "metadata.yaml").is_file()


HUGE_CURRENT = "disturbances:\n  current:\n    velocity_ned_m_s: [100.0, 0.0, 0.0]\n"


def test_a_diverging_run_fails_in_one_line_with_an_error_on_diagnostics_and_a_readable_bag(
    tmp_path, graph_tools
):
    """Issue 11: a 100 m/s current once ended the plant with a traceback, nothing on
    /diagnostics, and positions of 3e14 m in the bag."""
    scenario = graph_tools.short_scenario(tmp_path / "scenarios", 2.0, extra=HUGE_CURRENT)
    out = tmp_path / "out"
    result = graph_tools.uvms_run(
        "--scenario", str(scenario), "--case", "proposed_c1", "--out", str(out)
    )
    assert result.returncode == 1, result.stderr
    assert "Traceback" not in result.stderr
    failed = [line for line in result.stderr.splitlines() if "FAILED" in line]
    assert len(failed) == 1, result.stderr
    assert "the plant (uvms_plant) exited with code 1" in failed[0], failed[0]
    assert "aborted: diverged: |v| = " in failed[0], failed[0]

    bag = out / "proposed_c1" / "bag"
    assert (bag / "metadata.yaml").is_file()  # closed by the recorder, not rebuilt
    messages = read_messages(bag, ["/diagnostics", "odometry"])
    errors = [
        status.message
        for _, array in messages.by_topic["/diagnostics"]
        for status in array.status
        if status.name == "uvms_plant" and int(status.level) == ERROR
    ]
    assert errors and errors[-1].startswith("aborted: diverged: |v| = "), errors
    speeds = [
        np.linalg.norm([m.twist.twist.linear.x, m.twist.twist.linear.y, m.twist.twist.linear.z])
        for _, m in messages.by_topic["odometry"]
    ]
    assert speeds and max(speeds) <= 20.0  # max_linear_speed_m_s: no runaway state recorded
    record, extras = read_run(bag)
    assert record.t.size >= 1 and extras["scenario_name"] == "short_arc"
    assert not (out / "proposed_c1" / "metrics.json").exists()
