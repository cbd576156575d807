"""Message <-> numpy conversions of every topic payload, with the contract checked both ways.

One pair per payload (the topics, frames and units are in msg_defs/topics.py):

* ``odometry`` + ``joint_states`` <-> UvmsState: Odometry pose = p [m] and quat (x, y, z, w) of
  R_B^I, both in map_ned; Odometry twist = ν = [u v w p q r] [m/s, rad/s] in base_link_fsd;
  JointState position q [rad], velocity q̇ [rad/s], effort = applied τ_q [N m] or empty.
* ``planner/vehicle_reference`` + ``planner/joint_reference`` + ``planner/ee_reference`` <->
  ControlReference: the same layout for (p_r, quat_r, ν_r) and (q_r, q̇_r); the EE reference
  Odometry carries p_d [m] and R_d (as a quaternion) in map_ned and ẋ_d = [ṗ_d; ω_d] in map_ned
  axes (child_frame_id map_ned). ζ_r = [ν_r; q̇_r].
* ``controller/wrench`` + ``controller/joint_effort`` <-> τ (6+n,) = [τ_v (FSD body wrench [N,
  N m]); τ_q [N m]].
* ``plant/ee_pose`` <-> (p_ee [m], R_ee (3, 3)) in map_ned; ``plant/disturbance`` <-> the body
  wrench (6,) [N, N m] in base_link_fsd; ``plant/thrusters`` <-> u (k,) [N] in effort.
* ``/clock`` <-> t [s].
* ``planner/internals``, ``controller/internals`` <-> named values, as sensor_msgs/JointState:
  value names in ``name``, values in ``position``, velocity and effort empty, no frame_id.
  JointState is chosen over std_msgs/Float64MultiArray because it is stamped (in lockstep the
  analysis aligns a step's internals with its state by the exact stamp t_k, not by arrival time)
  and names each value in a field meant for names (MultiArrayDimension labels name array axes);
  diagnostic_msgs/KeyValue would turn every float into a string. A vector is flattened with
  indexed names, e.g. ``s[0]``, ``s[1]``.

Frames on the wire (WireFrames): the bridge topics (``odometry``, ``controller/wrench``) are
written and read in the driver's convention. ``ned`` (NED_WIRE, the default) is the contract's
own, map_ned / base_link_fsd. ``enu`` is REP-103, what mavros and most drivers publish: the pose
of the FLU body (x forward, y left, z up) in an ENU world (x east, y north, z up), the twist and
the wrench in FLU, converted here and only here with uvms_model.frames (p_enu = [y, x, -z] of
p_ned, R_enu = R_ENU<-NED R_ned R_FSD<-FLU, body vectors diag(1, -1, -1)); the frame ids are the
WireFrames' names (e.g. ``odom`` and ``base_link``). The planner's references, the internals and
the ground truth stay NED/FSD: they never leave the graph.

Time: a stamp is integer nanoseconds (builtin_interfaces/Time). seconds_to_stamp rounds t * 1e9 to
the nearest integer, so t_k = k dt gives exactly k dt_ns and a float read back with
stamp_to_seconds converts to the same nanoseconds again (exact for |t| below about 2^51 ns, 26
days). Every ``stamp`` argument is either seconds (float) or a Time, which is copied unchanged:
pass the incoming header.stamp on to answer a step with its own stamp, whatever its size.

Joint arrays are written in the order of ``joint_names`` and read back by name, so a publisher may
order them differently or carry more joints; a missing or repeated name is an error.

Checks: every ``*_from_*`` rejects non-finite values, wrong array lengths, missing joint names, a
zero, non-finite or non-unit (beyond 1e-3) quaternion and wrong frame ids; every ``*_to_*``
rejects non-finite or wrongly sized input (a node never publishes NaN). Both raise MessageError,
whose text is ``"<topic>: <field>: <problem>"``. Read quaternions are normalised.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Final

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import Point, Pose, PoseStamped, Quaternion, Vector3, Wrench, WrenchStamped
from nav_msgs.msg import Odometry
from numpy.typing import ArrayLike, NDArray
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, MultiArrayDimension

from uvms_model.frames import (
    enu_to_ned,
    ned_to_enu,
    quaternion_enu_flu_to_ned_fsd,
    quaternion_from_rotation,
    quaternion_ned_fsd_to_enu_flu,
    rotation_from_quaternion,
    twist_flu_to_fsd,
    twist_fsd_to_flu,
)
from uvms_model.reference import ControlReference
from uvms_model.state import UvmsState

from .topics import (
    BODY_FRAME,
    CLOCK,
    DISTURBANCE,
    EE_POSE,
    EE_REFERENCE,
    JOINT_EFFORT_COMMAND,
    JOINT_REFERENCE,
    JOINT_STATES,
    ODOMETRY,
    THRUSTERS,
    VEHICLE_REFERENCE,
    WORLD_FRAME,
    WRENCH_COMMAND,
    Topic,
)

Stamp = float | Time
"""A message time: seconds (float) or a builtin_interfaces/Time (copied exactly)."""

NANOSECONDS_PER_SECOND: Final = 1_000_000_000
QUATERNION_NORM_TOLERANCE: Final = 1e-3
ROTATION_TOLERANCE: Final = 1e-6
_EYE3: Final = np.eye(3)
_INT32_MIN: Final = -(2**31)
_INT32_MAX: Final = 2**31 - 1
_XYZ: Final = ("x", "y", "z")
_INTEGER: Final = (int, np.integer)
_REAL: Final = (int, float, np.integer, np.floating)
_XYZW: Final = ("x", "y", "z", "w")


CONVENTIONS: Final = ("ned", "enu")
"""Frame conventions on the wire: the contract's NED/FSD, or REP-103 ENU/FLU."""


