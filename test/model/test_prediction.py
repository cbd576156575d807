"""uvms_model.prediction: the state carried forward under the commands sent, the reference along
its own velocity; checked against a fine RK4 integration of the same model."""

from dataclasses import replace

import numpy as np
import pinocchio as pin
import pytest

from uvms_model.dynamics import Dynamics
from uvms_model.integrator import Rk4Integrator, state_to_vector, vector_to_state
from uvms_model.prediction import (
    CommandHistory,
    StatePredictor,
    advance_reference,
    align_joints,
    compensate_delay,
    extrapolate,
)
from uvms_model.reference import ControlReference
from uvms_model.scenario import load_scenario, scenario_path

MS = 1_000_000
SCENARIO = load_scenario(scenario_path("paper_arc"))


@pytest.fixture(scope="module")
def dynamics() -> Dynamics:
    return Dynamics(SCENARIO.description)


def moving_state(seed: int):
    rng = np.random.default_rng(seed)
    state = SCENARIO.initial_state
    return replace(state, nu=rng.normal(0.0, 0.2, 6), q_dot=rng.normal(0.0, 0.3, 3))


def test_segments_cover_the_horizon_with_the_command_acting_in_each_piece() -> None:
    history = CommandHistory(nv=2)
    history.add(10 * MS, np.array([1.0, 0.0]))
    history.add(20 * MS, np.array([2.0, 0.0]))
    pieces = history.segments(5 * MS, 25 * MS)
    assert [(a, b, tau[0]) for a, b, tau in pieces] == [
        (5 * MS, 10 * MS, 0.0),  # before the first command: zero
        (10 * MS, 20 * MS, 1.0),
        (20 * MS, 25 * MS, 2.0),
    ]
    assert [(a, b) for a, b, _ in history.segments(12 * MS, 15 * MS)] == [(12 * MS, 15 * MS)]
    assert history.segments(15 * MS, 12 * MS) == []


def test_without_a_new_command_the_measured_motion_is_carried_on(dynamics: Dynamics) -> None:
    state = moving_state(1)
    history = CommandHistory(nv=9)
    history.add(-5 * MS, np.full(9, 3.0))  # acting since before the measurement: no change
    predicted = StatePredictor(dynamics).predict(state, 0, 40 * MS, history)
    carried = extrapolate(state, 0.04, dynamics.model)
    np.testing.assert_allclose(predicted.q_pin, carried.q_pin, atol=1e-12)
    np.testing.assert_allclose(predicted.zeta, state.zeta, atol=1e-12)


def test_a_command_changed_since_the_measurement_acts_through_the_nominal_inertia(
    dynamics: Dynamics,
) -> None:
    """Against RK4 at 1 ms: the change of the motion that a new command makes over 40 ms (the
    difference of two runs, one keeping the old command) is what the prediction adds."""
    state = moving_state(2)
    tau_s = np.concatenate([[5.0, 0.0, 8.0, 0.0, 0.5, 0.0], [1.0, 2.0, 0.5]])
    change = np.concatenate([[20.0, -10.0, 15.0, 1.0, -2.0, 0.5], [2.0, -1.0, 0.5]])
    history = CommandHistory(nv=9)
    history.add(-5 * MS, tau_s)
    history.add(15 * MS, tau_s + change)
    predicted = StatePredictor(dynamics, max_step_s=0.005).predict(state, 0, 40 * MS, history)

    def rk4(taus: list[np.ndarray]) -> np.ndarray:
        integrator, x = Rk4Integrator(dynamics), state_to_vector(state)
        for tau in taus:
            x = integrator.step(x, tau, 1e-3)
        return vector_to_state(x, 3).zeta

    kept = rk4([tau_s] * 40)
    changed = rk4([tau_s] * 15 + [tau_s + change] * 25)
    effect_true, effect_predicted = changed - kept, predicted.zeta - state.zeta
    assert np.linalg.norm(effect_true) > 0.05  # a change worth predicting
    assert np.linalg.norm(effect_predicted - effect_true) < 0.1 * np.linalg.norm(effect_true)


