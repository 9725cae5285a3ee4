"""The decision tree on the seed library, without execution (and `clasp decide`)."""

from __future__ import annotations

import json

import pytest
import yaml

from clasp_tui.cli import main
from core.assistant.decision import decide
from core.perception.manual import objects_from_dicts
from core.perception.types import Observation
from core.vlm.reasoner import make_reasoner
from skill_library.library import SkillLibrary

TABLETOP = [
    {"label": "apple", "position": [0.50, -0.20, 0.0375]},
    {"label": "plate", "position": [0.55, 0.15, 0.012]},
    {"label": "potted_meat_can", "position": [0.45, 0.00, 0.041]},
    {"label": "cracker_box", "position": [0.65, -0.05, 0.105]},
    {"label": "master_chef_can", "position": [0.40, 0.25, 0.0695]},
]
RING = [
    {"label": "bearing_ring", "position": [0.45, -0.15, 0.008]},
    {"label": "ring_box", "position": [0.60, -0.10, 0.015]},
    {"label": "measurement_station", "position": [0.55, 0.15, 0.055]},
]


@pytest.fixture(scope="module")
def library(tmp_path_factory):
    return SkillLibrary.init(tmp_path_factory.mktemp("lib") / "lib")


@pytest.fixture(scope="module")
def reasoner():
    return make_reasoner("embedded")


def _obs(objs):
    return Observation(objects_from_dicts(objs))


def test_seed_library_ships_both_skills(library):
    assert {"pick_and_place", "pick_and_pour"} <= set(library.names())
    pp = library.load("pick_and_place")
    assert pp.frame_names == ["object", "target"]
    assert len(pp.recordings) == 4


@pytest.mark.parametrize("command, kind, skill, bindings", [
    ("put the apple on the plate", "match", "pick_and_place",
     {"object": "apple", "target": "plate"}),
    ("pour the meat can into the cracker box", "match", "pick_and_pour",
     {"source": "potted_meat_can", "target": "cracker_box"}),
    # no verb table knows "pop": the embeddings lean to insert, but a plate has no shaft
    ("pop the apple onto the plate", "match", "pick_and_place",
     {"object": "apple", "target": "plate"}),
    ("what can you do?", "reply", None, {}),
    ("put the banana on the plate", "clarify", None, {}),
    ("wipe the plate", "request_demo", None, {}),
])
def test_decisions_on_tabletop(library, reasoner, command, kind, skill, bindings):
    d = decide(command, _obs(TABLETOP), library, reasoner)
    assert d.decision == kind, d.reason
    if skill:
        assert d.skill == skill
        assert d.bindings == bindings


def test_insert_without_insert_skill_requests_a_demonstration(library, reasoner):
    d = decide("Insert the bearing ring into the measurement station", _obs(RING), library,
               reasoner)
    assert d.decision == "request_demo"
    assert d.missing == "insert"
    assert "insert" in d.message.lower() and "demonstrat" in d.message.lower()


def test_clasp_decide_prints_json(tmp_path, capsys):
    scene = tmp_path / "scene.yaml"
    scene.write_text(yaml.safe_dump({"objects": TABLETOP}))
    code = main(["decide", "place the apple onto the dish", "--scene", str(scene),
                 "--library", str(tmp_path / "lib"), "--json"])
    assert code == 0
    out = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert out["decision"] == "match"
    assert out["skill"] == "pick_and_place"
    assert out["bindings"] == {"object": "apple", "target": "plate"}
    assert set(out) >= {"decision", "skill", "bindings", "composition", "message"}


def test_clasp_decide_bad_scene_file_is_a_clear_error(tmp_path, capsys):
    scene = tmp_path / "scene.yaml"
    scene.write_text("objects: [{label: apple, position: [0.5, 0.1]}]")
    code = main(["decide", "put the apple on the plate", "--scene", str(scene),
                 "--library", str(tmp_path / "lib"), "--json"])
    assert code == 2
    err = capsys.readouterr().err
    assert "position" in err
