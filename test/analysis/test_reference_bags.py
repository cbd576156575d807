"""The reference bags of bags/ (scripts/record_reference_bags.py): what they hold, what it means.

Three checks, each catching something the others cannot:

* each bag's metrics (uvms_analysis.run_record.metrics_from_bag) equal bags/expected_metrics.json:
  a change of the analysis (reading, conversion, metrics) that moves a number;
* the article's facts hold on the bags, whatever the expected file says (it is written by the
  same code, so it cannot vouch for itself): the proposed planner pitches the vehicle least, the
  pseudoinverse most; proposed_c1 tracks the EE within millimetres; proposed_c2 misses the end;
* the in-process closed loop (uvms_bringup/closed_loop.py, the same planner, controller and plant
  cores as the graph) re-runs proposed_c1 and gives the bag's metrics: a change of the cores that
  moves the results. Lockstep bags give the same metrics from run to run; the closed loop agrees
  with the graph to about 1e-12 (another summation order), and a plant step of 10 ms instead of
  5 ms moved the metrics by 1e-9 (relative): the tolerance, 1e-6, lets numerical refinements
  through and stops any change of a model, a gain or an algorithm.

When a change is meant to move the results: ``make reference-bags`` and commit bags/.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest
from mcap.reader import make_reader
from rosbags.rosbag2 import Reader

from uvms_analysis.run_record import metrics_from_bag

BAGS = Path(__file__).resolve().parents[2] / "bags"
CASES = ("pse_c1", "wpse_c1", "proposed_c1", "proposed_c2")
STEPS = 3001  # paper_arc: 30 s at 100 Hz, t_0 .. t_3000
BUDGET_MIB = 8.0
# The bags are fixed bytes: only the platform's floating point may move an analysed number.
ANALYSIS_RTOL = 1e-9
ANALYSIS_ATOL = 1e-12
# The closed loop of today against the recorded graph (see the module docstring).
CLOSED_LOOP_RTOL = 1e-6
CLOSED_LOOP_ATOL = 1e-9
NOT_COMPARED = {"git_revision"}  # a property of the recording, not of the run
# Keys the closed loop has no counterpart for (they describe the bag).
BAG_ONLY = {"git_revision", "incomplete_steps", "ee_pose_source"}


@pytest.fixture(scope="module")
def expected() -> dict:
    return json.loads((BAGS / "expected_metrics.json").read_text())


@pytest.fixture(scope="module")
def metrics() -> dict[str, dict]:
    return {case: metrics_from_bag(BAGS / case) for case in CASES}


def _assert_same(found: dict, wanted: dict, tolerance: tuple[float, float], keys, what: str):
    rtol, atol = tolerance
    for key in keys:
        a, b = found.get(key), wanted.get(key)
        if isinstance(b, float) and isinstance(a, int | float):
            assert math.isclose(a, b, rel_tol=rtol, abs_tol=atol), f"{what}: {key} {a} != {b}"
        else:
            assert a == b, f"{what}: {key} {a!r} != {b!r}"


def test_the_four_bags_are_whole_rosbag2_folders_within_the_size_budget(expected):
    """Readable by rosbags and by the mcap package (its summary agrees), a few MiB in all."""
    total = 0
    for case in CASES:
        folder = BAGS / case
        (file,) = folder.glob("*.mcap")
        with Reader(folder) as reader:
            count = reader.message_count
        with file.open("rb") as stream:
            summary = make_reader(stream).get_summary()
        assert summary is not None and summary.statistics.message_count == count > 0
        total += sum(f.stat().st_size for f in folder.iterdir())
    assert total / 2**20 < BUDGET_MIB
    assert set(expected["metrics"]) == set(CASES)
    assert "make reference-bags" in (BAGS / "README.md").read_text()


@pytest.mark.parametrize("case", CASES)
def test_bag_metrics_equal_the_expected_values(case, expected, metrics):
    wanted = expected["metrics"][case]
    found = metrics[case]
    assert set(found) == set(wanted)
    _assert_same(found, wanted, (ANALYSIS_RTOL, ANALYSIS_ATOL), set(wanted) - NOT_COMPARED, case)


def test_each_bag_holds_the_whole_run_of_its_case(metrics):
    for case, m in metrics.items():
        assert m["case"] == case
        assert m["scenario"] == "paper_arc"
        assert (m["steps"], m["missed_steps"], m["incomplete_steps"]) == (STEPS, 0, 0)
        assert m["ee_pose_source"] == "plant/ee_pose"
        assert m["duration_s"] == pytest.approx(30.0)


def test_the_article_facts_hold_on_the_reference_bags(metrics):
    pitch = {case: m["vehicle_pitch_max_abs_deg"] for case, m in metrics.items()}
    assert pitch["proposed_c1"] < pitch["wpse_c1"] < pitch["pse_c1"], pitch
    assert metrics["proposed_c1"]["ee_position_error_rms_m"] < 5e-3
    assert metrics["proposed_c2"]["ee_position_error_final_m"] > 0.1
    assert pitch["proposed_c1"] <= 30.0  # the article's bound on the proposed planner


@pytest.mark.slow
def test_the_closed_loop_of_today_reproduces_the_proposed_c1_bag(metrics, paper_arc_loop):
    result = paper_arc_loop
    bag = metrics["proposed_c1"]
    keys = [key for key in bag if key not in BAG_ONLY]
    tolerance = (CLOSED_LOOP_RTOL, CLOSED_LOOP_ATOL)
    _assert_same(result.metrics, bag, tolerance, keys, "closed loop vs bag")
