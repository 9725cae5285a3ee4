"""Pinocchio kinematics and dynamics of the Franka Panda, built from the same URDF PyBullet loads.

The model has nine configuration variables: the seven arm joints then the two finger joints, in the
URDF's tree order. The tool centre point (TCP) is the URDF frame ``panda_grasptarget``, between the
fingertips, 0.105 m along the hand's z axis; its Jacobian is expressed LOCAL_WORLD_ALIGNED (linear
velocity of the TCP point and angular velocity, both in world axes).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin
import pybullet_data

__all__ = ["PANDA_URDF", "TCP_FRAME", "Kinematics", "PandaModel"]

PANDA_URDF = str(Path(pybullet_data.getDataPath()) / "franka_panda" / "panda.urdf")
TCP_FRAME = "panda_grasptarget"
N_ARM = 7


@dataclass(slots=True)
class Kinematics:
    """Model quantities at one state (arm joints only, fingers held fixed).

    Attributes
    ----------
    position : ndarray, shape (3,)
        TCP position (m).
    rotation : ndarray, shape (3, 3)
        TCP orientation matrix (columns: TCP axes in world).
    jacobian : ndarray, shape (6, 7)
        ``[v; omega] = J dq`` for the arm joints (LOCAL_WORLD_ALIGNED).
    mass : ndarray, shape (7, 7) or None
        Joint-space inertia of the arm joints (None when not evaluated).
    gravity : ndarray, shape (7,)
        Gravity torques g(q) of the arm joints.
    velocity : ndarray, shape (6,)
        TCP twist ``J dq`` (m/s, rad/s).
    """

    position: np.ndarray
    rotation: np.ndarray
    jacobian: np.ndarray
    mass: np.ndarray | None
    gravity: np.ndarray
    velocity: np.ndarray


class PandaModel:
    """Pinocchio model of the Panda (``nq = 9``: 7 arm joints then 2 fingers)."""

    def __init__(self, urdf: str = PANDA_URDF) -> None:
        self.model = pin.buildModelFromUrdf(urdf)
        self.data = self.model.createData()
        self.tcp = self.model.getFrameId(TCP_FRAME)
        self.lower = self.model.lowerPositionLimit[:N_ARM].copy()
        self.upper = self.model.upperPositionLimit[:N_ARM].copy()
        self.effort = self.model.effortLimit[:N_ARM].copy()
        self.velocity_limit = self.model.velocityLimit[:N_ARM].copy()

    @property
    def nq(self) -> int:
        return int(self.model.nq)

    def gravity(self, q: np.ndarray) -> np.ndarray:
        """Gravity torques, shape (9,), for ``q`` shape (9,)."""
        return pin.computeGeneralizedGravity(self.model, self.data, q).copy()

    def fk(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """TCP position (3,) and rotation (3, 3) for ``q`` shape (9,)."""
        pin.framesForwardKinematics(self.model, self.data, q)
        M = self.data.oMf[self.tcp]
        return M.translation.copy(), M.rotation.copy()

    def jacobian(self, q: np.ndarray) -> np.ndarray:
        """TCP frame Jacobian (LOCAL_WORLD_ALIGNED), shape (6, 9)."""
        return pin.computeFrameJacobian(self.model, self.data, q, self.tcp,
                                        pin.LOCAL_WORLD_ALIGNED).copy()

    def mass(self, q: np.ndarray) -> np.ndarray:
        """Joint-space inertia, shape (9, 9), symmetric."""
        return pin.crba(self.model, self.data, q).copy()

    def kinematics(self, q: np.ndarray, dq: np.ndarray, mass: bool = True) -> Kinematics:
        """Everything a controller needs at ``(q, dq)``, shapes (9,), (9,).

        With ``mass=False`` the inertia is skipped (``Kinematics.mass`` is None), for controllers
        that refresh it at a lower rate.
        """
        m, d = self.model, self.data
        pin.computeJointJacobians(m, d, q)
        pin.updateFramePlacement(m, d, self.tcp)
        J = pin.getFrameJacobian(m, d, self.tcp, pin.LOCAL_WORLD_ALIGNED)[:, :N_ARM].copy()
        M = pin.crba(m, d, q)[:N_ARM, :N_ARM].copy() if mass else None  # binding returns it full
        g = pin.computeGeneralizedGravity(m, d, q)[:N_ARM].copy()
        T = d.oMf[self.tcp]
        return Kinematics(T.translation.copy(), T.rotation.copy(), J, M, g, J @ dq[:N_ARM])
