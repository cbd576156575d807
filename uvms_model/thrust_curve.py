"""Thrust -> ESC PWM of a thruster from its static thrust-vs-PWM table (e.g. the Blue Robotics
T200 at 16 V, config/description/t200_16v.yaml).

The table gives the bollard thrust u_j [N] at PWM commands w_j [us], w increasing and u
non-decreasing in w (negative u: reverse). The ESC's dead band [w_lo, w_hi] (``dead_band_us``)
gives u = 0; its middle, the table's zero-thrust row (1500 us), is the neutral command. The
forward map u(w) interpolates the table linearly with the dead band's edges as zero-thrust points;
the inverse w(u) interpolates the same points the other way on each side of the dead band:

    w(0) = w_neutral,   w(u > 0) on [(w_hi, 0), rows with u > 0],
    w(u < 0) on [rows with u < 0, (w_lo, 0)],

u first clipped to the table's thrust range, so w stays within the table's PWM limits. Both
sides are strictly increasing, so u(w(u)) = u inside the range (interpolation inverts exactly).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml
from numpy.typing import ArrayLike, NDArray

from .errors import DescriptionError
from .paths import config_dir

DEFAULT_CURVE = "t200_16v.yaml"
"""The thrust curve of config/description/ used unless another is given (the model's thrusters
are T200s at 16 V, bluerov2_heavy_rrr.yaml)."""


class ThrustCurveError(DescriptionError):
    """A thrust-curve file that is missing or malformed; the text names the file and the fault."""


@dataclass(frozen=True)
class ThrustCurve:
    """Thrust u [N] <-> PWM w [us] of one thruster (module docstring).

    reverse (2, a): PWM and thrust of the reverse side, from the lowest PWM up to (w_lo, 0);
    forward (2, b): from (w_hi, 0) up to the highest PWM; both strictly increasing in both rows.
    neutral_us: the command of zero thrust.
    """

    reverse: NDArray[np.float64]
    forward: NDArray[np.float64]
    neutral_us: float

    @property
    def pwm_limits(self) -> tuple[float, float]:
        """The lowest and highest PWM command of the table [us]."""
        return float(self.reverse[0, 0]), float(self.forward[0, -1])

    @property
    def thrust_limits(self) -> tuple[float, float]:
        """The largest reverse (< 0) and forward (> 0) thrust of the table [N]."""
        return float(self.reverse[1, 0]), float(self.forward[1, -1])

    def pwm(self, thrust: ArrayLike) -> NDArray[np.float64]:
        """w(u) [us] of forces u [N] (any shape), elementwise; 0 N -> neutral, clipped to the
        table's range. A non-finite force is refused (ThrustCurveError)."""
        u = np.asarray(thrust, dtype=float)
        if not np.all(np.isfinite(u)):
            raise ThrustCurveError(f"ThrustCurve.pwm: thrust must be finite, got {u}")
        u = np.clip(u, *self.thrust_limits)
        forward = np.interp(u, self.forward[1], self.forward[0])
        reverse = np.interp(u, self.reverse[1], self.reverse[0])
        return np.where(u > 0.0, forward, np.where(u < 0.0, reverse, self.neutral_us))

    def thrust(self, pwm: ArrayLike) -> NDArray[np.float64]:
        """u(w) [N] of PWM commands w [us] (any shape): 0 in the dead band, the table's end thrust
        beyond its PWM limits."""
        w = np.asarray(pwm, dtype=float)
        forward = np.interp(w, self.forward[0], self.forward[1])
        reverse = np.interp(w, self.reverse[0], self.reverse[1])
        return np.where(
            w > self.forward[0, 0], forward, np.where(w < self.reverse[0, -1], reverse, 0.0)
        )


def thrust_curve_path(name: str) -> Path:
    """The thrust-curve file ``name``: a path, or a file name in config/description/."""
    path = Path(name)
    return path if path.is_file() else config_dir() / "description" / name


def load_thrust_curve(path: str | Path | None = None) -> ThrustCurve:
    """The thrust curve of a YAML file (``table: [[pwm_us, thrust_n, ...], ...]``, the neutral
    row at 0 N, ``dead_band_us: [w_lo, w_hi]`` around it); default
    config/description/t200_16v.yaml. ThrustCurveError names the file and the fault."""
    file = Path(path) if path is not None else config_dir() / "description" / DEFAULT_CURVE
    try:
        data = yaml.safe_load(file.read_text())
        table = np.array(data["table"], dtype=float)
        w_lo, w_hi = (float(w) for w in data["dead_band_us"])
    except (OSError, yaml.YAMLError, KeyError, TypeError, ValueError) as error:
        raise ThrustCurveError(f"{file}: not a thrust-curve table ({error})") from None
    if table.ndim != 2 or table.shape[1] < 2 or not np.all(np.isfinite(table)):
        raise ThrustCurveError(f"{file}: 'table' needs finite rows of [pwm_us, thrust_n, ...]")
    w, u = table[:, 0], table[:, 1]
    zero = np.flatnonzero(u == 0.0)
    if np.any(np.diff(w) <= 0.0) or np.any(np.diff(u) <= 0.0) or zero.size != 1:
        raise ThrustCurveError(
            f"{file}: 'table' PWM and thrust must increase strictly and pass 0 N once"
        )
    neutral = w[zero[0]]
    below, above = u < 0.0, u > 0.0
    if not (np.any(below) and np.any(above)):
        raise ThrustCurveError(f"{file}: 'table' needs reverse and forward thrust rows")
    if not (w[below][-1] < w_lo <= neutral <= w_hi < w[above][0]):
        raise ThrustCurveError(
            f"{file}: 'dead_band_us' [{w_lo}, {w_hi}] must hold the 0 N row ({neutral} us) and "
            "no row with thrust"
        )
    reverse = np.vstack((np.append(w[below], w_lo), np.append(u[below], 0.0)))
    forward = np.vstack((np.insert(w[above], 0, w_hi), np.insert(u[above], 0, 0.0)))
    return ThrustCurve(reverse, forward, float(neutral))


@functools.cache
def default_thrust_curve() -> ThrustCurve:
    """:func:`load_thrust_curve` of the default table, read once per process."""
    return load_thrust_curve()
