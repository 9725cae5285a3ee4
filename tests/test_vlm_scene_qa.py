"""Questions about the scene and the skills, answered from the perceived objects."""

import numpy as np
import pytest

from core.perception.types import DetectedObject, Observation
from core.vlm.cases import seed_schemas
from core.vlm.language import parse
from core.vlm.scene_qa import answer, relation_holds

Q = np.array([0.0, 0.0, 0.0, 1.0])


def _obj(label, xyz, size):
    return DetectedObject(label, np.array(xyz, float), Q, np.array(size, float))


SCENE = Observation([
    _obj("plate", [0.55, 0.15, 0.012], [0.258, 0.258, 0.024]),
    _obj("apple", [0.57, 0.12, 0.062], [0.075, 0.075, 0.075]),       # resting on the plate
    _obj("potted_meat_can", [0.45, -0.20, 0.041], [0.05, 0.097, 0.082]),
    _obj("master_chef_can", [0.40, 0.35, 0.07], [0.102, 0.102, 0.139]),
    _obj("ring_box", [0.62, -0.15, 0.015], [0.09, 0.09, 0.03]),
    _obj("bearing_ring", [0.62, -0.15, 0.012], [0.056, 0.056, 0.016]),  # inside the box
])


def _ask(q):
    return answer(parse(q, SCENE.labels()), SCENE, seed_schemas())


@pytest.mark.parametrize(("question", "start"), [
    ("is the apple on the plate?", "Yes: the apple is on the plate."),
    ("is the spam on the plate?", "No: the potted_meat_can is not on the plate"),
    ("is the ring in the ring box?", "Yes: the bearing_ring is in the ring_box."),
    ("what is on the plate?", "The apple is on the plate."),
    ("what is in the ring box?", "The bearing_ring is in the ring_box."),
    ("is there anything on the master chef can?", "Nothing is on the master_chef_can."),
    ("how many cans do you see?", "2: the potted_meat_can and the master_chef_can."),
    ("how many bananas do you see?", "No bananas (I can see:"),
    ("where is the apple?", "The apple is at (0.57, 0.12, 0.06) m, size 0.075 x 0.075 x 0.075 m, "
                            "on the plate."),
    ("can you see a banana?", "No, I don't see a banana here."),
    ("which skill can pour?", "pick_and_pour pours."),
    ("which skill can insert?", "None of my skills does that yet"),
])
def test_answers_come_from_the_poses_and_the_schemas(question, start):
    assert _ask(question).startswith(start), _ask(question)


def test_relations_by_footprint_height_and_side():
    o = {x.label: x for x in SCENE.objects}
    assert relation_holds(o["apple"], "on", o["plate"])
    assert not relation_holds(o["plate"], "on", o["apple"])          # the apple is above it
    assert relation_holds(o["master_chef_can"], "left_of", o["potted_meat_can"])  # y 0.35 > -0.2
    assert not relation_holds(o["potted_meat_can"], "left_of", o["master_chef_can"])
    assert relation_holds(o["bearing_ring"], "next_to", o["ring_box"])
    assert not relation_holds(o["master_chef_can"], "next_to", o["ring_box"])


def test_a_command_is_no_question():
    assert _ask("put the apple on the plate") is None
