"""Disturbances the plant injects: ocean current, payload, sensor noise (MATH.md 2.2, 7.3).

* Current: an irrotational current of velocity V_c(t) [m/s] in the world frame NED,
  V_c(t) = V_c + x(t), with an optional seeded first-order Gauss-Markov deviation x (3,) per NED
  axis (uuv_simulator style), x_dot = -x / tau_c + w. It is integrated exactly over each step,
  x_k+1 = a x_k + sigma sqrt(1 - a^2) xi_k, a = exp(-dt / tau_c), xi_k ~ N(0, I), so sigma [m/s]
  is the stationary standard deviation of every component whatever the step; each component is
  then clipped to +-max_deviation. A deviation vector varies speed and direction together and
  stays defined when V_c = 0. x(0) = 0, and without noise V_c(t) is exactly the constant V_c.
* Payload: mass m_p [kg] and displaced volume V_p [m^3] rigidly held at the EE from attach_time_s
  on; its net force in NED is [0, 0, (m_p - rho V_p) g] [N].
* Sensor noise: zero-mean Gaussian noise on the measured position [m] (NED), attitude (a small
  body-frame rotation [rad] applied to the quaternion), body velocity nu = [u v w p q r] (FSD)
  [m/s, rad/s], joint positions [rad] and rates [rad/s]; a zero standard deviation leaves its
  channel untouched.

Each spec is built from its section of the scenario YAML with ``from_config``; unknown or missing
keys and out-of-range values raise DisturbanceError naming the key, value and rule.
"""

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .config_reader import ConfigReader, check_integer, check_number, check_vector
from .frames import quaternion_from_rotation_vector, quaternion_multiply


class DisturbanceError(ValueError):
    """A disturbance spec (scenario section current, payload, sensor_noise) or input is invalid."""


def _number(value: Any, key: str) -> float:
    """A finite real >= 0, or DisturbanceError naming key."""
    return check_number(value, key, DisturbanceError, at_least=0.0)


def _seed(value: Any, key: str) -> int:
    """An integer >= 0, or DisturbanceError naming key."""
    return check_integer(value, key, DisturbanceError, at_least=0)


def _section(
    section: Any, where: str, allowed: tuple[str, ...], required: tuple[str, ...]
) -> None:
    """Refuse a section that is not a mapping, has unknown keys or misses required ones."""
    ConfigReader(section, DisturbanceError, where=where, allowed=allowed, required=required)


# --- current -------------------------------------------------------------------------------------


@dataclass(frozen=True)
class GaussMarkovSpec:
    """Deviation process of the current: time constant tau_c [s] > 0, stationary std sigma [m/s],
    per-component bound max_deviation [m/s], and the seed of its random generator."""

    time_constant_s: float
    sigma_m_s: float
    max_deviation_m_s: float
    seed: int = 0

    def __post_init__(self) -> None:
        where = "current.gauss_markov"
        tau_c = check_number(
            self.time_constant_s, f"{where}.time_constant_s", DisturbanceError, above=0.0
        )
        object.__setattr__(self, "time_constant_s", tau_c)
        for key in ("sigma_m_s", "max_deviation_m_s"):
            object.__setattr__(self, key, _number(getattr(self, key), f"{where}.{key}"))
        object.__setattr__(self, "seed", _seed(self.seed, f"{where}.seed"))

    @classmethod
    def from_config(cls, section: Mapping[str, Any]) -> "GaussMarkovSpec":
        """From the scenario's ``current.gauss_markov`` mapping (seed optional, default 0)."""
        required = ("time_constant_s", "sigma_m_s", "max_deviation_m_s")
        _section(section, "current.gauss_markov", (*required, "seed"), required)
        return cls(**section)


