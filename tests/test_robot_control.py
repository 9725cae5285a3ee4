"""Gravity compensation and Cartesian impedance on the simulated Panda (numbers that matter)."""

import numpy as np
import pybullet as p
import pytest

from core.robot.arm import HAND_LINK
from core.robot.control import CartesianImpedance, GravityCompensation
from core.robot.execute import execute_trajectory, min_jerk
from core.robot.world import World


def _push(force):
    def fn(world):
        pos, _ = world.arm.tcp_pose()
        p.applyExternalForce(world.arm.body, HAND_LINK, list(force), pos.tolist(), p.WORLD_FRAME,
                             physicsClientId=world.client)
    return fn


@pytest.fixture
def world():
    w = World()
    yield w
    w.close()


def test_gravity_compensation_holds_and_push_then_stays(world):
    world.controller = GravityCompensation()
    p0, _ = world.arm.tcp_pose()
    world.step(2000)
    p1, _ = world.arm.tcp_pose()
    assert np.linalg.norm(p1 - p0) < 1e-3  # drift < 1 mm over 2 s
    push = _push((0.0, 15.0, 0.0))
    world.add_pre_step(push)
    world.step(300)
    world.remove_pre_step(push)
    world.step(3000)  # let it come to rest
    p2, _ = world.arm.tcp_pose()
    moved = np.linalg.norm(p2 - p1)
    assert moved > 0.01  # the push moved the arm by centimetres ...
    world.step(2000)
    p3, _ = world.arm.tcp_pose()
    assert np.linalg.norm(p3 - p2) < 1e-3  # ... and it stays where it was left


def test_static_stiffness_matches_kp(world):
    imp = CartesianImpedance()
    imp.hold_current(world)
    world.controller = imp
    x0 = imp.target_position.copy()
    world.add_pre_step(_push((10.0, 0.0, 0.0)))
    world.step(3000)
    d = world.arm.tcp_pose()[0] - x0
    assert d[0] == pytest.approx(10.0 / 750.0, rel=0.02)  # 13.3 mm
    assert np.linalg.norm(d[1:]) < 5e-4


def test_tracking_smooth_10s_trajectory(world):
    pos, quat = world.arm.tcp_pose()
    t = np.linspace(0.0, 10.0, 1001)
    goal = pos + np.array([0.12, 0.25, -0.20])
    b, _ = min_jerk(t / t[-1])
    traj = pos + b[:, None] * (goal - pos)
    res = execute_trajectory(world, t, traj, np.tile(quat, (len(t), 1)), np.full(len(t), 0.08),
                             settle=0.5)
    assert res.ok, res.reason
    assert res.tracking_error_final < 2e-3
    assert res.tracking_error_max < 5e-3  # velocity feed-forward keeps the lag small
    assert np.linalg.norm(world.arm.tcp_pose()[0] - goal) < 2e-3


def _self_motion(q0: np.ndarray, steps: int, step: float) -> np.ndarray:
    """Postures (steps + 1, 7) that turn the elbow about its self-motion, the TCP held still."""
    from core.robot.ik import solve_ik
    from core.robot.model import PandaModel

    m = PandaModel()
    q9 = np.zeros(m.nq)
    q9[:7] = q0
    p0, R0 = m.fk(q9)
    q, qs = q0.copy(), [q0.copy()]
    for _ in range(steps):
        q9[:7] = q
        J = m.jacobian(q9)[:, :7]
        d = (np.eye(7) - np.linalg.pinv(J) @ J)[:, 0]  # the self-motion that turns joint 1
        res = solve_ik(p0, R0, starts=[q + step * d / np.linalg.norm(d)], iterations=60)
        assert res.ok
        q = res.q
        qs.append(q)
    return np.array(qs)


class _DampedOnly(CartesianImpedance):
    """The null-space posture damped against the joint velocity alone (no feed-forward)."""

    posture_velocity = property(lambda self: np.zeros(7), lambda self, value: None)


@pytest.mark.parametrize("controller, lag", [(CartesianImpedance, (0.0, 0.05)),
                                             (_DampedOnly, (0.3, 9.0))])
def test_a_moving_posture_is_tracked_without_lag(world, controller, lag):
    """The planned elbow swings in 2 s with the hand still: the feed-forward follows it (0.004 rad
    behind at the end); damping against the joint velocity alone lags by ``d_n dq_n / k_n``
    (0.45 rad; in the pose suite the arm then took another branch and stuck on a wrist limit)."""
    q0 = world.arm.q[:7].copy()
    qs = _self_motion(q0, 60, 0.02)
    assert abs(qs[-1, 0] - q0[0]) > 0.8  # joint 1 turns 0.84 rad in 2 s
    pos, quat = world.arm.tcp_pose()
    t = np.linspace(0.0, 2.0, 201)
    res = execute_trajectory(world, t, np.tile(pos, (len(t), 1)), np.tile(quat, (len(t), 1)),
                             np.full(len(t), 0.08), settle=0.0, controller=controller(),
                             postures=(np.linspace(0.0, 2.0, len(qs)), qs))
    assert res.ok, res.reason
    assert res.tracking_error_max < 3e-3  # the hand stays put either way
    behind = float(np.max(np.abs(world.arm.q[:7] - qs[-1])))
    assert lag[0] <= behind < lag[1]
