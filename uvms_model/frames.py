"""Frame conventions of the model and the rotation helpers it uses (MATH.md section 0).

The model lives in NED (world, frame id ``map_ned``) and FSD = forward-starboard-down (vehicle
body, ``base_link_fsd``; FSD is Fossen's FRD), with ZYX Euler angles eta2 = [phi, theta, psi]
(roll, pitch, yaw, rad) and R = R_B^I = Rz(psi) Ry(theta) Rx(phi) mapping body vectors to world
vectors. ROS tools (REP-103/105) expect ENU (world) and FLU (body); the conversions here are used
only at the edges:

* world vectors (positions, world velocities, forces): v_enu = R_ENU<-NED v_ned = [y, x, -z]
* body vectors (velocity, angular rate, force, torque): v_flu = diag(1, -1, -1) v_fsd
* attitudes: R_enu = R_ENU<-NED R_ned R_FSD<-FLU, and the same product for quaternions

Both constant maps are 180-degree rotations, hence symmetric and their own inverses.

Quaternions use the ROS order (x, y, z, w), Hamilton convention, R(q1 q2) = R(q1) R(q2).
Units: metres, radians, m/s, rad/s. Every function accepts a leading batch shape ``...``.

Library math where it is not slower: a single rotation (the per-step case) goes to Pinocchio
(pin.rpy, pin.Quaternion, pin.exp3_quat, pin.skew). Measured in one process against the former
numpy/scalar code (µs per call, a loaded 2-core machine): rotation_from_rpy 4.8 -> 0.6,
rpy_from_rotation 12.7 -> 3.1, quaternion_from_rotation 5.1 -> 4.2, rotation_from_quaternion
22 -> 2.9, quaternion_multiply 43 -> 5.5, skew 5.2 -> 0.4, quaternion_from_rotation_vector
23 -> 0.4. A batch (the analysis of a recorded run) stays vectorised numpy, kept because it is
faster: against scipy.spatial.transform.Rotation on 1000 rotations numpy was 5-15x faster for
rpy -> matrix and matrix -> rpy and 2-3x for matrix -> quaternion; scipy was faster only for
quaternion -> matrix, not enough to import scipy (seconds under load) in every process.
"""

import math
from typing import Final

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

R_ENU_FROM_NED: Final[NDArray[np.float64]] = np.array(
    [[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]]
)
R_FSD_FROM_FLU: Final[NDArray[np.float64]] = np.diag([1.0, -1.0, -1.0])
R_ENU_FROM_NED.setflags(write=False)
R_FSD_FROM_FLU.setflags(write=False)

# The same two maps as unit quaternions (x, y, z, w): 180 deg about (1, 1, 0)/sqrt(2) and about x.
_Q_ENU_FROM_NED: Final = np.array([np.sqrt(0.5), np.sqrt(0.5), 0.0, 0.0])
_Q_FSD_FROM_FLU: Final = np.array([1.0, 0.0, 0.0, 0.0])
_Q_CONJUGATE: Final = np.array([-1.0, -1.0, -1.0, 1.0])

# Below this |cos(theta)| (about 0.06 mdeg from +-90 deg) roll and yaw are not separable.
_GIMBAL_LOCK_COS: Final = 1e-9
_QUATERNION_NORM_MIN: Final = 1e-12


class FrameError(ValueError):
    """An array handed to a frame or rotation function has the wrong shape or value."""


def _vectors(a: ArrayLike, size: int, name: str, where: str) -> NDArray[np.float64]:
    array = np.asarray(a, dtype=float)
    if array.ndim == 0 or array.shape[-1] != size:
        raise FrameError(f"{where}: {name} must have shape (..., {size}), got {array.shape}")
    return array


def _matrices(a: ArrayLike, name: str, where: str) -> NDArray[np.float64]:
    array = np.asarray(a, dtype=float)
    if array.ndim < 2 or array.shape[-2:] != (3, 3):
        raise FrameError(f"{where}: {name} must have shape (..., 3, 3), got {array.shape}")
    return array


