"""Thruster allocation: the matrix B_T, the pseudoinverse allocation and per-thruster saturation.

MATH.md 2.1 and 2.3: the body wrench is tau_v = B_T u, u (k,) thruster forces [N], and column i of
B_T (6, k) is [e_i; r_i x e_i] for a thruster at r_i [m] pushing along the unit axis e_i, both in
the vehicle body frame FSD; tau_v = [X Y Z K M N] is about the body origin [N, N m].

Allocation is u = B_T^+ tau_v followed by a per-thruster clip to [u_min, u_max]; the wrench that
reaches the vehicle is tau_applied = B_T u. B_T may have rank r < 6 (an under-actuated vehicle):
the pseudoinverse is taken on the singular values above a relative tolerance, so without
saturation tau_applied is the orthogonal projection of tau_v onto range(B_T), spanned by the
orthonormal columns of ``actuated_directions`` (6, r).
"""

from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .errors import DescriptionError

_DIRECTION_NORM_MIN = 1e-9


class ThrusterError(DescriptionError):
    """A thruster geometry, limit or allocation input is malformed or unphysical."""


def allocation_matrix(positions: ArrayLike, directions: ArrayLike) -> NDArray[np.float64]:
    """B_T (6, k) with columns [e_i; r_i x e_i] from positions (k, 3) [m] and directions (k, 3).

    Each direction is normalised to the unit axis e_i; a zero or non-finite one is refused.
    """
    r = np.asarray(positions, dtype=float)
    e = np.asarray(directions, dtype=float)
    if r.ndim != 2 or r.shape[1] != 3 or r.shape != e.shape:
        raise ThrusterError(
            f"allocation_matrix: positions and directions must both be (k, 3), got {r.shape} "
            f"and {e.shape}"
        )
    if not np.all(np.isfinite(r)):
        bad = np.flatnonzero(~np.all(np.isfinite(r), axis=1))
        raise ThrusterError(f"allocation_matrix: thruster(s) {bad.tolist()}: position not finite")
    norm = np.linalg.norm(e, axis=1)
    bad = np.flatnonzero(~np.isfinite(norm) | (norm < _DIRECTION_NORM_MIN))
    if bad.size:
        raise ThrusterError(
            f"allocation_matrix: thruster(s) {bad.tolist()}: direction must be finite and "
            f"non-zero, got {e[bad].tolist()}"
        )
    e = e / norm[:, None]
    return np.vstack((e.T, np.cross(r, e).T))


class AllocationResult(NamedTuple):
    """One allocation: u (..., k) [N], tau_applied = B_T u (..., 6), saturated (..., k) bool."""

    u: NDArray[np.float64]
    tau_applied: NDArray[np.float64]
    saturated: NDArray[np.bool_]


def _limits(value: ArrayLike, k: int, name: str) -> NDArray[np.float64]:
    array = np.asarray(value, dtype=float)
    if array.ndim > 1 or (array.ndim == 1 and array.shape != (k,)):
        raise ThrusterError(
            f"ThrusterAllocation: {name} must be a scalar or ({k},), got {array.shape}"
        )
    return np.array(np.broadcast_to(array, (k,)))


def _read_only(array: NDArray[np.float64]) -> NDArray[np.float64]:
    array.setflags(write=False)
    return array