def test_no_horizon_gives_the_state_itself(dynamics: Dynamics) -> None:
    state = moving_state(2)
    predictor = StatePredictor(dynamics)
    assert predictor.predict(state, 10 * MS, 10 * MS, CommandHistory(9)) is state
    with pytest.raises(ValueError):
        StatePredictor(dynamics, max_step_s=0.0)


def test_joints_are_carried_to_the_odometry_stamp_with_their_rate() -> None:
    state = moving_state(3)
    aligned = align_joints(state, joints_stamp_ns=100 * MS, to_ns=120 * MS)
    np.testing.assert_allclose(aligned.q, state.q + 0.02 * state.q_dot)
    np.testing.assert_array_equal(aligned.p, state.p)


def test_vehicle_and_joints_are_each_predicted_from_their_own_stamp(dynamics: Dynamics) -> None:
    """The joints measured after the odometry already show the commands up to their stamp: from
    there on they are predicted, the vehicle from the odometry stamp (not counted twice)."""
    state = moving_state(4)
    history = CommandHistory(nv=9)
    history.add(10 * MS, np.r_[np.full(6, 20.0), np.full(3, 5.0)])
    reference = ControlReference(
        zeta_r=np.zeros(9),
        p_r=np.zeros(3),
        quat_r=np.array([0.0, 0.0, 0.0, 1.0]),
        q_r=np.zeros(3),
        p_d=np.zeros(3),
        R_d=np.eye(3),
        v_d=np.zeros(6),
    )
    predictor = StatePredictor(dynamics)

    def compensated(joints_stamp_ns):
        return compensate_delay(
            predictor, history, state, 0, reference, 40 * MS, 40 * MS, joints_stamp_ns
        )[0]

    whole = predictor.predict(state, 0, 40 * MS, history)
    fresh = compensated(40 * MS)  # joints sampled when the command acts: nothing to predict
    np.testing.assert_array_equal(fresh.q, state.q)
    np.testing.assert_array_equal(fresh.q_dot, state.q_dot)
    np.testing.assert_allclose(fresh.nu, whole.nu, atol=1e-12)
    np.testing.assert_allclose(fresh.p, whole.p, atol=1e-12)
    assert np.abs(whole.q_dot - state.q_dot).max() > 0.01  # the change that was counted twice
    later = compensated(25 * MS)
    np.testing.assert_allclose(
        later.q_dot, predictor.predict(state, 25 * MS, 40 * MS, history).q_dot, atol=1e-12
    )
    np.testing.assert_allclose(compensated(None).zeta, whole.zeta, atol=1e-12)


def test_extrapolation_moves_the_pose_along_the_body_velocity(dynamics: Dynamics) -> None:
    state = replace(SCENARIO.initial_state, nu=np.array([0.5, 0.0, 0.0, 0.0, 0.0, 0.0]))
    moved = extrapolate(state, 0.1, dynamics.model)
    np.testing.assert_allclose(moved.p - state.p, state.R @ np.array([0.05, 0.0, 0.0]), atol=1e-12)


def test_the_reference_advances_along_its_own_velocity() -> None:
    R_d = pin.rpy.rpyToMatrix(0.1, -0.2, 0.3)
    reference = ControlReference(
        zeta_r=np.array([0.1, 0.0, 0.0, 0.0, 0.0, 0.2, 0.3, 0.0, 0.0]),
        p_r=np.zeros(3),
        quat_r=np.array([0.0, 0.0, 0.0, 1.0]),
        q_r=np.zeros(3),
        p_d=np.array([1.0, 2.0, 3.0]),
        R_d=R_d,
        v_d=np.array([0.1, -0.2, 0.05, 0.0, 0.0, 0.4]),
    )
    later = advance_reference(reference, 0.5)
    np.testing.assert_allclose(later.p_d, [1.05, 1.9, 3.025])
    np.testing.assert_allclose(later.R_d, pin.exp3(np.array([0.0, 0.0, 0.2])) @ R_d)
    np.testing.assert_allclose(later.p_r, [0.05, 0.0, 0.0])
    np.testing.assert_allclose(later.q_r, [0.15, 0.0, 0.0])
    yaw = pin.rpy.matrixToRpy(pin.Quaternion(later.quat_r).toRotationMatrix())[2]
    assert yaw == pytest.approx(0.1)
    assert advance_reference(reference, 0.0) is reference