# --- NED/FSD <-> ENU/FLU -------------------------------------------------------------------------


def ned_to_enu(v_ned: ArrayLike) -> NDArray[np.float64]:
    """World vector (position, velocity, force) NED -> ENU: (..., 3) -> (..., 3) = [y, x, -z]."""
    v = _vectors(v_ned, 3, "v_ned", "ned_to_enu")
    return v @ R_ENU_FROM_NED.T


def enu_to_ned(v_enu: ArrayLike) -> NDArray[np.float64]:
    """World vector ENU -> NED: (..., 3) -> (..., 3) = [y, x, -z] (the map is an involution)."""
    v = _vectors(v_enu, 3, "v_enu", "enu_to_ned")
    return v @ R_ENU_FROM_NED


def fsd_to_flu(v_fsd: ArrayLike) -> NDArray[np.float64]:
    """Body vector (velocity, angular rate, force, torque) FSD -> FLU: (..., 3) -> (..., 3)."""
    v = _vectors(v_fsd, 3, "v_fsd", "fsd_to_flu")
    return v @ R_FSD_FROM_FLU


def flu_to_fsd(v_flu: ArrayLike) -> NDArray[np.float64]:
    """Body vector from FLU to FSD: (..., 3) -> (..., 3) = diag(1, -1, -1) v."""
    v = _vectors(v_flu, 3, "v_flu", "flu_to_fsd")
    return v @ R_FSD_FROM_FLU.T


def twist_fsd_to_flu(nu_fsd: ArrayLike) -> NDArray[np.float64]:
    """Body twist nu = [u v w p q r] (or wrench [X Y Z K M N]) FSD -> FLU: (..., 6) -> (..., 6).

    Both halves map with diag(1, -1, -1); the reference point (body origin) is unchanged.
    """
    nu = _vectors(nu_fsd, 6, "nu_fsd", "twist_fsd_to_flu")
    return np.concatenate((fsd_to_flu(nu[..., :3]), fsd_to_flu(nu[..., 3:])), axis=-1)


def twist_flu_to_fsd(nu_flu: ArrayLike) -> NDArray[np.float64]:
    """Body twist (or wrench) from FLU to FSD: (..., 6) -> (..., 6)."""
    nu = _vectors(nu_flu, 6, "nu_flu", "twist_flu_to_fsd")
    return np.concatenate((flu_to_fsd(nu[..., :3]), flu_to_fsd(nu[..., 3:])), axis=-1)


def rotation_ned_fsd_to_enu_flu(R_ned: ArrayLike) -> NDArray[np.float64]:
    """Attitude R_ned (FSD -> NED) as R_enu (FLU -> ENU): (..., 3, 3) -> (..., 3, 3)."""
    R = _matrices(R_ned, "R_ned", "rotation_ned_fsd_to_enu_flu")
    return R_ENU_FROM_NED @ R @ R_FSD_FROM_FLU


def rotation_enu_flu_to_ned_fsd(R_enu: ArrayLike) -> NDArray[np.float64]:
    """Attitude R_enu (FLU -> ENU) as R_ned (FSD -> NED): (..., 3, 3) -> (..., 3, 3)."""
    R = _matrices(R_enu, "R_enu", "rotation_enu_flu_to_ned_fsd")
    return R_ENU_FROM_NED.T @ R @ R_FSD_FROM_FLU.T


def quaternion_ned_fsd_to_enu_flu(q_ned: ArrayLike) -> NDArray[np.float64]:
    """Attitude quaternion (x, y, z, w) of FSD in NED as FLU in ENU: (..., 4) -> (..., 4).

    q_enu = q_ENU<-NED q_ned q_FSD<-FLU; the norm and sign of q_ned are carried through, so the
    inverse conversion returns q_ned exactly (not just up to sign).
    """
    q = _vectors(q_ned, 4, "q_ned", "quaternion_ned_fsd_to_enu_flu")
    return quaternion_multiply(quaternion_multiply(_Q_ENU_FROM_NED, q), _Q_FSD_FROM_FLU)


