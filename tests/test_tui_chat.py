"""Pilot tests of the chat screen: typed commands reach the assistant, its events reach the log."""

from __future__ import annotations

import asyncio
import time

import pytest
from test_tui_support import type_line, wait_idle

from clasp_tui.app import AppConfig, make_app
from clasp_tui.screens.chat import EventLog
from clasp_tui.screens.library import LibraryScreen
from clasp_tui.widgets.history import HistoryInput
from skill_library.library import SkillLibrary

SIZE = (110, 36)


@pytest.fixture
def app(tmp_path):
    lib = SkillLibrary.init(tmp_path / "lib", empty=False)
    return make_app(AppConfig(library=lib, cursor_blink=False))


def test_typed_command_events_reach_the_log_and_history_recalls(app):
    async def run():
        async with app.run_test(size=SIZE) as pilot:
            await type_line(pilot, "/help")
            await wait_idle(pilot, app)
            log = app.chat.query_one(EventLog)
            kinds = [k for k, _ in log.entries]
            assert kinds[-2:] == ["you", "reply"]
            assert log.entries[-1][1].startswith("skills:")
            assert "/perception vision|manual|truth" in " ".join(log.plain_text().split())
            # the event came from the assistant's own list, in order
            assert app.assistant.events[-1].message == log.entries[-1][1]
            await type_line(pilot, "/symmetry off")
            await wait_idle(pilot, app)
            assert app.assistant.symmetric_frames is False
            box = app.chat.query_one(HistoryInput)
            assert box.value == ""
            await pilot.press("up")
            assert box.value == "/symmetry off"
            await pilot.press("up")
            assert box.value == "/help"
            await pilot.press("down", "down")
            assert box.value == ""

    asyncio.run(run())


def test_status_bar_follows_perception_and_library(app, tmp_path, monkeypatch):
    monkeypatch.setenv("HOME", str(tmp_path))  # the library path is shown with ~ for home

    async def run():
        async with app.run_test(size=SIZE) as pilot:
            status = str(app.chat.query_one("#status").render())
            assert "scene tabletop" in status and "perception vision" in status  # the default
            assert "reasoner embedded" in status and "library ~/lib (2 skills)" in status
            await type_line(pilot, "/perception truth")
            await wait_idle(pilot, app)
            assert "perception truth" in str(app.chat.query_one("#status").render())
            await type_line(pilot, f"/library {tmp_path / 'other'}", keys=False)
            await wait_idle(pilot, app)
            status = str(app.chat.query_one("#status").render())
            assert "library ~/other (2 skills)" in status and status.endswith("idle")

    asyncio.run(run())


def test_errors_are_notified_and_logged_and_the_app_survives(app):
    async def run():
        async with app.run_test(size=SIZE) as pilot:
            await type_line(pilot, "/bogus")
            await wait_idle(pilot, app)
            kind, message = app.chat.query_one(EventLog).entries[-1]
            assert kind == "error" and "unknown command /bogus" in message
            assert any("unknown command" in n.message for n in app._notifications)
            # a job that raises is an error event too, and the next command still runs
            app.run_job("broken", lambda stop: 1 / 0)
            await wait_idle(pilot, app)
            assert app.chat.query_one(EventLog).entries[-1][1].startswith("ZeroDivisionError")
            await type_line(pilot, "/help")
            await wait_idle(pilot, app)
            assert app.chat.query_one(EventLog).entries[-1][0] == "reply"
            assert app.is_running

    asyncio.run(run())


def test_long_work_is_cancelled_with_f8_and_one_job_at_a_time(app):
    seen = []

    def job(should_stop):
        t0 = time.monotonic()
        while not should_stop():
            if time.monotonic() - t0 > 10:
                return "timed out"
            time.sleep(0.01)
        seen.append("stopped")
        return "stopped"

    async def run():
        async with app.run_test(size=SIZE) as pilot:
            done = []
            assert app.run_job("sim", job, done.append)
            await pilot.pause(0.1)
            assert app.busy and "busy: sim" in str(app.chat.query_one("#status").render())
            assert not app.run_job("other", lambda stop: None)  # refused while busy
            t0 = time.monotonic()
            await pilot.press("f8")  # priority binding: works with the input focused
            await wait_idle(pilot, app)
            assert time.monotonic() - t0 < 2.0
            assert seen == ["stopped"] and done[0].cancelled and done[0].result == "stopped"

    asyncio.run(run())


