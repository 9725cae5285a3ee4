"""The simulated Franka Panda: PyBullet body under torque control plus its pinocchio model.

The URDF is loaded with ``URDF_USE_INERTIA_FROM_FILE`` (so PyBullet and pinocchio share
inertias), the default velocity motors of the arm joints are disabled and link damping is zeroed:
the arm moves only under the torques a controller applies each 1 ms step. The fingers are
position-controlled with a force limit (the Panda gripper is a separate force-limited device).
"""

from __future__ import annotations

import numpy as np
import pybullet as p

from core.objects import GRIPPER_CLOSED, GRIPPER_MAX
from core.robot.model import N_ARM, PANDA_URDF, Kinematics, PandaModel
from core.tpkmp.poses import rot_to_quat

__all__ = ["FINGER_FORCE", "GRIPPER_MAX", "HOME", "Arm"]

HOME = np.array([0.0, -0.5, 0.0, -2.3, 0.0, 1.8, np.pi / 4])
"""Home configuration: TCP about 0.47 m ahead of the base, 0.35 m above the table, pointing down."""
FINGER_FORCE = 30.0
"""Force limit of each finger (N) when closing."""
FINGER_FRICTION = 1.5
FINGER_SPINNING = 2.5
"""Torsional friction of the finger pads. Bullet multiplies the coefficients of the two bodies in
contact; with the objects' 0.002 this gives 5 mm, the torsional friction of a pad pressing over a
patch of about 5 mm radius (2/3 mu r). Without it the object pivots freely about the closing axis
(a point contact), so a box held at one end and tipped would swing in the fingers."""
_ARM_JOINTS = list(range(N_ARM))
_FINGERS = [9, 10]
HAND_LINK = 8
_JOINTS = _ARM_JOINTS + _FINGERS
TCP_LINK = 11


class Arm:
    """The Panda in one PyBullet client.

    Attributes
    ----------
    body : int
        PyBullet body id.
    model : PandaModel
        Pinocchio model on the same URDF.
    q, dq : ndarray, shape (9,)
        Joint positions and velocities read by :meth:`read` (7 arm joints, 2 fingers).
    tau : ndarray, shape (7,)
        The torques applied at the last :meth:`apply` (after clipping).
    """

    def __init__(self, client: int, q0: np.ndarray = HOME) -> None:
        self.client = client
        self.body = p.loadURDF(PANDA_URDF, [0, 0, 0], useFixedBase=True,
                               flags=p.URDF_USE_INERTIA_FROM_FILE, physicsClientId=client)
        self.model = PandaModel()
        self.effort = self.model.effort.copy()
        self.velocity_limit = self.model.velocity_limit.copy()
        for j in range(p.getNumJoints(self.body, physicsClientId=client)):
            p.changeDynamics(self.body, j, linearDamping=0.0, angularDamping=0.0,
                             jointDamping=0.0, physicsClientId=client)
        p.changeDynamics(self.body, -1, linearDamping=0.0, angularDamping=0.0,
                         physicsClientId=client)
        for f in _FINGERS:
            p.changeDynamics(self.body, f, lateralFriction=FINGER_FRICTION,
                             spinningFriction=FINGER_SPINNING, physicsClientId=client)
        # the two fingers are coupled like the real gripper's rack (equal and opposite motion)
        gear = p.createConstraint(self.body, _FINGERS[0], self.body, _FINGERS[1], p.JOINT_GEAR,
                                  [1, 0, 0], [0, 0, 0], [0, 0, 0], physicsClientId=client)
        p.changeConstraint(gear, gearRatio=-1, erp=0.1, maxForce=20, physicsClientId=client)
        self.link_names = {j: p.getJointInfo(self.body, j, physicsClientId=client)[12].decode()
                           for j in range(p.getNumJoints(self.body, physicsClientId=client))}
        self.link_names[-1] = "panda_link0"
        self.q = np.zeros(9)
        self.dq = np.zeros(9)
        self.tau = np.zeros(N_ARM)
        self.gripper_command = GRIPPER_MAX
        self.reset(q0)

    # ----------------------------------------------------------------- state
    def reset(self, q: np.ndarray = HOME, gripper: float = GRIPPER_MAX) -> None:
        """Teleport the joints (only for set-up) and open the gripper to ``gripper`` metres."""
        c = self.client
        for j, v in zip(_ARM_JOINTS, q, strict=True):
            p.resetJointState(self.body, j, float(v), 0.0, physicsClientId=c)
        for f in _FINGERS:
            p.resetJointState(self.body, f, gripper / 2, 0.0, physicsClientId=c)
        p.setJointMotorControlArray(self.body, _ARM_JOINTS, p.VELOCITY_CONTROL,
                                    forces=[0.0] * N_ARM, physicsClientId=c)
        self.set_gripper(gripper)
        self.read()

    def read(self) -> None:
        """Read joint positions and velocities from PyBullet into :attr:`q`, :attr:`dq`."""
        states = p.getJointStates(self.body, _JOINTS, physicsClientId=self.client)
        self.q[:] = [s[0] for s in states]
        self.dq[:] = [s[1] for s in states]

    def kinematics(self) -> Kinematics:
        """Read the state and evaluate the model at it."""
        self.read()
        return self.model.kinematics(self.q, self.dq)

    def tcp_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """TCP position (3,) and quaternion ``[x, y, z, w]`` (4,) from the model at current q."""
        self.read()
        pos, R = self.model.fk(self.q)
        return pos, rot_to_quat(R)

    # --------------------------------------------------------------- actuation
    def apply(self, tau: np.ndarray) -> np.ndarray:
        """Apply arm torques (7,), clipped to the URDF effort limits; returns the applied torques.

        Call it once per physics step (the controllers do): PyBullet adds up TORQUE_CONTROL
        commands issued between two steps.
        """
        self.tau = np.clip(tau, -self.effort, self.effort)
        p.setJointMotorControlArray(self.body, _ARM_JOINTS, p.TORQUE_CONTROL,
                                    forces=self.tau.tolist(), physicsClientId=self.client)
        return self.tau

    def set_gripper(self, width: float, force: float = FINGER_FORCE) -> None:
        """Command the finger opening (m): below 0.04 closes fully with ``force`` per finger."""
        self.gripper_command = float(np.clip(width, 0.0, GRIPPER_MAX))
        target = 0.0 if self.gripper_command < GRIPPER_CLOSED else self.gripper_command / 2
        p.setJointMotorControlArray(self.body, _FINGERS, p.POSITION_CONTROL,
                                    targetPositions=[target, target], forces=[force, force],
                                    positionGains=[0.05, 0.05], physicsClientId=self.client)

    @property
    def gripper_width(self) -> float:
        """Measured finger opening (m), from the last :meth:`read`."""
        return float(self.q[7] + self.q[8])

    @property
    def gripper_closed(self) -> bool:
        return self.gripper_command < GRIPPER_CLOSED
