"""The bridge double's simulator and sampling, without ROS processes."""

import numpy as np
import pytest

from msg_defs.convert import array_to_msg, tau_to_messages
from uvms_bringup.bridge_double import (
    Schedule,
    build_parser,
    checked_options,
    joint_effort_from_wire,
    start_state,
    thruster_wrench_from_wire,
)
from uvms_bringup.double_model import DoubleModel
from uvms_controller.outputs import thruster_commands_from_parameters
from uvms_model.frames import rotation_from_quaternion, rotation_from_rpy
from uvms_model.scenario import load_scenario, scenario_path
from uvms_model.thrust_curve import default_thrust_curve


@pytest.fixture(scope="module")
def scenario():
    return load_scenario(scenario_path("paper_arc"))


def _model(scenario, current=(0.0, 0.0, 0.0), payload=(0.0, 0.0)) -> DoubleModel:
    model = DoubleModel.from_files(
        scenario.description.source,
        np.asarray(current, float),
        payload[0],
        payload[1],
        scenario.description.tool_rotation,
    )
    s = scenario.initial_state
    model.set_state(s.p, s.quat, s.q, s.nu, s.q_dot)
    return model


def test_starts_at_the_scenarios_ee_pose(scenario):
    p_ee, R_ee = _model(scenario).ee_pose()
    np.testing.assert_allclose(p_ee, [-0.90, 0.70, 0.0], atol=1e-9)
    np.testing.assert_allclose(R_ee, rotation_from_rpy(np.radians([139.0, 0.0, 90.0])), atol=1e-9)


def test_without_commands_the_heavier_than_water_system_sinks(scenario):
    model = _model(scenario)
    zeta_dot = model.acceleration(np.zeros(6 + model.n))
    assert np.all(np.isfinite(zeta_dot))
    # The URDF mass 21 kg outweighs the displaced water (13.4 + 2.5 + 2 x 2.5 litres): it sinks.
    assert zeta_dot[2] > 0.0


def test_damping_stops_a_drifting_vehicle_and_the_current_carries_it(scenario):
    still = _model(scenario)
    still.zeta[:6] = [0.5, 0, 0, 0, 0, 0]
    drifting = _model(scenario, current=(0.2, 0.0, 0.0))
    hold = np.zeros(9)  # no command
    for _ in range(2000):  # 4 s at 2 ms
        still.step(hold, 0.002)
        drifting.step(hold, 0.002)
    assert abs(still.zeta[0]) < 0.2  # slowed from 0.5 m/s
    assert drifting.x[0] > scenario.initial_state.p[0] + 0.05  # pushed north by the current


def test_commands_are_clipped_to_the_box(scenario):
    model = _model(scenario)
    tau = np.full(9, 1e6)
    np.testing.assert_array_equal(model.saturate(tau), model.tau_limit)
    assert model.tau_limit[6:].tolist() == [30.0, 30.0, 30.0]
    assert 100.0 < model.tau_limit[0] < 120.0  # 4 horizontal T200 at 45 deg, 39.9 N each way


def test_schedule_samples_on_the_first_tick_at_or_after_each_instant():
    schedule = Schedule(rate_hz=100.0, offset_s=0.0037)
    ticks = [t for t in range(0, 40_000_000, 2_000_000) if schedule.due(t)]
    assert ticks == [4_000_000, 14_000_000, 24_000_000, 34_000_000]


def test_bad_options_get_one_line():
    options = build_parser().parse_args(["--odometry-rate-hz", "0"])
    assert checked_options(options) == "--odometry-rate-hz: 0.0 (must be > 0)"
    assert checked_options(build_parser().parse_args(["--odometry-delay-s", "nan"])) is not None
    assert checked_options(build_parser().parse_args([])) is None


def _pwm_message(scenario, tau_v):
    """The controller's controller/thrusters PWM message for the body wrench tau_v (FSD)."""
    pwm = thruster_commands_from_parameters(
        scenario, {"thruster_output": "pwm", "thrust_curve": "t200_16v.yaml"}
    )
    return array_to_msg(
        pwm.commands(np.asarray(tau_v, float)), "thrusters", "controller/thrusters"
    )


def test_the_doubles_thrusters_are_the_descriptions(scenario):
    model = _model(scenario)
    np.testing.assert_allclose(
        model.thruster_matrix, scenario.description.thruster_matrix, atol=1e-8
    )
    u = np.full(8, 100.0)
    np.testing.assert_allclose(model.thruster_wrench(u), model.thruster_matrix @ np.full(8, 51.5))


@pytest.mark.parametrize(
    "tau_v",
    [[40.0, 0, 0, 0, 0, 0], [0, -30.0, 20.0, 0, 0, 0], [10.0, 5.0, -60.0, 2.0, -3.0, 4.0]],
    ids=["surge", "sway heave", "all six"],
)
def test_the_controllers_pwm_comes_back_as_its_wrench(scenario, tau_v):
    """Controller: τ_v -> allocation -> T200 PWM; double: PWM -> thrust (the curve's inverse)
    -> B u. Within the thrusters' reach nothing is lost (up to the table's interpolation)."""
    model = _model(scenario)
    tau = thruster_wrench_from_wire(_pwm_message(scenario, tau_v), model, default_thrust_curve())
    np.testing.assert_allclose(tau, tau_v, atol=1e-9)


def test_neutral_pwm_is_no_wrench(scenario):
    model = _model(scenario)
    neutral = array_to_msg(np.full(8, 1500.0), "thrusters", "controller/thrusters")
    tau = thruster_wrench_from_wire(neutral, model, default_thrust_curve())
    np.testing.assert_array_equal(tau, 0.0)


def test_the_arm_command_is_read_by_name_or_as_the_ros2_control_array(scenario):
    model = _model(scenario)
    names = model.joint_names
    _, by_name = tau_to_messages(np.r_[np.zeros(6), 1.0, -2.0, 3.0], names, 0.0)
    array = array_to_msg([1.0, -2.0, 3.0], "joints", "controller/joint_effort_array")
    for msg, is_array in ((by_name, False), (array, True)):
        np.testing.assert_array_equal(joint_effort_from_wire(msg, names, is_array), [1, -2, 3])


def test_the_vehicle_can_start_elsewhere(scenario):
    options = build_parser().parse_args(
        ["--start-position-m", "1", "-2", "3", "--start-yaw-deg", "60"]
    )
    state = start_state(scenario.initial_state, options)
    np.testing.assert_allclose(state.p, [1.0, -2.0, 3.0])
    R = rotation_from_quaternion(state.quat)
    assert np.degrees(np.arctan2(R[1, 0], R[0, 0])) == pytest.approx(60.0)
    np.testing.assert_array_equal(state.q, scenario.initial_state.q)
    same = start_state(scenario.initial_state, build_parser().parse_args([]))
    np.testing.assert_allclose(same.p, scenario.initial_state.p)
    np.testing.assert_allclose(same.quat, scenario.initial_state.quat, atol=1e-12)