@dataclass(frozen=True)
class WireFrames:
    """The convention (``ned`` or ``enu``) of the bridge topics and their frame ids: ``world``
    the header.frame_id of ``odometry``, ``body`` its child_frame_id and the frame of
    ``controller/wrench``."""

    convention: str = "ned"
    world: str = WORLD_FRAME
    body: str = BODY_FRAME

    def __post_init__(self) -> None:
        if self.convention not in CONVENTIONS:
            raise ValueError(
                f"frame convention {self.convention!r}: expected one of {', '.join(CONVENTIONS)}"
            )
        if not (self.world and self.body):
            raise ValueError("frame ids: the world and body frame names must not be empty")

    @property
    def enu(self) -> bool:
        return self.convention == "enu"

    def name(self, contract_frame: str | None) -> str | None:
        """The wire name of a contract frame id (map_ned -> world, base_link_fsd -> body)."""
        return {WORLD_FRAME: self.world, BODY_FRAME: self.body}.get(contract_frame, contract_frame)


NED_WIRE: Final = WireFrames()
"""The contract's own frames (map_ned, base_link_fsd): no conversion."""


class MessageError(ValueError):
    """A message, or an array about to become one, breaks the topic contract.

    The text is ``"<topic>: <field>: <problem>"``, e.g. ``"odometry: pose.pose.orientation:
    quaternion norm 0 (must be 1 within 0.001)"``.
    """

    def __init__(self, topic: str, field: str, problem: str):
        super().__init__(f"{topic}: {field}: {problem}")
        self.topic, self.field, self.problem = topic, field, problem


# --- time ----------------------------------------------------------------------------------------


def seconds_to_stamp(t: float) -> Time:
    """Time of t [s], rounded to the nearest nanosecond (round(t * 1e9), exact for t = k dt)."""
    return nanoseconds_to_stamp(_nanoseconds_of_seconds(t, "stamp", "t"))


def stamp_to_seconds(stamp: Time) -> float:
    """t [s] of a Time: its integer nanoseconds / 1e9, correctly rounded."""
    return stamp_to_nanoseconds(stamp) / NANOSECONDS_PER_SECOND


