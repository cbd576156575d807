"""Run metrics (ARCHITECTURE.md 6, MATH.md 7.4) from time series, whatever recorded them.

The same function serves the library closed loop and the bags of the node graph: its input is a
:class:`RunRecord` of arrays sampled once per control period. Units are SI, angles in degrees where
the key says so. Definitions:

* EE position error e_p = p_d − p (NED), RMS / max / final of ‖e_p‖; orientation error ‖e_o‖ with
  e_o the rotation-matrix error of MATH.md 1.2, RMS.
* Vehicle roll and pitch: ZYX Euler angles of R_B^I; pitch at 15 s and 30 s is the sample nearest
  that time (absent when the run is shorter).
* Joint limits: time with any joint outside [q_min, q_max] [s]; the smallest distance to a limit
  over the run [rad] (negative when violated).
* Energy ∫ |τᵀζ| dt [J] with the commanded τ and the measured ζ (rectangle rule at the control
  period); chattering Σ_k ‖τ_{k+1} − τ_k‖₁ (control_total_variation).
* Thruster saturation: fraction of control periods in which any thruster was at its limit.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from uvms_model.frames import orientation_error, rotation_from_quaternion, rpy_from_rotation


@dataclass(frozen=True)
class RunRecord:
    """Time series of one run, K samples at the control period.

    t (K,) [s]; p_ee (K, 3), R_ee (K, 3, 3): EE pose; p_d (K, 3), R_d (K, 3, 3): desired EE pose;
    quat (K, 4) xyzw: vehicle attitude; zeta (K, 6+n); q (K, n); tau (K, 6+n) commanded;
    thruster_saturated (K,) bool or None when unknown (a real vehicle without that topic).
    """

    t: np.ndarray
    p_ee: np.ndarray
    R_ee: np.ndarray
    p_d: np.ndarray
    R_d: np.ndarray
    quat: np.ndarray
    zeta: np.ndarray
    q: np.ndarray
    tau: np.ndarray
    thruster_saturated: np.ndarray | None


def _at(t: np.ndarray, values: np.ndarray, when: float) -> float | None:
    if t.size == 0 or when > t[-1] + 1e-9:
        return None
    return float(values[int(np.argmin(np.abs(t - when)))])


def compute_metrics(
    record: RunRecord, q_min: np.ndarray, q_max: np.ndarray, dt: float
) -> dict[str, float | int | None]:
    """The metrics of ARCHITECTURE.md 6 that depend on the time series (not on wall time)."""
    e_p = np.linalg.norm(record.p_d - record.p_ee, axis=1)
    e_o = np.linalg.norm(orientation_error(record.R_ee, record.R_d), axis=1)
    rpy = np.degrees(rpy_from_rotation(rotation_from_quaternion(record.quat)))
    outside = np.any((record.q < q_min) | (record.q > q_max), axis=1)
    margin = np.minimum(record.q - q_min, q_max - record.q)
    power = np.abs(np.einsum("ki,ki->k", record.tau, record.zeta))
    saturation = (
        None if record.thruster_saturated is None else float(np.mean(record.thruster_saturated))
    )
    return {
        "duration_s": float(record.t[-1] - record.t[0]) if record.t.size else 0.0,
        "ee_position_error_rms_m": float(np.sqrt(np.mean(e_p**2))),
        "ee_position_error_max_m": float(np.max(e_p)),
        "ee_position_error_final_m": float(e_p[-1]),
        "ee_orientation_error_rms_rad": float(np.sqrt(np.mean(e_o**2))),
        "vehicle_pitch_max_abs_deg": float(np.max(np.abs(rpy[:, 1]))),
        "vehicle_pitch_at_15s_deg": _at(record.t, rpy[:, 1], 15.0),
        "vehicle_pitch_at_30s_deg": _at(record.t, rpy[:, 1], 30.0),
        "vehicle_roll_max_abs_deg": float(np.max(np.abs(rpy[:, 0]))),
        "joint_limit_violation_s": float(np.count_nonzero(outside) * dt),
        "joint_limit_margin_min_rad": float(np.min(margin)),
        "energy_J": float(np.sum(power) * dt),
        "control_total_variation": float(np.sum(np.abs(np.diff(record.tau, axis=0)))),
        "thruster_saturation_fraction": saturation,
        "steps": int(record.t.size),
    }
