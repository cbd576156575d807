"""The robustness envelope (config/scenarios/envelope/, bench/bench_envelope.py, issue 12): every
member loads; one short member runs in the library loop with the gains of paper_arc. The whole
envelope is a benchmark (`make envelope`), not a test."""

import dataclasses

import numpy as np
import pytest

from uvms_bringup.closed_loop import run_case
from uvms_model.paths import config_dir, ros_parameters
from uvms_model.scenario import load_scenario

ENVELOPE = sorted((config_dir() / "scenarios" / "envelope").glob("*.yaml"))


def test_the_envelope_has_its_members():
    stems = {p.stem for p in ENVELOPE}
    for member in ("helix", "line_turning", "current_0p5_gusts", "payload_3kg_midrun"):
        assert member in stems
    assert "no_roll_authority" in stems and "joints_near_limits" in stems


@pytest.mark.parametrize("path", ENVELOPE, ids=lambda p: p.stem)
def test_every_envelope_member_loads_and_names_itself_after_its_file(path):
    scenario = load_scenario(path)
    assert scenario.name == f"envelope_{path.stem}"


def test_the_first_seconds_of_the_helix_member_track_within_two_centimetres():
    scenario = load_scenario(config_dir() / "scenarios" / "envelope" / "helix.yaml")
    short = dataclasses.replace(scenario, duration_s=8.0)
    result = run_case(short, "proposed_c1")
    assert result.metrics["failsafe_steps"] == 0
    assert np.all(np.isfinite(result.series["p_ee"]))
    travelled = np.linalg.norm(result.series["p_d"][-1] - result.series["p_d"][0])
    assert travelled > 0.05  # the helix moved the reference: not a run at rest
    assert result.metrics["ee_position_error_rms_m"] < 0.02
    assert result.metrics["joint_limit_violation_s"] == 0.0


def test_the_pitch_guard_keeps_the_pitch_under_15_degrees_through_the_3kg_grab():
    """Our extension (docs/math.md): after the grab at 10 s q2 comes within 8 deg of its limit,
    the network keeps α_VA near 0 (JL close) and the vehicle pitches past 15 deg without the
    guard (18.6 deg at 12 s); with the guard it stays under 15 deg and the EE still tracks."""
    scenario = load_scenario(config_dir() / "scenarios" / "envelope" / "payload_3kg_midrun.yaml")
    short = dataclasses.replace(scenario, duration_s=14.0)
    params = ros_parameters("uvms_planner")
    pitch = {}
    for guard in (False, True):
        result = run_case(short, "proposed_c1", planner_params={**params, "pitch_guard": guard})
        pitch[guard] = result.metrics["vehicle_pitch_max_abs_deg"]
        assert result.metrics["ee_position_error_final_m"] < 0.02
    assert pitch[False] > 15.0 > pitch[True]


def test_the_manipulability_task_keeps_the_vehicle_without_roll_authority_on_its_path():
    """Our extension (docs/math.md): on the rank-5 vehicle the run starts where J S has rank 5
    (q1 = 0); without the manipulability task vehicle and arm diverge within 6 s (pitch past
    60 deg, q2 on its limit), with it the EE tracks and the pitch stays under 15 deg."""
    scenario = load_scenario(config_dir() / "scenarios" / "envelope" / "no_roll_authority.yaml")
    short = dataclasses.replace(scenario, duration_s=6.0)
    params = ros_parameters("uvms_planner")
    off = run_case(short, "proposed_c1", planner_params={**params, "manipulability_gain": 0.0})
    on = run_case(short, "proposed_c1")
    assert off.metrics["vehicle_pitch_max_abs_deg"] > 30.0
    assert on.metrics["vehicle_pitch_max_abs_deg"] < 15.0
    assert on.metrics["ee_position_error_rms_m"] < 0.02
    assert on.metrics["joint_limit_violation_s"] == 0.0
    assert np.max(np.abs(on.series["zeta_r"][:, 3])) == 0.0  # no roll asked for
