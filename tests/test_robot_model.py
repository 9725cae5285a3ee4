"""Pinocchio model vs PyBullet on the same URDF: gravity torques, TCP Jacobian and pose."""

import numpy as np
import pybullet as p
import pytest

from core.robot.arm import TCP_LINK
from core.robot.world import World
from core.tpkmp.poses import rot_to_quat


@pytest.fixture(scope="module")
def world():
    w = World()
    yield w
    w.close()


def _configs(n: int = 5) -> np.ndarray:
    rng = np.random.default_rng(3)
    lo = np.array([-2.8, -1.7, -2.8, -3.0, -2.8, 0.0, -2.8])
    hi = np.array([2.8, 1.7, 2.8, -0.1, 2.8, 3.7, 2.8])
    return rng.uniform(lo, hi, size=(n, 7))


def test_gravity_torques_agree(world):
    arm = world.arm
    for q in _configs():
        q9 = np.r_[q, 0.02, 0.02]
        g_pin = arm.model.gravity(q9)
        g_pb = p.calculateInverseDynamics(arm.body, q9.tolist(), [0.0] * 9, [0.0] * 9,
                                          physicsClientId=world.client)
        assert np.max(np.abs(g_pin - np.array(g_pb))) < 1e-11  # measured ~4e-14 Nm


def test_tcp_jacobian_and_pose_agree(world):
    arm = world.arm
    for q in _configs():
        arm.reset(q, gripper=0.04)
        q9 = arm.q.copy()
        J = arm.model.jacobian(q9)
        local = p.getLinkState(arm.body, TCP_LINK, physicsClientId=world.client)[2]
        lin, ang = p.calculateJacobian(arm.body, TCP_LINK, list(local), q9.tolist(),
                                       [0.0] * 9, [0.0] * 9, physicsClientId=world.client)
        J_pb = np.vstack([np.array(lin), np.array(ang)])
        assert np.max(np.abs(J - J_pb)) < 1e-11  # measured ~2e-15
        pos, R = arm.model.fk(q9)
        ls = p.getLinkState(arm.body, TCP_LINK, computeForwardKinematics=1,
                            physicsClientId=world.client)
        assert np.linalg.norm(pos - np.array(ls[4])) < 1e-6  # PyBullet link states are float32
        q_pin = rot_to_quat(R)
        q_pb = np.array(ls[5])
        assert min(np.linalg.norm(q_pin - q_pb), np.linalg.norm(q_pin + q_pb)) < 1e-6
