"""uvms_planner/priority.py: strict priority, the secondary tasks, velocity limits, parameters."""

import dataclasses

import numpy as np
import pytest

from uvms_model.paths import config_dir, ros_parameters
from uvms_model.scenario import load_scenario, scenario_path
from uvms_model.state import UvmsState
from uvms_planner.parameters import load_fuzzy_network, planner_from_parameters
from uvms_planner.priority import (
    PlannerConfig,
    PlannerConfigError,
    TaskPriorityPlanner,
    led_pitch,
    pitch_guard,
)
from uvms_planner.trajectory import TrajectorySample, trajectory_from_config


@pytest.fixture(scope="module")
def scenario():
    return load_scenario(scenario_path("paper_arc"))


def _planner(scenario, **overrides):
    params = ros_parameters("uvms_planner")
    params.update(overrides)
    return planner_from_parameters(scenario, params)


def _kinematic_run(planner, state, seconds):
    """Integrate ζ_r exactly (perfect tracking); returns the states at every control period."""
    states = [state]
    for k in range(round(seconds / planner.dt)):
        out = planner.update(k * planner.dt, state)
        r = out.reference
        zeta = r.zeta_r
        state = UvmsState.from_pinocchio(np.concatenate([r.p_r, r.quat_r, r.q_r]), zeta)
        states.append(state)
    return states


@pytest.mark.parametrize("method", ["pse", "wpse", "proposed"])
def test_every_method_tracks_the_ee_path_within_a_millimetre_under_perfect_tracking(
    scenario, method
):
    planner = _planner(scenario, method=method, feedback="integrated")
    states = _kinematic_run(planner, scenario.initial_state, 10.0)
    traj = planner.trajectory
    for k in (0, 500, 1000):
        p_ee, _ = planner.kinematics.ee_pose(states[k].q_pin)
        np.testing.assert_allclose(p_ee, traj.sample(k * planner.dt).p, atol=1e-3)


def test_secondary_gains_leave_the_ee_velocity_unchanged(scenario, random_state):
    """Strict priority: J ζ_r is the same whatever the secondary tasks ask for."""
    rng = np.random.default_rng(4)
    for _ in range(5):
        state = random_state(rng, speed=0.1)
        outputs = []
        for gains in ([0.0, 0.0, 0.3], [1.0, 1.0, 0.3]):
            planner = _planner(
                scenario,
                gain_source="fixed",
                fixed_gains=gains,
                max_joint_rate=10.0,
                max_vehicle_linear=10.0,
                max_vehicle_angular=10.0,
            )
            p_ee, R_ee = planner.kinematics.ee_pose(state.q_pin)
            planner.set_trajectory(_Still(p_ee + 0.01, R_ee))
            planner.reset(state)
            out = planner.update(3.0, state)
            assert out.internals["velocity_scale"] == 1.0
            outputs.append(out.reference.zeta_r)
        J = planner.kinematics.ee_jacobian(state.q_pin)
        assert not np.allclose(outputs[0], outputs[1])  # the null-space motion differs
        np.testing.assert_allclose(J @ outputs[0], J @ outputs[1], atol=1e-8)


def test_pitch_task_alone_drives_the_pitch_to_zero(scenario):
    # EE held still (t > T holds the end of the path), vehicle pitched by 15°, only α_VA on.
    planner = _planner(
        scenario, feedback="integrated", gain_source="fixed", fixed_gains=[0.0, 1.0, 0.2]
    )
    start = scenario.initial_state
    pitched = UvmsState.from_eta(start.eta + np.r_[0, 0, 0, 0, np.radians(15.0), 0], start.q)
    p_ee, R_ee = planner.kinematics.ee_pose(pitched.q_pin)
    planner.set_trajectory(_Still(p_ee, R_ee))
    planner.reset(pitched)
    states = _kinematic_run(planner, pitched, 8.0)
    pitch = np.degrees([s.rpy[1] for s in states])
    assert abs(pitch[-1]) < 0.1
    assert np.all(np.diff(np.abs(pitch)) <= 1e-9)  # monotone
    p_end, _ = planner.kinematics.ee_pose(states[-1].q_pin)
    np.testing.assert_allclose(p_end, p_ee, atol=1e-4)  # while the EE stays put


