"""The embedded reasoner: match / no_match / clarify / reply, composition, demo requests."""

import pytest

from core.vlm.cases import evaluate, load_cases, seed_schemas
from core.vlm.embedded import EmbeddedReasoner, embed
from core.vlm.reasoner import make_reasoner
from core.vlm.writer import schema_for_action


@pytest.fixture(scope="module")
def reasoner():
    r = make_reasoner("embedded")
    embed(["warm up"])  # load the model once for the module
    return r


@pytest.fixture(scope="module")
def scenes():
    return load_cases()[0]


SKILLS = seed_schemas()


@pytest.mark.parametrize(("command", "scene", "skill", "bindings"), [
    ("put the apple on the plate", "tabletop", "pick_and_place",
     {"object": "apple", "target": "plate"}),
    ("plonk the apple on the plate", "tabletop", "pick_and_place",  # verb in no table
     {"object": "apple", "target": "plate"}),
    ("the apple belongs on the dish", "tabletop", "pick_and_place",
     {"object": "apple", "target": "plate"}),
    ("put the ring in the box", "ring_station", "pick_and_place",
     {"object": "bearing_ring", "target": "ring_box"}),
    ("fill the cracker box with the spam", "tabletop", "pick_and_pour",
     {"source": "potted_meat_can", "target": "cracker_box"}),
    ("put the second apple on the plate", "two_apples", "pick_and_place",
     {"object": "apple_2", "target": "plate"}),
    ("apple on the dish please", "tabletop", "pick_and_place",  # no verb: the structure says it
     {"object": "apple", "target": "plate"}),
    ("take the apple off the table and put it on the plate", "tabletop", "pick_and_place",
     {"object": "apple", "target": "plate"}),
    ("give the spam a pour into the cracker box", "tabletop", "pick_and_pour",
     {"source": "potted_meat_can", "target": "cracker_box"}),
])
def test_match_binds_detected_objects(reasoner, scenes, command, scene, skill, bindings):
    r = reasoner.match(command, scenes[scene], SKILLS)
    assert (r.kind, r.skill, r.bindings) == ("match", skill, bindings)
    assert 0.5 < r.score <= 1.0


@pytest.mark.parametrize(("command", "missing"), [
    ("insert the ring into the station", "insert"),
    ("stack the meat can on the cracker box", "stack"),
    ("juggle the apple", None),  # no table knows "juggle": the embeddings find no skill
    ("wipe the plate", "wipe"),
    ("the ring on the peg please", "insert"),  # verbless, read as an insertion
])
def test_gap_is_no_match_not_a_forced_match(reasoner, scenes, command, missing):
    scene = scenes["ring_station" if "ring" in command else "tabletop"]
    r = reasoner.match(command, scene, SKILLS)
    assert r.kind == "no_match" and r.skill is None
    if missing:
        assert r.missing == missing
    assert reasoner.propose_composition(command, scene, SKILLS) is None
    msg = reasoner.demo_request(command, r.missing).message
    assert msg.startswith("I don't have a skill for") and "physically guiding" in msg


def test_insert_request_message(reasoner):
    req = reasoner.demo_request("insert the ring into the station", "insert")
    assert req.message == ("I don't have a skill for inserting. Please demonstrate by "
                           "physically guiding the end effector.")


@pytest.mark.parametrize(("command", "scene", "needle"), [
    ("put the banana on the plate", "tabletop", "I don't see a banana"),
    ("pour the can into the cracker box", "tabletop", "potted_meat_can or master_chef_can"),
    ("put the apple on the plate", "two_apples", "apple or apple_2"),
    ("put the apple on the plate", "no_plate", "I don't see a plate"),
    ("put the apple", "tabletop", "Where should I put the apple"),
])
def test_clarify_asks_the_right_question(reasoner, scenes, command, scene, needle):
    r = reasoner.match(command, scenes[scene], SKILLS)
    assert r.kind == "clarify" and needle in r.question


def test_reply_lists_skills_and_objects(reasoner, scenes):
    r = reasoner.match("what can you do?", scenes["tabletop"], SKILLS)
    assert r.kind == "reply" and "pick_and_place" in r.text and "pick_and_pour" in r.text
    r = reasoner.match("what do you see?", scenes["ring_station"], SKILLS)
    assert r.kind == "reply" and "bearing_ring" in r.text
    assert reasoner.match("hello", scenes["tabletop"], SKILLS).kind == "reply"


