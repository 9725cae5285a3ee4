"""The skill library: schema, frames, demonstrations and provenance of each skill; export to
YAML, delete to the trash, rename, open a skill's plot."""

from __future__ import annotations

from pathlib import Path
from typing import ClassVar

from rich.cells import cell_len
from rich.text import Text
from textual import work
from textual.app import ComposeResult
from textual.binding import Binding, BindingType
from textual.containers import Vertical
from textual.message import Message
from textual.screen import ModalScreen, Screen
from textual.widgets import DataTable, Footer, Header, Input, Label, Static

from clasp_tui.adapters import SkillRow, compat_from_skill, skill_rows

__all__ = ["LibraryScreen", "RenameScreen"]

COLUMNS = ("skill", "schema", "frames", "demos", "provenance")
FLEXIBLE = (1, 4)
"""Columns (schema, provenance) that wrap onto more lines when the row does not fit the screen;
the others are as wide as their longest cell."""
MIN_FLEX = 24
"""Narrowest a wrapping column gets (cells), unless the terminal is too narrow for it."""


def column_widths(cells: list[tuple[str, ...]], width: int, padding: int = 1) -> list[int]:
    """Each column as wide as its longest cell (header included) when the table fits in
    ``width`` cells, else the wrapping columns share what the others leave: the shorter one
    whole if it fits in an even share, the longer one the rest (at least :data:`MIN_FLEX`
    each, less on a narrow terminal)."""
    natural = [max(cell_len(c[k]) for c in [COLUMNS, *cells]) for k in range(len(COLUMNS))]
    room = width - 2 * padding * len(COLUMNS) - 2  # cell padding, the scrollbar
    if sum(natural) <= room:
        return natural
    fixed = sum(w for k, w in enumerate(natural) if k not in FLEXIBLE)
    left = room - fixed
    floor = min(MIN_FLEX, max(8, left // len(FLEXIBLE)))  # narrower on a narrow terminal
    left = max(left, floor * len(FLEXIBLE))
    out = list(natural)
    todo = sorted(FLEXIBLE, key=lambda k: natural[k])  # the shorter text is kept whole first
    for i, k in enumerate(todo):
        share = left // (len(todo) - i)
        out[k] = natural[k] if i == len(todo) - 1 and natural[k] <= left else \
            max(floor, min(natural[k], share if i < len(todo) - 1 else left))
        left -= out[k]
    return out


class RenameScreen(ModalScreen[str | None]):
    """Ask for a new name (Enter to confirm, Escape to cancel)."""

    BINDINGS: ClassVar[list[BindingType]] = [
        Binding("escape", "cancel", "Cancel", priority=True)]

    def __init__(self, old: str) -> None:
        super().__init__()
        self.old = old

    def compose(self) -> ComposeResult:
        with Vertical():
            yield Label(f"Rename {self.old} to:")
            yield Input(self.old, id="new-name")

    def on_mount(self) -> None:
        self.app.tune_inputs(self)

    def on_input_submitted(self, event: Input.Submitted) -> None:
        self.dismiss(event.value.strip() or None)

    def action_cancel(self) -> None:
        self.dismiss(None)


class LibraryScreen(Screen):
    """List of skills; acts on the highlighted row."""

    BINDINGS: ClassVar[list[BindingType]] = [
        Binding("e", "export", "Export YAML"),
        Binding("delete", "delete", "Delete"),
        Binding("n", "rename", "Rename"),
        Binding("p", "plot", "Plot"),
        Binding("escape", "app.pop_screen", "Back", priority=True),
    ]

    def __init__(self, export_dir: str | Path | None = None) -> None:
        super().__init__()
        self.export_dir = Path(export_dir) if export_dir is not None else None

    def compose(self) -> ComposeResult:
        yield Header(show_clock=False)
        yield DataTable(cursor_type="row", zebra_stripes=True, id="skills")
        yield Static("", id="detail")
        yield Footer()

    def on_mount(self) -> None:
        self._set_columns([])
        self.reload()
        self.query_one(DataTable).focus()

    def _set_columns(self, cells: list[tuple[str, ...]]) -> list[int]:
        """(Re)create the columns with widths measured here (:func:`column_widths`): the
        table's own measuring runs on idle, and under load a screen was once drawn before it
        had run."""
        table = self.query_one(DataTable)
        table.clear(columns=True)
        widths = column_widths(cells, self.app.size.width, table.cell_padding)
        for col, w in zip(COLUMNS, widths, strict=True):
            table.add_column(col, key=col, width=w)
        return widths

    @property
    def library(self):
        return self.app.assistant.library

    def reload(self) -> None:
        """Refill the table from the library (read in a thread: loading skills takes time)."""
        self.query_one("#detail", Static).update(f"reading {self.library.root}...")
        self._read_rows()

    @work(thread=True, exclusive=True, group="library-read", exit_on_error=False)
    def _read_rows(self) -> None:
        try:
            rows = skill_rows(self.library)
        except Exception as exc:  # an unreadable library is a message, not a crash
            self.app.call_from_thread(self.notify, f"cannot read the library: {exc}",
                                      severity="error")
            return
        self.post_message(self.Rows(rows))

    class Rows(Message):
        """Rows read by :meth:`_read_rows`."""

        def __init__(self, rows: list[SkillRow]) -> None:
            super().__init__()
            self.rows = rows

    def on_resize(self) -> None:
        """Widths follow the terminal: refill the table with the rows already read."""
        if getattr(self, "_rows", None) is not None:
            self.on_library_screen_rows(self.Rows(self._rows))

    def on_library_screen_rows(self, message: Rows) -> None:
        self._rows = message.rows
        table = self.query_one(DataTable)
        selected = self.selected()
        cells = [(r.name, _cut(r.schema if not r.error else f"[broken] {r.error}", 400),
                  r.frames, str(r.demos), r.provenance) for r in message.rows]
        self._set_columns(cells)
        for r, row in zip(message.rows, cells, strict=True):
            table.add_row(*(Text(c) for c in row), key=r.name, height=None)
        names = [r.name for r in message.rows]
        if selected in names:  # keep the cursor on the skill it was on
            table.move_cursor(row=names.index(selected))
        self.query_one("#detail", Static).update(
            f"{len(message.rows)} skills in {self.library.root}" if message.rows else
            f"no skills yet in {self.library.root}: type 'teach' in the chat to show one")

    def selected(self) -> str | None:
        table = self.query_one(DataTable)
        if table.row_count == 0:
            return None
        key = table.coordinate_to_cell_key(table.cursor_coordinate).row_key
        return str(key.value)

    def on_data_table_row_highlighted(self, event: DataTable.RowHighlighted) -> None:
        if event.row_key is None or event.row_key.value is None:
            return
        self._describe(str(event.row_key.value))

    @work(thread=True, exclusive=True, group="library-detail", exit_on_error=False)
    def _describe(self, name: str) -> None:
        """Load the highlighted skill off the UI thread (a big model takes a while to read)."""
        try:
            s = self.library.load(name)
            text = (f"{s.name}: {s.explanation}\nexample: {s.schema.example_usage}\n"
                    f"phases: {' > '.join(s.schema.phases())} · frames: "
                    f"{', '.join(s.frame_names)} · duration {s.duration:.1f} s")
        except Exception as exc:
            text = f"cannot load {name}: {exc}"
        self.app.call_from_thread(self._show_detail, name, text)

    def _show_detail(self, name: str, text: str) -> None:
        if self.selected() == name:  # the cursor may have moved on while the skill loaded
            self.query_one("#detail", Static).update(text)

    # ------------------------------------------------------------------ actions
    # Library writes and model loads take seconds on big skills: each runs as a core job.
    def _job(self, what: str, job, done) -> None:
        def finish(msg) -> None:
            if not msg.error:  # a failure was already logged and notified as an error event
                done(msg.result)

        self.app.run_job(what, lambda stop: job(), finish)

    def action_export(self) -> None:
        name = self.selected()
        if name is None:
            return
        folder = self.export_dir or (self.library.root / "exports")

        def export():
            folder.mkdir(parents=True, exist_ok=True)
            return self.library.export_yaml(name, folder / f"{name}.yaml")

        self._job("export", export, lambda path: self.notify(f"exported {name} to {path}"))

    def action_delete(self) -> None:
        name = self.selected()
        if name is None:
            return

        def deleted(dest) -> None:
            self.notify(f"moved {name} to the trash ({dest.name})")
            self.reload()

        self._job("delete", lambda: self.library.delete(name), deleted)

    def action_rename(self) -> None:
        name = self.selected()
        if name is None:
            return

        def renamed(new: str) -> None:
            self.notify(f"renamed {name} to {new}")
            self.reload()

        def asked(new: str | None) -> None:
            def rename() -> str:
                self.library.rename(name, new)
                return new

            if new and new != name:
                self._job("rename", rename, renamed)

        self.app.push_screen(RenameScreen(name), asked)

    def action_plot(self) -> None:
        name = self.selected()
        if name is None:
            return
        from clasp_tui.screens.compat import CompatScreen

        objects = list(self.app.last_objects)
        self._job("plot", lambda: compat_from_skill(self.library.load(name), objects),
                  lambda data: self.app.push_screen(CompatScreen(data)))

    def on_data_table_row_selected(self, event: DataTable.RowSelected) -> None:
        self.action_plot()


def _cut(text: str, n: int) -> str:
    return text if len(text) <= n else text[: n - 1] + "…"
