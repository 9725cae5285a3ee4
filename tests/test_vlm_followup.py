"""Answers to clarifying questions complete the pending command (then decided again)."""

import pytest

from core.vlm.cases import load_cases, seed_schemas
from core.vlm.embedded import EmbeddedReasoner
from core.vlm.followup import is_no, is_yes, resume

SCENES = load_cases()[0]
SKILLS = seed_schemas()


@pytest.fixture(scope="module")
def reasoner():
    return EmbeddedReasoner()


@pytest.mark.parametrize(("command", "answer", "scene", "filled", "bindings"), [
    ("pour the can into the cracker box", "the master chef can", "tabletop",
     "pour the master chef can into the cracker box",
     {"source": "master_chef_can", "target": "cracker_box"}),
    ("pour the can into the cracker box", "the first one", "tabletop",
     "pour the potted meat can into the cracker box",
     {"source": "potted_meat_can", "target": "cracker_box"}),
    ("put the banana on the plate", "the apple", "tabletop", "put the apple on the plate",
     {"object": "apple", "target": "plate"}),
    ("put the apple", "on the plate", "tabletop", "put the apple on the plate",
     {"object": "apple", "target": "plate"}),
    ("put the apple", "the cracker box", "tabletop", "put the apple on the cracker box",
     {"object": "apple", "target": "cracker_box"}),
    ("apple", "put it on the plate", "tabletop", "put the apple on the plate",
     {"object": "apple", "target": "plate"}),
    ("put it on the plate", "the apple", "tabletop", "put the apple on the plate",
     {"object": "apple", "target": "plate"}),
    ("put the apple on the plate", "apple_2", "two_apples", "put the apple 2 on the plate",
     {"object": "apple_2", "target": "plate"}),
    ("what would happen if you put the apple on the plate?", "yes", "tabletop",
     "put the apple on the plate", {"object": "apple", "target": "plate"}),
])
def test_answer_fills_the_question(reasoner, command, answer, scene, filled, bindings):
    obs = SCENES[scene]
    q = reasoner.match(command, obs, SKILLS)
    assert q.kind == "clarify" and q.slot is not None
    got = resume(command, q.slot, answer, obs.labels())
    assert got == filled
    r = reasoner.match(got, obs, SKILLS)
    assert (r.kind, r.bindings) == ("match", bindings)


@pytest.mark.parametrize(("answer", "source"), [
    ("the blue one", "potted_meat_can"), ("the big one", "master_chef_can"),   # "one": the can
    ("the smaller can", "potted_meat_can"), ("the taller one", "master_chef_can"),
    ("either", "potted_meat_can"),                                            # the first
    ("the one on the left", "master_chef_can"), ("the right one", "potted_meat_can"),
])
def test_an_answer_by_look_size_or_place_picks_one_can(reasoner, answer, source):
    obs = SCENES["tabletop"]
    command = "pour the can into the cracker box"
    q = reasoner.match(command, obs, SKILLS)
    positions = {o.label: o.position for o in obs.objects}
    got = resume(command, q.slot, answer, obs.labels(), positions)
    r = reasoner.match(got, obs, SKILLS)
    assert (r.kind, r.bindings) == ("match", {"source": source, "target": "cracker_box"}), got


def test_a_new_command_is_not_an_answer(reasoner):
    obs = SCENES["tabletop"]
    q = reasoner.match("pour the can into the cracker box", obs, SKILLS)
    assert resume(q.command, q.slot, "put the apple on the plate", obs.labels()) is None
    q = reasoner.match("put the apple", obs, SKILLS)
    assert resume(q.command, q.slot, "pour the spam into the box", obs.labels()) is None
    assert resume("x", None, "the apple", obs.labels()) is None


def test_yes_and_no():
    assert is_yes("Yes!") and is_yes("go ahead") and not is_yes("yes, the apple")
    assert is_no("no thanks") and is_no("cancel") and not is_no("not the apple")
