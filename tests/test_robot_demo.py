"""Scripted kinesthetic demonstrations and their replay through the impedance controller.

Each test records one demonstration (the hand drags the gravity-compensated arm), checks the task
succeeded by physics, then replays the recorded TCP trajectory with the impedance controller in a
fresh world holding the same scene and checks the task again.
"""

import numpy as np
import pytest

from core.robot import checks
from core.robot.demonstrator import TASKS, demonstration_set, scripted_demo
from core.robot.execute import execute_trajectory
from core.robot.recording import Recording
from core.robot.scenes import make_scene
from core.robot.world import World


def _judge(world, task, roles):
    if task == "pick_and_place":
        return checks.placed_on(world, roles["pick"], roles["place"])
    if task == "pick_and_pour":
        return checks.poured(world, roles["source"], roles["target"])
    return checks.inserted(world, roles["ring"], roles["station"])


def _demo_then_replay(task, seed, tmp_path):
    spec = make_scene(TASKS[task][0], seed=seed)
    with World(seed=seed) as world:
        world.load_scene(spec)
        rec = scripted_demo(world, task, rng=np.random.default_rng(seed),
                            save_to=tmp_path / "demo.npz")
        demo_ok = _judge(world, task, rec.meta["roles"])
    assert demo_ok.ok, f"demonstration failed: {demo_ok.reason}"
    rec = Recording.load(tmp_path / "demo.npz")  # replay what was saved
    with World(seed=seed) as world:
        world.load_scene(spec)
        res = execute_trajectory(world, rec.time, rec.position, rec.quaternion, rec.gripper)
        assert res.ok, res.reason
        replay_ok = _judge(world, task, rec.meta["roles"])
    assert replay_ok.ok, f"replay failed: {replay_ok.reason}"
    assert res.tracking_error_max < 0.01
    assert res.tracking_error_final < 0.004
    return rec, res


def test_pick_and_place_apple_on_plate(tmp_path):
    rec, _ = _demo_then_replay("pick_and_place", 1, tmp_path)
    assert rec.rate == 100.0
    assert np.allclose(np.diff(rec.time), 0.01, atol=1e-9)
    assert 10.0 < rec.duration < 40.0
    closed = rec.gripper < 0.04
    assert closed.any() and not closed[0] and not closed[-1]  # grasp then release
    assert {o["label"] for o in rec.objects} == {"apple", "plate"}
    assert np.allclose(np.linalg.norm(rec.quaternion, axis=1), 1.0)
    assert np.all(np.sum(rec.quaternion[1:] * rec.quaternion[:-1], axis=1) > 0)


def test_pick_and_pour_meat_can_into_cracker_box(tmp_path):
    _demo_then_replay("pick_and_pour", 2, tmp_path)


def test_insert_ring_onto_station(tmp_path):
    _demo_then_replay("pick_and_insert", 3, tmp_path)


@pytest.mark.slow
def test_demonstration_set_randomises_object_poses(tmp_path):
    recs = demonstration_set("pick", n=2, seed=5, directory=tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["pick_0.npz", "pick_1.npz"]
    a, b = (np.array(r.object("apple")["position"]) for r in recs)
    assert np.linalg.norm(a - b) > 0.01
    # the recorded motion is object-relative: the grasp happens where the apple was
    for r in recs:
        k = int(np.argmax(r.gripper < 0.04))
        apple = np.array(r.object("apple")["position"])
        assert np.linalg.norm(r.position[k, :2] - apple[:2]) < 0.005


def test_a_tall_box_is_tipped_over_its_short_rim_into_a_can():
    """The paper's pose-suite pair: the 158 mm long mouth of the cracker box would spill past a
    94 mm can, so the box is pitched about the fingers' axis and pours over its 60 mm rim."""
    from core.robot.demonstrator import pour_mode

    assert pour_mode("cracker_box", "master_chef_can", [0, 0, 0, 1]) == "pitch"
    assert pour_mode("potted_meat_can", "cracker_box", [0, 0, -0.38, 0.92]) == "roll"
    pair = {"source": "cracker_box", "target": "master_chef_can"}
    with World(seed=4) as world:
        world.load_scene(make_scene("pick_pour", seed=4, **pair))
        rec = scripted_demo(world, "pick_and_pour", rng=np.random.default_rng(4), **pair)
        poured = checks.poured(world, **pair)
        assert poured.ok, poured.reason
        assert checks.safe(world).ok
    from core.vlm.motion import summarize

    summary = summarize([rec])  # what learning will see: a pour into the can
    assert summary.action == "pick_and_pour", summary
    assert summary.labels == ["cracker_box", "master_chef_can"]


def test_a_can_wider_than_the_gripper_is_taken_by_its_rim():
    with World(seed=2) as world:
        world.load_scene(make_scene("pick", seed=2, pick="master_chef_can"))
        scripted_demo(world, "pick", rng=np.random.default_rng(2), pick="master_chef_can")
        held = checks.grasped(world, "master_chef_can")
        assert held.ok, held.reason
        assert world.arm.gripper_width < 0.02  # one finger inside, one outside its 4 mm wall