def test_function_keys_and_palette_commands_work_from_the_input(app):
    async def run():
        async with app.run_test(size=SIZE) as pilot:
            assert isinstance(app.focused, HistoryInput)
            await pilot.press("f2")
            await pilot.pause(0.2)
            assert isinstance(app.screen, LibraryScreen)
            await pilot.press("escape")
            await pilot.pause(0.2)
            titles = {c.title for c in app.get_system_commands(app.screen)}
            assert {"Teach a skill", "Skill library", "Compatibility plot", "Cancel",
                    "Clear chat", "Scene: ring_station", "Perception: vision"} <= titles
            await pilot.press("f3")  # no composition yet: a warning, no screen
            await pilot.pause(0.1)
            assert app.screen is app.chat
            assert any("no composition yet" in n.message for n in app._notifications)

    asyncio.run(run())


def test_execution_events_drive_the_progress_bar_not_the_log(app):
    from textual.widgets import ProgressBar

    from core.assistant.events import Event

    async def run():
        async with app.run_test(size=SIZE) as pilot:
            log = app.chat.query_one(EventLog)
            n0 = len(log.entries)
            app._emit(Event("execution", "executing **insert** (25.9 s)",
                            {"skill": "insert", "phase": "start", "fraction": 0.0}))
            app._emit(Event("execution", "insert: 40%",
                            {"skill": "insert", "phase": "progress", "fraction": 0.4}))
            await pilot.pause(0.1)
            row = app.chat.query_one("#progress-row")
            assert row.display and app.chat.query_one(ProgressBar).progress == 40.0
            assert str(app.chat.query_one("#progress-left").render()) == ""  # not yet known
            app._emit(Event("execution", "insert: 50%, about 12 s left",
                            {"skill": "insert", "phase": "progress", "fraction": 0.5,
                             "remaining": 12.4}))
            await pilot.pause(0.1)
            assert app.chat.query_one(ProgressBar).progress == 50.0
            assert str(app.chat.query_one("#progress-left").render()) == "about 12 s left"
            assert "executing insert" in str(app.chat.query_one("#progress-label").render())
            app._emit(Event("execution", "insert finished", {"skill": "insert", "phase": "end",
                                                             "fraction": 1.0}))
            app._emit(Event("decision", "Please demonstrate.", {"decision": "request_demo"}))
            app._emit(Event("outcome", "**failed**: ring 3 mm off", {"success": False}))
            await pilot.pause(0.1)
            assert not row.display
            # start, end and outcome logged; progress and the repeated decision are not
            assert [k for k, _ in log.entries[n0:]] == ["execution", "execution", "outcome"]
            assert "failed: ring 3 mm off" in log.plain_text()

    asyncio.run(run())


def test_execution_with_a_path_shows_the_arm_live(app):
    """The assistant reports the planned path at the start and the TCP while the arm moves: the
    chat shows top and side views with the plan, the path so far and the TCP among the objects."""
    from clasp_tui.widgets.plot import PlotView
    from core.assistant.events import Event

    plan = [[0.3 + 0.01 * i, -0.2 + 0.01 * i, 0.4 - 0.003 * i] for i in range(40)]
    objects = [{"label": "apple", "position": [0.45, -0.12, 0.04]},
               {"label": "plate", "position": [0.55, 0.15, 0.01]}]

    async def run():
        async with app.run_test(size=SIZE) as pilot:
            view = app.chat.query_one("#arm-view")
            assert not view.display
            app._emit(Event("execution", "executing **pick_and_place** (18 s)",
                            {"skill": "pick_and_place", "phase": "start", "fraction": 0.0,
                             "path": plan, "objects": objects}))
            for k in range(5):
                app._emit(Event("execution", f"{20 * k}%", {
                    "skill": "pick_and_place", "phase": "progress", "fraction": 0.2 * k,
                    "tcp": plan[8 * k]}))
            await pilot.pause(0.2)
            assert view.display
            top = app.chat.query_one("#arm-top", PlotView).spec
            side = app.chat.query_one("#arm-side", PlotView).spec
            labels = {s.label: len(s.x) for s in top.series}
            assert labels == {"plan": 40, "executed": 5}
            assert [m.char for m in top.markers] == ["A", "P", "@"]
            tcp = top.markers[-1]
            assert (tcp.x, tcp.y) == (plan[32][0], plan[32][1])
            assert side.markers[-1].y == plan[32][2]  # side view: x right, z up
            await type_line(pilot, "hello", keys=False)  # a new line hides the view
            await pilot.pause(0.1)
            assert not view.display

    asyncio.run(run())
