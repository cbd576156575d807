"""A real-time `uvms run` is controlled from its first control periods (issue 9).

The plant holds its clock at 0 until the graph hears it (uvms_plant.node, ``start_when_heard``),
so the controller's first answer comes within a few control periods of the clock's start, read
two ways: metrics.json's ``realtime.first_answer_s`` (from the controller's /diagnostics) and the
bag's first ``plant/thrusters`` with a force that is not the failsafe's zero. Before, the clock
ran from the plant's start and, at a load of 6 on 2 cores, the first answer came at t = 2.6 s
(the planner's references meanwhile refused as "ahead" of the controller's unstarted clock);
composed, with the controller held out of the executor until the recorder heard the planner,
at 2.8 s. And the bag has the clock's start: in a graph of processes the runner releases the
plant's clock (START_SIGNAL) only once the recorder reports it heard the plant; before, the
plant's own check saw its writers matched, not the recorder's readers, and once in four full
runs the bag held the plant's topics only from t = 2.88 s.
"""

from __future__ import annotations

import json
import os
import signal

import numpy as np
import pytest

from uvms_analysis.bag import read_messages

pytestmark = [pytest.mark.graph, pytest.mark.slow]

FIRST_ANSWER_S = 0.5  # 50 control periods: load alone stays well inside, 2.6 s did not
HEARD_HELD = "the graph hears the plant"  # the plant's log while the runner holds its clock


@pytest.mark.parametrize("composed", [(), ("--composed",)], ids=["processes", "composed"])
def test_a_realtime_run_is_controlled_from_the_start_of_the_plants_clock(
    tmp_path, graph_tools, composed
):
    scenario = graph_tools.short_scenario(tmp_path / "scenarios", duration_s=4.0)
    out = tmp_path / "out"
    run = graph_tools.uvms_run(
        "--scenario", str(scenario), "--case", "proposed_c1", "--out", str(out),
        "--mode", "realtime", *composed,
    )  # fmt: skip
    run_dir = out / "proposed_c1"
    metrics_file = run_dir / "metrics.json"
    assert metrics_file.is_file(), f"exit {run.returncode}: {run.stderr}"
    realtime = json.loads(metrics_file.read_text())["realtime"]
    assert realtime["first_answer_s"] is not None, run.stderr
    assert realtime["first_answer_s"] < FIRST_ANSWER_S, run.stderr

    thrusters = read_messages(run_dir / "bag", ["plant/thrusters"]).by_topic["plant/thrusters"]
    acting = [stamp for stamp, msg in thrusters if np.any(np.asarray(msg.effort) != 0.0)]
    assert acting and min(acting) / 1e9 < FIRST_ANSWER_S, run.stderr
    assert min(stamp for stamp, _ in thrusters) == 0  # the bag has the clock's start
    assert "ahead of the clock" not in run.stderr  # no start-up refusals (the contract warning)


def test_a_realtime_clock_starts_only_once_the_recorder_hears_the_plant(tmp_path, graph_tools):
    """A recorder that matches the plant late (stopped, SIGSTOP, from the plant's start until
    the plant has heard the rest of the graph): the clock stays at 0 until the recorder hears
    the plant, and the bag holds every plant topic from the clock's start."""
    scenario = graph_tools.short_scenario(tmp_path / "scenarios", duration_s=2.0)
    out = tmp_path / "out"
    run_dir = out / "proposed_c1"
    plant_log = run_dir / "logs" / "plant.log"
    run = graph_tools.start_run(
        "--scenario", str(scenario), "--case", "proposed_c1", "--out", str(out),
        "--mode", "realtime", "--min-answered", "0", "--max-failsafe", "10",  # not the control
    )  # fmt: skip
    recorder = None
    try:
        graph_tools.wait_for(lambda: graph_tools.node_pid(run_dir, "plant"), 120, "the plant")
        recorder = graph_tools.node_pid(run_dir, "recorder")
        os.kill(recorder, signal.SIGSTOP)  # before the plant's participant exists

        def plant_says(*texts: str) -> bool:
            log = plant_log.read_text() if plant_log.is_file() else ""
            return any(text in log for text in texts)

        graph_tools.wait_for(
            lambda: plant_says(HEARD_HELD, "clock started"), 60, "the plant to hear the graph"
        )
        started_early = plant_says("clock started")
        os.kill(recorder, signal.SIGCONT)
        recorder = None
        _, stderr = run.communicate(timeout=180)
    finally:
        if recorder is not None:
            os.kill(recorder, signal.SIGCONT)
        graph_tools.stop_process(run)
    assert not started_early, plant_log.read_text()  # held while the recorder did not hear it
    assert run.returncode == 0, stderr
    plant_topics = ["/clock", "odometry", "joint_states", "plant/ee_pose", "plant/disturbance"]
    plant_topics += ["plant/thrusters"]
    recorded = read_messages(run_dir / "bag", plant_topics).by_topic
    for topic in plant_topics:
        assert recorded[topic] and min(s for s, _ in recorded[topic]) == 0, topic
