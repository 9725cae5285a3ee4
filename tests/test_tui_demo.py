"""Demonstration capture: teleop in the real workcell, recording to disk, review and save."""

from __future__ import annotations

import asyncio

import numpy as np
from test_tui_support import library_with, synthetic_skill, wait_idle

from clasp_tui.app import AppConfig, make_app
from clasp_tui.screens.demo import DemoScreen
from clasp_tui.screens.review import ReviewScreen
from core.assistant.events import Event
from core.robot.recording import Recording
from skill_library.library import SkillLibrary

SIZE = (120, 36)


async def settle(pilot, seconds: float) -> None:
    for _ in range(int(seconds / 0.05)):
        await pilot.pause(0.05)


async def open_teach(pilot, app) -> None:
    """F4, then wait until the demonstration screen has its teaching session."""
    await pilot.press("f4")
    for _ in range(600):  # the app may still be loading its reasoner
        await pilot.pause(0.05)
        if isinstance(app.screen, DemoScreen) and app.screen.session is not None:
            return


def test_teleop_moves_the_hand_records_and_discards(tmp_path):
    lib = SkillLibrary.init(tmp_path / "lib", empty=False)
    app = make_app(AppConfig(library=lib, cursor_blink=False))

    async def run():
        async with app.run_test(size=SIZE) as pilot:
            await open_teach(pilot, app)
            screen = app.screen
            s = screen.session
            legend = str(screen.query_one("#legend").render())
            assert "A apple" in legend and "@ TCP" in legend
            tcp0 = np.array(s.status()["position"])
            target0 = np.array(s.status()["target"])
            await pilot.press("space")  # start recording
            assert s.recording
            await pilot.press(*"fffff")  # five 1 cm steps down
            await settle(pilot, 1.5)
            st = s.status()
            np.testing.assert_allclose(np.array(st["target"]) - target0, [0, 0, -0.05],
                                       atol=1e-9)
            assert tcp0[2] - st["position"][2] > 0.03  # the arm followed the hand down
            assert len(s.path) > 10
            await pilot.press("space")  # stop: saved, but an aimless demo is not kept silently
            assert not s.recording and s.accepted == []
            assert screen.note.startswith("not kept: the gripper never closed")
            assert "demo 1 of 4 · 0 kept" in str(screen.query_one("#state").render())
            await pilot.press("y")  # the teacher keeps it anyway
            assert len(s.accepted) == 1 and "although it failed its check" in screen.note
            files = sorted((lib.root / "captures").glob("*.npz"))
            assert len(files) == 1
            rec = Recording.load(files[0])
            # 100 Hz (core.robot.teach's first interval is 9 ms: reported to its owner)
            assert np.allclose(np.diff(rec.time)[1:], 0.01, atol=1e-9)
            assert rec.meta["demonstrator"] == "teleop"
            assert {o["label"] for o in rec.objects} >= {"apple", "plate"}
            assert rec.position[0, 2] - rec.position[-1, 2] > 0.02
            assert "demo 2 of 4 · 1 kept" in str(screen.query_one("#state").render())
            await pilot.press("f5")  # one demonstration is not enough to learn
            assert any("at least two" in n.message for n in app._notifications)
            await pilot.press("x")  # discard the kept one
            assert s.accepted == [] and "discarded demonstration 1" in screen.note
            await pilot.press("escape")
            await pilot.pause(0.2)
            assert app.screen is app.chat and not s.teleop.hand.attached

    asyncio.run(run())


def test_demo_request_opens_the_screen_with_prompt_and_missing(tmp_path):
    app = make_app(AppConfig(library=SkillLibrary.init(tmp_path / "lib", empty=False),
                             cursor_blink=False))

    async def run():
        async with app.run_test(size=SIZE) as pilot:
            app._emit(Event("demo_request", "I cannot *wave* yet. Please demonstrate it.",
                            {"missing": "wave", "command": "wave at me"}))
            await pilot.pause(0.3)
            screen = app.screen
            assert isinstance(screen, DemoScreen)
            assert screen.missing == "wave" and screen.command == "wave at me"
            assert "Please demonstrate it. (missing: wave)" in str(
                screen.query_one("#prompt").render())
            assert "demo_request" in [k for k, _ in app.chat.log_widget.entries]
            await pilot.press("f6")  # nothing scripted for "wave"
            assert any("scripted demonstrator needs" in n.message for n in app._notifications)
            await wait_idle(pilot, app)

    asyncio.run(run())


