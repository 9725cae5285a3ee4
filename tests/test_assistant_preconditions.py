"""Preconditions before execution and before teaching, on scenes built in the real simulator and
perceived (truth and vision): a seated ring, an apple already on the plate or inside a box, a
can with something on it, objects absent from the scene."""

from __future__ import annotations

import numpy as np
import pybullet as p
import pytest

from core.assistant.preconditions import check_execution, check_teaching
from core.assistant.scene_source import resolve_scene
from core.perception import Perception
from core.robot.scenes import make_scene
from core.robot.world import World
from core.vlm.schema import SkillSchema

ROOT = __import__("pathlib").Path(__file__).resolve().parents[1]


def schema(action: str, prims: list[tuple[str, str]], params: dict[str, str]) -> SkillSchema:
    return SkillSchema.from_dict({
        "skill_name": action, "explanation": f"{action} skill", "example_usage": action,
        "preconditions": [], "postconditions": [],
        "primitive_skills": [{"name": n, "phase": i + 1, "frame_role": r}
                             for i, (n, r) in enumerate(prims)],
        "parameters": {r: {"description": r, "object": o} for r, o in params.items()},
        "object_order": list(params), "action": action})


INSERT = schema("composed", [("grasp", "object"), ("insert", "station")],
                {"object": "bearing_ring", "station": "measurement_station"})
HELD_INSERT = schema("insert", [("insert", "station")], {"station": "measurement_station"})
PLACE = schema("pick_and_place", [("grasp", "object"), ("place", "target")],
               {"object": "apple", "target": "plate"})
POUR = schema("pick_and_pour", [("grasp", "source"), ("pour", "target")],
              {"source": "potted_meat_can", "target": "cracker_box"})


def observe(world: World, mode: str = "truth"):
    return Perception(mode=mode).observe(world=world)


def settle(world: World, label: str, position, seconds: float = 0.8) -> None:
    """Put ``label`` at ``position`` (upright) and let the physics settle it."""
    p.resetBasePositionAndOrientation(world.bodies[label], position, [0, 0, 0, 1],
                                      physicsClientId=world.client)
    world.step(int(seconds / 0.001))


@pytest.fixture
def ring_world():
    with World() as w:
        w.load_scene(make_scene("ring_station"))
        yield w


@pytest.mark.parametrize("mode", ["truth", "vision"])
def test_a_seated_ring_is_not_inserted_again(ring_world, mode):
    obs = observe(ring_world, mode)
    bindings = {"object": "bearing_ring", "station": "measurement_station"}
    assert check_execution(INSERT, bindings, obs, "ring_station").ok  # beside the station
    station = ring_world.object_pose("measurement_station")[0]
    settle(ring_world, "bearing_ring", station + [0, 0, -0.007])  # onto the shaft, on its seat
    from core.robot import checks

    assert checks.inserted(ring_world, "bearing_ring", "measurement_station").ok
    check = check_execution(INSERT, bindings, observe(ring_world, mode), "ring_station")
    assert not check.ok
    assert check.problems == ["the `bearing_ring` is already seated on the "
                              "`measurement_station` (the command's goal already holds)"]
    assert "`/scene ring_station`" in check.message()
    # a skill shown with the ring already in the hand: the shaft is not free either
    held = check_execution(HELD_INSERT, {"station": "measurement_station"},
                           observe(ring_world, mode))
    assert "already seated" in held.message()


def test_apple_already_on_the_plate_or_in_a_box_or_under_something():
    with World() as w:
        w.load_scene(make_scene("tabletop"))
        bind = {"object": "apple", "target": "plate"}
        assert check_execution(PLACE, bind, observe(w)).ok
        plate = w.object_pose("plate")[0]
        settle(w, "apple", plate + [0.03, -0.02, 0.012 + 0.0375 + 0.002])
        check = check_execution(PLACE, bind, observe(w), "tabletop")
        assert check.problems == ["the `apple` is already on the `plate` (the command's goal "
                                  "already holds)"]
        # taking it from the plate into the box is fine
        box = {"object": "apple", "target": "cracker_box"}
        assert check_execution(PLACE, box, observe(w)).ok
        # inside the open master chef can: out of the gripper's reach
        can = w.object_pose("master_chef_can")[0]
        settle(w, "apple", can + [0, 0, -0.06])
        inside = check_execution(PLACE, bind, observe(w))
        assert inside.problems == ["the `apple` is inside the `master_chef_can`"]
        # something resting on the pour source
        source = w.object_pose("potted_meat_can")[0]
        settle(w, "apple", source + [0, 0, 0.041 + 0.0375 + 0.002], seconds=0.3)
        pour = check_execution(POUR, {"source": "potted_meat_can", "target": "cracker_box"},
                               observe(w))
        assert pour.problems == ["the `apple` rests on top of the `potted_meat_can`"]


def test_an_object_the_gripper_cannot_take_or_that_is_not_there():
    with World() as w:
        w.load_scene(make_scene("tabletop"))
        obs = observe(w)
        plate_pick = check_execution(PLACE, {"object": "plate", "target": "cracker_box"}, obs)
        assert plate_pick.problems == ["the `plate` cannot be grasped (it is not something the "
                                       "gripper can take)"]
        wide = check_execution(PLACE, {"object": "cracker_box", "target": "plate"}, obs)
        assert wide.ok  # 60 mm across its narrow side: the fingers open to 76 mm
        gone = check_execution(INSERT, {"object": "bearing_ring",
                                        "station": "measurement_station"}, obs, "tabletop")
        assert gone.missing == ["bearing_ring", "measurement_station"]
        assert gone.scenes == ["ring_station", "insert"]
        assert "not in scene tabletop" in gone.message()


def test_teaching_names_the_absent_objects_and_the_scenes_that_have_them():
    src = resolve_scene("tabletop")
    obs = src.observation()
    check = check_teaching("Insert the bearing ring into the measurement station", obs,
                           "tabletop")
    assert check.missing == ["bearing_ring", "measurement_station"]
    assert check.scenes == ["ring_station", "insert"]
    msg = check.message("I can't learn it here")
    assert msg.startswith("I can't learn it here: the `bearing_ring` and the "
                          "`measurement_station` are not in scene tabletop (it has apple, plate, "
                          "potted_meat_can, cracker_box, master_chef_can).")
    assert "`/scene ring_station`" in msg
    ring = resolve_scene("ring_station").observation()
    assert check_teaching("Insert the bearing ring into the measurement station", ring).ok
    # an object the catalogue does not know is the reasoner's business, not a missing object
    assert check_teaching("wave at me", obs).ok


def test_the_example_seated_scene_file_reads_as_seated():
    src = resolve_scene(str(ROOT / "examples" / "scenes" / "ring_seated.yaml"))
    check = check_execution(INSERT, {"object": "bearing_ring",
                                     "station": "measurement_station"}, src.observation())
    assert "already seated" in check.message()
    ring = src.observation().get("bearing_ring")
    np.testing.assert_allclose(ring.position, [0.5, 0.16, 0.048])
