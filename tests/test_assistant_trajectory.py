"""From a skill's prediction to what runs: leaving from the arm's pose, bridging loose transits,
equivalent frames of symmetric objects, the arm's reach along the path."""

import numpy as np
import pytest

from core.assistant.trajectory import bridge_loose, leave_from
from core.robot.arm import HOME
from core.robot.plan import plan_joints
from core.tpkmp import Trajectory
from core.tpkmp.poses import quat_exp, quat_log, quat_multiply, quat_to_matrix, rot_to_quat

DOWN = np.array([1.0, 0.0, 0.0, 0.0])


def _traj(sd_of_phase, n=101):
    """A trajectory along x at 0.3 m height, pointing down, with position std ``sd(s)``."""
    s = np.linspace(0.0, 1.0, n)
    pos = np.column_stack([0.3 + 0.3 * s, 0.1 * np.sin(3 * s), 0.3 + 0.1 * np.sin(np.pi * s)])
    turn = quat_exp(np.column_stack([np.zeros(n), np.zeros(n), 0.8 * s]))
    quat = quat_multiply(turn, np.broadcast_to(DOWN, (n, 4)))
    cov = np.zeros((n, 7, 7))
    sd = np.array([sd_of_phase(x) for x in s])
    cov[:, np.arange(6), np.arange(6)] = sd[:, None] ** 2
    cov[:, 6, 6] = 1e-6
    return Trajectory(s, pos, quat, np.full(n, 0.08), cov, 10.0)


