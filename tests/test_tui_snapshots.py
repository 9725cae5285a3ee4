"""Snapshot tests of every screen with deterministic content (fixed size, no cursor blink, no
clock, synthetic skills with fixed provenance, the nominal workcell layout).

Update with ``pytest tests/test_tui_snapshots.py --snapshot-update`` and look at the report.
"""

from __future__ import annotations

import numpy as np
import pytest
from test_tui_support import (
    library_with,
    synthetic_skill,
    type_line,
    wait_detail,
    wait_idle,
    wait_rows,
)

from clasp_tui.adapters import CompatData
from clasp_tui.app import AppConfig, make_app
from clasp_tui.screens.compat import CompatScreen
from clasp_tui.screens.demo import DemoScreen
from clasp_tui.screens.review import ReviewScreen
from core.assistant.events import Event

SIZE = (120, 40)


@pytest.fixture(autouse=True)
def _home(tmp_path, monkeypatch):
    """The status bar shows the library path with the home directory as ``~``: with HOME at the
    test's directory it reads ``~/lib`` in every run."""
    monkeypatch.setenv("HOME", str(tmp_path))


def _app(tmp_path, names=("pick_and_place", "place_fruit")):
    return make_app(AppConfig(library=library_with(tmp_path / "lib", names=names),
                              cursor_blink=False))


FLOW = [
    ("observation", "I see `bearing_ring`, `ring_box`, `measurement_station` (truth).", {}),
    ("decision", "I don't have a skill for inserting.", {"decision": "request_demo"}),
    ("demo_request", "I don't have a skill for inserting. Please demonstrate by physically "
                     "guiding the end effector.", None),  # logged only: it opens a screen
    ("demo_recorded", "demonstration 1/4 recorded (26.8 s)", {}),
    ("skill_trained", "trained **insert** on 4 demonstrations in 0.89 s (frames: ring, "
                      "station)", {}),
    ("skill_added", "added **insert** to the library", {}),
    ("decision", "No single skill fits; composing pick_and_place.pick + insert.station "
                 "(compatible: regions a 0.00..0.48, b 0.52..1.00; worst margin 0.0031).",
     {"decision": "compose"}),
    ("compatibility", "compatibility of pick_and_place.pick + insert.station: **holds**. "
                      "regions a 0.00..0.48, b 0.52..1.00; worst margin 0.0031", {}),
    ("execution", "executing **grasp_and_insert** (25.9 s)", {"phase": "start", "fraction": 0,
                                                           "skill": "grasp_and_insert"}),
    ("execution", "grasp_and_insert: 60%", {"phase": "progress", "fraction": 0.6,
                                            "skill": "grasp_and_insert", "remaining": 9.6}),
    ("outcome", "**succeeded**: bearing_ring: axis offset 0.67 mm (clearance 1.0 mm)", {}),
    ("clarify", "Which apple do you mean: `apple` or `apple_2`?", {}),
    ("outcome", "**not started**: the `bearing_ring` is already seated on the "
                "`measurement_station` (the command's goal already holds). You could reload the "
                "layout with `/scene ring_station`.", {"success": False, "executed": False}),
    ("error", "ValueError: usage: /scene NAME [--seed N]", {}),
]
"""Every event kind the chat renders (fixed text: the core's wording may change freely)."""


def test_chat_screen(snap_compare, tmp_path):
    async def run_before(pilot):
        await pilot.pause(0.2)  # the input has focus before the first key
        await type_line(pilot, "/help")  # a real round trip through the assistant first
        await wait_idle(pilot, pilot.app)
        pilot.app.action_clear()
        pilot.app.chat.log_widget.add("you", "Insert the bearing ring into the measurement "
                                             "station")
        for kind, message, data in FLOW:
            if data is None:
                await pilot.pause(0.1)  # the events posted so far are shown first
                pilot.app.chat.log_widget.add(kind, message)
            else:
                pilot.app._emit(Event(kind, message, data))
        await pilot.pause(0.3)
        assert pilot.app.screen is pilot.app.chat
        pilot.app.clear_notifications()

    assert snap_compare(_app(tmp_path), terminal_size=SIZE, run_before=run_before)


