"""Kinesthetic teaching: the hand drags the gravity-compensated arm; teleop steps; recording."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from core.robot.recording import Recording
from core.robot.teach import Hand, Teleop
from core.robot.world import World


def test_hand_drags_arm_to_target_and_it_stays():
    with World() as world:
        hand = Hand(world)
        hand.attach()
        p0, _ = world.arm.tcp_pose()
        hand.move(0.05, -0.04, -0.06)
        world.step(2500)
        e_pos, e_rot = hand.error()
        assert e_pos < 2e-3 and e_rot < 0.02
        assert np.linalg.norm(world.arm.tcp_pose()[0] - (p0 + [0.05, -0.04, -0.06])) < 2e-3
        assert np.abs(world.arm.tau).max() > 0  # gravity compensation torques only
        hand.detach()  # let go: gravity compensation alone keeps it there
        world.step(500)
        p1, _ = world.arm.tcp_pose()
        world.step(2000)
        assert np.linalg.norm(world.arm.tcp_pose()[0] - p1) < 1e-3


def test_teleop_steps_gripper_and_recording(tmp_path):
    with World() as world:
        tele = Teleop(world, step=0.01)
        p0, _ = world.arm.tcp_pose()
        tele.start_recording()
        for _ in range(3):
            tele.translate(x=1)
            tele.step(0.4)
        tele.rotate(yaw=2)
        tele.step(0.6)
        assert tele.toggle_gripper() is False  # closes
        tele.step(0.6)
        assert world.arm.gripper_width < 0.005
        rec = tele.stop_recording(tmp_path / "teleop.npz", task="test")
        tele.close()
    moved = rec.position[-1] - p0
    assert moved[0] == pytest.approx(0.03, abs=0.003)
    assert np.linalg.norm(moved[1:]) < 0.003
    back = Recording.load(tmp_path / "teleop.npz")
    assert len(back) == len(rec) == pytest.approx(1 + 100 * 2.4, abs=1)
    assert back.meta["demonstrator"] == "teleop" and back.meta["task"] == "test"
    assert back.gripper[0] == pytest.approx(0.08) and back.gripper[-1] == 0.0
    turn = (Rotation.from_quat(back.quaternion[-1]) * Rotation.from_quat(back.quaternion[0]).inv())
    assert turn.as_rotvec() == pytest.approx([0.0, 0.0, 0.1], abs=0.02)  # two yaw steps


def test_discard_drops_samples():
    with World() as world:
        tele = Teleop(world)
        tele.start_recording()
        tele.step(0.2)
        tele.discard()
        assert not tele.recording
        with pytest.raises(ValueError):
            tele.stop_recording()
