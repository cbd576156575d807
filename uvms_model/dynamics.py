"""UVMS dynamics with hydrodynamics: M(q) ζ̇ + n(q, ζ, V_c) = τ (MATH.md 2.1-2.2, seed eq. (2)).

Rigid-body part (CRBA, RNEA with NED gravity) from Pinocchio; hydrodynamics per body i (vehicle,
links, payload), each in its own hydrodynamic frame with twist v_i = J_i ζ (LOCAL, FSD-like):

    M      = M_RB + Σ J_iᵀ M_A,i J_i
    n      = C_RB ζ + g_RB + Σ J_iᵀ [ M_A,i (J̇_i ζ + [ω_i × v_c,i; 0]) + C_A,i(v_r,i) v_r,i
                                      + D_i(v_r,i) v_r,i − w_b,i ] + D_q q̇

with the current V_c constant in NED, v_c,i = R_iᵀ V_c, v_r,i = v_i − [v_c,i; 0] (added mass and
damping act on the relative velocity, rigid-body terms on v), C_A from Fossen's m2c, D_i = D_L +
D_Q|v_r| per axis plus, for a slender body (axis x_i), the cross-flow drag on the whole normal
velocity k_v |v_n| v_n and k_w |ω_n| ω_n, v_n = [0, v_r,y, v_r,z], ω_n = [0, ω_y, ω_z] (MATH.md
2.2), and w_b,i the buoyancy wrench [f_b; r_b × f_b], f_b = R_iᵀ [0, 0, −ρ V_i g] (NED: z
down). Joint viscous friction D_q from the URDF. τ = [τ_v (body wrench, FSD); τ_q (joint torques)]
(6 + n,).

Configurations are Pinocchio vectors q_pin = [p, quat xyzw, q]; velocities are ζ = [ν; q̇].
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from . import small_linalg
from .description import UvmsDescription, shared_pinocchio_model

_LOCAL = pin.ReferenceFrame.LOCAL


def _levi_civita() -> np.ndarray:
    eps = np.zeros((3, 3, 3))
    eps[0, 1, 2] = eps[1, 2, 0] = eps[2, 0, 1] = 1.0
    eps[0, 2, 1] = eps[2, 1, 0] = eps[1, 0, 2] = -1.0
    return eps.transpose(1, 2, 0).reshape(9, 3)  # [j*3 + k, i] = ε_ijk


_EPS = _levi_civita()


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise cross product of (N, 3) arrays as one outer product and one matmul.

    np.cross costs tens of µs at this size; this is a few µs.
    """
    return (a[:, :, None] * b[:, None, :]).reshape(-1, 9) @ _EPS


