"""Pilot tests of the skill library screen: listing, export, rename, delete to trash, plot."""

from __future__ import annotations

import asyncio

import yaml
from test_tui_support import library_with, wait_detail, wait_idle, wait_rows

from clasp_tui.adapters import skill_rows
from clasp_tui.app import AppConfig, make_app
from clasp_tui.screens.compat import CompatScreen
from clasp_tui.screens.library import LibraryScreen, RenameScreen
from skill_library.library import SkillLibrary

SIZE = (120, 34)


def test_rows_show_schema_frames_demos_and_provenance(tmp_path):
    rows = skill_rows(library_with(tmp_path / "lib"))
    assert [r.name for r in rows] == ["pick_and_place", "place_fruit"]
    r = rows[0]
    assert r.schema.startswith("grasp > place: Pick up an object")
    assert r.frames == "object, target" and r.demos == 3
    assert r.provenance == "scripted:pick_and_place in synthetic, 2026-01-01"


def test_broken_skill_is_listed_with_its_error(tmp_path):
    lib = library_with(tmp_path / "lib")
    (lib.path("place_fruit") / "skill.yaml").write_text("format: nonsense\n")
    rows = {r.name: r for r in skill_rows(lib)}
    assert rows["pick_and_place"].error == ""
    assert "skill.yaml" in rows["place_fruit"].error


def test_export_rename_delete_and_plot(tmp_path):
    lib = library_with(tmp_path / "lib")
    app = make_app(AppConfig(library=lib, cursor_blink=False))

    async def run():
        async with app.run_test(size=SIZE) as pilot:
            await pilot.press("f2")
            await pilot.pause(0.2)
            await wait_rows(pilot, 2)
            screen = app.screen
            assert isinstance(screen, LibraryScreen)
            assert screen.selected() == "pick_and_place"
            await wait_detail(pilot, "pick_and_place: Pick up an object")
            # export: one self-contained YAML that imports back
            await pilot.press("e")
            await wait_idle(pilot, app)
            exported = lib.root / "exports" / "pick_and_place.yaml"
            doc = yaml.safe_load(exported.read_text())
            assert doc["name"] == "pick_and_place"
            other = SkillLibrary.init(tmp_path / "other", empty=True)
            assert other.import_yaml(exported).frame_names == ["object", "target"]
            # rename through the modal
            await pilot.press("down")
            assert screen.selected() == "place_fruit"
            await pilot.press("n")
            await pilot.pause(0.2)
            assert isinstance(app.screen, RenameScreen)
            app.screen.query_one("#new-name").value = "place_apple"
            await pilot.press("enter")
            await wait_idle(pilot, app)
            await wait_rows(pilot, 2)
            assert lib.names() == ["pick_and_place", "place_apple"]
            assert lib.load("place_apple").schema.skill_name == "place_apple"
            # a bad name is refused with a notification, nothing changes
            await pilot.press("n")
            await pilot.pause(0.2)
            app.screen.query_one("#new-name").value = "Bad Name"
            await pilot.press("enter")
            await wait_idle(pilot, app)
            assert lib.names() == ["pick_and_place", "place_apple"]
            assert any("not snake_case" in n.message for n in app._notifications)
            # delete to the trash
            screen.query_one("DataTable").move_cursor(row=0)
            await pilot.press("delete")
            await wait_idle(pilot, app)
            await wait_rows(pilot, 1)
            assert lib.names() == ["place_apple"]
            trashed = list(lib.trash_dir.iterdir())
            assert len(trashed) == 1 and trashed[0].name.startswith("pick_and_place-")
            assert (trashed[0] / "skill.yaml").is_file()
            # plot of the remaining skill: its two frames against each other
            await pilot.press("p")
            await wait_idle(pilot, app)
            await pilot.pause(0.2)
            assert isinstance(app.screen, CompatScreen)
            assert app.screen.data.labels == ("place_apple.object", "place_apple.target")

    asyncio.run(run())
