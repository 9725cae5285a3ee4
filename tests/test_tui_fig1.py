"""The paper's Fig. 1 flow in the app, with the scripted demonstrator: a command the library
cannot do -> demonstration request -> scripted demonstrations -> skill learned and reviewed ->
retried (composed with pick_and_place's grasp) -> executed in the simulated workcell ->
physics-judged outcome."""

from __future__ import annotations

import asyncio
import time

from test_tui_support import type_line, wait_idle

from clasp_tui.app import AppConfig, make_app
from clasp_tui.screens.demo import DemoScreen
from clasp_tui.screens.review import ReviewScreen
from skill_library.library import SkillLibrary

COMMAND = "Insert the bearing ring into the measurement station"


async def wait_for(pilot, cond, timeout: float) -> None:
    """Pause until ``cond()``; fail at once when the assistant reports an error."""
    t0 = time.monotonic()
    while not cond():
        errors = [m for k, m in pilot.app.chat.log_widget.entries if k == "error"]
        assert not errors, errors[0]
        if time.monotonic() - t0 > timeout:
            raise TimeoutError("condition not met in time")
        await pilot.pause(0.1)


def test_fig1_flow_with_the_scripted_demonstrator(tmp_path):
    lib = SkillLibrary.init(tmp_path / "lib", empty=False)
    app = make_app(AppConfig(library=lib, scene="ring_station", cursor_blink=False))

    async def run():
        async with app.run_test(size=(120, 40)) as pilot:
            await pilot.pause(0.2)
            await type_line(pilot, COMMAND, keys=False)
            await wait_for(pilot, lambda: isinstance(app.screen, DemoScreen), 120)
            demo = app.screen
            assert demo.missing and demo.command == COMMAND
            await wait_idle(pilot, app, 60)
            await pilot.press("f6")  # let the scripted demonstrator do it
            await wait_for(pilot, lambda: isinstance(app.screen, ReviewScreen), 600)
            learned = app.screen.skill_name
            assert learned in lib.names()
            await pilot.press("f5")  # save as trained
            await wait_for(pilot, lambda: app.screen is app.chat, 60)
            await wait_idle(pilot, app, 600)  # the retried command runs to its outcome
            await wait_for(pilot, lambda: True, 1)  # no error on the way

            kinds = [k for k, _ in app.chat.log_widget.entries]
            for kind in ("observation", "decision", "demo_request", "demo_recorded",
                         "skill_trained", "skill_added", "execution", "outcome"):
                assert kind in kinds, f"no {kind} event reached the chat log"
            assert kinds.count("demo_recorded") == 4
            assert kinds.index("demo_request") < kinds.index("skill_trained") < \
                len(kinds) - 1 - kinds[::-1].index("execution")
            final = app.assistant.last_decision
            assert final.decision == "compose"  # pick_and_place's grasp + the new insert skill
            assert final.composition["compatible"] is True
            # one line per decision: the composition's verdict is in its decision line (the
            # compatibility event itself is not logged again; F3 plots it)
            assert "compatibility" not in kinds
            assert any(e.kind == "compatibility" for e in app.assistant.events)
            composed = [m for k, m in app.chat.log_widget.entries
                        if k == "decision" and "composing" in m]
            assert composed and "(compatible:" in composed[-1]
            assert app.assistant.last_outcome["success"], app.assistant.last_outcome["reason"]
            assert "succeeded" in app.chat.log_widget.entries[-1][1]

            # the same command again: the ring is seated now, so nothing moves and the
            # assistant says why (no safety stop from grasping a ring on its shaft)
            n_exec = sum(e.kind == "execution" for e in app.assistant.events)
            await type_line(pilot, COMMAND, keys=False)
            await wait_idle(pilot, app, 120)
            await pilot.pause(0.2)
            kind, message = app.chat.log_widget.entries[-1]
            assert kind == "outcome" and message.startswith(
                "**not started**: the `bearing_ring` is already seated on the "
                "`measurement_station`"), message
            assert "`/scene ring_station`" in message
            assert sum(e.kind == "execution" for e in app.assistant.events) == n_exec

    asyncio.run(run())
