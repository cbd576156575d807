"""The UVMS state: vehicle pose η and body velocity ν, joint positions q and rates q̇ (MATH.md 0).

Position p [m] of the vehicle body origin in NED, attitude as a unit quaternion (x, y, z, w) of the
rotation R_B^I (FSD body -> NED world; the integrator keeps it free of the Euler singularity),
joint positions q [rad] and rates q̇ [rad/s], body velocity ν = [u v w p q r] in FSD [m/s, rad/s].
η = [x y z φ θ ψ] with ZYX Euler angles is derived for people and plots.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .frames import (
    quaternion_from_rotation,
    rotation_from_quaternion,
    rotation_from_rpy,
    rpy_from_rotation,
)


@dataclass(frozen=True)
class UvmsState:
    """p (3,) NED [m], quat (4,) xyzw, q (n,) [rad], nu (6,) FSD, q_dot (n,) [rad/s]."""

    p: np.ndarray
    quat: np.ndarray
    q: np.ndarray
    nu: np.ndarray
    q_dot: np.ndarray

    @classmethod
    def from_eta(
        cls,
        eta: np.ndarray,
        q: np.ndarray,
        nu: np.ndarray | None = None,
        q_dot: np.ndarray | None = None,
    ) -> UvmsState:
        """Build from η (6,) = [x y z φ θ ψ] (NED, ZYX Euler [rad]); ν and q̇ default to zero."""
        eta = np.asarray(eta, dtype=float)
        q = np.asarray(q, dtype=float)
        return cls(
            p=eta[:3].copy(),
            quat=quaternion_from_rotation(rotation_from_rpy(eta[3:])),
            q=q.copy(),
            nu=np.zeros(6) if nu is None else np.asarray(nu, dtype=float),
            q_dot=np.zeros(q.shape) if q_dot is None else np.asarray(q_dot, dtype=float),
        )

    @classmethod
    def from_pinocchio(cls, q_pin: np.ndarray, zeta: np.ndarray) -> UvmsState:
        """Build from a Pinocchio configuration (7 + n,) and ζ (6 + n,)."""
        return cls(
            q_pin[:3].copy(), q_pin[3:7].copy(), q_pin[7:].copy(), zeta[:6].copy(), zeta[6:].copy()
        )

    @property
    def R(self) -> np.ndarray:
        """R_B^I (3, 3): body FSD -> world NED."""
        return rotation_from_quaternion(self.quat)

    @property
    def rpy(self) -> np.ndarray:
        """[φ θ ψ] (3,) ZYX Euler angles [rad]."""
        return rpy_from_rotation(self.R)

    @property
    def eta(self) -> np.ndarray:
        """η (6,) = [x y z φ θ ψ]."""
        return np.concatenate([self.p, self.rpy])

    @property
    def zeta(self) -> np.ndarray:
        """ζ (6 + n,) = [ν; q̇] (Antonelli eq. 2.58)."""
        return np.concatenate([self.nu, self.q_dot])

    @property
    def q_pin(self) -> np.ndarray:
        """Pinocchio configuration (7 + n,) = [p, quat xyzw, q]."""
        return np.concatenate([self.p, self.quat, self.q])

    def is_finite(self) -> bool:
        """True when every component is finite."""
        parts = (self.p, self.quat, self.q, self.nu, self.q_dot)
        return bool(np.isfinite(np.concatenate(parts)).all())
