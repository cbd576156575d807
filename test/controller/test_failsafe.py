"""uvms_controller/failsafe.py: the watchdog's failsafe gives zero wrench and holds the joints."""

import numpy as np
import pytest

from uvms_controller.failsafe import JointHold
from uvms_model.dynamics import Dynamics
from uvms_model.paths import ros_parameters
from uvms_model.scenario import load_scenario, scenario_path
from uvms_model.state import UvmsState
from uvms_plant.simulator import PlantSimulator

SCENARIO = load_scenario(scenario_path("paper_arc"))
NOMINAL = SCENARIO.nominal_description()  # 10 % off the plant's model, as the controller's
EFFORT_LIMIT = np.full(3, 30.0)


def _hold(kp: float | None = None) -> JointHold:
    """The hold with config/params/controller.yaml's gains (or another K_p)."""
    params = ros_parameters("uvms_controller")
    kp_ = params["hold_kp"] if kp is None else np.full(3, kp)
    return JointHold(NOMINAL, np.asarray(kp_, float), np.asarray(params["hold_kd"]), EFFORT_LIMIT)


def _drift(hold: JointHold | None, seconds: float = 5.0) -> float:
    """Largest joint excursion [rad] of the true plant under the failsafe, every 10 ms."""
    plant = PlantSimulator.from_scenario(SCENARIO)
    q0 = plant.state.q.copy()
    worst = 0.0
    for _ in range(round(seconds / SCENARIO.control_period_s)):
        tau = np.zeros(9) if hold is None else hold.tau(plant.state)
        plant.advance(tau, SCENARIO.control_period_s)
        worst = max(worst, float(np.max(np.abs(plant.state.q - q0))))
    return worst


def test_the_failsafe_holds_the_arm_of_the_true_plant_where_zero_torque_lets_it_fall():
    held = _drift(_hold())
    free = _drift(None)
    assert free > 0.3  # under gravity, buoyancy, current and payload the arm moves a lot
    # what is left is the PD's offset under the payload the nominal model does not know
    assert held < 0.05 * free
    assert held < 0.04


def test_the_failsafe_gives_zero_wrench_and_stays_within_the_effort_limit():
    hold = _hold(kp=1e4)
    state = SCENARIO.initial_state
    hold.hold(state)
    moved = UvmsState(state.p, state.quat, state.q + 0.3, state.nu, state.q_dot)
    tau = hold.tau(moved)
    assert np.all(tau[:6] == 0.0)
    np.testing.assert_allclose(np.abs(tau[6:]), EFFORT_LIMIT)  # saturated by the 1e4 gain
    assert np.all(np.sign(tau[6:]) == -1.0)  # pushing back towards q_hold


def test_without_any_state_the_failsafe_is_all_zero_and_release_forgets_the_hold():
    hold = _hold()
    assert np.all(hold.tau(None) == 0.0)
    nan = UvmsState(
        SCENARIO.initial_state.p,
        SCENARIO.initial_state.quat,
        np.full(3, np.nan),
        SCENARIO.initial_state.nu,
        SCENARIO.initial_state.q_dot,
    )
    assert np.all(hold.tau(nan) == 0.0)
    hold.tau(SCENARIO.initial_state)
    assert hold.q_hold is not None
    hold.release()
    assert hold.q_hold is None


def test_negative_gains_are_refused():
    with pytest.raises(ValueError, match="kp >= 0"):
        JointHold(NOMINAL, np.full(3, -1.0), np.full(3, 1.0), EFFORT_LIMIT)


def test_at_the_hold_position_at_rest_the_torque_is_the_nominal_gravity_and_buoyancy():
    hold = _hold()
    state = SCENARIO.initial_state  # at rest
    hold.hold(state)
    _, n = Dynamics(NOMINAL).terms(state.q_pin, np.zeros(9))
    tau = hold.tau(state)
    np.testing.assert_allclose(tau[6:], n[6:], atol=1e-12)  # no PD term: only the feed-forward
    assert np.any(np.abs(n[6:]) > 0.1)  # the links do weigh in water