class _Still:
    """A trajectory holding one EE pose."""

    def __init__(self, p, R):
        zero = np.zeros(3)
        self._sample = TrajectorySample(p, zero, zero, R, zero, zero)

    def sample(self, t):
        return self._sample


def test_velocity_limits_scale_zeta_r_uniformly(scenario):
    planner = _planner(scenario, max_joint_rate=0.01, k_p=[50.0] * 6)
    state = scenario.initial_state
    shifted = UvmsState.from_eta(state.eta + np.r_[0.3, 0, 0, 0, 0, 0], state.q)
    out = planner.update(0.0, shifted)
    assert np.max(np.abs(out.reference.zeta_r[6:])) <= 0.01 + 1e-12
    assert out.internals["velocity_scale"] < 1.0


def test_internals_expose_memberships_rules_and_gains(scenario):
    out = _planner(scenario).update(0.0, scenario.initial_state)
    names = list(out.internals)
    assert sum(n.startswith("mu_") for n in names) == 6
    assert sum(n.startswith("rule_") for n in names) == 8
    rules = [v for n, v in out.internals.items() if n.startswith("rule_")]
    assert sum(rules) == pytest.approx(1.0)
    for key in ("alpha_jl", "alpha_va", "beta"):
        assert 0.0 <= out.internals[key] <= 1.0


@pytest.mark.parametrize(
    ("override", "word"),
    [
        ({"method": "magic"}, "method"),
        ({"k_p": [1.0, 2.0]}, "k_p"),
        ({"k_jl": float("nan")}, "k_jl"),
        ({"max_joint_rate": 0.0}, "max_joint_rate: expected a finite number > 0"),
        ({"max_vehicle_linear": 0.0}, "max_vehicle_linear: expected a finite number > 0"),
        ({"max_vehicle_angular": 0}, "max_vehicle_angular: expected a finite number > 0"),
        ({"beta_0": 1.5}, "beta_0"),
        ({"fixed_gains": [0.0, 2.0, 0.0]}, "fixed_gains"),
        ({"colour": 1}, "colour"),
        ({"pitch_guard_band_deg": 0.0}, "pitch_guard_band_deg"),
        ({"pitch_guard_lead_s": -1.0}, "pitch_guard_lead_s"),
        ({"manipulability_gain": -1.0}, "manipulability_gain"),
        ({"manipulability_sigma_on": 0.0}, "manipulability_sigma_on"),
    ],
)
def test_bad_parameters_are_refused_by_name(scenario, override, word):
    with pytest.raises(PlannerConfigError, match=word):
        _planner(scenario, **override)


def test_an_underactuated_vehicle_gets_no_reference_along_unactuated_directions(scenario):
    # Six thrusters: the four vertical ones and two surge thrusters: no sway force (rank 5).
    description = scenario.description
    vertical = description.thrusters[4:]
    surge = [
        dataclasses.replace(t, direction=np.array([1.0, 0.0, 0.0]))
        for t in description.thrusters[:2]
    ]
    torpedo = dataclasses.replace(description, thrusters=(*surge, *vertical))
    assert np.linalg.matrix_rank(torpedo.thruster_matrix) == 5
    config = PlannerConfig.from_params(ros_parameters("uvms_planner"))
    planner = TaskPriorityPlanner(torpedo, config, 0.01, load_fuzzy_network(config.fuzzy_network))
    planner.set_trajectory(scenario_trajectory(scenario, planner))
    planner.reset(scenario.initial_state)
    B = torpedo.thruster_matrix
    projector = B @ np.linalg.pinv(B)
    for t in (0.0, 5.0, 15.0):
        nu_r = planner.update(t, scenario.initial_state).reference.zeta_r[:6]
        np.testing.assert_allclose(projector @ nu_r, nu_r, atol=1e-10)
        assert abs(nu_r[1]) < 1e-10  # no sway