def quaternion_enu_flu_to_ned_fsd(q_enu: ArrayLike) -> NDArray[np.float64]:
    """Attitude quaternion (x, y, z, w) of FLU in ENU as FSD in NED: (..., 4) -> (..., 4)."""
    q = _vectors(q_enu, 4, "q_enu", "quaternion_enu_flu_to_ned_fsd")
    q_ned_from_enu = _Q_ENU_FROM_NED * _Q_CONJUGATE
    q_flu_from_fsd = _Q_FSD_FROM_FLU * _Q_CONJUGATE
    return quaternion_multiply(quaternion_multiply(q_ned_from_enu, q), q_flu_from_fsd)


# --- rotation helpers ----------------------------------------------------------------------------


def skew(a: ArrayLike) -> NDArray[np.float64]:
    """Cross-product matrix S(a), S(a) b = a x b: (..., 3) -> (..., 3, 3)."""
    a = _vectors(a, 3, "a", "skew")
    if a.shape == (3,):
        return pin.skew(a)
    S = np.zeros(a.shape + (3,))
    S[..., 0, 1], S[..., 0, 2] = -a[..., 2], a[..., 1]
    S[..., 1, 0], S[..., 1, 2] = a[..., 2], -a[..., 0]
    S[..., 2, 0], S[..., 2, 1] = -a[..., 1], a[..., 0]
    return S


def rotation_from_rpy(rpy: ArrayLike) -> NDArray[np.float64]:
    """R = Rz(psi) Ry(theta) Rx(phi) of rpy = [phi, theta, psi] (rad): (..., 3) -> (..., 3, 3)."""
    rpy = _vectors(rpy, 3, "rpy", "rotation_from_rpy")
    if rpy.shape == (3,):
        return pin.rpy.rpyToMatrix(rpy)
    cf, sf = np.cos(rpy[..., 0]), np.sin(rpy[..., 0])
    ct, st = np.cos(rpy[..., 1]), np.sin(rpy[..., 1])
    cp, sp = np.cos(rpy[..., 2]), np.sin(rpy[..., 2])
    R = np.empty(rpy.shape + (3,))
    R[..., 0, 0] = cp * ct
    R[..., 0, 1] = cp * st * sf - sp * cf
    R[..., 0, 2] = cp * st * cf + sp * sf
    R[..., 1, 0] = sp * ct
    R[..., 1, 1] = sp * st * sf + cp * cf
    R[..., 1, 2] = sp * st * cf - cp * sf
    R[..., 2, 0] = -st
    R[..., 2, 1] = ct * sf
    R[..., 2, 2] = ct * cf
    return R


def rpy_from_rotation(R: ArrayLike) -> NDArray[np.float64]:
    """ZYX Euler angles [phi, theta, psi] of R: (..., 3, 3) -> (..., 3).

    Ranges: phi, psi in (-pi, pi], theta in [-pi/2, pi/2]. At gimbal lock (|cos theta| < 1e-9)
    only phi - psi (theta = +90 deg) or phi + psi (theta = -90 deg) is defined: psi is set to 0 and
    phi carries the whole angle, so rotation_from_rpy(rpy_from_rotation(R)) == R still holds.
    """
    R = _matrices(R, "R", "rpy_from_rotation")
    if R.shape == (3, 3) and np.hypot(R[0, 0], R[1, 0]) >= _GIMBAL_LOCK_COS:
        return pin.rpy.matrixToRpy(R)
    cos_theta = np.hypot(R[..., 0, 0], R[..., 1, 0])
    theta = np.arctan2(-R[..., 2, 0], cos_theta)
    locked = cos_theta < _GIMBAL_LOCK_COS
    phi = np.where(
        locked,
        np.arctan2(-R[..., 1, 2], R[..., 1, 1]),
        np.arctan2(R[..., 2, 1], R[..., 2, 2]),
    )
    psi = np.where(locked, 0.0, np.arctan2(R[..., 1, 0], R[..., 0, 0]))
    return np.stack((phi, theta, psi), axis=-1)


