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


# ---------------------------------------------------------------------- plans and follow-ups
def test_compound_command_is_a_plan_of_gated_steps(library, reasoner):
    d = decide("put the apple on the plate and then push it gently", _obs(TABLETOP), library,
               reasoner)
    assert d.decision == "plan" and d.missing == "push"
    assert [(s.decision, s.skill, s.bindings, s.missing) for s in d.steps] == [
        ("match", "pick_and_place", {"object": "apple", "target": "plate"}, None),
        ("request_demo", None, {}, "push")]
    assert d.command == "put the apple on the plate and then push the apple gently"
    assert [s["decision"] for s in d.to_dict()["steps"]] == ["match", "request_demo"]
    # nothing can run before the demonstration: the plan is a request
    d = decide("shake the meat can and then pour it into the cracker box", _obs(TABLETOP),
               library, reasoner)
    assert d.decision == "request_demo" and d.missing == "shake" and len(d.steps) == 2
    # an unclear step is asked before anything moves
    d = decide("put the apple on the plate and then pour the can into the cracker box",
               _obs(TABLETOP), library, reasoner)
    assert d.decision == "clarify" and "potted_meat_can or master_chef_can" in d.message


def test_confidence_and_failures_are_decisions(library, reasoner):
    d = decide("put the apple on the plate", _obs(TABLETOP), library, reasoner)
    assert d.confidence == pytest.approx(0.9)
    d = decide("plonk the apple on the plate", _obs(TABLETOP), library, reasoner)
    assert d.decision == "match" and d.confidence < 0.6  # a guessed verb: confirmed first


def _assistant(library, **kw):
    from core.assistant.session import Assistant

    return Assistant(library=library, scene="tabletop", **kw)


def _kinds(events):
    return [e.kind for e in events if not (e.kind == "execution"
                                           and e.data.get("phase") == "progress")]


def test_clarification_answer_resumes_the_pending_command(library):
    a = _assistant(library, confirm_below=1.0)  # every decision to move is confirmed
    try:
        ev = a.handle("pour the can into the cracker box")
        assert ev[-1].kind == "clarify" and ev[-1].message.startswith("Which can")
        assert sorted(ev[-1].data["slot"]["candidates"]) == ["master_chef_can", "potted_meat_can"]
        ev = a.handle("the master chef can")
        resumed = next(e for e in ev if e.kind == "info" and e.data.get("resumed"))
        assert resumed.data["command"] == "pour the master chef can into the cracker box"
        d = next(e for e in ev if e.kind == "decision")
        assert d.data["bindings"] == {"source": "master_chef_can", "target": "cracker_box"}
        assert ev[-1].kind == "clarify" and ev[-1].data.get("confirm")
        assert ev[-1].message.startswith("I'm not sure I understood. Shall I run pick_and_pour")
        ev = a.handle("no")
        assert _kinds(ev) == ["reply"] and a.pending_confirm is None
        # an answer that is a new command is handled as one
        a.handle("put the apple")
        ev = a.handle("what do you see?")
        assert ev[-1].kind == "reply" and a.pending_clarify is None
    finally:
        a.close()


def test_unsure_decision_asks_first_and_yes_runs_it(library):
    a = _assistant(library)
    try:
        ev = a.handle("plonk the apple on the plate")
        assert ev[-1].kind == "clarify" and ev[-1].data["confirm"]
        assert "execution" not in _kinds(ev)
        ev = a.handle("yes", should_stop=lambda: True)  # run, and cancel at once
        ran = [k for k in _kinds(ev) if k != "progress"]  # the scene is perceived again first
        assert ran[:1] == ["execution"] and ev[-1].kind == "outcome"
        assert ev[-1].data["success"] is False and "stopped" in ev[-1].data["reason"]
    finally:
        a.close()


def test_plan_stops_at_the_first_failed_step(library):
    a = _assistant(library)
    try:
        def moving():  # stop the arm as soon as it starts: the first step fails
            return any(e.kind == "execution" for e in a.events)

        ev = a.handle("put the apple on the plate and then put the meat can in the cracker box",
                      should_stop=moving)
        kinds = _kinds(ev)
        assert kinds.count("outcome") == 1 and kinds.count("decision") == 1
        stop = [e for e in ev if e.kind == "info" and e.data.get("stopped")]
        assert len(stop) == 1 and "step 1 of 2" in stop[0].message
    finally:
        a.close()


def test_plan_runs_in_the_workcell_perceiving_between_steps(library):
    a = _assistant(library)
    try:
        ev = a.handle("put the apple on the plate and then push it")
        kinds = _kinds(ev)
        # step 1 executed and judged by physics; the scene perceived again; step 2 decided on
        # it: no push skill, so the plan waits for a demonstration of the rest
        outcome = next(e for e in ev if e.kind == "outcome")
        assert outcome.data["success"] is True, outcome.message
        first = kinds.index("outcome")
        assert "observation" in kinds[first:] and kinds[-1] == "demo_request"
        assert ev[-1].data["missing"] == "push" and a.pending_command == "push the apple"
        assert a.pending is not None and a.pending.command == "push the apple"
    finally:
        a.close()