def test_the_motion_leaves_from_the_arm_and_joins_where_the_demonstrations_agree():
    traj = _traj(lambda s: 0.1 if s < 0.2 else 0.005)
    start_p = np.array([0.45, -0.1, 0.45])
    start_q = quat_multiply(quat_exp(np.array([0.0, 0.0, -0.5])), DOWN)
    out = leave_from(traj, start_p, start_q)
    k = 20  # the first certain sample (s = 0.2)
    np.testing.assert_allclose(out.position[0], start_p, atol=1e-12)
    np.testing.assert_allclose(out.position[k:], traj.position[k:], atol=1e-12)
    np.testing.assert_allclose(out.quaternion[k:], traj.quaternion[k:], atol=1e-12)
    mid = out.position[k // 2]  # minimum jerk: half way at half the window
    np.testing.assert_allclose(mid, 0.5 * (start_p + traj.position[k]), atol=1e-9)
    angle = np.linalg.norm(quat_log(quat_multiply(out.quaternion[0],
                                                  start_q * np.array([-1, -1, -1, 1]))))
    assert angle < 1e-9


def test_a_loose_transit_is_bridged_straight_keeping_its_height():
    traj = _traj(lambda s: 0.003 if s <= 0.3 or 0.7 <= s <= 0.9 else 0.2)
    out = bridge_loose(traj)
    a, b = 30, 70
    np.testing.assert_allclose(out.position[: a + 1], traj.position[: a + 1], atol=1e-12)
    np.testing.assert_allclose(out.position[b:91], traj.position[b:91], atol=1e-12)
    u = (np.arange(a, b + 1) - a) / (b - a)
    m = 10 * u**3 - 15 * u**4 + 6 * u**5
    line = traj.position[a, :2] + m[:, None] * (traj.position[b, :2] - traj.position[a, :2])
    np.testing.assert_allclose(out.position[a:b + 1, :2], line, atol=1e-12)
    # the height keeps the predicted bump (here the ends already meet it: unchanged)
    np.testing.assert_allclose(out.position[a:b + 1, 2], traj.position[a:b + 1, 2], atol=1e-12)
    # after the last governed sample the hand keeps its horizontal place
    np.testing.assert_allclose(out.position[91:, :2] - traj.position[90, :2], 0.0, atol=1e-12)
    dots = np.abs(np.sum(out.quaternion[1:] * out.quaternion[:-1], axis=1))
    assert dots.min() > 0.99  # a smooth turn, no flips


def test_a_path_governed_throughout_is_unchanged():
    traj = _traj(lambda s: 0.004)
    out = bridge_loose(traj)
    np.testing.assert_array_equal(out.position, traj.position)


def test_the_arm_reaches_a_path_in_front_of_it_but_not_beyond_its_reach():
    n = 30
    s = np.linspace(0, 1, n)
    R = quat_to_matrix(np.broadcast_to(DOWN, (n, 4)))
    near = np.column_stack([0.35 + 0.2 * s, -0.1 + 0.2 * s, np.full(n, 0.2)])
    plan = plan_joints(s * 5, near, R, HOME, samples=12)
    assert plan.feasible and plan.q.shape == (12, 7)
    assert 0.0 < plan.travel < 7.0
    far = near.copy()
    far[:, 0] += 0.6  # 0.95-1.15 m ahead: beyond the Panda's reach
    plan = plan_joints(s * 5, far, R, HOME, samples=12)
    assert plan.unreachable.all() and plan.cost() > 12 * 7 * 2 * np.pi


@pytest.mark.parametrize("label, count", [("cracker_box", 2), ("measurement_station", 4),
                                          ("master_chef_can", 12)])
def test_equivalent_frames_of_a_symmetric_object(label, count):
    from core.assistant.frames import skill_frame_choices
    from core.objects import model_for
    from core.perception.types import DetectedObject, Observation
    from skill_library.skill import Skill

    class _Schema:  # only what the frames read of a schema
        primitive_skills = ()

    yaw = 0.4
    det = DetectedObject(label, [0.5, 0.2, model_for(label).size[2] / 2],
                         [0, 0, np.sin(yaw / 2), np.cos(yaw / 2)], model_for(label).size, 1.0,
                         "truth")
    skill = Skill.__new__(Skill)
    skill.provenance = {"frames": "anchored", "frame_yaw": {"object": -0.8},
                        "frame_bearing": {"object": -0.3}}
    skill.schema = _Schema()
    choices = skill_frame_choices(skill, Observation([det]), {"object": label})
    assert len(choices) == count
    yaws = [2 * np.arctan2(c["object"].quaternion[2], c["object"].quaternion[3])
            for c in choices]
    if count == 12:  # the first keeps the demonstrated approach as seen from the base
        bearing = np.arctan2(0.2, 0.5)
        from core.assistant.frames import ROUND_YAW

        expected = ROUND_YAW + bearing - (-0.3)
        assert np.angle(np.exp(1j * (yaws[0] - expected))) == pytest.approx(0.0, abs=1e-9)
    else:  # the first is the equivalent orientation nearest the demonstrated yaw
        d = [abs(np.angle(np.exp(1j * (y + 0.8)))) for y in yaws]
        assert d[0] == min(d)
    assert len({round(float(np.angle(np.exp(1j * y))), 6) for y in yaws}) == count


def test_a_path_that_needs_the_wrist_at_its_limit_is_not_feasible():
    """A hand turned so far that the wrist sits at its limit is reported pinned (the controller
    cannot follow once the path asks a little more), unless a posture clear of every limit
    reaches it; a path in the wrist's comfortable range is feasible."""
    from core.robot.model import PandaModel
    from core.robot.plan import PINNED

    m = PandaModel()
    n = 20
    s = np.linspace(0, 1, n)
    q = np.concatenate([HOME[:7], [0.04, 0.04]])
    q[6] = m.upper[6] - 0.02  # the last joint 1 degree from its limit
    p, R = m.fk(q)
    path = np.broadcast_to(p, (n, 3)).copy()
    plan = plan_joints(s * 5, path, np.broadcast_to(R, (n, 3, 3)), q[:7], samples=8)
    clear = np.all((plan.q > m.lower + PINNED) & (plan.q < m.upper - PINNED), axis=1)
    np.testing.assert_array_equal(plan.pinned, ~clear)
    assert plan.feasible == bool(clear.all() and not plan.unreachable.any())
    assert plan.pinned.any() or plan.feasible  # never feasible while leaning on a limit
    q[6] = 0.3  # the same hand position, the wrist well inside its range
    p, R = m.fk(q)
    plan = plan_joints(s * 5, np.broadcast_to(p, (n, 3)).copy(),
                       np.broadcast_to(R, (n, 3, 3)), q[:7], samples=8)
    assert plan.feasible and not plan.pinned.any()


def test_the_hand_turned_half_a_turn_holds_the_same_way_and_frees_a_pinned_wrist():
    """The turned trajectory keeps every position and approach axis and reverses the fingers'
    axes (closed form); a path that pins the last joint at its limit becomes feasible turned
    (joint 7 half a turn away), as plan_execution then chooses it."""
    from core.assistant.trajectory import hand_turned
    from core.robot.model import PandaModel

    t = _traj(lambda s: 0.01)
    turned = hand_turned(t)
    R, Rt = quat_to_matrix(t.quaternion), quat_to_matrix(turned.quaternion)
    np.testing.assert_array_equal(turned.position, t.position)
    np.testing.assert_allclose(Rt[:, :, 2], R[:, :, 2], atol=1e-12)
    np.testing.assert_allclose(Rt[:, :, :2], -R[:, :, :2], atol=1e-12)
    back = quat_to_matrix(hand_turned(turned).quaternion)
    np.testing.assert_allclose(back, R, atol=1e-12)

    m = PandaModel()
    n = 20
    s = np.linspace(0, 1, n)
    q = np.concatenate([HOME[:7], [0.04, 0.04]])
    q[6] = m.upper[6] - 0.02
    p, R0 = m.fk(q)
    path = Trajectory(s, np.broadcast_to(p, (n, 3)).copy(),
                      np.broadcast_to(rot_to_quat(R0), (n, 4)).copy(),
                      np.full(n, 0.08), np.zeros((n, 7, 7)), 5.0)
    plain = plan_joints(s * 5, path.position, quat_to_matrix(path.quaternion), q[:7], samples=8)
    other = hand_turned(path)
    freed = plan_joints(s * 5, other.position, quat_to_matrix(other.quaternion), q[:7],
                        samples=8)
    assert not plain.feasible and freed.feasible
    assert q[6] - freed.q[-1, 6] > np.pi / 2  # joint 7 turned back, clear of its limit


def test_a_wrist_that_must_flip_to_the_other_side_is_a_branch_switch():
    """The hand spun 300 degrees about its axis at a fixed point: joint 7 runs out of range, and
    the only postures on are on another branch (the wrist several radians away). The arm cannot
    flip there while the hand holds its pose, however slowly, so the plan marks the switch and
    costs it as an unreachable sample; 150 degrees, on one branch, have none."""
    from scipy.spatial.transform import Rotation

    from core.robot.model import PandaModel

    m = PandaModel()
    p, R = m.fk(np.concatenate([HOME[:7], [0.04, 0.04]]))
    n = 40
    for degrees, duration in ((300, 4.0), (300, 60.0), (150, 4.0)):
        turn = np.linspace(0.0, np.radians(degrees), n)
        rot = np.array([R @ Rotation.from_euler("z", a).as_matrix() for a in turn])
        plan = plan_joints(np.linspace(0.0, duration, n), np.broadcast_to(p, (n, 3)).copy(), rot,
                           HOME[:7], samples=20)
        step = np.abs(np.diff(plan.q, axis=0)).max(axis=1)
        if degrees == 300:
            assert plan.jumps.sum() >= 1 and not plan.feasible
            k = int(np.flatnonzero(plan.jumps)[0])
            assert step[k - 1] > 2.0  # the wrist goes round the other way
            assert plan.cost() >= 7 * 2 * np.pi * int(plan.stopping.sum())
        else:
            assert not plan.jumps.any() and step.max() < 0.5


def test_an_opening_over_the_objects_goes_up_across_and_down():
    """leave_from with ``over``: from the start to the first governed sample through the given
    height, smoothly, and the governed part unchanged."""
    from core.assistant.trajectory import leave_from

    traj = _traj(lambda s: 0.05 if s < 0.4 else 0.004)
    start = np.array([0.40, 0.0, 0.43])
    out = leave_from(traj, start, DOWN, over=0.30)
    straight = leave_from(traj, start, DOWN)
    k = int(np.flatnonzero(traj.phase >= 0.4)[0])
    np.testing.assert_allclose(out.position[0], start)
    np.testing.assert_allclose(out.position[k:], straight.position[k:])
    middle = out.position[int(0.3 * k) + 1:int(0.7 * k)]
    np.testing.assert_allclose(middle[:, 2], 0.30, atol=1e-9)  # across at the height
    step = np.linalg.norm(np.diff(out.position[:k + 1], axis=0), axis=1)
    assert step.max() < 3 * np.linalg.norm(out.position[k] - start) / k + 0.02  # no jumps


def test_a_frame_choice_whose_path_leaves_the_workspace_is_passed_over(monkeypatch):
    """The executor refuses a path that leaves its workspace; the planner screens for it, so the
    plate (round: twelve equivalent frames) is approached by another turn. Here the workspace
    refuses exactly the path of the choice the planner takes first."""
    from core.assistant.trajectory import plan_execution
    from core.evaluation.trials import perceive
    from core.robot import execute as ex
    from core.robot.scenes import make_scene
    from core.robot.world import World
    from skill_library.library import SEEDS_DIR, load_skill_dir

    skill = load_skill_dir(SEEDS_DIR / "pick_and_place")
    bindings = {"object": "apple", "target": "plate"}
    with World(seed=21) as world:
        world.load_scene(make_scene("pick_place", seed=21))
        obs = perceive(world, "truth")
        first = plan_execution(skill, obs, bindings, world)
        assert first.plan.feasible and ex.workspace_violation(first.trajectory.position) is None
        real = ex.outside_workspace

        def refuses_the_first(position):
            same = position.shape == first.trajectory.position.shape and np.allclose(
                position, first.trajectory.position)
            return np.ones(len(position), bool) if same else real(position)

        monkeypatch.setattr(ex, "outside_workspace", refuses_the_first)
        other = plan_execution(skill, obs, bindings, world)
        assert other.plan.feasible and not other.touching
        assert not refuses_the_first(other.trajectory.position).any()  # not the first's path
        # with every path outside, the first clean one is still returned (and refused unmoved)
        monkeypatch.setattr(ex, "outside_workspace", lambda pos: np.ones(len(pos), bool))
        again = plan_execution(skill, obs, bindings, world)
        assert np.allclose(again.trajectory.position, first.trajectory.position)


def test_the_workspace_mask_and_the_refusal_agree():
    from core.robot import execute as ex

    rng = np.random.default_rng(0)
    for _ in range(200):
        pos = rng.uniform([0.0, -0.8, -0.1], [1.0, 0.8, 0.9], (3, 3))
        assert ex.outside_workspace(pos).any() == (ex.workspace_violation(pos) is not None)


def test_a_path_a_fraction_of_a_millimetre_past_the_wall_is_moved_onto_it():
    """Near the base the arm's reach ends about at the x = 0.15 m wall: a clean path crossing it
    by 0.3 mm runs along the wall instead of being refused; 5 mm past it stays refused."""
    from core.assistant.trajectory import FENCE_TOL, into_workspace
    from core.robot import execute as ex
    from core.robot.ik import POSITION_TOL

    assert FENCE_TOL == POSITION_TOL  # within the IK's tolerance the checked plan holds

    inside = _traj(lambda s: 0.01)
    assert into_workspace(inside) is inside
    for past, kept in ((0.0003, True), (FENCE_TOL * 0.99, True), (0.005, False)):
        pos = inside.position.copy()
        pos[:, 0] += (ex.WORKSPACE["x"][0] - past) - pos[:, 0].min()  # the nearest dips past
        traj = Trajectory(inside.phase, pos, inside.quaternion, inside.gripper,
                          inside.covariance, inside.duration)
        assert ex.workspace_violation(traj.position) is not None
        moved = into_workspace(traj)
        assert (moved is not None) == kept, past
        if kept:
            assert ex.workspace_violation(moved.position) is None
            assert np.abs(moved.position - pos).max() == pytest.approx(past, abs=1e-9)
            assert np.array_equal(moved.quaternion, traj.quaternion)


def test_the_fallback_plan_a_fraction_of_a_millimetre_past_the_wall_is_moved_onto_it(
        monkeypatch):
    """With no clean plan the executor runs the best one anyway: crossing the workspace's wall
    by 0.3 mm it is moved onto the wall like a clean plan, not handed on to be refused whole;
    5 mm past at its start (the arm's own pose, which no push may move) it is left as it is
    (and refused)."""
    from core.assistant.trajectory import plan_execution
    from core.evaluation.trials import perceive
    from core.robot import execute as ex
    from core.robot.clearance import PlanningScene
    from core.robot.scenes import make_scene
    from core.robot.world import World
    from skill_library.library import SEEDS_DIR, load_skill_dir

    skill = load_skill_dir(SEEDS_DIR / "pick_and_place")
    bindings = {"object": "apple", "target": "plate"}
    monkeypatch.setattr(PlanningScene, "collisions",  # every posture touches: nothing is clean
                        lambda self, q, *rest: np.ones(len(q), bool))
    with World(seed=21) as world:
        world.load_scene(make_scene("pick_place", seed=21))
        obs = perceive(world, "truth")
        best = plan_execution(skill, obs, bindings, world)
        assert best.touching and ex.workspace_violation(best.trajectory.position) is None
        low = best.trajectory.position[:, 0].min()
        monkeypatch.setitem(ex.WORKSPACE, "x", (low + 0.0003, ex.WORKSPACE["x"][1]))
        moved = plan_execution(skill, obs, bindings, world)
        assert ex.workspace_violation(moved.trajectory.position) is None
        assert moved.trajectory.position[:, 0].min() == pytest.approx(low + 0.0003, abs=1e-9)
        np.testing.assert_allclose(moved.trajectory.position, best.trajectory.position,
                                   atol=0.0003 + 1e-9)
        monkeypatch.setitem(ex.WORKSPACE, "x", (low + 0.005, ex.WORKSPACE["x"][1]))
        far = plan_execution(skill, obs, bindings, world)
        np.testing.assert_allclose(far.trajectory.position, best.trajectory.position)
        assert ex.workspace_violation(far.trajectory.position) is not None


def _side_grasp(depth, n=120):
    """A side grasp of an upright cracker box at (0.5, 0, 0.105), approached along world +y (the
    hand turning square on the way in), the TCP ``depth`` (m) from the box's centre when the
    gripper closes (half-way), then lifted."""
    from core.objects import model_for
    from core.perception.types import DetectedObject, Observation

    box = np.array([0.5, 0.0, 0.105])
    size = np.asarray(model_for("cracker_box").size)
    obs = Observation([DetectedObject("cracker_box", box, [0, 0, 0, 1], size)])
    a = np.array([0.0, 1.0, 0.0])
    R = np.column_stack([[0.0, 0.0, -1.0], np.cross(a, [0.0, 0.0, -1.0]), a])
    s = np.linspace(0.0, 1.0, n)
    grasp = box + [0.0, -depth, 0.004]
    pos = grasp - np.clip(0.5 - s, 0.0, None)[:, None] * 0.2 * a  # in along y, then still
    pos[:, 2] += np.clip(s - 0.8, 0.0, None) * 0.5  # lifted at the end
    turn = quat_exp(np.column_stack([np.zeros((n, 2)), 0.8 * np.clip(0.4 - s, 0.0, None)]))
    quat = quat_multiply(turn, np.broadcast_to(rot_to_quat(R), (n, 4)))  # squares up on the way
    grip = np.where(s < 0.5, 0.08, 0.0)
    return obs, Trajectory(s, pos, quat, grip, np.zeros((n, 7, 7)), 12.0)


def test_a_grasp_with_the_palm_on_the_box_is_moved_back_along_the_approach():
    """The palm 0.3 mm off the box's end face (as in the pose suite's dev run, where the box
    then turned 31 degrees in the hand): the path is moved back along the TCP's z axis by the
    shortfall, every sample alike (the held box's path is unchanged); a grasp with room is
    returned as it is; a far too deep one is moved back by :data:`BACK_OFF` only."""
    from core.assistant.trajectory import BACK_OFF, PALM_GAP, palm_clear
    from core.robot.clearance import HAND_MARGIN, PlanningScene
    from core.robot.ik import solve_ik

    assert PALM_GAP == HAND_MARGIN

    # the palm meets the end face with the TCP 41 mm from the box's centre
    for depth, case in ((0.0413, "short"), (0.050, "room"), (0.028, "deep")):
        obs, traj = _side_grasp(depth)
        with PlanningScene(obs) as scene:
            out = palm_clear(traj, scene, HOME)
            k = int(np.argmax(out.gripper < 0.04))
            before = scene.palm_gap(solve_ik(traj.position[k],
                                             quat_to_matrix(traj.quaternion[k])).q, "cracker_box")
            after = scene.palm_gap(solve_ik(out.position[k],
                                            quat_to_matrix(out.quaternion[k])).q, "cracker_box")
        z = quat_to_matrix(traj.quaternion)[:, :, 2]
        z[:k] = z[k]  # before the grasp along the grasp's approach axis
        back = float(-(out.position - traj.position)[k] @ z[k])
        np.testing.assert_allclose(out.position - traj.position, -back * z, atol=1e-12)
        assert np.array_equal(out.quaternion, traj.quaternion)
        if case == "room":
            assert out is traj and before > PALM_GAP
        elif case == "short":
            assert 0.0 < before < 0.001 and 0.0 < back < BACK_OFF
            assert after == pytest.approx(PALM_GAP, abs=5e-4)
        else:
            assert before < -0.005 and back == pytest.approx(BACK_OFF)
    held = Trajectory(traj.phase, traj.position, traj.quaternion, np.zeros(len(traj.phase)),
                      traj.covariance, traj.duration)
    with PlanningScene(obs) as scene:  # it holds the box already: moving the hand moves it
        assert palm_clear(held, scene, HOME) is held


def _pick_and_release(n=201):
    """A side grasp at (0.5, 0, 0.11) approached along world +y with the hand level (its x axis
    down, the fingers closing along world x), closed at s = 0.4, lifted 0.1 m, put back,
    released at s = 0.8 and left back along -y."""
    a = np.array([0.0, 1.0, 0.0])
    R = np.column_stack([[0.0, 0.0, -1.0], np.cross(a, [0.0, 0.0, -1.0]), a])
    s = np.linspace(0.0, 1.0, n)
    grasp = np.array([0.5, 0.0, 0.11])
    back = 0.75 * np.clip(0.4 - s, 0.0, None) + 1.5 * np.clip(s - 0.8, 0.0, None)
    pos = grasp - back[:, None] * a  # 0.3 m away at the start and the end
    pos[:, 2] += 0.1 * np.sin(np.pi * np.clip((s - 0.45) / 0.3, 0.0, 1.0))  # up and back down
    quat = np.broadcast_to(rot_to_quat(R), (n, 4)).copy()
    grip = np.where((s >= 0.4) & (s < 0.8), 0.0, 0.08)
    return Trajectory(s, pos, quat, grip, np.zeros((n, 7, 7)), 20.0)


def test_a_slanted_grasp_holds_the_same_and_comes_in_and_leaves_along_its_approach():
    """Turned about the fingers' closing axis, the hold is the same (the TCP where it was, the
    closing axis unchanged, the object turning with the hand exactly as before); before the
    grasp and after the release every pose sees the grasp (release) point where it did in its
    own axes, so the hand still heads along its approach; beyond the reach nothing changes."""
    from core.assistant.trajectory import SLANT_REACH, slanted

    traj = _pick_and_release()
    out = slanted(traj, 0.6)
    closed = np.flatnonzero(traj.gripper < 0.04)
    k, r = closed[0], closed[-1]
    R0, R1 = quat_to_matrix(traj.quaternion), quat_to_matrix(out.quaternion)
    held = slice(k, r + 1)
    np.testing.assert_allclose(out.position[held], traj.position[held], atol=1e-12)
    np.testing.assert_allclose(R1[held, :, 1], R0[held, :, 1], atol=1e-12)  # closing axis
    cos = np.einsum("ti,ti->t", R1[held, :, 2], R0[held, :, 2])
    np.testing.assert_allclose(cos, np.cos(0.6), atol=1e-12)
    turn0 = np.einsum("tij,kj->tik", R0[held], R0[k])  # the hand's (and object's) turn since
    turn1 = np.einsum("tij,kj->tik", R1[held], R1[k])  # the grasp: the same
    np.testing.assert_allclose(turn1, turn0, atol=1e-12)
    assert R1[k, 2, 2] == pytest.approx(-np.sin(0.6))  # the approach tipped down, the wrist up
    for part, pivot in ((slice(0, k), k), (slice(r + 1, None), r)):
        seen0 = np.einsum("tji,tj->ti", R0[part], traj.position[pivot] - traj.position[part])
        seen1 = np.einsum("tji,tj->ti", R1[part], out.position[pivot] - out.position[part])
        np.testing.assert_allclose(seen1, seen0, atol=1e-12)
        far = np.linalg.norm(traj.position[part] - traj.position[pivot], axis=1) > SLANT_REACH
        assert far.any()
        np.testing.assert_allclose(out.position[part][far], traj.position[part][far])
        np.testing.assert_allclose(out.quaternion[part][far], traj.quaternion[part][far])
    step = np.linalg.norm(np.diff(out.position, axis=0), axis=1)
    assert step.max() < 1.5 * np.linalg.norm(np.diff(traj.position, axis=0), axis=1).max()
    held_from_start = Trajectory(traj.phase, traj.position, traj.quaternion,
                                 np.zeros_like(traj.gripper), traj.covariance, traj.duration)
    assert slanted(held_from_start, 0.6) is None


def test_the_slants_tip_the_approach_down():
    from core.assistant.trajectory import SLANTS, slant_angles, slanted

    traj = _pick_and_release()
    k = int(np.argmax(traj.gripper < 0.04))
    angles = slant_angles(traj)
    assert sorted(np.abs(angles)) == sorted(SLANTS)
    for angle in angles:  # the level approach (z = 0) comes down onto the grasp
        z = quat_to_matrix(slanted(traj, angle).quaternion[k])[:, 2]
        assert z[2] == pytest.approx(-np.sin(abs(angle)))
    top = Trajectory(traj.phase, traj.position, np.broadcast_to(DOWN, traj.quaternion.shape),
                     traj.gripper, traj.covariance, traj.duration)
    assert slant_angles(top) == [SLANTS[0], -SLANTS[0]]  # pointing down: either way is a slant
    assert slant_angles(_traj(lambda s: 0.01)) == []  # no grasp


def test_a_box_whose_reachable_end_faces_a_can_is_taken_at_a_slant():
    """The seed pour, the box far out at 23 degrees and the can beside its near end: every
    demonstrated grasp puts the forearm over the can (or the wrist out of reach); the planner
    takes the same hold with the hand coming down at a slant, and the plan is clean."""
    from core.assistant.trajectory import plan_execution
    from core.evaluation.trials import perceive
    from core.robot.scenes import make_scene
    from core.robot.world import World
    from skill_library.library import SEEDS_DIR, load_skill_dir

    skill = load_skill_dir(SEEDS_DIR / "pick_and_pour")
    with World(seed=7) as world:
        world.load_scene(make_scene("pick_pour", seed=7, source="cracker_box",
                                    target="master_chef_can",
                                    cracker_box=[0.6407, 0.1003, np.radians(23.1)],
                                    master_chef_can=[0.3998, 0.3616, 0.0]))
        obs = perceive(world, "truth")
        ex = plan_execution(skill, obs, {"source": "cracker_box", "target": "master_chef_can"},
                            world)
    assert ex.plan.feasible and not ex.touching
    k = int(np.argmax(ex.trajectory.gripper < 0.04))
    assert quat_to_matrix(ex.trajectory.quaternion[k])[2, 2] < -0.4  # coming down onto it


def _transit(dip: float, at: float = 0.5, n=601):
    """A 12 s pick-and-place-like path at x = 0.3 m that swings ``dip`` (m) past the x = 0.15 m
    wall around phase ``at`` (a Gaussian in phase, sd 0.04), grasping at s = 0.2 and releasing
    at s = 0.8."""
    s = np.linspace(0.0, 1.0, n)
    x = 0.3 - (0.15 + dip) * np.exp(-0.5 * ((s - at) / 0.04) ** 2)
    pos = np.column_stack([x, 0.2 * s - 0.1, np.full(n, 0.3)])
    quat = np.broadcast_to(DOWN, (n, 4)).copy()
    grip = np.where((s >= 0.2) & (s < 0.8), 0.0, 0.08)
    return Trajectory(s, pos, quat, grip, np.zeros((n, 7, 7)), 12.0)


def test_a_transit_that_swings_past_the_base_wall_is_pushed_smoothly_inside():
    """A clean path 6 cm past the x = 0.15 m wall in its transit is moved back inside by a
    smooth bump (every sample at least the margin in, grasp, release and start where they
    were, the extra speed bounded); past the largest push, or at the grasp, it is not."""
    from core.assistant.trajectory import PUSH_HOLD, PUSH_KEEP, PUSH_MARGIN, PUSH_MAX, pushed_inside
    from core.robot import execute as ex

    inside = _transit(-0.05)  # stays 5 cm inside
    assert pushed_inside(inside) is inside
    traj = _transit(0.06)
    assert ex.workspace_violation(traj.position) is not None
    moved = pushed_inside(traj)
    assert moved is not None and ex.workspace_violation(moved.position) is None
    wall = ex.WORKSPACE["x"][0] + PUSH_MARGIN
    assert moved.position[:, 0].min() >= wall - 1e-9
    delta = moved.position - traj.position
    assert np.abs(delta[:, 1:]).max() == 0.0 and delta[:, 0].min() >= 0.0  # along the normal
    assert delta[:, 0].max() == pytest.approx(wall - traj.position[:, 0].min(), rel=0.05)
    time = traj.phase * traj.duration
    for event in (0.0, 0.2 * 12.0, 0.8 * 12.0):
        near = np.abs(time - event) <= PUSH_KEEP
        assert np.abs(delta[near]).max() <= 0.001
    # a raised cosine over about 2 PUSH_HOLD: peak slope ~ pi / 2 * height / (2 PUSH_HOLD)
    speed = np.abs(np.diff(delta[:, 0])) / np.diff(time)
    assert speed.max() <= 1.2 * np.pi / 2 * delta[:, 0].max() / (2 * PUSH_HOLD) + 1e-9
    np.testing.assert_array_equal(moved.quaternion, traj.quaternion)
    np.testing.assert_array_equal(moved.gripper, traj.gripper)
    assert pushed_inside(_transit(PUSH_MAX + 0.01)) is None  # too far to push
    assert pushed_inside(_transit(0.03, at=0.22)) is None  # at the grasp: another grasp


def test_a_clean_plan_past_a_wall_in_its_transit_is_pushed_inside_and_checked_again(monkeypatch):
    """The seed pick-and-place carries the apple back to x = 0.443 m between grasp and
    release. With the workspace's near wall put at x = 0.4465 m the clean plan crosses it by
    3 mm (more than FENCE_TOL: no choice is inside); the planner runs it pushed inside,
    checked clean again, with start, grasp and release where they were, instead of handing
    on a plan the executor refuses. With the wall at x = 0.47 m the crossing reaches the grasp
    and the clean plan is handed on as it is (refused). The push's time constants are
    shortened: the seed's transit back is shorter than the product's windows."""
    from core.assistant import trajectory as tj
    from core.evaluation.trials import perceive
    from core.robot import execute as ex
    from core.robot.arm import HOME
    from core.robot.scenes import make_scene
    from core.robot.world import World
    from skill_library.library import SEEDS_DIR, load_skill_dir

    skill = load_skill_dir(SEEDS_DIR / "pick_and_place")
    bindings = {"object": "apple", "target": "plate"}
    monkeypatch.setattr(tj, "PUSH_HOLD", 0.2)
    monkeypatch.setattr(tj, "PUSH_KEEP", 0.1)
    with World(seed=21) as world:
        world.load_scene(make_scene("pick_place", seed=21))
        world.arm.reset(np.asarray(HOME, float) + [0, 0.3, 0, 0.3, 0, 0, 0])  # TCP x = 0.5 m
        obs = perceive(world, "truth")
        free = tj.plan_execution(skill, obs, bindings, world, symmetric=False)
        x = free.trajectory.position[:, 0]
        assert not free.touching and x[0] > 0.49 and 0.44 < x.min() < 0.4435
        monkeypatch.setitem(ex.WORKSPACE, "x", (0.4465, ex.WORKSPACE["x"][1]))
        pushed = tj.plan_execution(skill, obs, bindings, world, symmetric=False)
        t = pushed.trajectory
        assert ex.workspace_violation(t.position) is None and not pushed.touching
        assert pushed.plan.feasible and t.position[:, 0].min() >= 0.4465 + tj.PUSH_MARGIN - 1e-9
        closed = t.gripper < 0.04
        events = np.flatnonzero(closed[1:] != closed[:-1]) + 1
        assert len(events) == 2
        for k in [0, *events]:  # start, grasp and release within a millimetre
            assert np.linalg.norm(t.position[k] - free.trajectory.position[k]) <= 0.001
        monkeypatch.setitem(ex.WORKSPACE, "x", (0.47, ex.WORKSPACE["x"][1]))
        refused = tj.plan_execution(skill, obs, bindings, world, symmetric=False)
        assert ex.workspace_violation(refused.trajectory.position) is not None


def test_the_full_plan_is_spaced_by_the_hands_travel_not_by_time():
    """A 30 cm dash in a tenth of the time, a slow crawl and a turn in place: consecutive
    checked samples are at most CHECK_STEP of travel apart (plus one path step), the turn
    counts at CHECK_LEVER, and a time-even plan of the same count would leave 3 cm gaps."""
    from core.assistant.trajectory import CHECK_LEVER, CHECK_STEP, full_index

    n = 1000
    s = np.linspace(0.0, 1.0, n)
    x = np.interp(s, [0.0, 0.1, 0.8, 1.0], [0.3, 0.6, 0.62, 0.62])
    pos = np.column_stack([x, np.zeros(n), np.full(n, 0.3)])
    angle = np.interp(s, [0.0, 0.8, 1.0], [0.0, 0.0, 1.5])
    quat = quat_multiply(quat_exp(np.column_stack([np.zeros((n, 2)), angle])),
                         np.broadcast_to(DOWN, (n, 4)))
    traj = Trajectory(s, pos, quat, np.full(n, 0.08), np.zeros((n, 7, 7)), 10.0)
    idx = full_index(traj)
    travel = np.concatenate([[0.0], np.cumsum(np.abs(np.diff(x)) + CHECK_LEVER
                                              * np.abs(np.diff(angle)))])
    assert idx[0] == 0 and idx[-1] == n - 1 and np.all(np.diff(idx) > 0)
    assert np.diff(travel[idx]).max() <= CHECK_STEP + np.diff(travel).max() + 1e-9
    total = 0.32 + CHECK_LEVER * 1.5
    assert len(idx) == pytest.approx(total / CHECK_STEP, abs=2)
    dash = (idx < 100).sum()  # 30 cm in the first tenth: about 30 samples, not 3
    assert 28 <= dash <= 32
    even = np.linspace(0, n - 1, len(idx)).round().astype(int)
    assert np.diff(travel[even]).max() > 2.5 * CHECK_STEP


def test_the_executors_posture_reference_is_evenly_timed_whatever_the_checked_samples():
    """The collision check samples by travel; the null-space reference handed to the executor
    is the plan at posture_samples() instants evenly spaced in time (the density the executor
    was tuned with: with the travel-spaced postures themselves, three dev pours from two
    demonstrations that had poured lost their particles)."""
    from types import SimpleNamespace

    from core.assistant.trajectory import CHECK_STEP, Execution, posture_samples

    n = 500
    s = np.linspace(0.0, 1.0, n)
    pos = np.column_stack([0.3 + 0.6 * s, np.zeros(n), np.full(n, 0.3)])
    traj = Trajectory(s, pos, np.broadcast_to(DOWN, (n, 4)).copy(), np.full(n, 0.08),
                      np.zeros((n, 7, 7)), 10.0)
    t = np.array([0.0, 0.5, 0.6, 0.7, 4.0, 10.0])  # uneven, as the travel-spaced check gives
    q = np.outer(t, np.arange(1.0, 8.0))  # joint j moves at (j + 1) rad per 10 s
    ex = Execution(traj, {}, SimpleNamespace(time=t, q=q), 0, 1)
    grid, ref = ex.postures
    assert len(grid) == posture_samples(traj) == round(0.6 / CHECK_STEP)
    assert np.allclose(np.diff(grid), grid[1] - grid[0]) and grid[0] == 0 and grid[-1] == 10
    assert np.allclose(ref, np.outer(grid, np.arange(1.0, 8.0)))