def test_library_screen(snap_compare, tmp_path):
    async def run_before(pilot):
        await pilot.press("f2")
        await pilot.pause(0.2)
        await wait_rows(pilot, 2)
        await wait_detail(pilot, "pick_and_place: Pick up")  # loaded off the UI thread

    assert snap_compare(_app(tmp_path), terminal_size=SIZE, run_before=run_before)


def fixed_compat_data() -> CompatData:
    """Analytic std curves (a certain early, b late, a conflict band in between) so the
    snapshot does not move when the learning code is tuned; the numbers from real models are
    asserted in test_tui_compat.py."""
    s = np.linspace(0.0, 1.0, 200)
    dims = (0, 1, 2, 3, 4, 5)
    std_a = np.column_stack([0.01 + 0.2 * s**2 * (1 + 0.1 * d) for d in dims])
    std_b = np.column_stack([0.01 + 0.2 * (1 - s) ** 2 * (1 + 0.1 * d) for d in dims])
    owner = np.where(s < 0.45, "a", np.where(s > 0.55, "b", "none")).astype("<U8")
    owner[(s > 0.48) & (s < 0.5)] = "conflict"
    cuts = np.flatnonzero(owner[1:] != owner[:-1]) + 1
    starts, ends = np.r_[0, cuts], np.r_[cuts - 1, len(s) - 1]
    regions = [(float(s[a]), float(s[b]), str(owner[a])) for a, b in zip(starts, ends, strict=True)]
    t = np.linspace(0.0, 1.0, 120)
    mean_a = np.column_stack([0.5 + 0 * t, -0.2 + 0.1 * t, 0.3 - 0.2 * np.sin(np.pi * t)])
    mean_b = np.column_stack([0.5 + 0 * t, 0.25 - 0.1 * (1 - t), 0.35 - 0.2 * t])
    w = t[:, None] ** 2
    return CompatData(("pick_and_place.object", "place_fruit.target"), s, std_a, std_b, dims,
                      owner, regions, 0.01, -0.004, False,
                      "dimensions disagree on 4 of 200 phase samples", t,
                      (1 - w) * mean_a + w * mean_b,
                      {"pick_and_place.object": mean_a, "place_fruit.target": mean_b})


def test_compatibility_screen(snap_compare, tmp_path):
    data = fixed_compat_data()

    async def run_before(pilot):
        pilot.app.push_screen(CompatScreen(data))
        await pilot.pause(0.3)

    assert snap_compare(_app(tmp_path, names=()), terminal_size=SIZE, run_before=run_before)


def test_demonstration_screen(snap_compare, tmp_path):
    """The capture screen after two demonstrations, drawn from fixed data (the live workcell
    view is exercised in test_tui_demo.py; here the layout must not follow scene tuning)."""
    skill = synthetic_skill()
    objects = [skill.recordings[0].object(label) for label in ("apple", "plate")]

    async def run_before(pilot):
        pilot.app.last_objects = objects
        screen = DemoScreen(missing="insert", command="insert the ring", autostart=False,
                            prompt="I have no skill to insert. Please demonstrate by guiding "
                                   "the end effector.")
        screen.demo_paths = [r.position for r in skill.recordings[:2]]
        screen.state = "2 demonstrations kept"
        pilot.app.push_screen(screen)
        await pilot.pause(0.3)

    assert snap_compare(_app(tmp_path, names=()), terminal_size=SIZE, run_before=run_before)


def test_review_screen(snap_compare, tmp_path):
    async def run_before(pilot):
        pilot.app.push_screen(ReviewScreen("pick_and_place"))
        await pilot.pause(0.3)

    assert snap_compare(_app(tmp_path, names=("pick_and_place",)), terminal_size=SIZE,
                        run_before=run_before)