def test_pour_then_place_is_a_plan_not_a_composition(reasoner, scenes):
    # Before plans, this compound command was a composition of three frames (which the
    # compatibility constraint refused); it is now two steps, the second binding "it".
    cmd = "pour the meat can into the cracker box and then put it on the plate"
    r = reasoner.match(cmd, scenes["tabletop"], SKILLS)
    assert r.kind == "plan"
    assert [(s.kind, s.skill, s.bindings) for s in r.steps] == [
        ("match", "pick_and_pour", {"source": "potted_meat_can", "target": "cracker_box"}),
        ("match", "pick_and_place", {"object": "potted_meat_can", "target": "plate"})]
    assert [s.command for s in r.steps] == ["pour the meat can into the cracker box",
                                            "put the meat can on the plate"]
    assert reasoner.propose_composition(cmd, scenes["tabletop"], SKILLS) is None


def test_composition_takes_grasp_and_insert_from_two_skills(reasoner, scenes):
    insert = schema_for_action("insert", ["bearing_ring", "measurement_station"], "insert")
    skills = [SKILLS[0], insert]
    cmd = "insert the ring into the station"
    assert reasoner.match(cmd, scenes["ring_station"], skills).skill == "insert"
    p = reasoner.propose_composition(cmd, scenes["ring_station"], skills)
    assert [(q.skill, q.frame_role) for q in p.parts] == [("pick_and_place", "object"),
                                                          ("insert", "station")]
    assert p.bindings == {"object": "bearing_ring", "station": "measurement_station"}


def test_a_taught_skill_owns_its_verb(reasoner, scenes):
    stack = schema_for_action("pick_and_place", ["potted_meat_can", "cracker_box"], "stack_can")
    r = reasoner.match("stack the meat can on the cracker box", scenes["tabletop"],
                       [*SKILLS, stack])
    assert r.kind == "match" and r.skill == "stack_can"
    assert r.bindings == {"object": "potted_meat_can", "target": "cracker_box"}


def test_decision_set_accuracy(reasoner):
    out = evaluate(reasoner)
    assert out["tuned"]["total"] >= 80 and out["heldout"]["total"] >= 20
    assert out["tuned"]["accuracy"] >= 0.95, out["failures"]
    assert out["heldout"]["accuracy"] >= 0.9, out["failures"]
    assert out["heldout_2"]["accuracy"] >= 0.85, out["failures"]  # untuned batch


def test_thresholds_are_configurable(scenes):
    strict = EmbeddedReasoner(t_action=0.99)
    r = strict.match("plonk the apple on the plate", scenes["tabletop"], SKILLS)
    assert r.kind == "no_match"


def test_non_graspable_object_and_object_questions(reasoner, scenes):
    r = reasoner.match("put the plate on the apple", scenes["tabletop"], SKILLS)
    assert r.kind == "clarify" and "can't pick up the plate" in r.question
    r = reasoner.match("what is the apple?", scenes["tabletop"], SKILLS)
    assert r.kind == "reply" and "0.075 x 0.075 x 0.075 m" in r.text
    r = reasoner.match("apple", scenes["tabletop"], SKILLS)
    assert r.kind == "clarify" and r.question == "What should I do with the apple?"


def test_empty_library_and_empty_scene(reasoner, scenes):
    from core.perception.types import Observation
    r = reasoner.match("put the apple on the plate", scenes["tabletop"], [])
    assert r.kind == "no_match" and r.missing == "place"
    r = reasoner.match("put the apple on the plate", Observation([]), SKILLS)
    assert r.kind == "clarify" and "I can see: nothing" in r.question


@pytest.mark.parametrize(("command", "source"), [
    ("pour the left can into the cracker box", "master_chef_can"),          # y 0.25 against 0
    ("pour the can on the right into the cracker box", "potted_meat_can"),
    ("pour the can that is on the left into the cracker box", "master_chef_can"),
    ("pour the can next to the apple into the cracker box", "potted_meat_can"),  # 21 vs 46 cm
])
def test_where_words_and_a_locator_pick_one_of_two_cans(reasoner, scenes, command, source):
    r = reasoner.match(command, scenes["tabletop"], SKILLS)
    assert (r.kind, r.bindings) == ("match", {"source": source, "target": "cracker_box"})


@pytest.mark.parametrize("command", [
    "pour the far can into the cracker box",          # 47 against 45 cm from the base: too close
    "pour the can beside the plate into the cracker box",  # both 18 cm from the plate
])
def test_a_where_word_that_cannot_tell_asks(reasoner, scenes, command):
    r = reasoner.match(command, scenes["tabletop"], SKILLS)
    assert r.kind == "clarify" and r.slot["type"] == "mention"
