"""The compatibility plot: data from the core's report, the screen for the last composition."""

from __future__ import annotations

import asyncio

import numpy as np
from test_tui_support import library_with, synthetic_skill, type_line, wait_idle

from clasp_tui.adapters import compat_from_decision, compat_from_parts
from clasp_tui.app import AppConfig, make_app
from clasp_tui.plots import OWNER_COLORS
from clasp_tui.screens.compat import CompatScreen, verdict_text
from clasp_tui.widgets.plot import PlotView
from core.assistant.decision import Decision
from core.tpkmp import compatibility, compose
from skill_library.skill import Skill, make_provenance

OBJECTS = [
    {"label": "apple", "position": [0.5, -0.2, 0.04], "quaternion": [0, 0, 0, 1],
     "size": [0.075, 0.075, 0.075]},
    {"label": "plate", "position": [0.5, 0.25, 0.01], "quaternion": [0, 0, 0, 1],
     "size": [0.26, 0.26, 0.02]},
]


def composition_decision() -> Decision:
    """Grasp from one skill (its object frame), place from another (its target frame)."""
    a, b = synthetic_skill("pick_and_place", 0), synthetic_skill("place_fruit", 1)
    model = compose([(a.model, "object"), (b.model, "target")], names=["object", "target"])
    report = compatibility(a.model.local("object"), b.model.local("target"))
    skill = Skill("grasp_and_place", model, a.schema.__class__.from_dict(
        {**a.schema.to_dict(), "skill_name": "grasp_and_place"}), [],
        make_provenance(parents=[{"skill": "pick_and_place", "frame": "object"},
                                 {"skill": "place_fruit", "frame": "target"}]))
    comp = {"parts": [{"skill": "pick_and_place", "frame": "object"},
                      {"skill": "place_fruit", "frame": "target"}],
            "compatible": bool(report.compatible), "report": {}}
    return Decision("compose", "composing", skill=skill.name,
                    bindings={"object": "apple", "target": "plate"}, composition=comp,
                    composed=skill, report=report)


def test_decision_data_carries_the_core_report_and_the_fused_trajectory():
    d = composition_decision()
    data = compat_from_decision(d, OBJECTS)
    rep = d.report
    assert data.labels == ("pick_and_place.object", "place_fruit.target")
    np.testing.assert_array_equal(data.std_a, rep.std_a)
    assert data.compatible == rep.compatible and data.reason == rep.reason
    assert data.tau == 0.01 and len(data.regions) == len(rep.regions)
    # the fused trajectory starts its grasp at the bound apple and ends at the plate
    grasp = data.fused[int(0.47 * 119)]
    assert np.linalg.norm(grasp[:2] - [0.5, -0.2]) < 0.03
    assert np.linalg.norm(data.fused[-1][:2] - [0.5, 0.25]) < 0.03
    assert compat_from_decision(Decision("match", "m"), OBJECTS) is None


def test_verdict_text_names_tau_fractions_and_reason():
    data = compat_from_decision(composition_decision(), OBJECTS)
    text = verdict_text(data).plain
    assert "tau = 0.01" in text and data.reason in text
    assert f"a {100 * (data.owner == 'a').mean():.0f}%" in text
    assert text.count("verdict: ") == 1


def test_f3_opens_the_plot_of_the_last_composition(tmp_path):
    app = make_app(AppConfig(library=library_with(tmp_path / "lib", names=()),
                             cursor_blink=False))

    async def run():
        async with app.run_test(size=(120, 40)) as pilot:
            app.assistant.last_decision = composition_decision()
            app.last_objects = OBJECTS
            await pilot.press("f3")
            await pilot.pause(0.3)
            screen = app.screen
            assert isinstance(screen, CompatScreen)
            plots = list(screen.query(PlotView))
            assert len(plots) == 9  # 6 std dims + fused x, y, z
            assert plots[0].spec.title == "std x [m]" and plots[6].spec.title.startswith("x [m]")
            assert {b.color for b in plots[0].spec.bands} <= set(OWNER_COLORS.values())
            await pilot.press("escape")
            await pilot.pause(0.2)
            assert app.screen is app.chat

    asyncio.run(run())


def test_plot_command_compares_two_chosen_local_kmps(tmp_path):
    lib = library_with(tmp_path / "lib")
    data = compat_from_parts(lib, ("pick_and_place", "object"), ("place_fruit", "target"))
    ref = compatibility(lib.load("pick_and_place").model.local("object"),
                        lib.load("place_fruit").model.local("target"))
    np.testing.assert_allclose(data.std_b, ref.std_b)
    assert data.reason == ref.reason
    apple = lib.load("pick_and_place").recordings[0].object("apple")["position"]
    plate = lib.load("place_fruit").recordings[0].object("plate")["position"]
    assert np.linalg.norm(data.fused[int(0.47 * 119)][:2] - np.asarray(apple)[:2]) < 0.03
    assert np.linalg.norm(data.fused[-1][:2] - np.asarray(plate)[:2]) < 0.03
    app = make_app(AppConfig(library=lib, cursor_blink=False))

    async def run():
        async with app.run_test(size=(120, 40)) as pilot:
            await pilot.pause(0.2)
            await type_line(pilot, "/plot pick_and_place.object", keys=False)
            await pilot.pause(0.1)
            assert any("usage: /plot" in n.message for n in app._notifications)
            await type_line(pilot, "/plot pick_and_place.object place_fruit.target", keys=False)
            await wait_idle(pilot, app)
            await pilot.pause(0.2)
            assert isinstance(app.screen, CompatScreen)
            assert app.screen.data.labels == ("pick_and_place.object", "place_fruit.target")
            await pilot.press("escape")
            await type_line(pilot, "/plot pick_and_place.nowhere place_fruit.target", keys=False)
            await wait_idle(pilot, app)
            assert app.screen is app.chat
            assert "no frame 'nowhere'" in app.chat.log_widget.entries[-1][1]

    asyncio.run(run())