@dataclass(frozen=True, eq=False)
class ThrusterAllocation:
    """Pseudoinverse allocation with per-thruster saturation for B (6, k) and limits (k,) [N].

    u_min (k,) < 0 < u_max (k,) (a scalar is broadcast to every thruster). ``rank_tolerance`` is
    relative: singular values below rank_tolerance * sigma_max count as zero.
    """

    B: NDArray[np.float64]
    u_min: NDArray[np.float64]
    u_max: NDArray[np.float64]
    rank_tolerance: float = 1e-6
    B_pinv: NDArray[np.float64] = field(init=False, repr=False)
    actuated_directions: NDArray[np.float64] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        B = np.array(self.B, dtype=float)
        if B.ndim != 2 or B.shape[0] != 6 or B.shape[1] < 1:
            raise ThrusterError(f"ThrusterAllocation: B must be (6, k) with k >= 1, got {B.shape}")
        if not np.all(np.isfinite(B)):
            raise ThrusterError("ThrusterAllocation: B contains non-finite entries")
        k = B.shape[1]
        u_min = _limits(self.u_min, k, "u_min")
        u_max = _limits(self.u_max, k, "u_max")
        for name, values, ok in (("u_min", u_min, u_min < 0.0), ("u_max", u_max, u_max > 0.0)):
            bad = np.flatnonzero(~ok)
            if bad.size:
                rule = "< 0" if name == "u_min" else "> 0"
                raise ThrusterError(
                    f"ThrusterAllocation: {name} of thruster(s) {bad.tolist()} must be {rule} N, "
                    f"got {values[bad].tolist()}"
                )
        if not (np.isfinite(self.rank_tolerance) and 0.0 < self.rank_tolerance < 1.0):
            raise ThrusterError(
                f"ThrusterAllocation: rank_tolerance must be in (0, 1), got {self.rank_tolerance}"
            )
        U, sigma, Vt = np.linalg.svd(B, full_matrices=False)
        rank = int(np.count_nonzero(sigma > self.rank_tolerance * sigma[0])) if sigma[0] else 0
        B_pinv = (Vt[:rank].T / sigma[:rank]) @ U[:, :rank].T
        object.__setattr__(self, "B", _read_only(B))
        object.__setattr__(self, "u_min", _read_only(u_min))
        object.__setattr__(self, "u_max", _read_only(u_max))
        object.__setattr__(self, "B_pinv", _read_only(B_pinv))
        object.__setattr__(self, "actuated_directions", _read_only(U[:, :rank].copy()))

    @classmethod
    def from_geometry(
        cls,
        positions: ArrayLike,
        directions: ArrayLike,
        u_min: ArrayLike,
        u_max: ArrayLike,
        rank_tolerance: float = 1e-6,
    ) -> "ThrusterAllocation":
        """Build from thruster positions (k, 3) [m], directions (k, 3) and limits (k,) [N], FSD."""
        return cls(allocation_matrix(positions, directions), u_min, u_max, rank_tolerance)

    @property
    def n_thrusters(self) -> int:
        """Number of thrusters k."""
        return self.B.shape[1]

    @property
    def rank(self) -> int:
        """Numerical rank r of B (6 for a fully actuated vehicle)."""
        return self.actuated_directions.shape[1]

    def allocate(self, tau_v: ArrayLike) -> AllocationResult:
        """Thruster forces for the body wrench tau_v (..., 6): u = clip(B^+ tau_v) (..., k).

        tau_applied = B u (..., 6) is what the thrusters deliver, saturated or not.

        ``saturated`` marks the thrusters whose unclipped force was outside [u_min, u_max].
        """
        tau = np.asarray(tau_v, dtype=float)
        if tau.ndim == 0 or tau.shape[-1] != 6:
            raise ThrusterError(f"allocate: tau_v must have shape (..., 6), got {tau.shape}")
        if not np.all(np.isfinite(tau)):
            raise ThrusterError(f"allocate: tau_v must be finite, got {tau}")
        u_unclipped = tau @ self.B_pinv.T
        u = np.clip(u_unclipped, self.u_min, self.u_max)
        saturated = (u_unclipped < self.u_min) | (u_unclipped > self.u_max)
        return AllocationResult(u=u, tau_applied=u @ self.B.T, saturated=saturated)

    def project_to_actuated(self, tau_v: ArrayLike) -> NDArray[np.float64]:
        """Orthogonal projection of tau_v (..., 6) onto range(B), the wrenches B can produce."""
        basis = self.actuated_directions
        return (np.asarray(tau_v, dtype=float) @ basis) @ basis.T
