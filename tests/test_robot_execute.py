"""Execution safety: workspace refusal, contact-force stop, cancellation, progress, speed
limits."""

import numpy as np
import pytest

from core.robot import execute as ex
from core.robot.demonstrator import grasp_pose
from core.robot.execute import execute_trajectory, waypoint_trajectory
from core.robot.scenes import make_scene
from core.robot.world import World
from core.tpkmp.poses import quat_multiply, rot_to_quat


def test_workspace_violation_is_refused_before_moving():
    with World() as world:
        p0, q0 = world.arm.tcp_pose()
        t = np.array([0.0, 1.0])
        res = execute_trajectory(world, t, np.array([p0, [1.2, 0.0, 0.3]]), np.array([q0, q0]),
                                 np.array([0.08, 0.08]))
        assert not res.ok and "workspace" in res.reason
        assert "x = 1.2000 m, 350.0 mm outside [0.15, 0.85]" in res.reason
        assert np.linalg.norm(world.arm.tcp_pose()[0] - p0) < 1e-6
    # a sample just behind the boundary says by how much (it printed as "x = 0.150 m outside")
    bad = ex.workspace_violation(np.array([[0.1496, 0.0, 0.3]]))
    assert "x = 0.1496 m, 0.4 mm outside [0.15, 0.85]" in bad
    # a path that crosses the wall says how deep it goes, not where it first crossed
    # (the first of these samples is 0.4 mm out, the path 68 mm: read as 0.4 mm, it was not)
    path = np.array([[0.30, 0.0, 0.3], [0.1496, 0.0, 0.3], [0.082, 0.0, 0.3], [0.14, 0.0, 0.3]])
    assert ex.workspace_violation(path) == (
        "sample 2 leaves the workspace: x = 0.0820 m, 68.0 mm outside [0.15, 0.85] "
        "(3 samples outside from sample 1)")
    # and so does the reach (it printed "0.861 m from the shoulder > 0.86")
    far = np.array([[0.84, 0.0, 0.333 + np.sqrt(0.8611**2 - 0.84**2)]])
    assert ex.workspace_violation(far) == (
        "sample 0 is out of reach: 0.8611 m from the shoulder, 1.1 mm beyond the 0.86 m reach")


def test_pressing_into_the_table_stops_with_a_reason(monkeypatch):
    monkeypatch.setitem(ex.WORKSPACE, "z", (-0.2, 0.8))  # let the target go below the table top
    with World() as world:
        p0, q0 = world.arm.tcp_pose()
        goal = np.array([p0[0], p0[1], -0.08])
        traj = waypoint_trajectory(p0, q0, [(goal, q0, 0.08, 3.0)])
        res = execute_trajectory(world, *traj)
        assert not res.ok and not res.cancelled
        assert res.reason.startswith("safety stop") and "and table exceeds 70 N" in res.reason
        assert res.max_contact_force > ex.FORCE_LIMIT
        # stopped safely: the arm holds just above the table instead of pushing on
        world.step(500)
        assert ex.contact_forces(world)[0][0] < ex.FORCE_LIMIT
        assert world.arm.tcp_pose()[0][2] > 0.0


def test_the_monitor_drops_solver_impulses_but_not_a_pressing_contact():
    held = [(30.0, "panda_leftfinger", "cracker_box"), (30.0, "panda_rightfinger", "cracker_box")]
    spike = held + [(88.0, "held cracker_box", "table")]
    mon = ex.ForceMonitor()
    assert ex.excessive_force(spike) is not None  # unfiltered, the 88 N impulse would stop it
    # an impulse in one sample of three is dropped, wherever it falls
    assert [mon.excess(x) for x in (spike, held, held, spike, held, held)] == [None] * 6
    # a contact in two samples of three counts at its middle value
    mon = ex.ForceMonitor()
    press = [held + [(f, "held cracker_box", "table")] for f in (91.0, 75.0, 20.0, 95.0)]
    got = [mon.excess(x) for x in press]
    assert got[0] is None  # seen once
    assert got[1] == (75.0, "held cracker_box", "table", ex.FORCE_LIMIT)  # median(0, 91, 75)
    assert got[2] == (75.0, "held cracker_box", "table", ex.FORCE_LIMIT)  # median(91, 75, 20)
    assert got[3] == (75.0, "held cracker_box", "table", ex.FORCE_LIMIT)  # median(75, 20, 95)
    assert [f for f, *_ in mon.update(held)] == [30.0, 30.0, 20.0]  # median(20, 95, 0)


def test_a_held_object_pressed_on_the_table_is_the_robot_touching_it(monkeypatch):
    monkeypatch.setitem(ex.WORKSPACE, "z", (-0.3, 0.8))
    with World() as world:
        world.load_scene(make_scene("pick", pick="potted_meat_can"))
        pos, quat = world.object_pose("potted_meat_can")
        g, R = grasp_pose("potted_meat_can", pos, quat)
        q = rot_to_quat(R)
        start_p, start_q = world.arm.tcp_pose()
        down = g - [0.0, 0.0, 0.25]  # the can's bottom 25 cm into the table
        traj = waypoint_trajectory(start_p, start_q, [
            (g + [0, 0, 0.10], q, 0.08, 2.0), (g, q, 0.08, 1.5), (g, q, 0.0, 0.8),
            (g + [0, 0, 0.05], q, 0.0, 1.0), (down, q, 0.0, 3.0)])
        res = execute_trajectory(world, *traj)
        assert not res.ok
        assert "between held potted_meat_can and table exceeds 70 N" in res.reason
        # stopped while still holding it, the can's weight on the table well under the limit
        forces = ex.contact_forces(world)
        assert ex.held_bodies(forces) == {"potted_meat_can"}
        assert ex.excessive_force(forces) is None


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


