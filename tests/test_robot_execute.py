"""Execution safety: workspace refusal, contact-force stop, cancellation, progress."""

import numpy as np

from core.robot.execute import execute_trajectory, waypoint_trajectory
from core.robot.world import World


def test_workspace_violation_is_refused_before_moving():
    with World() as world:
        p0, q0 = world.arm.tcp_pose()
        t = np.array([0.0, 1.0])
        res = execute_trajectory(world, t, np.array([p0, [1.2, 0.0, 0.3]]), np.array([q0, q0]),
                                 np.array([0.08, 0.08]))
        assert not res.ok and "workspace" in res.reason and "x = 1.200" in res.reason
        assert np.linalg.norm(world.arm.tcp_pose()[0] - p0) < 1e-6


def test_pressing_into_the_table_stops_with_a_reason():
    with World() as world:
        p0, q0 = world.arm.tcp_pose()
        # command the TCP 8 cm below the table top: the fingers hit the table and press
        traj = waypoint_trajectory(p0, q0, [(p0 * [1, 1, 0] + [0, 0, 0.0], q0, 0.08, 3.0)])
        traj[1][-1, 2] = 0.0
        res = execute_trajectory(world, traj[0], traj[1] - [0, 0, 0.0], traj[2], traj[3])
        assert res.ok  # reaching z = 0 touches lightly (fingertips are below the TCP) ...
        deep = waypoint_trajectory(*world.arm.tcp_pose(), [(p0 * [1, 1, 0], q0, 0.08, 0.5)])
        deep[1][:, 2] -= np.linspace(0, 0.0, len(deep[0]))
        # ... then push down through it by forcing the target below the workspace's floor
        p_low = deep[1].copy()
        p_low[:, 2] = np.minimum(p_low[:, 2], 0.0)
        from core.robot import execute as ex
        floor = ex.WORKSPACE["z"]
        ex.WORKSPACE["z"] = (-0.2, floor[1])
        try:
            p_low[-1, 2] = -0.15
            p_low[len(p_low) // 2:, 2] = -0.15
            res = execute_trajectory(world, deep[0], p_low, deep[2], deep[3])
        finally:
            ex.WORKSPACE["z"] = floor
        assert not res.ok
        assert "safety stop" in res.reason and "table" in res.reason and " N " in res.reason
        assert res.max_contact_force > ex.FORCE_LIMIT or res.max_contact_force > 60


def test_cancel_and_progress():
    with World() as world:
        p0, q0 = world.arm.tcp_pose()
        traj = waypoint_trajectory(p0, q0, [(p0 + [0.0, 0.1, 0.0], q0, 0.08, 3.0)])
        calls = []
        state = {"n": 0}

        def stop():
            state["n"] += 1
            return state["n"] > 100  # about 1 s of simulated time

        res = execute_trajectory(world, *traj, progress=calls.append, should_stop=stop)
        assert res.cancelled and not res.ok and res.reason.startswith("cancelled at t = 1.0")
        assert res.duration < 1.5
        assert all(0.0 <= c <= 1.0 for c in calls)