def nanoseconds_to_stamp(ns: int) -> Time:
    """Time of an integer number of nanoseconds (sec may be negative, nanosec in [0, 1e9))."""
    if isinstance(ns, bool) or not isinstance(ns, _INTEGER):
        raise MessageError("stamp", "ns", f"expected an integer, got {ns!r}")
    sec, nanosec = divmod(int(ns), NANOSECONDS_PER_SECOND)
    if not _INT32_MIN <= sec <= _INT32_MAX:
        raise MessageError("stamp", "sec", f"{sec} s is outside the int32 range of a Time")
    return Time(sec=sec, nanosec=nanosec)


def stamp_to_nanoseconds(stamp: Time) -> int:
    """Integer nanoseconds sec * 1e9 + nanosec of a Time (nanosec must be below 1e9)."""
    return _nanoseconds_of_stamp(stamp, "stamp", "stamp")


def clock_msg(t: Stamp) -> Clock:
    """/clock message of the simulated time t [s] (or a Time)."""
    return Clock(clock=_stamp(t, CLOCK.name))


def clock_from_msg(msg: Clock) -> float:
    """Simulated time t [s] of a /clock message."""
    return _nanoseconds_of_stamp(msg.clock, CLOCK.name, "clock") / NANOSECONDS_PER_SECOND


# --- odometry + joint_states <-> UvmsState -------------------------------------------------------


def state_to_messages(
    state: UvmsState,
    joint_names: Sequence[str],
    stamp: Stamp,
    effort: ArrayLike | None = None,
    frames: WireFrames = NED_WIRE,
) -> tuple[Odometry, JointState]:
    """(``odometry``, ``joint_states``) of a measured state at ``stamp``.

    joint_names (n,) name state.q in order; effort (n,) [N m] is the applied joint torque, or
    None for an empty effort array; the odometry in the ``frames`` convention.
    """
    names = _names(joint_names, JOINT_STATES.name, "joint_names")
    n = len(names)
    p = _vector(state.p, 3, ODOMETRY.name, "p")
    quat = _unit_quaternion(state.quat, ODOMETRY.name, "quat")
    nu = _vector(state.nu, 6, ODOMETRY.name, "nu")
    if frames.enu:
        p, quat, nu = ned_to_enu(p), quaternion_ned_fsd_to_enu_flu(quat), twist_fsd_to_flu(nu)
    odometry = _odometry_msg(ODOMETRY, stamp, p, quat, nu, frames)
    joints = _joint_state_msg(
        names,
        _stamp(stamp, JOINT_STATES.name),
        position=_vector(state.q, n, JOINT_STATES.name, "q"),
        velocity=_vector(state.q_dot, n, JOINT_STATES.name, "q_dot"),
        effort=None if effort is None else _vector(effort, n, JOINT_STATES.name, "effort"),
    )
    return odometry, joints


def state_from_messages(
    odometry: Odometry,
    joints: JointState,
    joint_names: Sequence[str],
    frames: WireFrames = NED_WIRE,
) -> UvmsState:
    """UvmsState of an ``odometry`` and a ``joint_states`` message; q, q̇ in joint_names order.

    The effort of joint_states is not part of the state and is not read. The caller pairs the two
    messages (in lockstep they carry the same stamp).
    """
    p, quat, nu = vehicle_from_odometry(odometry, frames)
    q, q_dot = joints_from_msg(joints, joint_names)
    return UvmsState(p=p, quat=quat, q=q, nu=nu, q_dot=q_dot)


