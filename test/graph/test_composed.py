"""`uvms run --composed` (the four nodes in one process) records what the multi-process run does.

A 2 s lockstep run of each: the same metrics (but the wall-clock ones) and the same messages in
the bag read back (every topic but /diagnostics, whose reports come on a wall-clock timer); the
order of arrival within a step may differ, the set of (topic, stamp, serialized bytes) may not.
The multi-process run is the session's shared short run (test/conftest.py short_run_bag: its
scenario file and case); the composed run twice, at the same time on their own domains: on the
default executor and on rclpy's EventsExecutor (UVMS_EXECUTOR=events, bench/bench_composed.py's
evaluation); beside them the multi-process run on the EventsExecutor (the node processes read
UVMS_EXECUTOR as well).
"""

from __future__ import annotations

import json

import pytest

from uvms_ros.spin import EXECUTOR_VARIABLE

pytestmark = [pytest.mark.graph, pytest.mark.slow]

CASE = "proposed_c1"
WALL_CLOCK = ("real_time_factor", "wall_time_s", "domain_id", "git_revision")


def test_composed_run_records_the_same_bag_and_metrics_as_the_multi_process_run(
    tmp_path, graph_tools, monkeypatch, short_run_bag
):
    assert short_run_bag.parent.name == CASE
    scenario = short_run_bag.parents[2] / "scenarios" / "short_arc.yaml"  # the shared run's
    assert "duration_s: 2.0" in scenario.read_text()
    runs = {}
    for name, extra, executor in (
        ("composed", ("--composed",), "single"),
        ("events", ("--composed",), "events"),
        ("multi_events", (), "events"),
    ):
        monkeypatch.setenv(EXECUTOR_VARIABLE, executor)  # start_run copies the environment
        runs[name] = graph_tools.start_run(
            "--scenario", str(scenario), "--case", CASE, "--out", str(tmp_path / name), *extra
        )
    graph_tools.finish_runs(runs)
    folders = {"multi": short_run_bag.parent, **{name: tmp_path / name / CASE for name in runs}}
    assert (folders["composed"] / "logs" / "composed.log").is_file()
    assert (folders["events"] / "logs" / "composed.log").is_file()
    assert not (folders["composed"] / "logs" / "plant.log").exists()
    assert (folders["multi"] / "logs" / "plant.log").is_file()
    assert (folders["multi_events"] / "logs" / "plant.log").is_file()

    metrics = {
        name: json.loads((folder / "metrics.json").read_text()) for name, folder in folders.items()
    }
    for values in metrics.values():
        for key in WALL_CLOCK:
            values.pop(key, None)
    assert metrics["composed"] == metrics["multi"]
    assert metrics["events"] == metrics["multi"]
    assert metrics["multi_events"] == metrics["multi"]
    assert metrics["multi"]["steps"] == 201

    multi, composed, events, multi_events = (
        sorted(graph_tools.topic_bytes(folders[name] / "bag", exclude=("/diagnostics",)))
        for name in ("multi", "composed", "events", "multi_events")
    )
    assert len(multi) > 13 * 201
    assert composed == multi
    assert events == multi
    assert multi_events == multi
