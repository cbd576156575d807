"""Two lockstep runs of one scenario give the same bag contents (ARCHITECTURE.md 4).

Compared: the sequence of (topic, stamp, serialized bytes) of every topic but /diagnostics, whose
reports come on a wall-clock timer (their number and their wall-time values differ between runs
by design). The first run is the session's shared short run (test/conftest.py short_run_bag), the
second one of the same scenario file and case, made here, later. (That runs at the same time on
their own domains do not hear each other shows in test_composed.py: its two composed runs, made
together, record the same messages.)
"""

from __future__ import annotations

from collections import Counter

import pytest

pytestmark = [pytest.mark.graph, pytest.mark.slow]

CASE = "proposed_c1"


def test_two_lockstep_runs_record_identical_messages(tmp_path, graph_tools, short_run_bag):
    assert short_run_bag.parent.name == CASE
    scenario = short_run_bag.parents[2] / "scenarios" / "short_arc.yaml"  # the shared run's
    assert "duration_s: 2.0" in scenario.read_text()
    result = graph_tools.uvms_run(
        "--scenario", str(scenario), "--case", CASE, "--out", str(tmp_path / "second")
    )
    assert result.returncode == 0, result.stderr

    first, second = (
        graph_tools.topic_bytes(bag, exclude=("/diagnostics",))
        for bag in (short_run_bag, tmp_path / "second" / CASE / "bag")
    )
    per_topic = Counter(topic for topic, _, _ in first)
    assert per_topic.pop("/tf") == 2.0 / 0.05 + 1  # the recorder's link transforms at 20 Hz
    assert per_topic.pop("/robot_description") == per_topic.pop("/tf_static") == 1
    assert sum(per_topic.values()) == 13 * 201  # 13 per-step topics, t_0 .. t_200
    assert [(topic, stamp) for topic, stamp, _ in first] == [
        (topic, stamp) for topic, stamp, _ in second
    ]
    differing = [item[:2] for item, other in zip(first, second, strict=True) if item != other]
    assert not differing, f"{len(differing)} messages differ, the first at {differing[0]}"
