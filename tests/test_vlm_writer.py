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


def test_a_release_beside_the_target_is_a_next_to_skill():
    from test_vlm_motion import TABLE, _obj, _record, _up

    from core.vlm.cases import load_cases
    from core.vlm.embedded import EmbeddedReasoner
    from core.vlm.motion import summarize

    a, beside = np.array([0.50, -0.20, 0.0375]), np.array([0.55, 0.32, 0.0375])  # plate y 0.15
    end = [dict(o) for o in TABLE]
    end[0] = _obj("apple", beside[:2])
    rec = _record([(0, (0.4, 0, 0.3), 0, 0.08), (1.5, a + _up(0.1), 0, 0.08), (2.5, a, 0, 0.08),
                   (3.0, a, 0, 0.0), (4.0, a + _up(0.15), 0, 0.0),
                   (5.5, beside + _up(0.1), 0, 0.0), (6.3, beside, 0, 0.0),
                   (6.6, beside, 0, 0.08), (7.5, beside + _up(0.15), 0, 0.08)], TABLE, end)
    m = summarize([rec, rec])
    assert (m.action, m.relation, m.labels) == ("pick_and_place", "next_to", ["apple", "plate"])
    obs = load_cases()[0]["tabletop"]
    schema = write_schema(m, obs, name_hint="place_beside")
    assert schema.relations == ["next_to"] and "next to the plate" in schema.explanation
    # the relation decides: the taught skill does "next to", the seed one still does "on"
    from core.vlm.cases import seed_schemas

    skills = [*seed_schemas(), schema]
    r = EmbeddedReasoner()
    d = r.match("put the apple next to the plate", obs, skills)
    assert (d.kind, d.skill, d.bindings) == ("match", "place_beside",
                                             {"object": "apple", "target": "plate"})
    assert r.match("put the apple on the plate", obs, skills).skill == "pick_and_place"
    assert r.match("put the apple behind the plate", obs, skills).missing == "place behind"
