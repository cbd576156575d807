"""uvms_model/kinematics.py: EE pose and Jacobian against finite differences (MATH.md 1.2)."""

import numpy as np
import pinocchio as pin
import pytest

from uvms_model.frames import orientation_error
from uvms_model.kinematics import Kinematics
from uvms_model.state import UvmsState


@pytest.fixture(scope="module")
def kinematics(description):
    return Kinematics(description)


def _displaced(kinematics, state, zeta, h):
    """EE pose after moving the configuration by h ζ along the free-flyer manifold."""
    return kinematics.ee_pose(pin.integrate(kinematics.model, state.q_pin, h * zeta))


@pytest.mark.parametrize("seed", range(8))
def test_ee_jacobian_matches_central_finite_differences(kinematics, random_state, seed):
    rng = np.random.default_rng(seed)
    state = random_state(rng)
    J = kinematics.ee_jacobian(state.q_pin)
    h = 1e-6
    for k in range(kinematics.nv):
        e = np.zeros(kinematics.nv)
        e[k] = 1.0
        p_plus, R_plus = _displaced(kinematics, state, e, h)
        p_minus, R_minus = _displaced(kinematics, state, e, -h)
        linear = (p_plus - p_minus) / (2 * h)
        # angular velocity in NED: the rotation vector between the two poses over the step
        angular = pin.log3(R_plus @ R_minus.T) / (2 * h)
        np.testing.assert_allclose(J[:3, k], linear, atol=1e-6)
        np.testing.assert_allclose(J[3:, k], angular, atol=1e-6)


@pytest.mark.parametrize("seed", range(4))
def test_jdot_zeta_matches_finite_difference_of_the_jacobian(kinematics, random_state, seed):
    rng = np.random.default_rng(100 + seed)
    state = random_state(rng)
    zeta = state.zeta
    h = 1e-6
    J_plus = kinematics.ee_jacobian(pin.integrate(kinematics.model, state.q_pin, h * zeta))
    J_minus = kinematics.ee_jacobian(pin.integrate(kinematics.model, state.q_pin, -h * zeta))
    expected = (J_plus - J_minus) @ zeta / (2 * h)
    result = kinematics.evaluate(state.q_pin, zeta)
    np.testing.assert_allclose(result.Jdot_zeta, expected, atol=1e-5)
    np.testing.assert_allclose(result.twist, result.J @ zeta)


def test_level_vehicle_arm_hangs_below_the_bow_as_the_dh_table_says(kinematics):
    # q = [0, 45°, 90°]: mount [0.20, 0, 0.15], l1 down, l2 at 45° forward-down, l3 135°.
    state = UvmsState.from_eta(np.zeros(6), np.deg2rad([0.0, 45.0, 90.0]))
    p, _ = kinematics.ee_pose(state.q_pin)
    c = np.sqrt(0.5)
    expected = np.array([0.20 + 0.5 * c - 0.5 * c, 0.0, 0.15 + 0.15 + 0.5 * c + 0.5 * c])
    np.testing.assert_allclose(p, expected, atol=1e-12)


def test_tool_rotation_rotates_only_the_ee_orientation(description):
    R_tool = pin.rpy.rpyToMatrix(0.3, -0.2, 1.0)
    plain = Kinematics(description)
    tooled = Kinematics(description.with_tool_rotation(R_tool))
    state = UvmsState.from_eta(np.r_[1.0, 2.0, 3.0, 0.1, 0.2, 0.3], np.deg2rad([10, 40, 80]))
    p0, R0 = plain.ee_pose(state.q_pin)
    p1, R1 = tooled.ee_pose(state.q_pin)
    np.testing.assert_allclose(p1, p0)
    np.testing.assert_allclose(R1, R0 @ R_tool, atol=1e-12)
    np.testing.assert_allclose(orientation_error(R1, R0 @ R_tool), 0.0, atol=1e-12)


def test_vehicle_attitude_rows_give_the_world_angular_velocity(kinematics, random_state):
    rng = np.random.default_rng(7)
    state = random_state(rng)
    rows = kinematics.vehicle_attitude_rows(state.q_pin)
    np.testing.assert_allclose(rows @ state.zeta, state.R @ state.nu[3:], atol=1e-12)