class CurrentModel:
    """Ocean current V_c(t) (3,) [m/s] in NED: constant V_c plus a Gauss-Markov deviation x(t).

    Stateful and reproducible: the plant calls ``step(dt)`` once per integration step and holds the
    returned velocity through the step; the same seed and the same sequence of dt give the same
    velocities, and ``reset()`` starts the sequence again.
    """

    def __init__(
        self, velocity_ned_m_s: ArrayLike, gauss_markov: GaussMarkovSpec | None = None
    ) -> None:
        V_c = check_vector(velocity_ned_m_s, 3, "current.velocity_ned_m_s", DisturbanceError)
        if gauss_markov is not None and not isinstance(gauss_markov, GaussMarkovSpec):
            raise DisturbanceError(
                f"current.gauss_markov: expected a GaussMarkovSpec or None, got {gauss_markov!r}"
            )
        V_c.setflags(write=False)
        self.mean_velocity_ned: NDArray[np.float64] = V_c
        self.gauss_markov = gauss_markov
        self.reset()

    @classmethod
    def from_config(cls, section: Mapping[str, Any]) -> "CurrentModel":
        """From the scenario's ``current`` mapping: velocity_ned_m_s [3], optional gauss_markov."""
        _section(section, "current", ("velocity_ned_m_s", "gauss_markov"), ("velocity_ned_m_s",))
        gauss_markov = section.get("gauss_markov")
        return cls(
            section["velocity_ned_m_s"],
            None if gauss_markov is None else GaussMarkovSpec.from_config(gauss_markov),
        )

    @property
    def is_constant(self) -> bool:
        """True when V_c(t) never changes (no Gauss-Markov process, or zero sigma or bound)."""
        gm = self.gauss_markov
        return gm is None or gm.sigma_m_s == 0.0 or gm.max_deviation_m_s == 0.0

    @property
    def velocity_ned(self) -> NDArray[np.float64]:
        """The current velocity V_c(t) (3,) [m/s] at the present step."""
        return self.mean_velocity_ned + self._deviation

    def reset(self) -> None:
        """Back to t = 0: zero deviation and a freshly seeded generator."""
        self._deviation = np.zeros(3)
        seed = 0 if self.gauss_markov is None else self.gauss_markov.seed
        self._rng = np.random.default_rng(seed)

    def step(self, dt: float) -> NDArray[np.float64]:
        """Advance the deviation by dt [s] > 0 and return the new V_c(t + dt) (3,) [m/s] in NED."""
        if not (math.isfinite(dt) and dt > 0.0):
            raise DisturbanceError(
                f"CurrentModel.step: dt must be a finite number > 0 s, got {dt!r}"
            )
        gm = self.gauss_markov
        if gm is None or self.is_constant:
            return self.mean_velocity_ned.copy()
        a = math.exp(-dt / gm.time_constant_s)
        kick = gm.sigma_m_s * math.sqrt(1.0 - a * a) * self._rng.standard_normal(3)
        bound = gm.max_deviation_m_s
        self._deviation = np.clip(a * self._deviation + kick, -bound, bound)
        return self.velocity_ned


# --- payload -------------------------------------------------------------------------------------


@dataclass(frozen=True)
class PayloadSpec:
    """A payload of mass_kg >= 0 and volume_m3 >= 0 held at the EE from attach_time_s >= 0 on."""

    mass_kg: float
    volume_m3: float
    attach_time_s: float = 0.0

    def __post_init__(self) -> None:
        for key in ("mass_kg", "volume_m3", "attach_time_s"):
            object.__setattr__(self, key, _number(getattr(self, key), f"payload.{key}"))

    @classmethod
    def from_config(cls, section: Mapping[str, Any]) -> "PayloadSpec":
        """From the scenario's ``payload`` mapping (attach_time_s optional, default 0)."""
        required = ("mass_kg", "volume_m3")
        _section(section, "payload", (*required, "attach_time_s"), required)
        return cls(**section)

    def is_attached(self, t: float) -> bool:
        """True from attach_time_s on (t in s)."""
        return t >= self.attach_time_s

    def force_ned(self, t: float, rho: float, g: float) -> NDArray[np.float64]:
        """Net weight minus buoyancy (3,) [N] in NED at time t [s]; zero before it is attached.

        rho [kg/m^3] is the water density and g [m/s^2] gravity, from the description.
        """
        if not self.is_attached(t):
            return np.zeros(3)
        return np.array([0.0, 0.0, (self.mass_kg - rho * self.volume_m3) * g])


# --- sensor noise --------------------------------------------------------------------------------