def test_speed_limit_stretches_only_the_samples_that_are_too_fast():
    t = np.arange(5) * 0.1
    p = np.zeros((5, 3))
    p[:, 0] = [0.0, 0.01, 0.02, 0.22, 0.23]  # 0.1 m/s except one 2 m/s jump
    q = np.tile([0.0, 0.0, 0.0, 1.0], (5, 1))
    q[4] = [0.0, 0.0, np.sin(0.3), np.cos(0.3)]  # 0.6 rad in 0.1 s = 6 rad/s
    out = ex.speed_limited(t, p, q, max_speed=0.5, max_rate=2.0)
    np.testing.assert_allclose(np.diff(out), [0.1, 0.1, 0.2 / 0.5, 0.6 / 2.0], rtol=1e-9)
    assert out[0] == 0.0
    slow = ex.speed_limited(t, p * 0.01, np.tile([0.0, 0.0, 0.0, 1.0], (5, 1)))
    np.testing.assert_allclose(slow, t)  # already slow enough: untouched


def test_the_speed_override_slows_a_move_the_joints_cannot_follow():
    # 2 rad of yaw and 15 cm in 0.8 s: the TCP limits are off, so only the override can help
    results = {}
    for override in (False, True):
        with World() as world:
            p0, q0 = world.arm.tcp_pose()
            q1 = quat_multiply(np.array([0.0, 0.0, np.sin(1.0), np.cos(1.0)]), q0)
            goal = p0 + [0.0, 0.15, 0.0]
            traj = waypoint_trajectory(p0, q0, [(goal, q1, 0.08, 0.8), (goal, q1, 0.08, 0.5)])
            results[override] = execute_trajectory(world, *traj, max_speed=None,
                                                   override=override)
            if override:
                assert np.linalg.norm(world.arm.tcp_pose()[0] - goal) < 0.005
    assert not results[False].ok and "joint 7 velocity" in results[False].reason
    assert results[False].slowest_rate == 1.0
    fast, slowed = results[False], results[True]
    assert slowed.ok and slowed.slowest_rate < 0.8 and slowed.duration > fast.duration


def test_override_rate_follows_the_joint_load():
    assert ex.override_rate(1.0, 0.5) == 1.0 and ex.override_rate(1.0, 0.75) == 1.0
    rate, steps = 1.0, 0
    while rate > ex.OVERRIDE_MIN:  # at 95 % of a limit: down to the minimum in 16 steps
        rate, steps = ex.override_rate(rate, 0.95), steps + 1
    assert steps in (16, 17) and rate == ex.OVERRIDE_MIN  # 0.05 per 1 ms step
    # at 85 % the rate aims at 0.6: it falls fast from above and climbs slowly from below
    assert ex.override_rate(1.0, 0.85) == pytest.approx(0.95)
    assert ex.override_rate(0.5, 0.85) == pytest.approx(0.502)
    assert ex.override_rate(0.599, 0.85) == pytest.approx(0.6)


def test_the_palm_on_a_held_object_is_part_of_the_grasp():
    # a box held between both fingers that leans on the palm: the grasp's own force
    held = [(90.0, "panda_hand", "cracker_box"), (60.0, "panda_leftfinger", "cracker_box"),
            (60.0, "panda_rightfinger", "cracker_box")]
    assert ex.held_bodies(held) == {"cracker_box"}
    assert ex.excessive_force(held) is None
    # the same palm force on a box only one finger touches is a collision
    pushed = [(90.0, "panda_hand", "cracker_box"), (60.0, "panda_leftfinger", "cracker_box")]
    assert ex.held_bodies(pushed) == frozenset()
    assert ex.excessive_force(pushed) == (90.0, "panda_hand", "cracker_box", ex.FORCE_LIMIT)
    # holding something never lifts the limits against anything else, nor the table's
    other = held + [(75.0, "panda_hand", "master_chef_can"), (75.0, "panda_leftfinger", "table")]
    assert ex.excessive_force(other)[:3] == (75.0, "panda_hand", "master_chef_can")
    assert ex.excessive_force(held + [(75.0, "panda_rightfinger", "table")])[2] == "table"
    # the grasp's internal forces have no limit (a wedged box spikes); the held box's own
    # contacts with the world are the robot's and have the links' limit
    assert ex.excessive_force(held + [(450.0, "panda_hand", "cracker_box")]) is None
    on_can = held + [(75.0, "held cracker_box", "master_chef_can")]
    assert ex.excessive_force(on_can) == (75.0, "held cracker_box", "master_chef_can",
                                          ex.FORCE_LIMIT)
    # a finger on an object it does not hold keeps the fingers' limit
    assert ex.excessive_force(held + [(210.0, "panda_leftfinger", "apple")])[3] == 200.0
