"""A new user's first hour in the app (issue 16), driven with the pilot on the real core: scene
names checked when the app is built, teaching with the task's objects absent (the assistant says
what is missing and where to find it, no demonstration screen, no raw exception, F6 included),
progress for long work with the time left, F8 cancelling the scripted demonstrations, the
library's location and the reasoner's warm-up in the status bar."""

from __future__ import annotations

import asyncio
import time

import pytest
from test_tui_support import type_line, wait_idle

from clasp_tui.app import AppConfig, make_app, short_path
from clasp_tui.screens.demo import DemoScreen
from core.assistant.events import Event
from core.robot.scenes import SCENES, UnknownSceneError
from skill_library.library import SkillLibrary

SIZE = (120, 40)
INSERT = "Insert the bearing ring into the measurement station"
MOVES_IN_FIRST = 5
"""Distinct positions of the bar the test must see within the first scripted demonstration
(about 50 are posted over its ~6 s; a UI thread starved of the GIL saw one or two)."""


def _app(tmp_path, scene="tabletop"):
    return make_app(AppConfig(library=SkillLibrary.init(tmp_path / "lib"), scene=scene,
                              cursor_blink=False))


def test_an_unknown_scene_is_refused_before_the_app_opens(tmp_path):
    with pytest.raises(UnknownSceneError) as err:
        _app(tmp_path, scene="bogus")
    assert "unknown scene 'bogus'" in str(err.value)
    assert all(name in str(err.value) for name in SCENES)


def test_library_location_in_the_status_bar(tmp_path, monkeypatch):
    monkeypatch.setenv("HOME", str(tmp_path))
    assert short_path(tmp_path / ".local/share/clasp/library") == "~/.local/share/clasp/library"
    assert short_path("/tmp/pytest-of-someone/pytest-123/test_a_long_name0/lib") == \
        "/…/test_a_long_name0/lib"
    app = _app(tmp_path)

    async def run():
        async with app.run_test(size=SIZE) as pilot:
            await pilot.pause(0.1)
            status = str(app.chat.query_one("#status").render())
            assert "library ~/lib (2 skills)" in status
            # the reasoner warming up in the background is named while it lasts
            app._emit(Event("progress", "loading reasoner...", {"task": "reasoner",
                                                                "phase": "start"}))
            await pilot.pause(0.1)
            assert str(app.chat.query_one("#status").render()).endswith(
                "idle · loading reasoner...")
            app._emit(Event("progress", "reasoner ready", {"task": "reasoner",
                                                           "phase": "end"}))
            await pilot.pause(0.1)
            assert str(app.chat.query_one("#status").render()).endswith("│ idle")

    asyncio.run(run())


def test_teaching_with_the_objects_absent_says_so_and_offers_the_scenes(tmp_path):
    app = _app(tmp_path)

    async def run():
        async with app.run_test(size=SIZE) as pilot:
            await pilot.pause(0.2)
            await type_line(pilot, INSERT, keys=False)
            await wait_idle(pilot, app, 120)
            await pilot.pause(0.3)
            assert app.screen is app.chat  # no jump to the demonstration screen
            assert app.assistant.pending is None
            entries = app.chat.log_widget.entries
            kinds = [k for k, _ in entries]
            assert "error" not in kinds and "demo_request" not in kinds
            kind, message = entries[-1]
            assert kind == "outcome"
            assert message.startswith("I don't have a skill for inserting, and I **can't learn "
                                      "it here**: the `bearing_ring` and the "
                                      "`measurement_station` are not in scene tabletop")
            assert "`/scene ring_station`" in message
            # F6 on a demonstration screen opened for that command: the same plain message
            screen = DemoScreen(missing="insert", command=INSERT, autostart=False)
            app.push_screen(screen)
            await pilot.pause(0.3)
            await pilot.press("f6")
            await wait_idle(pilot, app, 60)
            await pilot.pause(0.2)
            state = str(screen.query_one("#state").render())
            assert "can't learn it here: the bearing_ring and the measurement_station are " \
                   "not in scene tabletop" in state
            log = app.chat.log_widget.plain_text()
            assert "ValueError" not in log and "Error" not in log
            assert not any(n.severity == "error" for n in app._notifications)

    asyncio.run(run())


