"""Incremental refinement: one more demonstration, a via-point from the arm's pose, undo; each a
new version of the skill in the library, driven through chat lines as ``clasp run`` does."""

import numpy as np
import pytest

from core.assistant.frames import skill_frames
from core.assistant.session import Assistant
from skill_library.library import SkillLibrary


@pytest.fixture(scope="module")
def assistant(tmp_path_factory):
    a = Assistant(library=tmp_path_factory.mktemp("refine") / "lib", scene="pick_place",
                  seed=3, perception="truth")
    yield a
    a.close()


def _lines(a, *lines):
    events = []
    for line in lines:
        events += a.handle(line)
    return events


def test_a_via_point_pins_the_trajectory_and_undo_takes_it_back(assistant):
    lib: SkillLibrary = assistant.library
    before = lib.load("pick_and_place")
    target = [0.48, 0.02, 0.32]
    events = _lines(assistant, f"/move {target[0]} {target[1]} {target[2]}",
                    "/via pick_and_place 0.5")
    assert not [e for e in events if e.kind == "error"], [e.message for e in events]
    tcp = np.array(next(e for e in events if "arm at" in e.message).data["tcp"])
    assert np.linalg.norm(tcp - target) < 0.01  # the hand dragged the arm there
    after = lib.load("pick_and_place")
    assert after.provenance["version"] == before.provenance.get("version", 1) + 1
    assert "via-point at phase 0.50" in after.provenance["changes"][-1]
    obs = assistant.observe()
    b = {r: after.schema.parameters[r].object for r in after.schema.object_order}
    frames = skill_frames(after, obs, b)
    pinned = after.model.predict(frames, np.array([0.5])).position[0]
    free = before.model.predict(frames, np.array([0.5])).position[0]
    assert np.linalg.norm(pinned - tcp) < 0.003 < np.linalg.norm(free - tcp)
    assert len(lib.versions("pick_and_place")) >= 1
    undo = _lines(assistant, "/undo pick_and_place")
    assert any("back to version" in e.message for e in undo)
    back = lib.load("pick_and_place")
    np.testing.assert_allclose(back.model.predict(frames, np.array([0.5])).position[0], free,
                               atol=1e-12)


def test_one_more_demonstration_retrains_the_skill_and_is_checked(assistant):
    lib = assistant.library
    n0 = len(lib.load("pick_and_place").recordings)
    events = _lines(assistant, "/scene pick_place --seed 5",
                    "add one more demonstration to pick_and_place")  # read as /demo add
    assert not [e for e in events if e.kind == "error"], [e.message for e in events]
    assert any(e.data.get("slash") == "/demo add pick_and_place" for e in events)
    added = next(e for e in events if e.kind == "skill_added")
    assert "one more demonstration" in added.message
    skill = lib.load("pick_and_place")
    assert len(skill.recordings) == min(n0 + 1, 5)
    assert skill.recordings[-1].meta["style"] == "human"
    captures = sorted((lib.root / "captures").glob("pick_and_place_refine_*.npz"))
    assert captures  # the raw recording is kept on disk
    told = _lines(assistant, "why did it fail?")
    assert (told[-1].kind, told[-1].message) == ("reply", "Nothing has run yet in this session.")
    assistant.emit("outcome", "**failed**: apple: not on the plate", success=False)
    told = _lines(assistant, "what went wrong?")
    assert told[-1].message == "The last run: **failed**: apple: not on the plate"
    undo = _lines(assistant, "undo that")  # the skill changed last
    assert any("back to version" in e.message for e in undo), [e.message for e in undo]
    assert len(lib.load("pick_and_place").recordings) == n0


def test_a_jog_sentence_drags_the_arm_and_a_target_past_the_table_is_refused(assistant):
    before = assistant.ensure_world().arm.tcp_pose()[0]
    events = _lines(assistant, "move the arm up 3 cm")
    assert any(e.data.get("slash", "").startswith("/move ") for e in events)
    after = np.array(next(e for e in events if "arm at" in e.message).data["tcp"])
    assert np.linalg.norm(after - before - [0, 0, 0.03]) < 0.005
    ev = assistant.handle(f"/move {after[0]} {after[1]} -0.05")
    assert ev[-1].kind == "error" and "won't move the hand there" in ev[-1].message
    assert np.linalg.norm(assistant.world.arm.tcp_pose()[0] - after) < 0.005  # not moved


def test_refinement_commands_say_their_usage(assistant):
    for line, usage in (("/via pick_and_place", "/via SKILL PHASE"), ("/move 1 2", "/move X Y Z"),
                        ("/demo pick_and_place", "/demo add SKILL"), ("/undo", "/undo SKILL")):
        ev = assistant.handle(line)
        assert ev[-1].kind == "error" and usage in ev[-1].message
    ev = assistant.handle("/via pick_and_place 1.5")
    assert ev[-1].kind == "error" and "[0, 1]" in ev[-1].message
