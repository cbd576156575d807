"""A lighter step (`uvms run --ground-truth-every N --internals-every N`) records the same run.

Three 1.9 s lockstep runs of proposed_c1 at the same time on their own domains: every step (the
article's runs), the optional topics (msg_defs.topics.OPTIONAL) never (processes), and every 4
steps (composed; 190 steps, so their last message is at step 188 and the runner must not wait for
one at 190). The control loop's messages are byte for byte the same in the three bags, the
decimated bag holds the optional topics at steps 0, 4, ..., 188 as the full one does, and the
metrics are the full run's (the EE pose of the other steps from the recorded state: paper_arc
has no sensor noise).
"""

from __future__ import annotations

import json
from collections import defaultdict

import pytest

from msg_defs.topics import OPTIONAL

pytestmark = [pytest.mark.graph, pytest.mark.slow]

CASE = "proposed_c1"
STEPS = 190
DT_NS = 10_000_000
WALL_CLOCK = ("real_time_factor", "wall_time_s", "domain_id", "git_revision")
EE_SOURCE = "ee_pose_source"


def test_a_lighter_step_records_the_same_control_loop_and_metrics(tmp_path, graph_tools):
    scenario = graph_tools.short_scenario(tmp_path / "scenarios", duration_s=STEPS / 100)
    options = {
        "full": (),
        "none": ("--ground-truth-every", "0", "--internals-every", "0"),
        "every4": ("--ground-truth-every", "4", "--internals-every", "4", "--composed"),
    }
    runs = {
        name: graph_tools.start_run(
            "--scenario", str(scenario), "--case", CASE, "--out", str(tmp_path / name), *extra
        )
        for name, extra in options.items()
    }
    for stderr in graph_tools.finish_runs(runs).values():
        assert "warning" not in stderr, stderr

    bags = {}
    for name in runs:
        by_topic = defaultdict(dict)
        for topic, stamp, raw in graph_tools.topic_bytes(
            tmp_path / name / CASE / "bag", exclude=("/diagnostics",)
        ):
            by_topic[topic.lstrip("/") if topic != "/clock" else topic].setdefault(stamp, raw)
        bags[name] = by_topic
    full = bags["full"]
    assert OPTIONAL <= set(full) and len(full["plant/ee_pose"]) == STEPS + 1
    loop = set(full) - OPTIONAL
    for name in ("none", "every4"):
        assert {t: bags[name][t] for t in loop} == {t: full[t] for t in loop}, name
    assert not OPTIONAL & set(bags["none"])
    for topic in OPTIONAL:
        kept = {s: raw for s, raw in full[topic].items() if s % (4 * DT_NS) == 0}
        assert bags["every4"][topic] == kept, topic
        assert max(kept) == 188 * DT_NS

    metrics = {
        name: json.loads((tmp_path / name / CASE / "metrics.json").read_text()) for name in runs
    }
    for values in metrics.values():
        for key in WALL_CLOCK:
            values.pop(key, None)
    assert metrics["full"][EE_SOURCE] == "plant/ee_pose"
    assert metrics["none"][EE_SOURCE] == "kinematics"
    assert (
        metrics["every4"][EE_SOURCE] == f"plant/ee_pose, kinematics for 143 of {STEPS + 1} steps"
    )
    for name in ("none", "every4"):
        assert set(metrics[name]) == set(metrics["full"])
        for key, expected in metrics["full"].items():
            if key == EE_SOURCE:
                continue
            if isinstance(expected, float):  # the EE pose by two computations: rounding
                expected = pytest.approx(expected, rel=1e-9, abs=1e-12)
            assert metrics[name][key] == expected, (name, key)