def test_scripted_demonstrations_show_progress_and_f8_cancels_them(tmp_path):
    """In ring_station the scripted demonstrator starts: the bar moves many times within the
    first demonstration as seen at the test's own turns of the event loop (a UI thread starved
    of the GIL by the worker got a turn only between demonstrations, see
    :mod:`core.robot.vec`), the state line gives the time left; F8 stops it between simulation
    steps and nothing is learned."""
    app = _app(tmp_path, scene="ring_station")
    seen: list[float] = []  # the bar at each of the test's turns of the event loop

    def inside_first() -> list[float]:
        return sorted({round(v, 3) for v in seen if 0 < v < 1})

    async def run():
        async with app.run_test(size=SIZE) as pilot:
            await pilot.pause(0.2)
            screen = DemoScreen(missing="insert", command=INSERT, autostart=False)
            app.push_screen(screen)
            await pilot.pause(0.3)
            await pilot.press("f6")
            bar = screen.query_one("#demo-bar")
            t0 = time.monotonic()
            while time.monotonic() - t0 < 120:
                await pilot.pause(0.1)
                seen.append(float(bar.progress))
                if seen[-1] >= 1:  # the first demonstration is over
                    break
                if "s left" in str(screen.query_one("#state").render()) and len(
                        inside_first()) >= MOVES_IN_FIRST:
                    break
            state = str(screen.query_one("#state").render())
            busy = app.busy
            status = str(app.chat.query_one("#status").render())
            await pilot.press("f8")
            await wait_idle(pilot, app, 30)
            await pilot.pause(0.2)
            assert len(inside_first()) >= MOVES_IN_FIRST, seen  # redrawn within demonstration 1
            assert "scripted demonstration 1/4:" in state and "s left in all" in state
            assert busy
            assert "busy: teach · demonstration 1/4:" in status
            assert "cancelled" in str(screen.query_one("#state").render())
            assert app.assistant.library.names() == ["pick_and_place", "pick_and_pour"]
            assert any(e.kind == "info" and e.data.get("cancelled")
                       for e in app.assistant.events)
            assert not any(e.kind == "error" for e in app.assistant.events)

    asyncio.run(run())


def test_library_columns_fit_the_screen_and_wrap_only_the_long_text():
    from clasp_tui.screens.library import COLUMNS, MIN_FLEX, column_widths

    short = [("pick", "grasp > place: Pick up.", "object, target", "4", "scripted, 2026")]
    assert column_widths(short, 120) == [max(len(c), len(h)) for c, h in zip(short[0], COLUMNS,
                                                                              strict=True)]
    long = [("pick_and_pour_into_the_box", "grasp > pour: " + "tilt it " * 30, "source, target",
             "4", "scripted:pick_and_pour in tabletop, 2026-01-01")]
    for width in (80, 120, 200):
        w = column_widths(long, width)
        assert sum(w) + 2 * len(COLUMNS) + 2 == width  # the row fills the screen exactly
        assert w[0] == 26 and w[2] == 14 and w[3] == 5  # the short columns are never cut
        assert min(w[1], w[4]) >= (MIN_FLEX if width >= 120 else 11)
    assert column_widths(long, 200)[4] == 46  # provenance whole once there is room


def test_a_scene_file_in_the_app_with_its_warning_in_the_chat(tmp_path):
    """``/scene FILE`` (as ``clasp --scene FILE``): the file's objects in the simulator, the
    rounded quaternion's normalisation told in the chat, the file's name in the status bar."""
    from pathlib import Path

    scene = Path(__file__).resolve().parents[1] / "examples" / "scenes" / "rotated_box.yaml"
    app = _app(tmp_path)

    async def run():
        async with app.run_test(size=SIZE) as pilot:
            await pilot.pause(0.2)
            await type_line(pilot, f"/scene {scene}", keys=False)
            await wait_idle(pilot, app, 60)
            entries = app.chat.log_widget.entries
            assert [k for k, _ in entries[-2:]] == ["info", "info"]
            assert "quaternion [0.0, 0.0, 0.38, 0.92] has norm 0.9954; normalised" in \
                entries[-2][1]
            assert entries[-1][1] == f"scene **{scene}**: apple, plate, cracker_box"
            status = str(app.chat.query_one("#status").render())
            assert status.startswith("scene rotated_box.yaml │")
            box = next(o for o in app.assistant.world.objects_truth()
                       if o["label"] == "cracker_box")
            q = box["quaternion"]
            assert abs(2 * __import__("math").atan2(q[2], q[3]) - 0.7834) < 0.02  # ~45 deg

    asyncio.run(run())
