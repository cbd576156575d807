"""Desired end-effector trajectories x_d(t) of a scenario (MATH.md §7.1).

Everything is in the NED world frame (`map_ned`): position p [m], velocity v [m/s], acceleration
a [m/s²], orientation R = R_E^I (EE -> world), angular velocity ω and its derivative ω̇ [rad/s,
rad/s²] expressed in the world frame (the ω of the geometric Jacobian J_w, MATH §1.2). Time t [s]
runs from 0 to the duration T; before 0 the start is held and after T the end, with zero
velocity and acceleration.

Kinds, built from the `trajectory:` section of a scenario YAML by trajectory_from_config:

* `arc` (MATH §7.1): circle arc from start A to end B about centre c, cubic (or quintic) time law
  s(t), radius blended r(s) = (1 - s)|A - c| + s|B - c| so that both endpoints are exact; analytic
  p, ṗ, p̈; orientation held at the initial EE rotation R0.
* `line`: straight segment A -> B with the same time laws; orientation held at R0, or with
  `end_rpy_deg` turned from R0 to that attitude by SLERP with the same s(t) (ω = ṡ R0 ρ,
  ρ = log(R0ᵀ R1), as one waypoint segment).
* `helix` (our addition): from start A about the axis n̂ through centre c, sweeping `angle_deg`
  (right-handed about n̂, may exceed 360) while advancing `rise_m` along n̂, with the same time
  laws: p(s) = b + r (cos(sΘ) u + sin(sΘ) v) + s h n̂, b the foot of A on the axis, r the distance
  of A from it, u = (A - b)/r, v = n̂ × u; analytic ṗ, p̈; orientation held at R0. `circle` is the
  same with no rise (a full circle ends where it starts).
* `waypoints`: a clamped cubic spline through waypoint positions at their times (C², zero velocity
  at both ends); orientation by SLERP between consecutive waypoint attitudes (ZYX roll-pitch-yaw in
  degrees) with the time law applied per segment, so ω is exact and vanishes at every waypoint.

Any of them can be placed where the EE is (AnchoredTrajectory, the planner's ``trajectory_anchor:
ee_at_arming``): moved to start at a given EE pose and turned about the vertical by a heading
change, its shape and timing kept.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.interpolate import CubicSpline
from scipy.spatial.transform import Rotation

from uvms_model.config_reader import ConfigReader
from uvms_model.frames import rotation_from_rpy
from uvms_model.scenario import ScenarioError

TIME_LAWS = ("cubic", "quintic")


@dataclass(frozen=True)
class TrajectorySample:
    """Desired EE state at one time: p, v, a, omega, omega_dot (3,), R (3, 3).

    From sample_many every field carries a leading time axis: (N, 3) and (N, 3, 3).
    """

    p: np.ndarray
    v: np.ndarray
    a: np.ndarray
    R: np.ndarray
    omega: np.ndarray
    omega_dot: np.ndarray


def time_law(kind: str, t: Any, duration: float) -> tuple[Any, Any, Any]:
    """Path parameter s(t) ∈ [0, 1] and its time derivatives ṡ, s̈, each of the shape of t.

    cubic: s = 3τ² - 2τ³; quintic: s = 10τ³ - 15τ⁴ + 6τ⁵, τ = t / T clipped to [0, 1]; ṡ = s̈ = 0
    outside [0, T]. t: an array, or a float (one sample: floats out, the same numbers; the
    quintic τ³ to an ulp, numpy's array power rounding otherwise than libm's).
    """
    one = isinstance(t, float)
    if one:
        tau = min(max(t / duration, 0.0), 1.0)
    else:
        tau = np.minimum(np.maximum(t / duration, 0.0), 1.0)
    if kind == "cubic":
        s = tau * tau * (3.0 - 2.0 * tau)
        s_dot = 6.0 * tau * (1.0 - tau) / duration
        s_ddot = (6.0 - 12.0 * tau) / duration**2
    else:
        s = tau**3 * (10.0 - 15.0 * tau + 6.0 * (tau * tau))
        s_dot = 30.0 * (tau * tau) * ((1.0 - tau) * (1.0 - tau)) / duration
        s_ddot = 60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau) / duration**2
    if one:
        inside = 0.0 <= t <= duration
        return s, s_dot if inside else 0.0, s_ddot if inside else 0.0
    inside = (t >= 0.0) & (t <= duration)
    return s, np.where(inside, s_dot, 0.0), np.where(inside, s_ddot, 0.0)


class Trajectory(ABC):
    """A desired EE trajectory over [0, duration] s; see the module docstring for frames."""

    duration: float

    @abstractmethod
    def sample_many(self, ts: np.ndarray) -> TrajectorySample:
        """Samples at times ts (N,) [s] -> fields (N, 3) and R (N, 3, 3)."""

    def sample(self, t: float) -> TrajectorySample:
        """Sample at one time t [s] -> fields (3,) and R (3, 3)."""
        many = self.sample_many(np.array([float(t)]))
        return TrajectorySample(
            many.p[0], many.v[0], many.a[0], many.R[0], many.omega[0], many.omega_dot[0]
        )


def _held_orientation(
    R0: np.ndarray, batch: tuple[int, ...]
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    if not batch:
        return R0.copy(), np.zeros(3), np.zeros(3)
    zeros = np.zeros((*batch, 3))
    return np.broadcast_to(R0, (*batch, 3, 3)).copy(), zeros, zeros.copy()


def _along_path(
    p: np.ndarray,
    dp_ds: np.ndarray,
    d2p_ds2: np.ndarray,
    s_dot: np.ndarray,
    s_ddot: np.ndarray,
    R0: np.ndarray,
) -> TrajectorySample:
    """The sample of a path p(s) (N, 3) under the time law: ṗ = p' ṡ, p̈ = p'' ṡ² + p' s̈, the
    orientation held at R0; s_dot, s_ddot (N, 1). One sample: p (3,), s_dot and s_ddot floats."""
    return TrajectorySample(
        p,
        dp_ds * s_dot,
        d2p_ds2 * (s_dot * s_dot) + dp_ds * s_ddot,
        *_held_orientation(R0, p.shape[:-1]),
    )


def _cos_sin(phase: Any) -> tuple[Any, Any]:
    """cos and sin of an array, or of a float by the math module (no numpy scalar between)."""
    if isinstance(phase, float):
        return math.cos(phase), math.sin(phase)
    return np.cos(phase), np.sin(phase)


class _HeldOrientationPath(Trajectory):
    """A path p(s) under the time law with the orientation held at R0 (arc, circle, helix): one
    formula, :meth:`_path`, for a batch (s (N, 1)) and for one sample (s a float, no arrays of
    one element in between)."""

    duration: float
    R0: np.ndarray
    law: str

    @abstractmethod
    def _path(self, s: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """p(s), p'(s), p''(s): (N, 3) each for s (N, 1), (3,) each for a float s."""

    def sample_many(self, ts: np.ndarray) -> TrajectorySample:
        """Samples at times ts (N,) [s] -> fields (N, 3) and R (N, 3, 3)."""
        ts = np.asarray(ts, dtype=float)
        s, s_dot, s_ddot = (x[:, None] for x in time_law(self.law, ts, self.duration))
        return _along_path(*self._path(s), s_dot, s_ddot, self.R0)

    def sample(self, t: float) -> TrajectorySample:
        """Sample at one time t [s] -> fields (3,) and R (3, 3)."""
        s, s_dot, s_ddot = time_law(self.law, float(t), self.duration)
        return _along_path(*self._path(s), s_dot, s_ddot, self.R0)


