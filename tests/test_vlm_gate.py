"""The semantic gate: wrong-but-valid decisions (what a grammar-forced small model produces) are
stopped before anything moves; right ones pass unchanged."""

import pytest

from core.assistant.decision import composed_schema
from core.vlm.cases import load_cases, seed_schemas
from core.vlm.gate import check_composition, check_match
from core.vlm.reasoner import CompositionPart, CompositionProposal, MatchResult, validate_match
from core.vlm.writer import held_schema, schema_for_action

SKILLS = seed_schemas()
SCENES = load_cases()[0]


def place(obj, target):
    return MatchResult("match", skill="pick_and_place", bindings={"object": obj,
                                                                  "target": target}, score=0.8)


def pour(src, target):
    return MatchResult("match", skill="pick_and_pour", bindings={"source": src,
                                                                 "target": target}, score=0.8)


WRONG = [
    # the findings with a real small model behind llama.cpp
    ("put the apple on the plate", pour("apple", "plate"), "does pour"),
    ("hello", pour("potted_meat_can", "cracker_box"), "no action"),
    ("put the banana on the plate", place("apple", "plate"), "banana"),
    ("zqx vlorp wux", pour("potted_meat_can", "cracker_box"), "no action"),
    # wrong objects, roles, relations, affordances
    ("put the apple on the plate", place("apple", "cracker_box"), "plate"),
    ("put the apple on the plate", place("plate", "apple"), "grasps the plate"),
    ("put the potted meat can on the plate", place("apple", "plate"), "potted meat can"),
    ("pour the apple into the plate", pour("apple", "plate"), "not a container"),
    ("put the meat can on the apple", place("potted_meat_can", "apple"), "no top"),
    ("put the apple under the plate", place("apple", "plate"), "not under"),
    ("put the apple next to the plate", place("apple", "plate"), "not next to"),
    ("pour the spam into the box", place("potted_meat_can", "cracker_box"), "does place"),
    ("wipe the plate", place("apple", "plate"), "wipe"),
    ("move the apple to the left", place("apple", "plate"), "plate"),
    # moods: nothing but a command executes
    ("don't put the apple on the plate", place("apple", "plate"), "not to"),
    ("can I put the apple on the plate?", place("apple", "plate"), "question"),
    ("what would happen if you put the apple on the plate?", place("apple", "plate"),
     "hypothetical"),
    ("the apple is on the plate", place("apple", "plate"), "statement"),
    # one decision for a two-step command
    ("put the apple on the plate and then push it", place("apple", "plate"), "2 steps"),
]


@pytest.mark.parametrize(("command", "decision", "needle"), WRONG)
def test_wrong_but_valid_decisions_become_clarify(command, decision, needle):
    obs = SCENES["tabletop"]
    validate_match(decision, obs, SKILLS)  # structurally fine: only the gate can stop it
    out = check_match(command, obs, SKILLS, decision)
    assert out.kind == "clarify", out
    assert needle in out.question + out.reason
    assert out.skill is None and out.score <= 0.5


@pytest.mark.parametrize(("command", "decision"), [
    ("put the apple on the plate", place("apple", "plate")),
    ("could you set the fruit down on the dish please", place("apple", "plate")),
    ("fill the cracker box with the spam", pour("potted_meat_can", "cracker_box")),
    ("pour the spam into the can", pour("potted_meat_can", "master_chef_can")),
    ("the apple belongs on the dish", place("apple", "plate")),
    ("put the apple on the plate, not in the cracker box", place("apple", "plate")),
    ("take the apple from the cracker box and put it on the plate", place("apple", "plate")),
])
def test_right_decisions_pass_unchanged(command, decision):
    out = check_match(command, SCENES["tabletop"], SKILLS, decision)
    assert (out.kind, out.skill, out.bindings) == ("match", decision.skill, decision.bindings)
    assert 0.4 <= out.score <= decision.score


def test_an_ambiguous_object_chosen_silently_is_asked():
    out = check_match("pour the can into the cracker box", SCENES["tabletop"], SKILLS,
                      pour("master_chef_can", "cracker_box"))
    assert out.kind == "clarify" and "potted_meat_can or master_chef_can" in out.question
    assert out.slot == {"type": "mention", "phrase": "can",
                        "candidates": ["potted_meat_can", "master_chef_can"]}


def test_a_taught_skill_owns_its_verb():
    stack = schema_for_action("pick_and_place", ["potted_meat_can", "cracker_box"], "stack_can")
    d = MatchResult("match", skill="stack_can", bindings={"object": "potted_meat_can",
                                                          "target": "cracker_box"}, score=0.8)
    out = check_match("stack the meat can on the cracker box", SCENES["tabletop"],
                      [*SKILLS, stack], d)
    assert out.kind == "match"


def test_held_skill_for_an_object_on_the_table_is_a_gap():
    insert = held_schema("insert", "bearing_ring", "measurement_station", "insert")
    d = MatchResult("match", skill="insert", bindings={"station": "measurement_station"},
                    score=0.8)
    out = check_match("insert the ring into the station", SCENES["ring_station"],
                      [*SKILLS, insert], d)
    assert out.kind == "no_match" and out.missing == "insert"  # the tree composes a grasp


def test_no_match_for_small_talk_is_a_reply():
    d = MatchResult("no_match", missing="hello", score=0.8, reason="model said so")
    assert check_match("hello", SCENES["tabletop"], SKILLS, d).kind == "reply"
    d = MatchResult("no_match", missing="wipe", score=0.8)
    assert check_match("wipe the plate", SCENES["tabletop"], SKILLS, d).kind == "no_match"


def test_composition_is_checked_too():
    insert = held_schema("insert", "bearing_ring", "measurement_station", "insert")
    skills = [SKILLS[0], insert]
    good = CompositionProposal([CompositionPart("pick_and_place", "object", "object"),
                                CompositionPart("insert", "station", "station")],
                               {"object": "bearing_ring", "station": "measurement_station"})
    schema = composed_schema(good, skills)
    obs = SCENES["ring_station"]
    assert check_composition("insert the ring into the station", obs, skills, good, schema).ok
    bad = CompositionProposal(good.parts, {"object": "bearing_ring", "station": "ring_box"})
    v = check_composition("insert the ring into the station", obs, skills, bad,
                          composed_schema(bad, skills))
    assert not v.ok and "station" in v.reason
    v = check_composition("put the ring in the box", obs, skills, bad,
                          composed_schema(bad, skills))
    assert not v.ok and "does insert" in v.reason