def test_review_edits_name_and_description_then_saves(tmp_path):
    lib = library_with(tmp_path / "lib", names=("pick_and_place",))
    app = make_app(AppConfig(library=lib, cursor_blink=False))
    result = []

    async def run():
        async with app.run_test(size=SIZE) as pilot:
            app.push_screen(ReviewScreen("pick_and_place"), result.append)
            await pilot.pause(0.3)
            screen = app.screen
            assert "grasp" in screen.query_one("#schema")._markdown
            screen.query_one("#name").value = "fruit_to_plate"
            screen.query_one("#description").value = "Move a fruit onto a plate."
            await pilot.press("f5")
            await wait_idle(pilot, app)
            await pilot.pause(0.1)

    asyncio.run(run())
    assert result == ["fruit_to_plate"]
    assert lib.names() == ["fruit_to_plate"]
    skill = lib.load("fruit_to_plate")
    assert skill.explanation == "Move a fruit onto a plate."
    assert skill.schema.skill_name == "fruit_to_plate" and len(skill.recordings) == 3


def test_accept_trains_reviews_and_saves_the_kept_demonstrations(tmp_path):
    """F5 with kept demonstrations: training with the real learner, schema review, save."""
    lib = SkillLibrary.init(tmp_path / "lib", empty=True)
    app = make_app(AppConfig(library=lib, cursor_blink=False))
    recordings = synthetic_skill().recordings  # real recordings: grasp at apple, release at plate

    async def run():
        async with app.run_test(size=SIZE) as pilot:
            await open_teach(pilot, app)
            screen = app.screen
            screen.session.accepted.extend(recordings)
            await pilot.press("f5")
            assert screen.session is None  # the arm is let go; training runs in a worker
            await wait_idle(pilot, app, 120)
            await pilot.pause(0.3)
            review = app.screen
            assert isinstance(review, ReviewScreen)
            name = review.skill_name
            assert name in lib.names()
            assert "kept" in str(screen.query_one("#state").render())
            review.query_one("#name").value = "apple_to_plate"
            await pilot.press("f5")
            await wait_idle(pilot, app)
            await pilot.pause(0.3)
            assert app.screen is app.chat  # no command to retry: back to the chat
            assert lib.names() == ["apple_to_plate"]
            skill = lib.load("apple_to_plate")
            assert len(skill.recordings) == 3 and len(skill.frame_names) == 2
            kinds = [k for k, _ in app.chat.log_widget.entries]
            assert "skill_trained" in kinds and "skill_added" in kinds

    asyncio.run(run())


def test_demo_add_in_the_app_retrains_by_teleop_or_the_demonstrator_and_undoes(tmp_path):
    """``/demo add SKILL`` opens the teaching screen for one more demonstration: a kept teleop
    demonstration and F5 retrain the skill as version 2, F6 asks the human-style demonstrator
    (version 3; asked by a sentence), undoing puts version 2 back."""
    from core.assistant.learn import MAX_DEMOS

    lib = SkillLibrary.init(tmp_path / "lib", empty=False)  # the seed skills
    app = make_app(AppConfig(library=lib, cursor_blink=False))
    extra = lib.load("pick_and_place").recordings[0]  # stands for a checked teleop recording

    async def opened():
        for _ in range(600):
            await asyncio.sleep(0.05)
            if isinstance(app.screen, DemoScreen) and app.screen.session is not None:
                return app.screen
        raise TimeoutError("no teaching session")

    async def run():
        async with app.run_test(size=SIZE) as pilot:
            await wait_idle(pilot, app, 120)
            app.submit("/demo add pick_and_place")
            screen = await opened()
            assert screen.refine == "pick_and_place"
            assert "One more demonstration of pick_and_place" in str(
                screen.query_one("#prompt").render())
            await pilot.press("f5")  # nothing kept yet: refused with a hint
            assert app.screen is screen and screen.session is not None
            screen.session.accepted.append(extra)
            await pilot.press("f5")
            await wait_idle(pilot, app, 180)
            await pilot.pause(0.3)
            assert app.screen is app.chat
            v2 = lib.load("pick_and_place")
            assert v2.provenance["version"] == 2 and len(v2.recordings) == min(5, MAX_DEMOS)
            assert v2.provenance["changes"][-1].startswith("retrained with one more")

            app.submit("add another demonstration to pick_and_place")  # a sentence, too
            screen = await opened()
            assert screen.refine == "pick_and_place"
            assert any("read as `/demo add pick_and_place`" in str(m)
                       for _, m in app.chat.log_widget.entries)
            await pilot.press("f6")  # the demonstrator in the app's workcell
            await wait_idle(pilot, app, 300)
            await pilot.pause(0.3)
            v3 = lib.load("pick_and_place")
            assert v3.provenance["version"] == 3 and app.screen is app.chat
            assert len(v3.recordings) == MAX_DEMOS and "the oldest dropped" in \
                v3.provenance["changes"][-1]
            assert v3.recordings[-1].meta.get("style") == "human"
            app.submit("undo the last change to pick_and_place")
            await wait_idle(pilot, app, 60)
            assert lib.load("pick_and_place").provenance["version"] == \
                v3.provenance["version"] - 1

    asyncio.run(run())