def test_chat_screen_while_the_arm_moves(snap_compare, tmp_path):
    """An execution under way: the arm's top and side views with their legend, the bar with
    the percentage and the time left; then a scripted-demonstration progress line replaces it
    in the status bar (what runs in the background is named there)."""
    plan = [[0.30 + 0.006 * i, -0.20 + 0.009 * i, 0.40 - 0.008 * np.sin(i / 12)]
            for i in range(40)]
    objects = [{"label": "apple", "position": [0.45, -0.12, 0.04]},
               {"label": "plate", "position": [0.55, 0.15, 0.01]}]

    async def run_before(pilot):
        await pilot.pause(0.2)
        app = pilot.app
        app.chat.log_widget.add("you", "put the apple on the plate")
        app._emit(Event("decision", "Using **pick_and_place** with object = apple, target = "
                        "plate.", {"decision": "match"}))
        app._emit(Event("execution", "executing **pick_and_place** (18.4 s)",
                        {"skill": "pick_and_place", "phase": "start", "fraction": 0.0,
                         "path": plan, "objects": objects}))
        for k in range(1, 5):
            app._emit(Event("execution", f"pick_and_place: {10 * k}%", {
                "skill": "pick_and_place", "phase": "progress", "fraction": 0.1 * k,
                "remaining": 12.0 - 2 * k, "tcp": plan[6 * k]}))
        app.busy, app.job_name = True, "command"
        app._emit(Event("progress", "loading reasoner...", {"task": "reasoner",
                                                            "phase": "start"}))
        await pilot.pause(0.3)
        app.clear_notifications()

    assert snap_compare(_app(tmp_path), terminal_size=SIZE, run_before=run_before)


def test_library_screen_with_long_rows(snap_compare, tmp_path):
    """Many skills with long schemas: the table is as tall as its rows, the schema and
    provenance wrap instead of being cut, and the detail pane sits right below the table."""
    from skill_library.library import SkillLibrary
    from skill_library.skill import Skill

    lib = SkillLibrary.init(tmp_path / "lib", empty=True)
    base = synthetic_skill()
    long = ("Pick up the potted meat can, carry it above the cracker box, tilt it to pour its "
            "contents into the cracker box, and set it back upright where it was.")
    for name in ("pick_and_place", "pick_and_pour_into_the_cracker_box", "place_fruit"):
        schema = base.schema.from_dict({**base.schema.to_dict(), "skill_name": name,
                                        "explanation": long if "pour" in name
                                        else base.schema.explanation})
        lib.add(Skill(name, base.model, schema, base.recordings,
                      {**base.provenance, "scene": "a scene with a long name for the test"}))

    async def run_before(pilot):
        await pilot.press("f2")
        await pilot.pause(0.2)
        await wait_rows(pilot, 3)
        await wait_detail(pilot, "pick_and_place: Pick up")

    app = make_app(AppConfig(library=lib, cursor_blink=False))
    assert snap_compare(app, terminal_size=SIZE, run_before=run_before)


def test_demonstration_screen_during_scripted_demonstrations(snap_compare, tmp_path):
    """F6 under way: the bar counts the demonstrations with the fraction within the current one,
    the state line says which one, how far it is and the time left in all."""
    async def run_before(pilot):
        app = pilot.app
        app.last_objects = [{"label": "bearing_ring", "position": [0.46, -0.08, 0.008]},
                            {"label": "ring_box", "position": [0.45, -0.25, 0.015]},
                            {"label": "measurement_station", "position": [0.5, 0.16, 0.055]}]
        screen = DemoScreen(missing="insert", command="insert the ring", autostart=False,
                            prompt="I don't have a skill for inserting. Please demonstrate by "
                                   "physically guiding the end effector.")
        app.push_screen(screen)
        await pilot.pause(0.3)
        app.busy, app.job_name = True, "teach"
        app._emit(Event("demo_recorded", "demonstration 1/4 recorded (11.8 s)",
                        {"index": 1, "of": 4, "duration": 11.8}))
        app._emit(Event("progress", "demonstration 2/4: 35% of all, about 31 s left",
                        {"task": "demonstrations", "phase": "update", "fraction": 0.35,
                         "remaining": 31.2, "index": 2, "of": 4, "within": 0.4}))
        await pilot.pause(0.3)

    assert snap_compare(_app(tmp_path, names=()), terminal_size=SIZE, run_before=run_before)
