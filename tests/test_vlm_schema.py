"""Skill schema validation, plain-data round trip and tool rendering."""

import copy

import pytest
import yaml

from core.perception.types import DetectedObject, Observation
from core.vlm.schema import SchemaError, SkillSchema
from core.vlm.writer import schema_for_action


def _obs(*labels):
    return Observation([DetectedObject(lb, [0.5, 0.0, 0.05], [0, 0, 0, 1], [0.05] * 3)
                        for lb in labels])


@pytest.fixture
def schema():
    return schema_for_action("pick_and_place", ["apple", "plate"], "pick_and_place",
                             {"apple": "apple (0.075 x 0.075 x 0.075 m)"})


def test_round_trip_through_yaml(schema):
    text = yaml.safe_dump(schema.to_dict())
    back = SkillSchema.from_dict(yaml.safe_load(text))
    assert back == schema
    assert back.phases() == ["grasp", "place"]
    assert back.role_of("grasp") == "object" and back.role_of("place") == "target"
    assert "0.075" in back.example_usage


@pytest.mark.parametrize(("mutate", "field"), [
    (lambda d: d.pop("explanation"), "explanation"),
    (lambda d: d.update(skill_name="Pick And Place"), "skill_name"),
    (lambda d: d.update(object_order=["object"]), "object_order"),
    (lambda d: d["primitive_skills"][1].update(frame_role="bowl"), "frame_role"),
    (lambda d: d["primitive_skills"][1].update(phase=1), "phase"),
    (lambda d: d["primitive_skills"][0].update(phase="one"), "phase"),
    (lambda d: d["primitive_skills"][0].update(name="teleport"), "name"),
    (lambda d: d.update(action="juggle"), "action"),
    (lambda d: d["parameters"]["target"].pop("object"), "parameters.target"),
    (lambda d: d.update(parameters={}), "parameters"),
])
def test_validation_names_the_field(schema, mutate, field):
    d = copy.deepcopy(schema.to_dict())
    mutate(d)
    with pytest.raises(SchemaError, match=field.replace(".", r"\.")):
        SkillSchema.from_dict(d)


def test_tool_enums_are_the_detected_labels(schema):
    obs = _obs("bearing_ring", "ring_box", "measurement_station")
    tool = schema.to_tool(obs)
    assert tool["type"] == "function"
    fn = tool["function"]
    assert fn["name"] == "pick_and_place" and fn["strict"] is True
    params = fn["parameters"]
    assert params["required"] == ["object", "target"]
    assert params["additionalProperties"] is False
    for role in ("object", "target"):
        assert params["properties"][role]["type"] == "string"
        assert params["properties"][role]["enum"] == ["bearing_ring", "ring_box",
                                                      "measurement_station"]
    assert "apple" in params["properties"]["object"]["description"]


def test_tool_needs_detected_objects(schema):
    with pytest.raises(SchemaError, match="no detected objects"):
        schema.to_tool(Observation([]))