def scenario_trajectory(scenario, planner):
    _, R0 = planner.kinematics.ee_pose(scenario.initial_state.q_pin)
    return trajectory_from_config(dict(scenario.trajectory), R0)


def _without_pitch_authority(description):
    """The vertical thrusters moved to x = 0: no pitch moment (rank 5)."""
    thrusters = tuple(
        dataclasses.replace(t, position=t.position * np.array([0.0, 1.0, 1.0]))
        if abs(t.direction[2]) > 0.5
        else dataclasses.replace(t, position=t.position * np.array([1.0, 1.0, 0.0]))
        for t in description.thrusters
    )
    return dataclasses.replace(description, thrusters=thrusters)


def test_secondary_tasks_move_only_along_actuated_directions(scenario):
    """MATH.md 4 (and the module docstring): the pitch and joint-limit tasks go through the null
    space restricted to what the thrusters produce. A vehicle without pitch authority, pitched by
    10 deg with q2, q3 off mid-range: ζ_r has no pitch rate, however hard the tasks push."""
    description = _without_pitch_authority(scenario.description)
    B = description.thruster_matrix
    assert np.linalg.matrix_rank(B) == 5 and np.allclose(B[4], 0.0)
    params = ros_parameters("uvms_planner")
    params.update(method="proposed", gain_source="fixed", fixed_gains=[1.0, 1.0, 0.5])
    config = PlannerConfig.from_params(params)
    planner = TaskPriorityPlanner(
        description, config, 0.01, load_fuzzy_network(config.fuzzy_network)
    )
    planner.set_trajectory(scenario_trajectory(scenario, planner))
    start = scenario.initial_state
    pitched = UvmsState.from_eta(
        np.r_[start.p, np.deg2rad([0.0, 10.0, 0.0])], start.q + np.deg2rad([0.0, 30.0, -40.0])
    )
    planner.reset(pitched)
    zeta_r = planner.update(0.0, pitched).reference.zeta_r
    assert abs(zeta_r[4]) < 1e-10  # no pitch rate: the pitch task cannot be served
    assert np.linalg.norm(zeta_r[6:]) > 1e-3  # the joint-limit task still moves the joints


def _first_zeta_r(scenario, description, **overrides):
    params = ros_parameters("uvms_planner")
    params.update(overrides)
    config = PlannerConfig.from_params(params)
    planner = TaskPriorityPlanner(
        description, config, 0.01, load_fuzzy_network(config.fuzzy_network)
    )
    planner.set_trajectory(scenario_trajectory(scenario, planner))
    planner.reset(scenario.initial_state)
    return planner, planner.update(0.0, scenario.initial_state).reference.zeta_r


def test_the_manipulability_task_turns_the_arm_out_of_the_rank_5_start(scenario):
    """Our extension (docs/math.md): without roll authority, at the article's start (q1 = 0) no
    actuated direction rotates the EE about body x (J S has rank 5); the task asks q1 to move
    (the forward difference picks q1 > 0), without it the planner leaves q1 at rest."""
    envelope = config_dir() / "scenarios" / "envelope"
    description = load_scenario(envelope / "no_roll_authority.yaml").description
    B = description.thruster_matrix
    assert np.linalg.matrix_rank(B) == 5 and np.allclose(B[3], 0.0)
    planner, with_task = _first_zeta_r(scenario, description)
    J_a = planner.kinematics.ee_jacobian(scenario.initial_state.q_pin) @ planner._actuated.S
    assert np.linalg.svd(J_a, compute_uv=False)[-1] < 1e-6
    _, without = _first_zeta_r(scenario, description, manipulability_gain=0.0)
    assert abs(without[6]) < 1e-6
    assert with_task[6] > 0.05  # rad/s
    assert abs(with_task[3]) < 1e-12  # still no roll rate


