"""uvms_planner/tasks.py: the secondary tasks and their Jacobians (MATH.md 4.4-4.5)."""

import numpy as np
import pytest

from uvms_model.frames import (
    quaternion_from_rotation_vector,
    rotation_from_quaternion,
    rotation_from_rpy,
    rpy_from_rotation,
)
from uvms_planner.tasks import (
    JointLimitTask,
    VehiclePitchTask,
    distance_to_nearest_bound,
    manipulability,
    manipulability_activation,
)


@pytest.fixture(scope="module")
def tasks(description):
    return (
        JointLimitTask(description.q_min, description.q_max),
        VehiclePitchTask(description.n_joints),
    )


def _moved(eta, q, zeta, h):
    """Configuration after moving for h seconds at constant ζ (attitude on SO(3): R Exp(ν2 h))."""
    R = rotation_from_rpy(eta[3:]) @ rotation_from_quaternion(
        quaternion_from_rotation_vector(h * zeta[3:6])
    )
    p = eta[:3] + h * rotation_from_rpy(eta[3:]) @ zeta[:3]
    return np.concatenate([p, rpy_from_rotation(R)]), q + h * zeta[6:]


@pytest.mark.parametrize("seed", range(10))
def test_task_jacobians_match_finite_differences_of_the_task_functions(tasks, random_state, seed):
    rng = np.random.default_rng(seed)
    state = random_state(rng)
    eta, q, zeta = state.eta, state.q, state.zeta
    h = 1e-6
    for task in tasks:
        plus = task.value(*_moved(eta, q, zeta, h))
        minus = task.value(*_moved(eta, q, zeta, -h))
        J = task.jacobian(eta, q)
        assert J.shape == (task.dimension, 6 + q.size)
        np.testing.assert_allclose(J @ zeta, (plus - minus) / (2 * h), atol=1e-7)


@pytest.mark.parametrize("seed", range(5))
def test_pitch_rate_is_c_phi_q_minus_s_phi_r(tasks, random_state, seed):
    state = random_state(np.random.default_rng(seed))
    roll, (q, r) = state.rpy[0], state.nu[4:]
    rate = tasks[1].jacobian(state.eta, state.q) @ state.zeta
    np.testing.assert_allclose(rate, [np.cos(roll) * q - np.sin(roll) * r], atol=1e-14)


def test_joint_limit_task_regulates_q2_q3_to_mid_range(tasks, description):
    joint_limits = tasks[0]
    q = description.q_min + 0.3 * (description.q_max - description.q_min)
    mid = 0.5 * (description.q_min + description.q_max)
    np.testing.assert_allclose(joint_limits.value(np.zeros(6), q), q[1:])
    np.testing.assert_allclose(joint_limits.error(np.zeros(6), q), mid[1:] - q[1:])
    np.testing.assert_array_equal(joint_limits.desired_rate, np.zeros(2))
    expected = np.zeros((2, 9))
    expected[0, 7] = expected[1, 8] = 1.0
    np.testing.assert_array_equal(joint_limits.jacobian(np.zeros(6), q), expected)


def test_pitch_task_error_is_minus_theta(tasks):
    eta = np.array([1.0, 2.0, 3.0, 0.3, -0.4, 2.0])
    np.testing.assert_allclose(tasks[1].error(eta, np.zeros(3)), [0.4])
    np.testing.assert_array_equal(tasks[1].desired_rate, np.zeros(1))


@pytest.mark.parametrize("seed", range(4))
def test_secondary_tasks_are_orthogonal(tasks, random_state, seed):
    state = random_state(np.random.default_rng(seed))
    J_jl, J_va = (task.jacobian(state.eta, state.q) for task in tasks)
    np.testing.assert_array_equal(J_jl @ J_va.T, 0.0)


def test_distance_to_nearest_bound_is_the_smaller_gap_and_negative_outside():
    q_min, q_max = np.array([0.0, -1.0]), np.array([2.0, 1.0])
    np.testing.assert_allclose(
        distance_to_nearest_bound(np.array([0.5, 0.9]), q_min, q_max), [0.5, 0.1]
    )
    np.testing.assert_allclose(
        distance_to_nearest_bound(np.array([-0.2, 1.5]), q_min, q_max), [-0.2, -0.5]
    )


def test_joint_limit_distances_feed_the_selected_joints(tasks, description):
    q = description.q_min + np.array([0.1, 0.2, 0.3])
    np.testing.assert_allclose(tasks[0].distances(q), [0.2, 0.3])


def test_manipulability_is_the_product_of_the_singular_values_and_zero_at_rank_loss():
    rng = np.random.default_rng(7)
    J_a = rng.normal(size=(6, 8))
    assert manipulability(J_a) == pytest.approx(np.sqrt(np.linalg.det(J_a @ J_a.T)))
    J_a[3] = 0.0  # no actuated direction rotates the EE about x
    assert manipulability(J_a) == pytest.approx(0.0, abs=1e-12)


def test_manipulability_activation_falls_linearly_to_zero_at_sigma_on():
    assert manipulability_activation(0.0, 0.6) == 1.0
    assert manipulability_activation(0.3, 0.6) == pytest.approx(0.5)
    assert manipulability_activation(0.6, 0.6) == 0.0
    assert manipulability_activation(0.9, 0.6) == 0.0