class Measurement(NamedTuple):
    """A measured state, in UvmsState's field order (p, quat, q, nu, q_dot), so that
    ``UvmsState(*measurement)`` rebuilds one; shapes as given to SensorNoise.apply."""

    p: NDArray[np.float64]
    quat: NDArray[np.float64]
    q: NDArray[np.float64]
    nu: NDArray[np.float64]
    q_dot: NDArray[np.float64]


_NOISE_KEYS = (
    "position_m",
    "attitude_rad",
    "linear_velocity_m_s",
    "angular_velocity_rad_s",
    "joint_position_rad",
    "joint_velocity_rad_s",
)


@dataclass(frozen=True)
class SensorNoise:
    """Standard deviations (>= 0) of zero-mean Gaussian measurement noise, and its seed.

    position_m on p (NED), attitude_rad per axis of a small body-frame rotation applied to the
    attitude quaternion, linear_velocity_m_s and angular_velocity_rad_s on nu[0:3] and nu[3:6]
    (FSD), joint_position_rad on q, joint_velocity_rad_s on q_dot. All default to 0 (exact).
    """

    position_m: float = 0.0
    attitude_rad: float = 0.0
    linear_velocity_m_s: float = 0.0
    angular_velocity_rad_s: float = 0.0
    joint_position_rad: float = 0.0
    joint_velocity_rad_s: float = 0.0
    seed: int = 0

    def __post_init__(self) -> None:
        for key in _NOISE_KEYS:
            object.__setattr__(self, key, _number(getattr(self, key), f"sensor_noise.{key}"))
        object.__setattr__(self, "seed", _seed(self.seed, "sensor_noise.seed"))

    @classmethod
    def from_config(cls, section: Mapping[str, Any]) -> "SensorNoise":
        """From the scenario's ``sensor_noise`` mapping; every key optional (default 0)."""
        _section(section, "sensor_noise", (*_NOISE_KEYS, "seed"), ())
        return cls(**section)

    def generator(self) -> np.random.Generator:
        """A new generator seeded with ``seed``: make one per run and pass it to every apply."""
        return np.random.default_rng(self.seed)

    def apply(
        self,
        p: ArrayLike,
        quat: ArrayLike,
        q: ArrayLike,
        nu: ArrayLike,
        q_dot: ArrayLike,
        rng: np.random.Generator,
    ) -> Measurement:
        """The measured state: the true one plus noise; the inputs are never modified.

        Shapes: p (..., 3) [m] NED, quat (..., 4) (x, y, z, w) of R_B^I, q (..., n) [rad],
        nu (..., 6) FSD [m/s, rad/s], q_dot (..., n) [rad/s]. The measured attitude is
        quat * exp(delta / 2), delta ~ N(0, attitude_rad^2 I) in the body frame, which keeps the
        quaternion's sign and unit norm. A channel with zero standard deviation is returned
        unchanged and draws nothing from rng; the draws are made in the order p, attitude, nu
        linear, nu angular, q, q_dot, so a given generator state and spec give the same noise.
        """
        p = _channel(p, 3, "p")
        quat = _channel(quat, 4, "quat")
        nu = _channel(nu, 6, "nu")
        q = np.array(q, dtype=float)
        q_dot = np.array(q_dot, dtype=float)
        if self.position_m > 0.0:
            p += rng.normal(0.0, self.position_m, size=p.shape)
        if self.attitude_rad > 0.0:
            delta = rng.normal(0.0, self.attitude_rad, size=quat.shape[:-1] + (3,))
            quat = quaternion_multiply(quat, quaternion_from_rotation_vector(delta))
        for view, std in (
            (nu[..., :3], self.linear_velocity_m_s),
            (nu[..., 3:], self.angular_velocity_rad_s),
            (q, self.joint_position_rad),
            (q_dot, self.joint_velocity_rad_s),
        ):
            if std > 0.0:
                view += rng.normal(0.0, std, size=view.shape)
        return Measurement(p=p, quat=quat, q=q, nu=nu, q_dot=q_dot)


def _channel(value: ArrayLike, size: int, name: str) -> NDArray[np.float64]:
    array = np.array(value, dtype=float)
    if array.ndim == 0 or array.shape[-1] != size:
        raise DisturbanceError(
            f"SensorNoise.apply: {name} must be (..., {size}), got {array.shape}"
        )
    return array
