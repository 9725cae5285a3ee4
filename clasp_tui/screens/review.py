"""Review a newly trained skill: its schema, and edits of its name and description."""

from __future__ import annotations

from typing import ClassVar

from textual.app import ComposeResult
from textual.binding import Binding, BindingType
from textual.containers import Horizontal, Vertical, VerticalScroll
from textual.screen import ModalScreen
from textual.widgets import Button, Input, Label, Markdown

from clasp_tui.adapters import edit_skill

__all__ = ["ReviewScreen", "schema_markdown"]


def schema_markdown(schema) -> str:
    """A skill schema as Markdown (the paper's fields)."""
    prims = "\n".join(f"{p.phase}. **{p.name}** in the `{p.frame_role}` frame: {p.description}"
                      for p in schema.primitive_skills)
    params = "\n".join(f"- `{role}`: {p.description} (default object `{p.object}`)"
                       for role, p in schema.parameters.items())
    pre = "; ".join(schema.preconditions) or "none"
    post = "; ".join(schema.postconditions) or "none"
    return (f"**Primitive skills**\n\n{prims}\n\n**Parameters**\n\n{params}\n\n"
            f"**Example**: `{schema.example_usage}`\n\n**Preconditions**: {pre}\n\n"
            f"**Postconditions**: {post}")


class ReviewScreen(ModalScreen[str | None]):
    """Shows the schema of ``name``; F5 saves the edited name and description and dismisses
    with the (possibly new) name; Escape keeps the skill as trained (dismisses with its name)."""

    BINDINGS: ClassVar[list[BindingType]] = [
        Binding("f5", "save", "Save", priority=True),
        Binding("escape", "keep", "Keep as is", priority=True),
    ]

    def __init__(self, name: str, skill=None) -> None:
        super().__init__()
        self.skill_name = name
        self.skill = skill  # the trained Skill if at hand (saves a reload from disk)

    def compose(self) -> ComposeResult:
        skill = self.skill or self.app.assistant.library.load(self.skill_name)
        with Vertical():
            yield Label(f"New skill: {skill.name} ({len(skill.recordings)} demonstrations, "
                        f"frames {', '.join(skill.frame_names)})", classes="title")
            yield Label("Name")
            yield Input(skill.name, id="name")
            yield Label("Description")
            yield Input(skill.explanation, id="description")
            with VerticalScroll(id="schema-box"):
                yield Markdown(schema_markdown(skill.schema), id="schema")
            with Horizontal():
                yield Button("Save (F5)", variant="primary", id="save")
                yield Button("Keep as trained (Esc)", id="keep")

    def on_mount(self) -> None:
        self.app.tune_inputs(self)

    def on_button_pressed(self, event: Button.Pressed) -> None:
        if event.button.id == "save":
            self.action_save()
        else:
            self.action_keep()

    def action_keep(self) -> None:
        self.dismiss(self.skill_name)

    def action_save(self) -> None:
        name = self.query_one("#name", Input).value.strip()
        text = self.query_one("#description", Input).value
        library = self.app.assistant.library

        def saved(msg) -> None:
            if msg.error:  # e.g. a bad name: already notified; the screen stays for another try
                return
            self.notify(f"saved {msg.result}")
            self.dismiss(msg.result)

        self.app.run_job("save", lambda stop: edit_skill(library, self.skill_name, name, text),
                         saved)