def vehicle_from_odometry(
    odometry: Odometry, frames: WireFrames = NED_WIRE
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """(p (3,) NED [m], unit quat (4,) xyzw, ν (6,) FSD) of an ``odometry`` message alone (real
    time: odometry and joint states come from different drivers with stamps of their own), the
    message in the ``frames`` convention."""
    p, quat, nu = _odometry_from_msg(odometry, ODOMETRY, frames)
    if frames.enu:
        return enu_to_ned(p), quaternion_enu_flu_to_ned_fsd(quat), twist_flu_to_fsd(nu)
    return p, quat, nu


def joints_from_msg(
    joints: JointState, joint_names: Sequence[str]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(q, q̇) (n,) of a ``joint_states`` message alone, in joint_names order."""
    q, q_dot = _joint_fields(joints, joint_names, JOINT_STATES.name, ("position", "velocity"))
    return q, q_dot


# --- planner references <-> ControlReference -----------------------------------------------------


def reference_to_messages(
    reference: ControlReference, joint_names: Sequence[str], stamp: Stamp
) -> tuple[Odometry, JointState, Odometry]:
    """(``planner/vehicle_reference``, ``planner/joint_reference``, ``planner/ee_reference``).

    vehicle_reference: pose (p_r, quat_r) in map_ned, twist ν_r = ζ_r[:6] in base_link_fsd;
    joint_reference: position q_r, velocity q̇_r = ζ_r[6:] in joint_names order; ee_reference:
    pose (p_d, R_d) and twist v_d = [ṗ_d; ω_d], all in map_ned.
    """
    names = _names(joint_names, JOINT_REFERENCE.name, "joint_names")
    n = len(names)
    zeta_r = _vector(reference.zeta_r, 6 + n, VEHICLE_REFERENCE.name, "zeta_r")
    vehicle = _odometry_msg(
        VEHICLE_REFERENCE,
        stamp,
        _vector(reference.p_r, 3, VEHICLE_REFERENCE.name, "p_r"),
        _unit_quaternion(reference.quat_r, VEHICLE_REFERENCE.name, "quat_r"),
        zeta_r[:6],
    )
    joints = _joint_state_msg(
        names,
        _stamp(stamp, JOINT_REFERENCE.name),
        position=_vector(reference.q_r, n, JOINT_REFERENCE.name, "q_r"),
        velocity=zeta_r[6:],
    )
    ee = _odometry_msg(
        EE_REFERENCE,
        stamp,
        _vector(reference.p_d, 3, EE_REFERENCE.name, "p_d"),
        _quaternion_of_rotation(reference.R_d, EE_REFERENCE.name, "R_d"),
        _vector(reference.v_d, 6, EE_REFERENCE.name, "v_d"),
    )
    return vehicle, joints, ee


def reference_from_messages(
    vehicle_reference: Odometry,
    joint_reference: JointState,
    ee_reference: Odometry,
    joint_names: Sequence[str],
) -> ControlReference:
    """ControlReference of the three planner messages; q_r, q̇_r in joint_names order."""
    p_r, quat_r, nu_r = _odometry_from_msg(vehicle_reference, VEHICLE_REFERENCE)
    q_r, q_dot_r = _joint_fields(
        joint_reference, joint_names, JOINT_REFERENCE.name, ("position", "velocity")
    )
    p_d, quat_d, v_d = _odometry_from_msg(ee_reference, EE_REFERENCE)
    return ControlReference(
        zeta_r=np.concatenate([nu_r, q_dot_r]),
        p_r=p_r,
        quat_r=quat_r,
        q_r=q_r,
        p_d=p_d,
        R_d=rotation_from_quaternion(quat_d),
        v_d=v_d,
    )


# --- controller commands <-> τ -------------------------------------------------------------------


def tau_to_messages(
    tau: ArrayLike, joint_names: Sequence[str], stamp: Stamp, frames: WireFrames = NED_WIRE
) -> tuple[WrenchStamped, JointState]:
    """(``controller/wrench``, ``controller/joint_effort``) of τ (6+n,) = [τ_v (FSD); τ_q], the
    wrench in the ``frames`` convention (FLU for ``enu``)."""
    names = _names(joint_names, JOINT_EFFORT_COMMAND.name, "joint_names")
    tau = _vector(tau, 6 + len(names), WRENCH_COMMAND.name, "tau")
    tau_v = twist_fsd_to_flu(tau[:6]) if frames.enu else tau[:6]
    wrench = _wrench_msg(WRENCH_COMMAND, stamp, tau_v, frames)
    joints = _joint_state_msg(names, _stamp(stamp, JOINT_EFFORT_COMMAND.name), effort=tau[6:])
    return wrench, joints


def tau_from_messages(
    wrench: WrenchStamped,
    joint_effort: JointState,
    joint_names: Sequence[str],
    frames: WireFrames = NED_WIRE,
) -> NDArray[np.float64]:
    """τ (6+n,) = [τ_v (FSD) [N, N m]; τ_q [N m] in joint_names order] of the two commands, the
    wrench read in the ``frames`` convention."""
    return np.concatenate(
        [wrench_command_from_msg(wrench, frames), joint_effort_from_msg(joint_effort, joint_names)]
    )


def wrench_command_from_msg(
    msg: WrenchStamped, frames: WireFrames = NED_WIRE
) -> NDArray[np.float64]:
    """τ_v (6,) [N, N m] in FSD of a ``controller/wrench`` message read in ``frames``."""
    tau_v = _wrench_from_msg(msg, WRENCH_COMMAND, frames)
    return twist_flu_to_fsd(tau_v) if frames.enu else tau_v


def joint_effort_from_msg(msg: JointState, joint_names: Sequence[str]) -> NDArray[np.float64]:
    """τ_q (n,) [N m] in joint_names order of a ``controller/joint_effort`` message."""
    (tau_q,) = _joint_fields(msg, joint_names, JOINT_EFFORT_COMMAND.name, ("effort",))
    return tau_q


# --- plant ground truth --------------------------------------------------------------------------


def ee_pose_to_msg(p_ee: ArrayLike, R_ee: ArrayLike, stamp: Stamp) -> PoseStamped:
    """``plant/ee_pose`` of the EE position p_ee (3,) [m] and attitude R_ee (3, 3) in map_ned."""
    msg = PoseStamped()
    msg.header.stamp = _stamp(stamp, EE_POSE.name)
    msg.header.frame_id = EE_POSE.frame_id
    msg.pose = _pose(
        _vector(p_ee, 3, EE_POSE.name, "p_ee"),
        _quaternion_of_rotation(R_ee, EE_POSE.name, "R_ee"),
    )
    return msg


def ee_pose_from_msg(msg: PoseStamped) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(p_ee (3,) [m], R_ee (3, 3)) in map_ned of a ``plant/ee_pose`` message."""
    _check_frame(msg.header.frame_id, EE_POSE.frame_id, EE_POSE.name, "header.frame_id")
    p, quat = _pose_from_msg(msg.pose, EE_POSE.name, "pose")
    return p, rotation_from_quaternion(quat)


def wrench_to_msg(wrench: ArrayLike, stamp: Stamp) -> WrenchStamped:
    """``plant/disturbance`` of the disturbance wrench (6,) = [force [N]; torque [N m]] in FSD."""
    return _wrench_msg(DISTURBANCE, stamp, _vector(wrench, 6, DISTURBANCE.name, "wrench"))


def wrench_from_msg(msg: WrenchStamped) -> NDArray[np.float64]:
    """Disturbance wrench (6,) [N, N m] in base_link_fsd of a ``plant/disturbance`` message."""
    return _wrench_from_msg(msg, DISTURBANCE)


def thrusters_to_msg(u: ArrayLike, names: Sequence[str], stamp: Stamp) -> JointState:
    """``plant/thrusters`` of the thruster forces u (k,) [N], named by the description."""
    thruster_names = _names(names, THRUSTERS.name, "names")
    return _joint_state_msg(
        thruster_names,
        _stamp(stamp, THRUSTERS.name),
        effort=_vector(u, len(thruster_names), THRUSTERS.name, "u"),
    )


def thrusters_from_msg(msg: JointState, names: Sequence[str]) -> NDArray[np.float64]:
    """Thruster forces u (k,) [N] in the order of ``names`` of a ``plant/thrusters`` message."""
    (u,) = _joint_fields(msg, names, THRUSTERS.name, ("effort",))
    return u


def array_to_msg(values: ArrayLike, label: str, topic: str) -> Float64MultiArray:
    """A Float64MultiArray of one finite 1-D array (its single dimension named ``label``, e.g.
    ``thrusters``); ``topic`` labels errors."""
    data = _vector(values, np.size(values), topic, "data")
    msg = Float64MultiArray(data=data.tolist())
    msg.layout.dim = [MultiArrayDimension(label=label, size=data.size, stride=data.size)]
    return msg


def array_from_msg(msg: Float64MultiArray, size: int, topic: str) -> NDArray[np.float64]:
    """The values (size,) of a one-dimensional Float64MultiArray, checked finite."""
    return _finite(np.array(msg.data, dtype=float), topic, "data", size=size)


# --- internals -----------------------------------------------------------------------------------


def named_values_to_msg(
    names: Sequence[str], values: ArrayLike, stamp: Stamp, *, topic: str = "internals"
) -> JointState:
    """Internals message: ``name`` = names, ``position`` = values (len(names),), rest empty.

    ``topic`` only labels errors (``planner/internals`` or ``controller/internals``).
    """
    value_names = _names(names, topic, "names")
    return _joint_state_msg(
        value_names,
        _stamp(stamp, topic),
        position=_vector(values, len(value_names), topic, "values"),
    )


def named_values_from_msg(
    msg: JointState, *, topic: str = "internals"
) -> tuple[tuple[str, ...], NDArray[np.float64]]:
    """(names, values (len(names),)) of an internals message, in the message's order."""
    names = _names(msg.name, topic, "name")
    values = _finite(np.array(msg.position, dtype=float), topic, "position", names, len(names))
    return names, values


# --- checks --------------------------------------------------------------------------------------


def _finite(
    values: NDArray[np.float64],
    topic: str,
    field: str,
    labels: Sequence[str] | None = None,
    size: int | None = None,
) -> NDArray[np.float64]:
    """``values`` itself once it is 1-D, of ``size`` entries (if given) and all finite."""
    if values.ndim != 1 or (size is not None and values.size != size):
        expected = "a 1-D array" if size is None else f"{size} values"
        raise MessageError(topic, field, f"expected {expected}, got shape {values.shape}")
    if np.isfinite(values).all():  # the per-step case: one reduction, no index search
        return values
    i = int(np.flatnonzero(~np.isfinite(values))[0])
    where = labels[i] if labels is not None else f"index {i}"
    raise MessageError(topic, field, f"not finite ({values[i]} at {where})")


def _vector(value: ArrayLike, size: int, topic: str, field: str) -> NDArray[np.float64]:
    """A finite float copy (size,) of an input array."""
    try:
        array = np.array(value, dtype=float)
    except (TypeError, ValueError) as error:
        raise MessageError(topic, field, f"not a numeric array ({error})") from None
    return _finite(array, topic, field, size=size)


def _names(names: Sequence[str], topic: str, field: str) -> tuple[str, ...]:
    """Names as a tuple, each a non-empty string, none repeated."""
    if isinstance(names, str) or not isinstance(names, Sequence):
        raise MessageError(topic, field, f"expected a sequence of names, got {names!r}")
    try:
        return _checked_names(tuple(names), topic, field)
    except TypeError:  # an unhashable entry (a list, a dict): not a name
        raise MessageError(topic, field, f"expected non-empty strings, got {names!r}") from None


@functools.lru_cache(maxsize=64)  # a node passes the same few name lists every step
def _checked_names(result: tuple[str, ...], topic: str, field: str) -> tuple[str, ...]:
    """``result`` once each name is a non-empty string and none is repeated (else MessageError,
    which lru_cache does not keep: a bad list is checked, and refused, every time)."""
    for name in result:
        if not isinstance(name, str) or not name:
            raise MessageError(topic, field, f"expected non-empty strings, got {name!r}")
    if len(set(result)) != len(result):
        repeated = sorted({name for name in result if result.count(name) > 1})
        raise MessageError(topic, field, f"repeated names {repeated}")
    return result


def _check_frame(actual: str, expected: str | None, topic: str, field: str) -> None:
    if actual != expected:
        raise MessageError(topic, field, f"frame {actual!r}, expected {expected!r}")


def _unit_quaternion(value: ArrayLike, topic: str, field: str) -> NDArray[np.float64]:
    """A finite quaternion (4,) (x, y, z, w) of norm 1 within the tolerance, normalised."""
    quat = _vector(value, 4, topic, field)
    x, y, z, w = quat.tolist()
    norm = math.sqrt(x * x + y * y + z * z + w * w)
    if abs(norm - 1.0) > QUATERNION_NORM_TOLERANCE:
        raise MessageError(
            topic,
            field,
            f"quaternion norm {norm:.6g} (must be 1 within {QUATERNION_NORM_TOLERANCE:g})",
        )
    return quat / norm


def _quaternion_of_rotation(value: ArrayLike, topic: str, field: str) -> NDArray[np.float64]:
    """Unit quaternion (x, y, z, w), w >= 0, of a finite rotation matrix (3, 3)."""
    try:
        R = np.array(value, dtype=float)
    except (TypeError, ValueError) as error:
        raise MessageError(topic, field, f"not a numeric array ({error})") from None
    if R.shape != (3, 3):
        raise MessageError(topic, field, f"expected a (3, 3) rotation, got shape {R.shape}")
    _finite(R.ravel(), topic, field)
    error = float(np.max(np.abs(R.T @ R - _EYE3)))
    (a, b, c), (d, e, f), (g, h, i) = R.tolist()  # det by cofactors: no numpy.linalg call
    det = a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g)
    if error > ROTATION_TOLERANCE or det < 0.0:
        raise MessageError(
            topic, field, f"not a rotation (|RᵀR - I| = {error:.3g}, det = {det:.6g})"
        )
    return quaternion_from_rotation(R)


def _stamp(stamp: Stamp, topic: str) -> Time:
    """A fresh Time of seconds or a copy of a Time."""
    if isinstance(stamp, Time):
        _nanoseconds_of_stamp(stamp, topic, "header.stamp")
        return Time(sec=stamp.sec, nanosec=stamp.nanosec)
    return nanoseconds_to_stamp(_nanoseconds_of_seconds(stamp, topic, "header.stamp"))


def _nanoseconds_of_seconds(t: float, topic: str, field: str) -> int:
    if isinstance(t, bool) or not isinstance(t, _REAL):
        raise MessageError(topic, field, f"expected seconds (a number) or a Time, got {t!r}")
    if not math.isfinite(t):
        raise MessageError(topic, field, f"time not finite ({t})")
    return round(float(t) * 1e9)


def _nanoseconds_of_stamp(stamp: Time, topic: str, field: str) -> int:
    if not isinstance(stamp, Time):
        raise MessageError(topic, field, f"expected a builtin_interfaces/Time, got {stamp!r}")
    if stamp.nanosec >= NANOSECONDS_PER_SECOND:
        raise MessageError(topic, field, f"nanosec {stamp.nanosec} is not below 1e9")
    return stamp.sec * NANOSECONDS_PER_SECOND + stamp.nanosec


# --- message pieces ------------------------------------------------------------------------------


def _pose(p: NDArray[np.float64], quat: NDArray[np.float64]) -> Pose:
    px, py, pz = p.tolist()
    x, y, z, w = quat.tolist()
    return Pose(position=Point(x=px, y=py, z=pz), orientation=Quaternion(x=x, y=y, z=z, w=w))


def _pose_from_msg(
    pose: Pose, topic: str, field: str
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    position, orientation = pose.position, pose.orientation
    p = np.array([position.x, position.y, position.z])
    _finite(p, topic, f"{field}.position", _XYZ)
    quat = np.array([orientation.x, orientation.y, orientation.z, orientation.w])
    _finite(quat, topic, f"{field}.orientation", _XYZW)
    return p, _unit_quaternion(quat, topic, f"{field}.orientation")


def _vector3(v: NDArray[np.float64]) -> Vector3:
    x, y, z = v.tolist()
    return Vector3(x=x, y=y, z=z)


def _vector3_from_msg(v: Vector3, topic: str, field: str) -> NDArray[np.float64]:
    return _finite(np.array([v.x, v.y, v.z]), topic, field, _XYZ)


def _odometry_msg(
    topic: Topic,
    stamp: Stamp,
    p: NDArray[np.float64],
    quat: NDArray[np.float64],
    twist: NDArray[np.float64],
    frames: WireFrames = NED_WIRE,
) -> Odometry:
    msg = Odometry()
    msg.header.stamp = _stamp(stamp, topic.name)
    msg.header.frame_id = frames.name(topic.frame_id)
    msg.child_frame_id = frames.name(topic.child_frame_id)
    msg.pose.pose = _pose(p, quat)
    msg.twist.twist.linear = _vector3(twist[:3])
    msg.twist.twist.angular = _vector3(twist[3:])
    return msg


def _odometry_from_msg(
    msg: Odometry, topic: Topic, frames: WireFrames = NED_WIRE
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """(p (3,), unit quat (4,), twist (6,)) of an Odometry of ``topic``, frames checked."""
    _check_frame(msg.header.frame_id, frames.name(topic.frame_id), topic.name, "header.frame_id")
    child = frames.name(topic.child_frame_id)
    _check_frame(msg.child_frame_id, child, topic.name, "child_frame_id")
    p, quat = _pose_from_msg(msg.pose.pose, topic.name, "pose.pose")
    twist = msg.twist.twist
    linear = _vector3_from_msg(twist.linear, topic.name, "twist.twist.linear")
    angular = _vector3_from_msg(twist.angular, topic.name, "twist.twist.angular")
    return p, quat, np.concatenate([linear, angular])


def _wrench_msg(
    topic: Topic, stamp: Stamp, wrench: NDArray[np.float64], frames: WireFrames = NED_WIRE
) -> WrenchStamped:
    msg = WrenchStamped()
    msg.header.stamp = _stamp(stamp, topic.name)
    msg.header.frame_id = frames.name(topic.frame_id)
    msg.wrench = Wrench(force=_vector3(wrench[:3]), torque=_vector3(wrench[3:]))
    return msg


def _wrench_from_msg(
    msg: WrenchStamped, topic: Topic, frames: WireFrames = NED_WIRE
) -> NDArray[np.float64]:
    _check_frame(msg.header.frame_id, frames.name(topic.frame_id), topic.name, "header.frame_id")
    force = _vector3_from_msg(msg.wrench.force, topic.name, "wrench.force")
    torque = _vector3_from_msg(msg.wrench.torque, topic.name, "wrench.torque")
    return np.concatenate([force, torque])


def _joint_state_msg(
    names: tuple[str, ...],
    stamp: Time,
    position: NDArray[np.float64] | None = None,
    velocity: NDArray[np.float64] | None = None,
    effort: NDArray[np.float64] | None = None,
) -> JointState:
    msg = JointState()
    msg.header.stamp = stamp
    msg.name = list(names)
    if position is not None:
        msg.position = position.tolist()
    if velocity is not None:
        msg.velocity = velocity.tolist()
    if effort is not None:
        msg.effort = effort.tolist()
    return msg


def _joint_fields(
    msg: JointState, joint_names: Sequence[str], topic: str, fields: tuple[str, ...]
) -> tuple[NDArray[np.float64], ...]:
    """The arrays ``fields`` of a JointState, reordered to joint_names (matched by name)."""
    wanted = _names(joint_names, topic, "joint_names")
    present = _names(msg.name, topic, "name")
    index = {name: i for i, name in enumerate(present)}
    missing = [name for name in wanted if name not in index]
    if missing:
        raise MessageError(
            topic, "name", f"missing joints {missing} (message has {list(present)})"
        )
    rows = [index[name] for name in wanted]
    result = []
    for field in fields:
        values = np.asarray(getattr(msg, field), dtype=float)
        if values.size != len(present):
            raise MessageError(topic, field, f"{values.size} values for {len(present)} names")
        result.append(_finite(values[rows], topic, field, wanted))
    return tuple(result)