def _slerp(
    R_from: np.ndarray,
    rotvec_body: np.ndarray,
    s: np.ndarray,
    s_dot: np.ndarray,
    s_ddot: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """R = R_from exp(s ρ) for ρ = rotvec_body (EE frame), with ω = ṡ R_from ρ and ω̇ = s̈ R_from ρ
    (world frame, the axis is fixed). R_from (N, 3, 3) or (3, 3), ρ (N, 3) or (3,), s (N,)."""
    step = Rotation.from_rotvec(s[:, None] * np.broadcast_to(rotvec_body, (len(s), 3)))
    axis = np.einsum("...ij,...j->...i", R_from, rotvec_body)
    return R_from @ step.as_matrix(), s_dot[:, None] * axis, s_ddot[:, None] * axis


@dataclass(frozen=True, eq=False)
class ArcTrajectory(_HeldOrientationPath):
    """Circle arc start -> end about centre (3,) [m], orientation held at R0 (MATH §7.1).

    Plane basis u = (A - c)/|A - c|, v = n̂ × u with n̂ ∥ (A - c) × (B - c); p(s) = c + r(s)
    (cos(sΘ) u + sin(sΘ) v), Θ the angle between A - c and B - c.
    """

    start: np.ndarray
    end: np.ndarray
    centre: np.ndarray
    duration: float
    R0: np.ndarray
    law: str = "cubic"
    angle: float = field(init=False)
    _u: np.ndarray = field(init=False, repr=False)
    _v: np.ndarray = field(init=False, repr=False)
    _radii: tuple[float, float] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        a, b = self.start - self.centre, self.end - self.centre
        normal = np.cross(a, b)
        u = a / np.linalg.norm(a)
        object.__setattr__(self, "angle", float(np.arctan2(np.linalg.norm(normal), a @ b)))
        object.__setattr__(self, "_u", u)
        object.__setattr__(self, "_v", np.cross(normal / np.linalg.norm(normal), u))
        object.__setattr__(self, "_radii", (float(np.linalg.norm(a)), float(np.linalg.norm(b))))

    def _path(self, s: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        r_start, r_end = self._radii
        phase = s * self.angle
        radius = (1.0 - s) * r_start + s * r_end
        radius_rate = r_end - r_start
        cos, sin = _cos_sin(phase)
        radial = cos * self._u + sin * self._v
        tangent = -sin * self._u + cos * self._v
        p = self.centre + radius * radial
        dp_ds = radius_rate * radial + radius * self.angle * tangent
        d2p_ds2 = 2.0 * radius_rate * self.angle * tangent - radius * self.angle**2 * radial
        return p, dp_ds, d2p_ds2


@dataclass(frozen=True, eq=False)
class LineTrajectory(Trajectory):
    """Straight segment start -> end (3,) [m]; orientation from R0 to R1 (3, 3) by SLERP with the
    time law (held at R0 when R1 is None)."""

    start: np.ndarray
    end: np.ndarray
    duration: float
    R0: np.ndarray
    law: str = "cubic"
    R1: np.ndarray | None = None

    def sample_many(self, ts: np.ndarray) -> TrajectorySample:
        """Samples at times ts (N,) [s] -> fields (N, 3) and R (N, 3, 3)."""
        ts = np.asarray(ts, dtype=float)
        s, s_dot, s_ddot = time_law(self.law, ts, self.duration)
        chord = self.end - self.start
        if self.R1 is None:
            orientation = _held_orientation(self.R0, ts.shape)
        else:
            turn = Rotation.from_matrix(self.R0.T @ self.R1).as_rotvec()
            orientation = _slerp(self.R0, turn, s, s_dot, s_ddot)
        return TrajectorySample(
            self.start + s[:, None] * chord,
            s_dot[:, None] * chord,
            s_ddot[:, None] * chord,
            *orientation,
        )


@dataclass(frozen=True, eq=False)
class HelixTrajectory(_HeldOrientationPath):
    """Helix (a circle for rise 0) from start (3,) [m] about the unit axis (3,) through centre
    (3,) [m], sweeping angle [rad] while rising by rise [m] along the axis; orientation held at R0.
    """

    start: np.ndarray
    centre: np.ndarray
    axis: np.ndarray
    angle: float
    rise: float
    duration: float
    R0: np.ndarray
    law: str = "cubic"
    radius: float = field(init=False)
    _foot: np.ndarray = field(init=False, repr=False)
    _u: np.ndarray = field(init=False, repr=False)
    _v: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        offset = self.start - self.centre
        foot = self.centre + (offset @ self.axis) * self.axis
        radial = self.start - foot
        radius = float(np.linalg.norm(radial))
        object.__setattr__(self, "radius", radius)
        object.__setattr__(self, "_foot", foot)
        object.__setattr__(self, "_u", radial / radius)
        object.__setattr__(self, "_v", np.cross(self.axis, radial / radius))

    def _path(self, s: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        phase = s * self.angle
        cos, sin = _cos_sin(phase)
        radial = cos * self._u + sin * self._v
        tangent = -sin * self._u + cos * self._v
        p = self._foot + self.radius * radial + s * self.rise * self.axis
        dp_ds = self.radius * self.angle * tangent + self.rise * self.axis
        d2p_ds2 = -self.radius * self.angle**2 * radial
        return p, dp_ds, d2p_ds2


@dataclass(frozen=True, eq=False)
class WaypointTrajectory(Trajectory):
    """Positions (K, 3) [m] and rotations (K, 3, 3) at strictly increasing times (K,) from 0 s."""

    times: np.ndarray
    positions: np.ndarray
    rotations: np.ndarray
    law: str = "cubic"
    duration: float = field(init=False)
    _spline: CubicSpline = field(init=False, repr=False)
    _rotvec_body: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        # Segment k turns by ρ_k = log(R_kᵀ R_k+1) (EE frame), i.e. about the world axis R_k ρ_k.
        relative = Rotation.from_matrix(
            np.einsum("kji,kjl->kil", self.rotations[:-1], self.rotations[1:])
        ).as_rotvec()
        object.__setattr__(self, "duration", float(self.times[-1]))
        object.__setattr__(
            self, "_spline", CubicSpline(self.times, self.positions, axis=0, bc_type="clamped")
        )
        object.__setattr__(self, "_rotvec_body", relative)

    def sample_many(self, ts: np.ndarray) -> TrajectorySample:
        """Samples at times ts (N,) [s] -> fields (N, 3) and R (N, 3, 3)."""
        ts = np.asarray(ts, dtype=float)
        inside = ((ts >= 0.0) & (ts <= self.duration))[:, None]
        clipped = np.clip(ts, 0.0, self.duration)
        p = self._spline(clipped)
        v = np.where(inside, self._spline(clipped, 1), 0.0)
        a = np.where(inside, self._spline(clipped, 2), 0.0)

        k = np.clip(np.searchsorted(self.times, clipped, side="right") - 1, 0, len(self.times) - 2)
        start, length = self.times[k], self.times[k + 1] - self.times[k]
        s, s_dot, s_ddot = time_law(self.law, ts - start, length)
        s_dot, s_ddot = np.where(inside[:, 0], s_dot, 0.0), np.where(inside[:, 0], s_ddot, 0.0)
        R, omega, omega_dot = _slerp(self.rotations[k], self._rotvec_body[k], s, s_dot, s_ddot)
        return TrajectorySample(p, v, a, R, omega, omega_dot)


def heading(R: np.ndarray) -> float:
    """ψ [rad]: the heading of a body (3, 3) R = R_B^I in NED, the angle of its x axis projected on
    the horizontal plane from north towards east, atan2(R[1, 0], R[0, 0]) (ZYX yaw)."""
    return float(np.arctan2(R[1, 0], R[0, 0]))


def yaw_rotation(psi: float) -> np.ndarray:
    """R_z(ψ) (3, 3): a turn by ψ [rad] about the NED z axis (down), east of north positive."""
    c, s = np.cos(psi), np.sin(psi)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


@dataclass(frozen=True, eq=False)
class AnchoredTrajectory(Trajectory):
    """A trajectory ``base`` moved rigidly so that it starts at the EE pose (p_start (3,) [m],
    R_start (3, 3)) and turned by ``yaw`` [rad] about the world z axis (gravity kept):

        p(t) = p_start + R_ψ (p_b(t) − p_b(0)),   v = R_ψ v_b,   a = R_ψ a_b,
        R(t) = R_ψ (R_b(t) R_b(0)ᵀ) R_ψᵀ R_start,   ω = R_ψ ω_b,   ω̇ = R_ψ ω̇_b,

    R_ψ = R_z(yaw), everything in map_ned. The path keeps its shape and timing, expressed in the
    turned world; its attitude changes are the base's, turned, applied to R_start (so R(0) =
    R_start: no jump at the start); the duration is the base's.
    """

    base: Trajectory
    p_start: np.ndarray
    R_start: np.ndarray
    yaw: float
    duration: float = field(init=False)
    _turn: np.ndarray = field(init=False, repr=False)
    _origin: TrajectorySample = field(init=False, repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "duration", self.base.duration)
        object.__setattr__(self, "_turn", yaw_rotation(self.yaw))
        object.__setattr__(self, "_origin", self.base.sample(0.0))

    def sample_many(self, ts: np.ndarray) -> TrajectorySample:
        """Samples at times ts (N,) [s] -> fields (N, 3) and R (N, 3, 3)."""
        b = self.base.sample_many(ts)
        turn, origin = self._turn, self._origin
        relative = b.R @ origin.R.T  # R_b(t) R_b(0)ᵀ, world frame
        return TrajectorySample(
            self.p_start + (b.p - origin.p) @ turn.T,
            b.v @ turn.T,
            b.a @ turn.T,
            turn @ relative @ turn.T @ self.R_start,
            b.omega @ turn.T,
            b.omega_dot @ turn.T,
        )


# --- configuration -----------------------------------------------------------------------------

_ARC_KEYS = {"type", "start_m", "end_m", "centre_m", "duration_s", "time_law"}
_LINE_KEYS = {"type", "start_m", "end_m", "end_rpy_deg", "duration_s", "time_law"}
_CIRCLE_KEYS = {"type", "start_m", "centre_m", "axis", "angle_deg", "duration_s", "time_law"}
_HELIX_KEYS = _CIRCLE_KEYS | {"rise_m"}
_WAYPOINTS_KEYS = {"type", "waypoints", "duration_s", "time_law"}
_KINDS = {
    "arc": _ARC_KEYS,
    "line": _LINE_KEYS,
    "circle": _CIRCLE_KEYS,
    "helix": _HELIX_KEYS,
    "waypoints": _WAYPOINTS_KEYS,
}
_MAX_LINE_TURN_DEG = 179.0  # SLERP's shortest way is ambiguous at 180 deg
_WAYPOINT_KEYS = {"position_m", "rpy_deg", "time_s"}
_ORTHONORMAL_TOLERANCE = 1e-6
_GEOMETRY_TOLERANCE = 1e-9


def trajectory_from_config(
    cfg: Mapping[str, Any], R0: np.ndarray, source: str = "scenario"
) -> Trajectory:
    """Build the trajectory of a scenario's `trajectory:` section.

    cfg: the section as a mapping; R0 (3, 3): initial EE rotation (held by arc and line; a
    waypoint without rpy_deg keeps the previous waypoint's attitude, R0 for the first); source
    names the file in error messages.
    """
    R0 = _rotation(R0, source)
    reader = ConfigReader(cfg, ScenarioError, source, "trajectory")
    kind = reader.choice("type", tuple(_KINDS))
    reader.allow(_KINDS[kind])
    law = reader.choice("time_law", TIME_LAWS, default="cubic")
    if kind == "waypoints":
        return _waypoints(reader, R0, law)
    if kind in ("circle", "helix"):
        return _helix(reader, R0, law)
    start, end = reader.vector("start_m", 3), reader.vector("end_m", 3)
    duration = reader.number("duration_s", above=0.0)
    if kind == "line":
        return LineTrajectory(start, end, duration, R0, law, _line_end_rotation(reader, R0))
    centre = reader.vector("centre_m", 3)
    a, b = start - centre, end - centre
    r_start, r_end = np.linalg.norm(a), np.linalg.norm(b)
    if min(r_start, r_end) < _GEOMETRY_TOLERANCE:
        reader.fail("centre_m", f"must differ from start_m and end_m, got {centre.tolist()}")
    if np.linalg.norm(np.cross(a, b)) < _GEOMETRY_TOLERANCE * r_start * r_end:
        reader.fail(
            "centre_m",
            f"start_m - centre_m and end_m - centre_m are parallel, got {centre.tolist()}",
        )
    return ArcTrajectory(start, end, centre, duration, R0, law)


def _line_end_rotation(reader: ConfigReader, R0: np.ndarray) -> np.ndarray | None:
    if not reader.has("end_rpy_deg"):
        return None
    rpy = reader.vector("end_rpy_deg", 3)
    R1 = rotation_from_rpy(np.deg2rad(rpy))
    turn = np.degrees(np.linalg.norm(Rotation.from_matrix(R0.T @ R1).as_rotvec()))
    if turn > _MAX_LINE_TURN_DEG:
        reader.fail(
            "end_rpy_deg",
            f"must turn the EE by at most {_MAX_LINE_TURN_DEG:g} deg from its initial attitude,"
            f" got {rpy.tolist()} ({turn:.1f} deg)",
        )
    return R1


def _helix(reader: ConfigReader, R0: np.ndarray, law: str) -> HelixTrajectory:
    start, centre = reader.vector("start_m", 3), reader.vector("centre_m", 3)
    axis = reader.vector("axis", 3)
    if np.linalg.norm(axis) < _GEOMETRY_TOLERANCE:
        reader.fail("axis", f"expected a non-zero direction, got {axis.tolist()}")
    axis = axis / np.linalg.norm(axis)
    angle = reader.number("angle_deg")
    if angle == 0.0:
        reader.fail("angle_deg", "expected a non-zero sweep, got 0")
    duration = reader.number("duration_s", above=0.0)
    rise = reader.number("rise_m", default=0.0)
    offset = start - centre
    if np.linalg.norm(offset - (offset @ axis) * axis) < _GEOMETRY_TOLERANCE:
        reader.fail(
            "centre_m", f"start_m lies on the axis through centre_m, got {centre.tolist()}"
        )
    return HelixTrajectory(start, centre, axis, np.deg2rad(angle), rise, duration, R0, law)


def _waypoints(reader: ConfigReader, R0: np.ndarray, law: str) -> WaypointTrajectory:
    readers = reader.items("waypoints", at_least=2, allowed=_WAYPOINT_KEYS)
    positions, rotations, times = [], [], []
    rotation = R0
    for waypoint in readers:
        positions.append(waypoint.vector("position_m", 3))
        if waypoint.has("rpy_deg"):
            rotation = rotation_from_rpy(np.deg2rad(waypoint.vector("rpy_deg", 3)))
        rotations.append(rotation)
        if waypoint.has("time_s"):
            times.append(waypoint.number("time_s"))
    if times and len(times) != len(readers):
        reader.fail("waypoints", "give time_s for every waypoint or for none")
    if times:
        if times[0] != 0.0:
            readers[0].fail("time_s", f"the first waypoint must be at 0 s, got {times[0]}")
        for i in range(1, len(times)):
            if not times[i] > times[i - 1]:
                readers[i].fail(
                    "time_s", f"must exceed the previous {times[i - 1]}, got {times[i]}"
                )
        if reader.has("duration_s"):
            duration = reader.number("duration_s", above=0.0)
            if duration != times[-1]:
                reader.fail(
                    "duration_s", f"must equal the last time_s {times[-1]}, got {duration}"
                )
    else:
        times = list(np.linspace(0.0, reader.number("duration_s", above=0.0), len(readers)))
    return WaypointTrajectory(np.array(times), np.array(positions), np.array(rotations), law)


def _rotation(R0: Any, source: str) -> np.ndarray:
    R = np.asarray(R0, dtype=float)
    if (
        R.shape != (3, 3)
        or not np.all(np.isfinite(R))
        or not np.allclose(R.T @ R, np.eye(3), atol=_ORTHONORMAL_TOLERANCE)
        or np.linalg.det(R) <= 0.0
    ):
        raise ScenarioError(f"{source}: R0 (initial EE rotation) must be a rotation matrix")
    return R
