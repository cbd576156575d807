"""The article's four cases in closed loop (uvms_bringup/closed_loop.py, MATH.md 8).

One run of each case of config/scenarios/paper_arc.yaml (30 s, 10 % model error, 0.2 m/s current,
a 1 kg payload the controller does not know about), two at a time, shared by the tests below; then
the straight line and the arc with twice the current with the same gains.
"""

from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pytest

from uvms_bringup.closed_loop import CASES, run_case
from uvms_model.scenario import load_scenario, scenario_path

pytestmark = pytest.mark.slow

RUNS = [("paper_arc", case) for case in CASES] + [
    ("straight_line", "proposed_c1"),
    ("paper_arc_double_current", "proposed_c1"),
]


def _run(job):
    scenario, case = job
    result = run_case(load_scenario(scenario_path(scenario)), case)
    e_z = result.series["p_d"][:, 2] - result.series["p_ee"][:, 2]
    return job, result.metrics, float(np.sqrt(np.mean(e_z**2)))


@pytest.fixture(scope="module")
def runs():
    with ProcessPoolExecutor(max_workers=2) as pool:
        return {job: (metrics, ez) for job, metrics, ez in pool.map(_run, RUNS)}


def _m(runs, case, scenario="paper_arc"):
    return runs[(scenario, case)][0]


def test_proposed_c1_tracks_the_arc_within_a_centimetre_with_a_level_vehicle(runs):
    m = _m(runs, "proposed_c1")
    assert m["ee_position_error_rms_m"] < 0.01
    assert m["ee_position_error_final_m"] < 0.01
    assert m["vehicle_pitch_max_abs_deg"] < 10.0
    assert m["joint_limit_violation_s"] == 0.0
    assert m["joint_limit_margin_min_rad"] > 0.0


def test_pseudoinverse_baselines_reach_the_end_but_pitch_more_and_wpse_less_than_pse(runs):
    proposed, pse, wpse = (_m(runs, c) for c in ("proposed_c1", "pse_c1", "wpse_c1"))
    for m in (pse, wpse):
        assert m["ee_position_error_final_m"] < 0.01
        assert m["vehicle_pitch_max_abs_deg"] > proposed["vehicle_pitch_max_abs_deg"]
        assert abs(m["vehicle_pitch_at_15s_deg"]) > abs(proposed["vehicle_pitch_at_15s_deg"])
    assert wpse["vehicle_pitch_max_abs_deg"] < pse["vehicle_pitch_max_abs_deg"]
    assert abs(wpse["vehicle_pitch_at_15s_deg"]) < abs(pse["vehicle_pitch_at_15s_deg"])


def test_proposed_c2_misses_the_endpoint_with_a_larger_z_error(runs):
    c1, c2 = _m(runs, "proposed_c1"), _m(runs, "proposed_c2")
    assert c2["ee_position_error_final_m"] > 0.1 > c1["ee_position_error_final_m"]
    assert runs[("paper_arc", "proposed_c2")][1] > runs[("paper_arc", "proposed_c1")][1]


@pytest.mark.xfail(
    strict=True,
    reason="the article reports the least energy for proposed_c1; in this model keeping the "
    "vehicle level costs more surge against the current (see the issue note)",
)
def test_proposed_c1_spends_less_energy_than_pse_c1(runs):
    assert _m(runs, "proposed_c1")["energy_J"] < _m(runs, "pse_c1")["energy_J"]


def test_c1_does_not_chatter(runs):
    # Σ|Δτ| over 3000 periods: a chattering sign() law reaches thousands (N, N m).
    for case in ("proposed_c1", "pse_c1", "wpse_c1"):
        assert _m(runs, case)["control_total_variation"] < 500.0


@pytest.mark.parametrize("scenario", ["straight_line", "paper_arc_double_current"])
def test_the_same_gains_track_other_paths_and_a_stronger_current(runs, scenario):
    m = _m(runs, "proposed_c1", scenario)
    assert m["ee_position_error_rms_m"] < 0.02
    assert m["joint_limit_violation_s"] == 0.0
