"""Collisions of a planned path with the perceived objects (core/robot/clearance.py)."""

import numpy as np

from core.perception.types import DetectedObject, Observation
from core.robot.arm import HOME
from core.robot.clearance import PlanningScene
from core.robot.model import PandaModel
from core.tpkmp.poses import quat_to_matrix, rot_to_quat


def _home_tcp():
    m = PandaModel()
    pos, R = m.fk(np.concatenate([HOME[:7], [0.04, 0.04]]))
    return pos, rot_to_quat(R)


def _scene(label, position):
    from core.objects import model_for

    return Observation([DetectedObject(label, position, [0, 0, 0, 1],
                                       np.asarray(model_for(label).size))])


def test_the_hand_touches_an_object_it_does_not_grasp_but_not_one_it_grasps():
    pos, quat = _home_tcp()
    q = np.tile(HOME[:7], (3, 1))
    path, quats = np.tile(pos, (3, 1)), np.tile(quat, (3, 1))
    apple = pos + [0.0, 0.0, -0.01]  # between the fingertips
    with PlanningScene(_scene("apple", apple)) as scene:
        open_hand = scene.collisions(q, path, quats, np.full(3, 0.08))
        grasping = scene.collisions(q, path, quats, np.array([0.08, 0.0, 0.0]))
    assert open_hand.all()  # never grasped: the fingers are in it
    assert not grasping.any()  # the object the path closes on is the hand's to touch
    with PlanningScene(_scene("apple", pos + [0.0, 0.4, 0.0])) as scene:
        assert not scene.collisions(q, path, quats, np.full(3, 0.08)).any()


def test_a_carried_object_follows_the_hand_and_is_checked_against_the_links():
    """A box grasped at the TCP and carried down past the elbow's side: checked where it is
    carried to (here onto the arm's own base), not where it was seen."""
    pos, quat = _home_tcp()
    R = quat_to_matrix(quat)
    seen = pos + R @ [0.0, 0.0, 0.03]  # just beyond the fingertips along the approach
    n = 2
    q = np.tile(HOME[:7], (n, 1))
    with PlanningScene(_scene("potted_meat_can", seen)) as scene:
        # grasp in place; then the same posture but the path says the TCP is at the base
        hit = scene.collisions(q, np.array([pos, [0.0, 0.0, 0.15]]), np.tile(quat, (n, 1)),
                               np.zeros(n))
        assert not hit[0] and hit[1]
        # the scene is left as perception saw it
        import pybullet as p

        back, _ = p.getBasePositionAndOrientation(scene.objects["potted_meat_can"],
                                                  physicsClientId=scene.client)
        np.testing.assert_allclose(back, seen, atol=1e-9)


def test_the_hand_may_touch_what_it_grasps_only_on_the_way_into_the_hold():
    """Touching the object the path grasps is the grasp only in the unbroken run that leads into
    the hold (and out of it); a touch with a clear sample before the grasp is a collision (a
    finger clipping the box's corner on the way to it)."""
    from core.robot.clearance import _attached

    held = np.array([0, 0, 0, 0, 1, 1, 1, 0, 0, 0], bool)
    near = np.array([0, 1, 0, 1, 1, 1, 1, 1, 0, 1], bool)
    np.testing.assert_array_equal(_attached(near, held), [0, 0, 0, 1, 1, 1, 1, 1, 0, 0])
    pos, quat = _home_tcp()
    q = np.tile(HOME[:7], (4, 1))
    path, quats = np.tile(pos, (4, 1)), np.tile(quat, (4, 1))
    apple = pos + [0.0, 0.0, -0.01]  # between the fingertips at home
    with PlanningScene(_scene("apple", apple)) as scene:
        q1 = q.copy()
        q1[1, 0] += 0.8  # at sample 1 the arm swings aside: the hand clear of the apple
        hit = scene.collisions(q1, path, quats, np.array([0.08, 0.08, 0.08, 0.0]))
        touch_then_close = scene.collisions(q, path, quats, np.array([0.08, 0.08, 0.08, 0.0]))
    assert hit.tolist() == [True, False, False, False]  # the first touch led nowhere
    assert not touch_then_close.any()  # touching all the way into the grasp
