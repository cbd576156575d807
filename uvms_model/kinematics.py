"""EE forward kinematics and the UVMS EE Jacobian (MATH.md 1.2), with Pinocchio.

The root is a free flyer whose velocity is the body velocity ν in FSD, so Pinocchio's generalized
velocity is exactly ζ = [ν; q̇]. The EE Jacobian J_w (6, 6 + n) maps ζ to the EE twist
[ṗ_ee; ω_ee], both in NED (Pinocchio's LOCAL_WORLD_ALIGNED): (S1) ẋ = J(R_B^I, q) ζ.
Configurations are Pinocchio vectors q_pin = [p (3), quat xyzw (4), q (n)].
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from .description import UvmsDescription, shared_pinocchio_model
from .frames import rotation_from_quaternion

_WORLD = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


@dataclass(frozen=True)
class EeKinematics:
    """EE quantities at one state, all in NED.

    p (3,) [m], R (3, 3) EE -> NED, J (6, 6+n) = J_w, Jdot_zeta (6,) = J̇ζ [m/s², rad/s²],
    twist (6,) = J ζ [m/s, rad/s].
    """

    p: np.ndarray
    R: np.ndarray
    J: np.ndarray
    Jdot_zeta: np.ndarray
    twist: np.ndarray


class Kinematics:
    """EE kinematics of one description (own Pinocchio data, shared model; not thread-safe)."""

    def __init__(self, description: UvmsDescription):
        self.description = description
        self.model = shared_pinocchio_model(description)
        self.data = self.model.createData()
        self.ee_id = self.model.getFrameId(description.ee_frame)
        self.nv = self.model.nv
        self._no_acceleration = np.zeros(self.nv)  # read by Pinocchio, never written

    def ee_pose(self, q_pin: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """EE position (3,) [m] and rotation (3, 3) in NED."""
        pin.framesForwardKinematics(self.model, self.data, q_pin)
        oMf = self.data.oMf[self.ee_id]
        return oMf.translation.copy(), oMf.rotation.copy()

    def ee_jacobian(self, q_pin: np.ndarray) -> np.ndarray:
        """J_w (6, 6+n): ζ -> [ṗ_ee; ω_ee] in NED."""
        return pin.computeFrameJacobian(self.model, self.data, q_pin, self.ee_id, _WORLD)

    def evaluate(self, q_pin: np.ndarray, zeta: np.ndarray) -> EeKinematics:
        """Pose, Jacobian, J̇ζ and twist of the EE in one forward pass."""
        model, data = self.model, self.data
        pin.forwardKinematics(model, data, q_pin, zeta, self._no_acceleration)
        pin.computeJointJacobians(model, data, q_pin)
        pin.updateFramePlacement(model, data, self.ee_id)
        J = pin.getFrameJacobian(model, data, self.ee_id, _WORLD)
        Jdot_zeta = pin.getFrameClassicalAcceleration(model, data, self.ee_id, _WORLD).vector
        oMf = data.oMf[self.ee_id]
        return EeKinematics(oMf.translation.copy(), oMf.rotation.copy(), J, Jdot_zeta, J @ zeta)

    def vehicle_attitude_rows(self, q_pin: np.ndarray) -> np.ndarray:
        """Rows (3, 6+n) mapping ζ to the vehicle's angular velocity in NED: [0, R_B^I, 0]."""
        R = rotation_from_quaternion(q_pin[3:7])
        rows = np.zeros((3, self.nv))
        rows[:, 3:6] = R
        return rows