def quaternion_from_rotation(R: ArrayLike) -> NDArray[np.float64]:
    """Unit quaternion (x, y, z, w) of rotation matrix R, with w >= 0: (..., 3, 3) -> (..., 4).

    Shepperd's method (largest of trace and diagonal as pivot), stable for every rotation: for
    one matrix Eigen's (pin.Quaternion), for a batch vectorised here. R is assumed orthonormal;
    a slightly non-orthonormal R gives a normalised nearby quaternion.
    """
    R = _matrices(R, "R", "quaternion_from_rotation")
    if R.shape == (3, 3):
        quaternion = pin.Quaternion(R)
        quaternion.normalize()
        q = quaternion.coeffs()
        return -q if q[3] < 0.0 else q
    batch = R.shape[:-2]
    m = R.reshape(-1, 3, 3)
    diagonal = np.diagonal(m, axis1=-2, axis2=-1)
    trace = diagonal.sum(axis=-1)
    pivot = np.argmax(np.concatenate((diagonal, trace[:, None]), axis=-1), axis=-1)
    q = np.empty((m.shape[0], 4))

    rows = np.flatnonzero(pivot == 3)
    q[rows, 0] = m[rows, 2, 1] - m[rows, 1, 2]
    q[rows, 1] = m[rows, 0, 2] - m[rows, 2, 0]
    q[rows, 2] = m[rows, 1, 0] - m[rows, 0, 1]
    q[rows, 3] = 1.0 + trace[rows]

    rows = np.flatnonzero(pivot != 3)
    i = pivot[rows]
    j = (i + 1) % 3
    k = (j + 1) % 3
    q[rows, i] = 1.0 - trace[rows] + 2.0 * m[rows, i, i]
    q[rows, j] = m[rows, j, i] + m[rows, i, j]
    q[rows, k] = m[rows, k, i] + m[rows, i, k]
    q[rows, 3] = m[rows, k, j] - m[rows, j, k]

    q /= np.linalg.norm(q, axis=-1, keepdims=True)
    q *= np.where(q[:, 3:] < 0.0, -1.0, 1.0)
    return q.reshape(batch + (4,))


def rotation_from_quaternion(q: ArrayLike) -> NDArray[np.float64]:
    """Rotation matrix of quaternion q = (x, y, z, w), normalised first: (..., 4) -> (..., 3, 3).

    Raises FrameError if q is not finite or has (near) zero norm.
    """
    q = _vectors(q, 4, "q", "rotation_from_quaternion")
    if q.shape == (4,):
        x, y, z, w = q.tolist()
        norm_1 = math.sqrt(x * x + y * y + z * z + w * w)
        if math.isfinite(norm_1) and norm_1 >= _QUATERNION_NORM_MIN:
            quaternion = pin.Quaternion(w, x, y, z)
            quaternion.normalize()
            return quaternion.toRotationMatrix()
    norm = np.linalg.norm(q, axis=-1, keepdims=True)
    if not np.all(np.isfinite(norm)) or np.any(norm < _QUATERNION_NORM_MIN):
        raise FrameError(
            "rotation_from_quaternion: q must be finite with a non-zero norm, "
            f"got norms {norm[..., 0]}"
        )
    u = q / norm
    x, y, z, w = u[..., 0], u[..., 1], u[..., 2], u[..., 3]
    R = np.empty(q.shape[:-1] + (3, 3))
    R[..., 0, 0] = 1.0 - 2.0 * (y * y + z * z)
    R[..., 0, 1] = 2.0 * (x * y - z * w)
    R[..., 0, 2] = 2.0 * (x * z + y * w)
    R[..., 1, 0] = 2.0 * (x * y + z * w)
    R[..., 1, 1] = 1.0 - 2.0 * (x * x + z * z)
    R[..., 1, 2] = 2.0 * (y * z - x * w)
    R[..., 2, 0] = 2.0 * (x * z - y * w)
    R[..., 2, 1] = 2.0 * (y * z + x * w)
    R[..., 2, 2] = 1.0 - 2.0 * (x * x + y * y)
    return R


