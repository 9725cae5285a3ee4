"""Schema writing from a motion summary and the self-verification pass fixing contradictions."""

import numpy as np

from core.perception.types import DetectedObject, Observation
from core.vlm.motion import FrameChoice, MotionSummary
from core.vlm.schema import SkillSchema
from core.vlm.writer import schema_for_action, verify_schema, write_schema

OBS = Observation([DetectedObject(lb, [0.5, 0.0, 0.05], [0, 0, 0, 1], [0.05, 0.05, 0.08])
                   for lb in ("potted_meat_can", "cracker_box", "plate")])


def _motion(action, labels, tilt=0.0):
    roles = {"pick_and_place": ("object", "target"), "pick_and_pour": ("source", "target")}
    return MotionSummary(action=action, max_tilt=tilt,
                         frames=[FrameChoice(r, lb, "test")
                                 for r, lb in zip(roles[action], labels, strict=True)])


def test_pour_without_tilt_is_relabelled_place():
    wrong = schema_for_action("pick_and_pour", ["potted_meat_can", "cracker_box"],
                              "pick_and_pour_can")
    motion = _motion("pick_and_place", ["potted_meat_can", "cracker_box"])
    fixed, fixes = verify_schema(wrong, motion, OBS)
    assert fixed.action == "pick_and_place"
    assert fixed.skill_name == "pick_and_place_can"
    assert fixed.phases() == ["grasp", "place"]
    assert fixed.roles == ["object", "target"]
    assert fixed.parameters["object"].object == "potted_meat_can"
    assert len(fixes) == 1 and "relabelled pick_and_pour as pick_and_place" in fixes[0]
    assert "no tilt" in fixes[0]


def test_place_with_tilt_is_relabelled_pour():
    wrong = schema_for_action("pick_and_place", ["potted_meat_can", "cracker_box"], "place_can")
    fixed, fixes = verify_schema(wrong, _motion("pick_and_pour", ["potted_meat_can",
                                                                  "cracker_box"],
                                                tilt=np.deg2rad(95)), OBS)
    assert fixed.action == "pick_and_pour" and fixed.skill_name == "pour_can"
    assert "95 deg tilt" in fixes[0]


def test_frames_not_in_the_scene_and_phases_out_of_order_are_fixed():
    d = schema_for_action("pick_and_place", ["potted_meat_can", "plate"], "move_can").to_dict()
    d["parameters"]["target"]["object"] = "banana"
    d["primitive_skills"] = [{**d["primitive_skills"][1], "phase": 1},
                             {**d["primitive_skills"][0], "phase": 2}]  # place before grasp
    bad = SkillSchema.from_dict(d)
    fixed, fixes = verify_schema(bad, _motion("pick_and_place", ["potted_meat_can", "plate"]), OBS)
    assert fixed.parameters["target"].object == "plate"
    assert [(p.name, p.phase) for p in fixed.primitive_skills] == [("grasp", 1), ("place", 2)]
    assert any("'banana' is not in the scene" in f for f in fixes)
    assert any("renumbered" in f for f in fixes)


def test_consistent_schema_needs_no_fix_and_write_uses_the_hint():
    motion = _motion("pick_and_pour", ["potted_meat_can", "cracker_box"], tilt=1.7)
    motion.sizes = {"potted_meat_can": (0.05, 0.097, 0.082)}
    s = write_schema(motion, OBS, name_hint="Pour Spam")
    assert s.skill_name == "pour_spam" and "spam" in s.verbs
    assert "potted_meat_can (0.050 x 0.097 x 0.082 m)" in s.example_usage
    again, fixes = verify_schema(s, motion, OBS)
    assert fixes == [] and again == s