def test_the_manipulability_task_does_nothing_on_a_fully_actuated_vehicle(scenario):
    _, on = _first_zeta_r(scenario, scenario.description, manipulability_gain=10.0)
    _, off = _first_zeta_r(scenario, scenario.description, manipulability_gain=0.0)
    np.testing.assert_array_equal(on, off)


def test_led_pitch_adds_the_euler_pitch_rate_times_the_lead():
    """θ + T θ̇ with θ̇ = q cos φ − r sin φ (ZYX Euler rates); T = 0 is θ itself."""
    theta, omega = 0.05, np.array([0.3, 0.1, -0.2])
    assert led_pitch(np.array([0.0, theta, 1.0]), omega, 0.0) == theta
    assert led_pitch(np.array([0.0, theta, 1.0]), omega, 2.0) == pytest.approx(theta + 0.2)
    rolled = np.array([np.pi / 2, theta, 0.0])
    assert led_pitch(rolled, omega, 2.0) == pytest.approx(theta + 0.4)  # −r sin φ = 0.2


def test_pitch_lead_raises_alpha_va_only_while_the_pitch_grows(scenario):
    """Our extension (pitch_lead_s): at a small pitch that grows, α_VA is larger with the lead;
    with the vehicle not pitching it is the article's α_VA."""
    rpy = np.array([0.0, np.deg2rad(3.0), 0.0])
    q0 = scenario.initial_state.q
    alphas = {}
    for lead in (0.0, 2.0):
        for rate in (0.0, 0.1):
            state = UvmsState.from_eta(
                np.r_[scenario.initial_state.p, rpy], q0, nu=np.array([0, 0, 0, 0, rate, 0])
            )
            planner = _planner(scenario, pitch_lead_s=lead, fuzzy_filter_time_constant_s=0.0)
            planner.reset(state)
            alphas[lead, rate] = planner.update(0.0, state).internals["alpha_va"]
    assert alphas[2.0, 0.0] == alphas[0.0, 0.0]
    assert alphas[0.0, 0.1] == alphas[0.0, 0.0]  # the article's network ignores the rate
    assert alphas[2.0, 0.1] > alphas[0.0, 0.1] + 0.1


def _away(scenario, yaw_deg):
    """The scenario's initial state moved 3 m away (and 1 m deeper) and turned by yaw_deg."""
    start = scenario.initial_state
    return UvmsState.from_eta(
        start.eta + np.r_[2.0, -3.0, 1.0, 0, 0, np.radians(yaw_deg)], start.q
    )


def test_start_anchors_the_path_at_the_ee_and_the_heading_with_ee_at_arming(scenario):
    planner = _planner(scenario, trajectory_anchor="ee_at_arming")
    absolute = planner.trajectory
    state = _away(scenario, 60.0)
    planner.start(state)
    p_ee, R_ee = planner.kinematics.ee_pose(state.q_pin)
    path = planner.trajectory
    np.testing.assert_allclose(path.sample(0.0).p, p_ee, atol=1e-12)
    np.testing.assert_allclose(path.sample(0.0).R, R_ee, atol=1e-12)
    c, s = np.cos(np.radians(60.0)), np.sin(np.radians(60.0))
    chord = absolute.sample(30.0).p - absolute.sample(0.0).p
    turned = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]) @ chord
    np.testing.assert_allclose(path.sample(30.0).p - p_ee, turned, atol=1e-9)
    # no EE error at the start: the vehicle is where its path begins
    errors = planner.update(0.0, state).internals
    assert max(abs(errors[f"e_{k}"]) for k in "xyzabc") < 1e-9
    # started again elsewhere: anchored again there, from the path as set (not the moved one)
    other = _away(scenario, -30.0)
    planner.start(other)
    p_other, _ = planner.kinematics.ee_pose(other.q_pin)
    np.testing.assert_allclose(planner.trajectory.sample(0.0).p, p_other, atol=1e-12)
    assert np.linalg.norm(planner.trajectory.sample(30.0).p - p_other) == pytest.approx(
        np.linalg.norm(chord), abs=1e-9
    )