def quaternion_multiply(q1: ArrayLike, q2: ArrayLike) -> NDArray[np.float64]:
    """Hamilton product q1 q2 in (x, y, z, w) order: (..., 4) x2 -> (..., 4).

    R(q1 q2) = R(q1) R(q2); the inputs are not normalised.
    """
    q1 = _vectors(q1, 4, "q1", "quaternion_multiply")
    q2 = _vectors(q2, 4, "q2", "quaternion_multiply")
    if q1.shape == q2.shape == (4,):
        (x1, y1, z1, w1), (x2, y2, z2, w2) = q1.tolist(), q2.tolist()
        return (pin.Quaternion(w1, x1, y1, z1) * pin.Quaternion(w2, x2, y2, z2)).coeffs()
    v1, w1 = q1[..., :3], q1[..., 3:]
    v2, w2 = q2[..., :3], q2[..., 3:]
    v = w1 * v2 + w2 * v1 + np.cross(v1, v2)
    w = w1 * w2 - np.sum(v1 * v2, axis=-1, keepdims=True)
    return np.concatenate((v, w), axis=-1)


def quaternion_from_rotation_vector(phi: ArrayLike) -> NDArray[np.float64]:
    """Unit quaternion (x, y, z, w) of the rotation vector phi: (..., 3) -> (..., 4).

    The rotation by |phi| rad about phi / |phi| (the exponential map), exact for every angle and
    smooth through phi = 0; w >= 0 for |phi| <= pi.
    """
    phi = _vectors(phi, 3, "phi", "quaternion_from_rotation_vector")
    if phi.shape == (3,):
        return pin.exp3_quat(phi)
    angle = np.linalg.norm(phi, axis=-1, keepdims=True)
    # sin(angle / 2) / angle, written with np.sinc(x) = sin(pi x) / (pi x) to stay finite at 0
    vector = 0.5 * np.sinc(angle / (2.0 * np.pi)) * phi
    return np.concatenate((vector, np.cos(0.5 * angle)), axis=-1)


def orientation_error(R: ArrayLike, R_d: ArrayLike) -> NDArray[np.float64]:
    """Siciliano's e_o = 1/2 (n x n_d + s x s_d + a x a_d) in the world frame.

    Shapes: R, R_d (..., 3, 3) -> (..., 3).

    R = [n s a] is the actual and R_d the desired attitude (columns in the world frame).
    e_o = sin(angle) * axis of the rotation R_d R^T (expressed in the world frame), so it equals
    the rotation vector to first order; it is not monotonic beyond 90 deg and vanishes again at
    180 deg (pin.log3(R_d R^T) is the rotation vector where large errors can occur).
    """
    R = _matrices(R, "R", "orientation_error")
    R_d = _matrices(R_d, "R_d", "orientation_error")
    # Σ_i (R e_i) × (R_d e_i) = vee(R_d Rᵀ − R R_dᵀ): one product instead of three crosses.
    A = R_d @ np.swapaxes(R, -1, -2)
    if A.shape == (3, 3):  # one pair (the per-step case): the same numbers without np.stack
        (_, a01, a02), (a10, _, a12), (a20, a21, _) = A.tolist()
        return np.array((0.5 * (a21 - a12), 0.5 * (a02 - a20), 0.5 * (a10 - a01)))
    return 0.5 * np.stack(
        (A[..., 2, 1] - A[..., 1, 2], A[..., 0, 2] - A[..., 2, 0], A[..., 1, 0] - A[..., 0, 1]),
        axis=-1,
    )