class Dynamics:
    """The dynamic model of one description (own Pinocchio data, shared model; not thread-safe)."""

    def __init__(self, description: UvmsDescription):
        self.description = description
        self.model = shared_pinocchio_model(description)
        self.data = self.model.createData()
        self.nv = self.model.nv
        bodies = description.hydro_bodies
        self._frames = [self.model.getFrameId(f"hydro/{b.name}") for b in bodies]
        self._M_A = np.array([b.added_mass for b in bodies])  # (b, 6, 6)
        self._D_L = np.array([b.linear_damping for b in bodies])  # (b, 6)
        self._D_Q = np.array([b.quadratic_damping for b in bodies])  # (b, 6)
        self._cross_flow = np.array([b.cross_flow_drag for b in bodies])  # (b, 2)
        self._buoyancy = description.rho * description.g * np.array([b.volume_m3 for b in bodies])
        self._cob = np.array([b.cob for b in bodies])  # (b, 3)
        self._joint_damping = self.model.damping.copy()
        self._rigid_joints = [
            int(self.model.frames[self.model.getFrameId(b.link)].parentJoint)
            for b in description.rigid_bodies
        ]
        self._setup_stacked()

    def _setup_stacked(self) -> None:
        """Constants of :meth:`terms`: every hydro body's 6-vectors stacked into one 6b-vector.

        Body i sits on joint j_i at the constant placement jMh_i, so its twist, bias acceleration
        and Jacobian in its hydro frame are Ad(hMj_i) times the joint's (LOCAL); Ad, M_A, D_L, D_Q
        become block-diagonal (6b, 6b) matrices or 6b-vectors built once here, and the bilinear
        velocity products and the cross-flow drag matrices on them.
        """
        model, b = self.model, len(self._frames)
        self._joints = [int(model.frames[f].parentJoint) for f in self._frames]
        Ad = np.zeros((6 * b, 6 * b))
        M_A = np.zeros((6 * b, 6 * b))
        for i, fid in enumerate(self._frames):
            blk = slice(6 * i, 6 * i + 6)
            Ad[blk, blk] = model.frames[fid].placement.inverse().action
            M_A[blk, blk] = self._M_A[i]
        self._M_A_Ad = M_A @ Ad
        self._K_and_M_A_K = np.vstack([Ad, self._M_A_Ad])  # stacked joint Jacobians ↦ [K; M_A K]
        self._D_L_stacked = self._D_L.reshape(-1)
        self._D_Q_stacked = self._D_Q.reshape(-1)
        self._zeta_pair = np.zeros((model.nv, 2))  # [ζ − ζ_c, ζ], filled by terms
        # The velocity products of body i are bilinear in y = v_r,i and [y, v_i] (v_i = y + v_c,i):
        #   M_A crm(y) v_c − crm(y)ᵀ M_A y = Σ_kl y_k (v_l M_A crm(e_k)[:, l]
        #                                           − y_l (crm(e_k)ᵀ M_A)[:, l])
        # (crm(y) y = 0, crm(v) = [[S(ω), S(u)], [0, S(ω)]] the motion cross product v×), so one
        # matrix maps the outer products y_k [y, v]_l of all bodies (72 per body, index
        # 12 k + 2 l + column) to them; its last 2b columns pick y_1² + y_2² and y_4² + y_5²,
        # the squared normal speeds |v_n|², |ω_n|² of the cross-flow drag.
        crm = np.zeros((6, 6, 6))
        for k in range(6):
            e = np.zeros(6)
            e[k] = 1.0
            S_u, S_w = pin.skew(e[:3]), pin.skew(e[3:])
            crm[k] = np.block([[S_w, S_u], [np.zeros((3, 3)), S_w]])
        products = np.zeros((b, 6, 6, 2, 8 * b))  # [i, k, l, column, output]
        for i in range(b):
            out = slice(6 * i, 6 * i + 6)
            for k in range(6):
                products[i, k, :, 0, out] = -(crm[k].T @ self._M_A[i]).T
                products[i, k, :, 1, out] = (self._M_A[i] @ crm[k]).T
            for k, pair in ((1, 0), (2, 0), (4, 1), (5, 1)):
                products[i, k, k, 0, 6 * b + 2 * i + pair] = 1.0
        self._products = products.reshape(72 * b, 8 * b)
        # Cross-flow: the drag coefficients k_v |v_n| on v_r,y, v_r,z and k_w |ω_n| on ω_y, ω_z
        # as [|v_n|, |ω_n|] of every body (2b,) times this (2b, 6b).
        cross_flow = np.zeros((2 * b, 6 * b))
        for i in range(b):
            cross_flow[2 * i, [6 * i + 1, 6 * i + 2]] = self._cross_flow[i, 0]
            cross_flow[2 * i + 1, [6 * i + 4, 6 * i + 5]] = self._cross_flow[i, 1]
        self._cross_flow_map = cross_flow
        # Buoyancy of body i = the weight of a point mass ρV_i at its CB under reversed gravity,
        # so that Pinocchio's generalized gravity of this second model is −Σ J_iᵀ w_b,i.
        buoyant = pin.Model(model)
        buoyant.gravity = pin.Motion(-model.gravity.vector)
        for j in range(model.njoints):
            buoyant.inertias[j] = pin.Inertia.Zero()
        for i, fid in enumerate(self._frames):
            volume_mass = self._buoyancy[i] / self.description.g  # ρ V_i [kg]
            cob_joint = model.frames[fid].placement.act(self._cob[i])
            buoyant.inertias[self._joints[i]] += pin.Inertia(
                volume_mass, cob_joint, np.zeros((3, 3))
            )
        self._buoyant_model = buoyant
        self._buoyant_data = buoyant.createData()

    def _hydro_kinematics(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Per hydro body, from the last forward pass: Jacobians (b, 6, nv) LOCAL, bias
        accelerations J̇_i ζ (b, 6) and rotations R_i (b, 3, 3) (body -> NED)."""
        model, data = self.model, self.data
        Js, biases, Rs = [], [], []
        for fid in self._frames:
            pin.updateFramePlacement(model, data, fid)
            Js.append(pin.getFrameJacobian(model, data, fid, _LOCAL))
            biases.append(pin.getFrameAcceleration(model, data, fid, _LOCAL).vector)
            Rs.append(data.oMf[fid].rotation)
        return np.array(Js), np.array(biases), np.array(Rs)

    def terms(
        self, q_pin: np.ndarray, zeta: np.ndarray, v_current_ned: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """M (nv, nv) symmetric positive definite and n (nv,) at one state (module docstring).

        v_current_ned (3,) [m/s]: the ocean current in NED (default: none). The same terms as
        :meth:`terms_reference`, all bodies at once on stacked 6b-vectors (K: the (6b, nv)
        stacked hydro-frame Jacobians): v_r = K (ζ − ζ_c) with ζ_c = [R_Bᵀ V_c; 0] (a uniform
        current is a translation of the whole system) and v = K ζ in one product, the velocity
        products M_A (ω × v_c) − crm(v_r)ᵀ M_A v_r (Fossen's m2c) and the squared normal speeds
        of the cross-flow drag as one matrix on the outer products of v_r and [v_r, v]
        (_setup_stacked), buoyancy as Pinocchio's gravity of point masses ρV_i at the CBs under
        reversed gravity.
        """
        model, data = self.model, self.data
        pin.computeAllTerms(model, data, q_pin, zeta)
        joints = self._joints
        K_and_M_A_K = self._K_and_M_A_K @ np.concatenate(
            [pin.getJointJacobian(model, data, j, _LOCAL) for j in joints]
        )
        b = len(joints)
        K = K_and_M_A_K[: 6 * b]
        velocities = self._zeta_pair
        velocities[:] = zeta[:, None]
        if v_current_ned is not None:
            # data.J: WORLD Jacobians; its block [:3, :3] is the vehicle's R_B (body -> NED).
            velocities[:3, 0] -= data.J[:3, :3].T @ v_current_ned
        v_pair = K @ velocities  # [v_r, v] (6b, 2)
        v_r = v_pair[:, 0]
        outer = v_r.reshape(b, 6, 1, 1) * v_pair.reshape(b, 1, 6, 2)
        products = outer.reshape(-1) @ self._products
        drag = self._D_L_stacked + self._D_Q_stacked * np.abs(v_r)
        drag += np.sqrt(products[6 * b :]) @ self._cross_flow_map
        accelerations = np.concatenate(
            [pin.getAcceleration(model, data, j).vector for j in joints]
        )
        wrench = self._M_A_Ad @ accelerations + products[: 6 * b] + drag * v_r
        M = data.M + K.T @ K_and_M_A_K[6 * b :]
        n = (
            data.nle
            + self._joint_damping * zeta
            + pin.computeGeneralizedGravity(self._buoyant_model, self._buoyant_data, q_pin)
            + K.T @ wrench
        )
        return M, n

    def terms_reference(
        self, q_pin: np.ndarray, zeta: np.ndarray, v_current_ned: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """M and n as :meth:`terms`, in the readable per-term form of the module docstring (each
        body in its hydrodynamic frame, Fossen's m2c, buoyancy from R_iᵀ e_z): the reference
        that :meth:`terms` is tested equal to."""
        model, data = self.model, self.data
        # One pass: M_RB (full, symmetric in Pinocchio >= 3), C_RB ζ + g_RB, joint Jacobians and
        # the bias accelerations J̇ζ of every joint (zero joint acceleration).
        pin.computeAllTerms(model, data, q_pin, zeta)
        n = data.nle + self._joint_damping * zeta
        Js, biases, Rs = self._hydro_kinematics()
        M_A = self._M_A
        M = data.M + (Js.transpose(0, 2, 1) @ M_A @ Js).sum(axis=0)
        v = Js @ zeta  # (b, 6) body twists
        w = v[:, 3:]
        v_r = v.copy()
        v_c = np.zeros_like(w)
        if v_current_ned is not None:
            v_c = Rs.transpose(0, 2, 1) @ v_current_ned  # (b, 3) current in each body frame
            v_r[:, :3] -= v_c
        momentum = (M_A @ v_r[:, :, None])[:, :, 0]
        up = Rs[:, 2, :]  # R_iᵀ e_z: NED down in each body frame
        # All row-wise cross products in one call (np.cross is slow at this size):
        # ω×v_c (relative acceleration), ω×p, v_r×p, ω×h (Fossen m2c), r_b×(R_iᵀ e_z) (buoyancy).
        crosses = _cross(
            np.concatenate([w, w, v_r[:, :3], w, self._cob]),
            np.concatenate([v_c, momentum[:, :3], momentum[:, :3], momentum[:, 3:], up]),
        ).reshape(5, -1, 3)
        a_r = biases.copy()
        a_r[:, :3] += crosses[0]
        c_a = np.concatenate([crosses[1], crosses[2] + crosses[3]], axis=1)
        damping = (self._D_L + self._D_Q * np.abs(v_r)) * v_r
        v_n, w_n = v_r[:, 1:3], v_r[:, 4:6]  # normal to each body's x axis
        damping[:, 1:3] += (self._cross_flow[:, :1] * np.linalg.norm(v_n, axis=1)[:, None]) * v_n
        damping[:, 4:6] += (self._cross_flow[:, 1:] * np.linalg.norm(w_n, axis=1)[:, None]) * w_n
        rho_v_g = self._buoyancy[:, None]
        w_b = -rho_v_g * np.concatenate([up, crosses[4]], axis=1)  # [f_b; r_b × f_b]
        wrench = (M_A @ a_r[:, :, None])[:, :, 0] + c_a + damping - w_b
        n = n + (Js.transpose(0, 2, 1) @ wrench[:, :, None]).sum(axis=0)[:, 0]
        return M, n

    def forward(
        self,
        q_pin: np.ndarray,
        zeta: np.ndarray,
        tau: np.ndarray,
        v_current_ned: np.ndarray | None = None,
    ) -> np.ndarray:
        """ζ̇ (nv,) = M⁻¹ (τ − n) for generalized forces τ (nv,) = [τ_v (FSD); τ_q]."""
        M, n = self.terms(q_pin, zeta, v_current_ned)
        return small_linalg.solve(M, tau - n)

    def potential_energy(self, q_pin: np.ndarray) -> float:
        """Gravity plus buoyancy potential [J] in NED: Σ −m g z_cg + Σ ρ V g z_cb."""
        model, data = self.model, self.data
        pin.forwardKinematics(model, data, q_pin)
        g = self.description.g
        U = 0.0
        for body, joint in zip(self.description.rigid_bodies, self._rigid_joints, strict=True):
            U -= body.mass * g * data.oMi[joint].act(body.com)[2]
        for fid, cob, b in zip(self._frames, self._cob, self._buoyancy, strict=True):
            pin.updateFramePlacement(model, data, fid)
            U += b * data.oMf[fid].act(cob)[2]
        return float(U)

    def kinetic_energy(self, q_pin: np.ndarray, zeta: np.ndarray) -> float:
        """½ ζᵀ M ζ [J], rigid body plus added mass."""
        M, _ = self.terms(q_pin, np.zeros(self.nv))
        return float(0.5 * zeta @ M @ zeta)

    def energy(self, q_pin: np.ndarray, zeta: np.ndarray) -> float:
        """Total energy [J]: kinetic (with added mass) + gravity and buoyancy potential."""
        return self.kinetic_energy(q_pin, zeta) + self.potential_energy(q_pin)
