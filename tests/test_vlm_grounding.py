"""Lexical grounding: object mentions to detected labels, role hints, verbs to phases."""

import pytest

from core.vlm.embedded import EmbeddedReasoner
from core.vlm.grounding import lemma, parse_command
from core.vlm.llm import ChatReasoner
from core.vlm.openai_backend import OpenAIReasoner
from core.vlm.reasoner import Reasoner

TABLE = ["apple", "plate", "potted_meat_can", "cracker_box", "master_chef_can"]


def _mentions(cmd, labels=TABLE):
    return [(m.text, m.candidates, m.hint) for m in parse_command(cmd, labels).mentions]


def test_synonyms_and_role_hints():
    assert _mentions("tip the spam into the box") == [
        ("spam", ["potted_meat_can"], "object"), ("box", ["cracker_box"], "target")]
    assert _mentions("decant the contents of the coffee can into the crackers") == [
        ("coffee can", ["master_chef_can"], "source"), ("crackers", ["cracker_box"], "target")]


def test_generic_nouns_are_ambiguous_and_modal_can_is_no_object():
    assert _mentions("can you pour the can into the box")[0] == (
        "can", ["potted_meat_can", "master_chef_can"], "object")
    assert len(_mentions("can you pour the can into the box")) == 2


def test_unknown_and_undetected_objects():
    p = parse_command("put the banana on the plate", TABLE)
    assert [(m.text, m.known, m.candidates) for m in p.mentions] == [
        ("banana", False, []), ("plate", True, ["plate"])]
    p = parse_command("put the ring in the box", TABLE)
    assert (p.mentions[0].text, p.mentions[0].known, p.mentions[0].candidates) == (
        "ring", True, [])


@pytest.mark.parametrize(("cmd", "label"), [
    ("put the second apple on the plate", "apple_2"),
    ("put apple 2 on the plate", "apple_2"),
    ("put the first apple on the plate", "apple"),
])
def test_instances(cmd, label):
    p = parse_command(cmd, ["apple", "apple_2", "plate"])
    assert p.mentions[0].candidates == [label]


def test_verbs_phases_and_unknown_actions():
    p = parse_command("grab the apple and drop it onto the plate", TABLE)
    assert p.phases == ["grasp", "place"] and p.pronoun
    p = parse_command("slide the ring over the shaft", ["bearing_ring", "measurement_station"])
    assert p.phases == ["insert"]
    p = parse_command("unscrew the coffee can", TABLE)
    assert p.unknown_actions == [("unscrew", "screw")] and p.phases == []
    assert [lemma(w) for w in ("moved", "putting", "pours", "emptied", "placing")] == [
        "move", "put", "pour", "empty", "place"]


def test_backends_satisfy_the_protocol():
    assert isinstance(EmbeddedReasoner(), Reasoner)
    assert isinstance(OpenAIReasoner("http://127.0.0.1:9/v1", "m"), Reasoner)
    assert isinstance(OpenAIReasoner("http://127.0.0.1:9/v1", "m"), ChatReasoner)