def test_start_keeps_the_absolute_path_and_a_new_planner_follows_the_placed_one(scenario):
    absolute = _planner(scenario)
    path = absolute.trajectory
    absolute.start(_away(scenario, 60.0))
    assert absolute.trajectory is path
    anchored = _planner(scenario, trajectory_anchor="ee_at_arming")
    anchored.start(_away(scenario, 60.0))
    successor = _planner(scenario, trajectory_anchor="ee_at_arming", k_p=[1.0] * 6)
    successor.follow_path_of(anchored)
    assert successor.trajectory is anchored.trajectory


def test_pitch_guard_is_zero_below_its_on_angle_one_above_its_band_and_linear_between():
    on, band = 10.0, 3.0
    assert pitch_guard(np.deg2rad(9.9), on, band) == 0.0
    assert pitch_guard(np.deg2rad(-11.5), on, band) == pytest.approx(0.5)  # |θ|: either sign
    assert pitch_guard(np.deg2rad(11.5), on, band) == pytest.approx(0.5)
    assert pitch_guard(np.deg2rad(13.0), on, band) == 1.0
    assert pitch_guard(np.deg2rad(40.0), on, band) == 1.0


def _near_limit_pitched(scenario, pitch_deg, pitch_rate=0.0):
    """q2 3 deg from its upper limit (the network: JL close -> α_VA low), the vehicle pitched."""
    q = scenario.initial_state.q.copy()
    q[1] = scenario.description.q_max[1] - np.deg2rad(3.0)
    rpy = np.array([0.0, np.deg2rad(pitch_deg), 0.0])
    nu = np.array([0.0, 0.0, 0.0, 0.0, pitch_rate, 0.0])
    return UvmsState.from_eta(np.r_[scenario.initial_state.p, rpy], q, nu=nu)


def _alpha_va(scenario, state, **overrides):
    planner = _planner(scenario, fuzzy_filter_time_constant_s=0.0, **overrides)
    planner.reset(state)
    return planner.update(0.0, state).internals["alpha_va"]


def test_pitch_guard_raises_alpha_va_near_the_pitch_bound_while_a_joint_is_near_its_limit(
    scenario,
):
    """Our extension: the network keeps α_VA low while q2 is close to its limit (rule 3, JL
    ranked above VA) even at 14 deg of pitch; the guard lifts it to 1, and does nothing at a
    pitch well inside the bound."""
    pitched = _near_limit_pitched(scenario, 14.0)
    assert _alpha_va(scenario, pitched, pitch_guard=False) < 0.1
    assert _alpha_va(scenario, pitched) == 1.0
    level = _near_limit_pitched(scenario, 5.0)
    assert _alpha_va(scenario, level) == _alpha_va(scenario, level, pitch_guard=False)


def test_pitch_guard_acts_on_the_predicted_pitch(scenario):
    """8 deg of pitch: below the guard at rest, inside it while pitching away at 0.15 rad/s
    (8 + 0.5 s x 8.6 deg/s = 12.3 deg), not while pitching back."""
    off = _alpha_va(scenario, _near_limit_pitched(scenario, 8.0), pitch_guard=False)
    assert _alpha_va(scenario, _near_limit_pitched(scenario, 8.0)) == off
    growing = _alpha_va(scenario, _near_limit_pitched(scenario, 8.0, 0.15))
    assert growing == pytest.approx((12.3 - 10.0) / 3.0, abs=0.02)
    assert _alpha_va(scenario, _near_limit_pitched(scenario, 8.0, -0.15)) == off
