"""Real contact grasps (friction only, no constraints): objects stay in hand through a lift."""

import numpy as np
import pytest

from core.robot import checks
from core.robot.demonstrator import grasp_pose
from core.robot.execute import execute_trajectory, waypoint_trajectory
from core.robot.scenes import make_scene
from core.robot.world import World
from core.tpkmp.poses import rot_to_quat


@pytest.mark.parametrize("label", ["apple", "potted_meat_can"])
def test_grasped_object_stays_in_hand_through_lift_and_transport(label):
    with World() as world:
        world.load_scene(make_scene("pick", pick=label))
        pos, quat = world.object_pose(label)
        g, R = grasp_pose(label, pos, quat)
        q = rot_to_quat(R)
        up = g + [0.0, 0.0, 0.30]
        moved = up + [0.0, 0.25, 0.0]
        start_p, start_q = world.arm.tcp_pose()
        traj = waypoint_trajectory(start_p, start_q, [
            (g + [0, 0, 0.10], q, 0.08, 2.0),
            (g, q, 0.08, 1.5),
            (g, q, 0.0, 0.8),          # close (force-limited), wait
            (up, q, 0.0, 2.0),         # 0.3 m lift
            (moved, q, 0.0, 2.0),      # transport
        ])
        res = execute_trajectory(world, *traj, settle=0.5)
        assert res.ok, res.reason
        held = checks.grasped(world, label)
        assert held.ok, held.reason
        obj, _ = world.object_pose(label)
        tcp, _ = world.arm.tcp_pose()
        assert obj[2] - pos[2] == pytest.approx(0.30, abs=0.01)  # lifted with the hand
        assert np.linalg.norm((obj - tcp)[:2]) < 0.01           # did not slip sideways
        assert 0.03 < world.arm.gripper_width < 0.078            # fingers on the object
