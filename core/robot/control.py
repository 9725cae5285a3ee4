"""Torque controllers of the arm: gravity compensation and Cartesian impedance.

Each controller is a callable ``controller(world)`` run by :meth:`World.step` before every 1 ms
physics step; it reads the arm state, evaluates the pinocchio model and applies joint torques.

References
----------
Ott, C. "Cartesian Impedance Control of Redundant and Flexible-Joint Robots", Springer 2008: the
impedance law ``tau = J^T (K e + D e_dot) + g + N tau_0`` with damping designed from the Cartesian
inertia ``Lambda = (J M^-1 J^T)^-1`` (``D = zeta (Lambda^1/2 K^1/2 + K^1/2 Lambda^1/2)``) and the
dynamically consistent null-space projector ``N = I - J^T (M^-1 J^T Lambda)^T``.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from core.robot.arm import HOME
from core.robot.model import Kinematics
from core.robot.vec import norm
from core.tpkmp.poses import rot_to_quat

if TYPE_CHECKING:
    from core.robot.world import World

__all__ = ["CartesianImpedance", "GravityCompensation", "cartesian_inertia", "damping_matrix",
           "impedance_wrench", "pose_error", "quat_to_rot", "rotvec"]

REFRESH = 10
"""The inertia-dependent terms (M, Lambda, D, N) are refreshed every this many 1 ms steps."""
GRAVITY_DAMPING = 6.0
"""Inertia-scaled joint damping of gravity compensation, 1/s: ``tau_d = -c diag(M) dq``."""


def quat_to_rot(q: np.ndarray) -> np.ndarray:
    """Unit quaternion ``[x, y, z, w]`` (4,) -> rotation matrix (3, 3)."""
    x, y, z, w = q / norm(q)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def rotvec(R: np.ndarray) -> np.ndarray:
    """Rotation vector (3,) of a rotation matrix (3, 3) (angle in [0, pi])."""
    c = 0.5 * (R[0, 0] + R[1, 1] + R[2, 2] - 1.0)
    v = 0.5 * np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    s = math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
    if s < 1e-9 and c > 0:
        return v
    if c > -0.99:
        return (math.atan2(s, c) / s) * v
    q = rot_to_quat(R)  # near pi: the skew part loses the axis
    n = norm(q[:3])
    return 2.0 * math.atan2(n, q[3]) * q[:3] / n


def pose_error(pos_d: np.ndarray, R_d: np.ndarray, kin: Kinematics) -> np.ndarray:
    """Pose error ``[x_d - x; rotvec(R_d R^T)]`` (6,) in world axes."""
    return np.concatenate([pos_d - kin.position, rotvec(R_d @ kin.rotation.T)])


def _sqrtm_spd(A: np.ndarray) -> np.ndarray:
    w, V = np.linalg.eigh(A)
    return (V * np.sqrt(np.maximum(w, 0.0))) @ V.T


def cartesian_inertia(kin: Kinematics) -> tuple[np.ndarray, np.ndarray]:
    """``Lambda`` (6, 6) and ``M^-1`` (7, 7), regularised near singularities."""
    Minv = np.linalg.inv(kin.mass)
    L_inv = kin.jacobian @ Minv @ kin.jacobian.T
    return np.linalg.inv(L_inv + 1e-6 * np.eye(6)), Minv


def damping_matrix(Lam: np.ndarray, stiffness: np.ndarray, zeta: float = 1.0) -> np.ndarray:
    """``D = zeta (Lambda^1/2 K^1/2 + K^1/2 Lambda^1/2)`` (6, 6) for diagonal K given as (6,)."""
    Ks = np.sqrt(stiffness)
    Ls = _sqrtm_spd(Lam)
    return zeta * (Ls * Ks[None, :] + Ks[:, None] * Ls)


def impedance_wrench(kin: Kinematics, stiffness: np.ndarray, error: np.ndarray,
                     velocity_error: np.ndarray, Lam: np.ndarray, zeta: float = 1.0) -> np.ndarray:
    """Spring-damper wrench (6,): ``K e + D e_dot`` with ``D`` critically damped through ``Lam``.

    Parameters
    ----------
    kin : Kinematics
        Current model quantities.
    stiffness : ndarray, shape (6,)
        Diagonal of K (N/m, Nm/rad).
    error, velocity_error : ndarray, shape (6,)
        Pose error and twist error (desired minus actual).
    Lam : ndarray, shape (6, 6)
        Cartesian inertia.
    zeta : float
        Damping ratio.
    """
    return stiffness * error + damping_matrix(Lam, stiffness, zeta) @ velocity_error


class GravityCompensation:
    """``tau = g(q) - c diag(M(q)) dq``: the arm floats and stops where it is left.

    Parameters
    ----------
    damping : float
        ``c`` in 1/s; scaled by each joint's inertia so the light wrist joints stay stable.
    posture_stiffness : float
        Optional null-space posture spring (Nm/rad) towards ``posture``, projected through the
        dynamically consistent null space of the TCP so it never moves the TCP: the teacher's
        other hand keeping the elbow near its rest posture. 0 (default) is pure gravity
        compensation.
    posture : ndarray, shape (7,)
        Rest configuration of that spring.
    refresh : int
        Steps between updates of the inertia-dependent terms.
    """

    def __init__(self, damping: float = GRAVITY_DAMPING, posture_stiffness: float = 0.0,
                 posture: np.ndarray = HOME, refresh: int = REFRESH) -> None:
        self.damping = damping
        self.posture_stiffness = posture_stiffness
        self.posture = np.asarray(posture, dtype=float)
        self.refresh = refresh
        self.kin: Kinematics | None = None
        self._mdiag = np.ones(7)
        self._N: np.ndarray | None = None
        self._count = 0

    def torques(self, kin: Kinematics, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """Joint torques (7,); refreshes the inertia terms when ``kin.mass`` is given."""
        if kin.mass is not None:
            self._mdiag = np.diag(kin.mass).copy()
            if self.posture_stiffness:
                Lam, Minv = cartesian_inertia(kin)
                J = kin.jacobian
                self._N = np.eye(7) - J.T @ (Minv @ J.T @ Lam).T
        tau = kin.gravity - self.damping * self._mdiag * dq[:7]
        if self.posture_stiffness and self._N is not None:
            tau = tau + self._N @ (self.posture_stiffness * (self.posture - q[:7]))
        return tau

    def __call__(self, world: World) -> None:
        arm = world.arm
        arm.read()
        self.kin = arm.model.kinematics(arm.q, arm.dq, mass=self._count % self.refresh == 0)
        self._count += 1
        arm.apply(self.torques(self.kin, arm.q, arm.dq))


class CartesianImpedance:
    """Cartesian impedance control of the TCP with velocity feed-forward and a null-space posture.

    ``tau = g + J^T (K e + D (v_d - v)) + N (k_n (q_n - q) + d_n (dq_n - dq))``, with ``d_n``
    critical posture damping plus ``c diag(M)`` (all inside the null space, so the TCP stiffness
    is exact). The posture's velocity ``dq_n`` is fed forward: a posture that moves (the planned
    elbow along a path) is tracked without the lag ``d_n dq_n / k_n`` that damping against the
    joint velocity alone leaves (about 1 rad/(rad/s) at the default gains).

    Parameters
    ----------
    kp_pos, kp_rot : float
        Translational (N/m) and rotational (Nm/rad) stiffness.
    zeta : float
        Damping ratio of the Cartesian inertia-based damping.
    null_stiffness : float
        Posture stiffness (Nm/rad) towards ``posture``, projected into the null space.
    posture : ndarray, shape (7,)
        Null-space rest configuration.
    joint_damping : float
        Small inertia-scaled joint damping (1/s) that keeps the null space quiet.

    Attributes
    ----------
    target_position : ndarray, shape (3,)
    target_rotation : ndarray, shape (3, 3)
    target_twist : ndarray, shape (6,)
        Feed-forward linear and angular velocity of the target.
    posture_velocity : ndarray, shape (7,)
        Feed-forward joint velocity of ``posture`` (rad/s); zero for a posture at rest.
    error : ndarray, shape (6,)
        Last pose error.
    wrench : ndarray, shape (6,)
        Last commanded task wrench.
    """

    def __init__(self, kp_pos: float = 750.0, kp_rot: float = 250.0, zeta: float = 1.0,
                 null_stiffness: float = 5.0, posture: np.ndarray = HOME,
                 joint_damping: float = 1.0, refresh: int = REFRESH) -> None:
        self.stiffness = np.array([kp_pos] * 3 + [kp_rot] * 3, dtype=float)
        self.zeta = zeta
        self.null_stiffness = null_stiffness
        self.posture = np.asarray(posture, dtype=float)
        self.posture_velocity = np.zeros(7)
        self.joint_damping = joint_damping
        self.target_position = np.zeros(3)
        self.target_rotation = np.eye(3)
        self.target_twist = np.zeros(6)
        self.error = np.zeros(6)
        self.wrench = np.zeros(6)
        self.kin: Kinematics | None = None
        self.refresh = refresh
        self._count = 0
        self._D: np.ndarray | None = None

    def set_target(self, position, quaternion, twist=None) -> None:
        """Target TCP pose (3,), (4,) ``[x, y, z, w]`` and optional twist (6,)."""
        self.target_position = np.asarray(position, dtype=float)
        self.target_rotation = quat_to_rot(np.asarray(quaternion, dtype=float))
        self.target_twist = np.zeros(6) if twist is None else np.asarray(twist, dtype=float)

    def hold_current(self, world: World) -> None:
        """Target the TCP's current pose, at rest."""
        kin = world.arm.kinematics()
        self.target_position = kin.position.copy()
        self.target_rotation = kin.rotation.copy()
        self.target_twist = np.zeros(6)

    def _refresh(self, kin: Kinematics) -> None:
        Lam, Minv = cartesian_inertia(kin)
        J = kin.jacobian
        self._D = damping_matrix(Lam, self.stiffness, self.zeta)
        self._N = np.eye(7) - J.T @ (Minv @ J.T @ Lam).T
        self._mdiag = np.diag(kin.mass).copy()
        self._dn = (2.0 * np.sqrt(self.null_stiffness * self._mdiag)
                    + self.joint_damping * self._mdiag)

    def torques(self, kin: Kinematics, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """Joint torques (7,); refreshes the inertia terms when ``kin.mass`` is given."""
        if kin.mass is not None or self._D is None:
            self._refresh(kin)
        self.error = pose_error(self.target_position, self.target_rotation, kin)
        self.wrench = self.stiffness * self.error + self._D @ (self.target_twist - kin.velocity)
        tau0 = (self.null_stiffness * (self.posture - q[:7])
                + self._dn * (self.posture_velocity - dq[:7]))
        return kin.gravity + kin.jacobian.T @ self.wrench + self._N @ tau0

    def __call__(self, world: World) -> None:
        arm = world.arm
        arm.read()
        self.kin = arm.model.kinematics(arm.q, arm.dq, mass=self._count % self.refresh == 0)
        self._count += 1
        arm.apply(self.torques(self.kin, arm.q, arm.dq))
