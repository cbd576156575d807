"""The bridge double's own simulator of the vehicle and arm: Pinocchio's CRBA/RNEA, simple hydro.

This is deliberately NOT the plant's code path (uvms_model.dynamics, uvms_plant): it stands in for
a vehicle simulator this project did not write, so that the real-time tests and benchmarks close
the loop through something independent. What it shares with the rest of the project is only the
facts: the URDF, the numbers of the description YAML (read here directly) and the scenario's
initial state, current and payload.

Model (world map_ned, NED z down; body base_link FSD; Pinocchio free-flyer root, so the
configuration is x = [p (3) in NED, quat (4) xyzw of R_B^I, q (n)] and the velocity is
ζ = [ν (6) = [u v w p q r] in FSD; q̇ (n)], the free-flyer velocity being the body twist):

    (M_RB(x) + diag(M_A, 0)) ζ̇ = τ + τ_hydro(x, ζ) − n(x, ζ) − D_q q̇

* M_RB from ``pin.crba`` and n = C ζ + g from ``pin.nonLinearEffects`` with gravity +g e_z (NED);
  the payload is a point mass at the EE, added to the last link's inertia.
* M_A = diag(added_mass) of the vehicle [kg, kg m²], constant in FSD (its Coriolis part and the
  links' added mass are left out: a simple double, not a second copy of the plant).
* Vehicle damping −(D_l + D_q |ν_r|) ν_r with ν_r = ν − [R_B^Iᵀ V_c; 0] (V_c the constant current
  in NED); vehicle buoyancy ρ V g upwards at its centre of buoyancy.
* Each arm link: buoyancy ρ π r² L g upwards at its cylinder centre, and the cross-flow drag
  −½ ρ C_d (2 r L) |v⊥| v⊥ at that centre (v⊥ the centre's velocity relative to the water,
  perpendicular to the cylinder axis); the payload's buoyancy ρ V_p g upwards at the EE.
* Joint viscous friction D_q from the URDF's ``<dynamics damping>``.
* τ = [τ_v (body wrench about the origin, FSD); τ_q] is clipped to a box: each wrench component
  to Σ_i |B_ji| min(f_fwd_i, f_rev_i) over the description's thrusters (B = [d_i; r_i × d_i]), a
  box inside the allocation's reach, and each joint torque to the URDF effort limit.
* Or, for a double driven per thruster (:meth:`DoubleModel.thruster_wrench`, the bridge double's
  ``--thruster-input``): τ_v = B u with each force u_i clipped to [−f_rev_i, f_fwd_i], B built
  here from the YAML's thruster positions and directions (not uvms_model.thrusters); the box is
  then lifted from τ_v (:meth:`DoubleModel.driven_by_thrusters`), the thrusters' range being the
  limit.

Integration: semi-implicit Euler at dt (ζ first, then x along ζ with ``pin.integrate``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
import yaml
from numpy.typing import NDArray

Array = NDArray[np.float64]


@dataclass(frozen=True)
class _LinkHydro:
    """Buoyancy [N] and drag of one arm link, at a Pinocchio frame at its cylinder centre."""

    frame: int
    buoyancy_n: float
    drag_gain: float  # ½ ρ C_d 2 r L [kg/m]
    axis: Array  # cylinder axis in the link frame (unit)


@dataclass
class DoubleModel:
    """The double's vehicle + arm: state, one integration step, the EE pose.

    Build it with :meth:`from_files`. ``x`` (7+n,) and ``zeta`` (6+n,) are the state (see the
    module docstring); ``tau_limit`` (6+n,) the command box [N, N m].
    """

    model: pin.Model
    data: pin.Data
    joint_names: tuple[str, ...]
    added_mass: Array
    linear_damping: Array
    quadratic_damping: Array
    vehicle_buoyancy_n: float
    centre_of_buoyancy: Array
    joint_damping: Array
    links: tuple[_LinkHydro, ...]
    ee_frame: int
    payload_buoyancy_n: float
    current_ned: Array
    tool_rotation: Array
    tau_limit: Array
    thruster_matrix: Array
    thrust_range: tuple[Array, Array]
    x: Array = field(default_factory=lambda: np.zeros(0))
    zeta: Array = field(default_factory=lambda: np.zeros(0))
    rho: float = 1000.0

    def __post_init__(self) -> None:
        self._added_mass_matrix = np.diag(self.added_mass)

    @classmethod
    def from_files(
        cls,
        description_yaml: Path,
        current_ned: Array,
        payload_mass_kg: float,
        payload_volume_m3: float,
        tool_rotation: Array,
    ) -> DoubleModel:
        """The model of a description YAML (and the URDF it names), with a current and payload.

        current_ned (3,) [m/s] in map_ned; payload [kg], [m³] at the EE; tool_rotation (3, 3) the
        constant rotation of the EE frame (the scenario's, so the EE attitude matches)."""
        text: dict[str, Any] = yaml.safe_load(Path(description_yaml).read_text())
        urdf = Path(description_yaml).parent / text["urdf"]
        model = pin.buildModelFromUrdf(str(urdf), pin.JointModelFreeFlyer())
        rho, g = float(text["water_density_kg_m3"]), float(text["gravity_m_s2"])
        model.gravity = pin.Motion(np.array([0.0, 0.0, g]), np.zeros(3))
        ee_frame = model.getFrameId(text["ee_frame"])
        ee_placement = model.frames[ee_frame].placement
        ee_joint = model.frames[ee_frame].parentJoint
        model.inertias[ee_joint] = model.inertias[ee_joint] + pin.Inertia(
            float(payload_mass_kg), ee_placement.translation, np.zeros((3, 3))
        )
        vehicle, links = None, []
        for body in text["bodies"]:
            if body["link"] == text["vehicle_link"]:
                vehicle = body
                continue
            cylinder = body["cylinder"]
            r, length = float(cylinder["radius_m"]), float(cylinder["length_m"])
            parent = model.frames[model.getFrameId(body["link"])]
            centre = parent.placement * pin.SE3(np.eye(3), np.asarray(cylinder["center_m"], float))
            frame = model.addFrame(
                pin.Frame(
                    f"double/{body['name']}",
                    parent.parentJoint,
                    model.getFrameId(body["link"]),
                    centre,
                    pin.FrameType.OP_FRAME,
                )
            )
            axis = parent.placement.rotation @ np.asarray(cylinder["axis"], float)
            links.append(
                _LinkHydro(
                    frame=frame,
                    buoyancy_n=rho * np.pi * r**2 * length * g,
                    drag_gain=0.5 * rho * float(body["drag_coefficient"]) * 2 * r * length,
                    axis=axis / np.linalg.norm(axis),
                )
            )
        if vehicle is None:
            raise ValueError(f"{description_yaml}: no body on the vehicle link")
        joint_names = tuple(text["arm_joints"])
        n = len(joint_names)
        limit = np.zeros(6 + n)
        columns, forward, reverse = [], [], []
        for thruster in text["thrusters"]:
            d = np.asarray(thruster["direction"], float)
            d = d / np.linalg.norm(d)
            column = np.r_[d, np.cross(np.asarray(thruster["position_m"], float), d)]
            limit[:6] += np.abs(column) * min(thruster["max_forward_n"], thruster["max_reverse_n"])
            columns.append(column)
            forward.append(float(thruster["max_forward_n"]))
            reverse.append(float(thruster["max_reverse_n"]))
        joint_ids = [model.getJointId(name) for name in joint_names]
        limit[6:] = [model.effortLimit[model.joints[j].idx_v] for j in joint_ids]
        damping = np.array([model.damping[model.joints[j].idx_v] for j in joint_ids])
        return cls(
            model=model,
            data=model.createData(),
            joint_names=joint_names,
            added_mass=np.asarray(vehicle["added_mass"], float),
            linear_damping=np.asarray(vehicle["linear_damping"], float),
            quadratic_damping=np.asarray(vehicle["quadratic_damping"], float),
            vehicle_buoyancy_n=rho * float(vehicle["volume_m3"]) * g,
            centre_of_buoyancy=np.asarray(vehicle["center_of_buoyancy_m"], float),
            joint_damping=damping,
            links=tuple(links),
            ee_frame=ee_frame,
            payload_buoyancy_n=rho * float(payload_volume_m3) * g,
            current_ned=np.asarray(current_ned, float),
            tool_rotation=np.asarray(tool_rotation, float),
            tau_limit=limit,
            thruster_matrix=np.array(columns).T,
            thrust_range=(-np.array(reverse), np.array(forward)),
            x=pin.neutral(model),
            zeta=np.zeros(model.nv),
            rho=rho,
        )

    def set_state(self, p: Array, quat: Array, q: Array, nu: Array, q_dot: Array) -> None:
        """Set x = [p; quat (xyzw, normalised); q] and ζ = [ν; q̇]."""
        quat = np.asarray(quat, float)
        self.x = np.r_[p, quat / np.linalg.norm(quat), q].astype(float)
        self.zeta = np.r_[nu, q_dot].astype(float)

    def thruster_wrench(self, u: Array) -> Array:
        """τ_v = B clip(u) (6,) [N, N m] in FSD of thruster forces u (k,) [N] in the YAML's
        order, each clipped to its range [−max_reverse_n, max_forward_n]."""
        return self.thruster_matrix @ np.clip(u, *self.thrust_range)

    def driven_by_thrusters(self) -> None:
        """Commands are now B u (thruster_wrench): no box on τ_v, the joints' limits kept."""
        self.tau_limit = np.r_[np.full(6, np.inf), self.tau_limit[6:]]

    def saturate(self, tau: Array) -> Array:
        """τ clipped to ±tau_limit (the module docstring's box)."""
        return np.clip(tau, -self.tau_limit, self.tau_limit)

    def acceleration(self, tau: Array) -> Array:
        """ζ̇ (6+n,) of the current state under the (already saturated) command τ (6+n,)."""
        model, data, x, zeta = self.model, self.data, self.x, self.zeta
        mass = pin.crba(model, data, x)
        mass = np.triu(mass) + np.triu(mass, 1).T
        mass[:6, :6] += self._added_mass_matrix
        forces = tau - pin.nonLinearEffects(model, data, x, zeta)
        R = pin.Quaternion(x[6], x[3], x[4], x[5]).toRotationMatrix()
        nu_r = zeta[:6].copy()
        nu_r[:3] -= R.T @ self.current_ned
        forces[:6] -= (self.linear_damping + self.quadratic_damping * np.abs(nu_r)) * nu_r
        up = -self.vehicle_buoyancy_n * R[2]  # R_B^Iᵀ [0, 0, −B]: the third row of R
        forces[:3] += up
        forces[3:6] += _cross(self.centre_of_buoyancy, up)
        forces[6:] -= self.joint_damping * zeta[6:]
        pin.computeJointJacobians(model, data, x)
        pin.updateFramePlacements(model, data)
        world = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        for link in self.links:
            J = pin.getFrameJacobian(model, data, link.frame, world)[:3]
            v = J @ zeta - self.current_ned
            axis = data.oMf[link.frame].rotation @ link.axis
            v_perp = v - axis * (axis @ v)
            f = -link.drag_gain * math.sqrt(v_perp @ v_perp) * v_perp
            f[2] -= link.buoyancy_n
            forces += J.T @ f
        J_ee = pin.getFrameJacobian(model, data, self.ee_frame, world)
        forces -= self.payload_buoyancy_n * J_ee[2]
        return np.linalg.solve(mass, forces)

    def step(self, tau: Array, dt: float) -> None:
        """Advance the state by dt [s] under τ (saturated here), semi-implicit Euler."""
        self.zeta = self.zeta + self.acceleration(self.saturate(tau)) * dt
        self.x = pin.integrate(self.model, self.x, self.zeta * dt)

    def ee_pose(self) -> tuple[Array, Array]:
        """(p_ee (3,) [m], R_ee (3, 3)) in map_ned, R_ee including the tool rotation."""
        pin.framesForwardKinematics(self.model, self.data, self.x)
        placement = self.data.oMf[self.ee_frame]
        return placement.translation.copy(), placement.rotation @ self.tool_rotation

    @property
    def n(self) -> int:
        """Number of arm joints."""
        return len(self.joint_names)


def _cross(a: Array, b: Array) -> Array:
    """a × b of two (3,) vectors (numpy.cross costs some 20 µs a call)."""
    return np.array(
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    )
