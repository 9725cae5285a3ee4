"""The main screen: the assistant's steps as a Markdown log, an input with history, a status bar."""

from __future__ import annotations

import numpy as np
from rich.markdown import Markdown
from rich.table import Table
from rich.text import Text
from textual.app import ComposeResult
from textual.containers import Horizontal
from textual.screen import Screen
from textual.widgets import Footer, Header, Input, ProgressBar, RichLog, Static

from clasp_tui.plots import DEMO_COLORS, execution_specs, marker_letters
from clasp_tui.widgets.history import HistoryInput
from clasp_tui.widgets.plot import PlotView
from core.assistant.events import Event

__all__ = ["KIND_STYLE", "NOT_LOGGED", "WELCOME", "ChatScreen", "EventLog", "arm_legend"]

KIND_STYLE = {
    "you": ("you", "bold cyan"),
    "info": ("info", "dim"),
    "observation": ("observed", "green"),
    "decision": ("decision", "bold yellow"),
    "compatibility": ("compatible?", "magenta"),
    "demo_request": ("request", "bold magenta"),
    "demo_recorded": ("recorded", "blue"),
    "skill_trained": ("trained", "blue"),
    "skill_added": ("library", "blue"),
    "execution": ("execute", "yellow"),
    "outcome": ("outcome", "bold green"),
    "reply": ("assistant", "bold white"),
    "clarify": ("question", "bold yellow"),
    "error": ("error", "bold red"),
}
"""Event kind -> (label shown in the log, its style)."""


WELCOME = ("Hello! Tell me what to do with the objects on the table, type **teach** to show me "
           "a new skill, or **/help**. F2 opens the skill library, F3 the plot of the last "
           "composition (`/plot SKILL.FRAME SKILL.FRAME` compares any two local KMPs), F4 the "
           "demonstration screen, F8 cancels, ctrl+p lists every action.")

SAID_BY_NEXT_EVENT = ("request_demo", "reply", "clarify")
"""Decisions whose message the very next event (demo_request, reply, clarify) repeats."""
NOT_LOGGED = ("progress", "compatibility")
"""Kinds shown elsewhere: progress in the bar and the status line; a composition's
compatibility in its decision's line (F3 plots it)."""


def arm_legend(objects: list[dict]) -> Text:
    """The key of the arm plots: each object's letter, the TCP, the plan and the executed path."""
    out = Text()
    for label, ch in marker_letters([o["label"] for o in objects]).items():
        out.append(ch, style="bold green")
        out.append(f" {label}  ")
    out.append("@", style="bold yellow")
    out.append(" TCP  ")
    out.append("──", style=DEMO_COLORS[0])
    out.append(" plan  ")
    out.append("──", style="bold yellow")
    out.append(" executed")
    return out


class EventLog(RichLog):
    """The chat log. :attr:`entries` keeps ``(kind, message)`` of every line written."""

    def __init__(self, **kwargs) -> None:
        super().__init__(wrap=True, markup=False, highlight=False, **kwargs)
        self.entries: list[tuple[str, str]] = []

    def add(self, kind: str, message: str) -> None:
        label, style = KIND_STYLE.get(kind, (kind, ""))
        if kind == "outcome" and ("failed" in message or "not started" in message
                                  or "can't" in message):
            style = "bold red"
        row = Table.grid(padding=(0, 1), expand=True)
        row.add_column(width=11, no_wrap=True)
        row.add_column(ratio=1)
        row.add_row(Text(label, style=style), Markdown(message) if kind != "you"
                    else Text(message))
        self.entries.append((kind, message))
        self.write(row, expand=True)

    def plain_text(self) -> str:
        """The rendered lines as plain text (for tests and copy)."""
        return "\n".join(strip.text for strip in self.lines)


class ChatScreen(Screen):
    """Chat with the assistant."""

    def compose(self) -> ComposeResult:
        yield Header(show_clock=False)
        yield EventLog(id="log")
        with Horizontal(id="arm-view"):
            yield PlotView(id="arm-top")
            yield PlotView(id="arm-side")
        yield Static("", id="arm-legend", classes="hint")
        with Horizontal(id="progress-row"):
            yield Static("", id="progress-label")
            yield ProgressBar(total=100, show_eta=False, id="progress")
            yield Static("", id="progress-left")
        yield HistoryInput(placeholder="Tell the robot what to do (e.g. put the apple on the "
                           "plate), or /help", id="command")
        yield Static("", id="status")
        yield Footer()

    def on_mount(self) -> None:
        self.query_one("#progress-row").display = False
        self._arm_view(False)
        self._plan: np.ndarray | None = None
        self._executing = False  # the bar follows the arm while it moves
        self._trail: list = []
        self._arm_objects: list[dict] = []
        self.refresh_status()
        self.log_widget.add("reply", WELCOME)
        self.app.tune_inputs(self)
        self.query_one(HistoryInput).focus()

    @property
    def log_widget(self) -> EventLog:
        return self.query_one(EventLog)

    def refresh_status(self) -> None:
        self.query_one("#status", Static).update(self.app.status_text())

    def clear_log(self) -> None:
        self.log_widget.clear()
        self.log_widget.entries.clear()

    def on_input_submitted(self, event: Input.Submitted) -> None:
        line = event.value
        box = self.query_one(HistoryInput)
        box.remember(line)
        box.value = ""
        if line.strip():
            self._arm_view(False)
            self.log_widget.add("you", line)
            self.app.submit(line)

    def _arm_view(self, show: bool) -> None:
        self.query_one("#arm-view").display = show
        self.query_one("#arm-legend").display = show

    def _watch_arm(self, data: dict) -> None:
        """Live top and side views of the arm's TCP during an execution (when reported)."""
        if data.get("phase") == "start":
            if not data.get("path"):
                return
            self._plan = np.asarray(data["path"], dtype=float).reshape(-1, 3)
            self._arm_objects = list(data.get("objects", []))
            self._trail = []
            self.query_one("#arm-legend", Static).update(arm_legend(self._arm_objects))
            self._arm_view(True)
        elif self._plan is None:
            return
        if data.get("tcp") is not None:
            self._trail.append(data["tcp"])
        trail = np.asarray(self._trail, dtype=float).reshape(-1, 3) if self._trail else None
        tcp = trail[-1] if trail is not None else None
        top, side = execution_specs(self._arm_objects, self._plan, trail, tcp)
        self.query_one("#arm-top", PlotView).spec = top
        self.query_one("#arm-side", PlotView).spec = side
        if data.get("phase") == "end":
            self._plan = None

    def _bar(self, label: str | None, fraction: float | None, remaining: float | None,
             show: bool = True) -> None:
        """The progress row: what runs, how far (an indeterminate bar when unknown), time left."""
        row, bar = self.query_one("#progress-row"), self.query_one(ProgressBar)
        row.display = show
        if not show:
            return
        if label is not None:
            self.query_one("#progress-label", Static).update(label)
        if fraction is None:
            bar.update(total=None)
        else:
            bar.update(total=100, progress=100.0 * float(fraction))
        self.query_one("#progress-left", Static).update(
            "" if remaining is None else f"about {float(remaining):.0f} s left")

    def show_event(self, ev: Event) -> None:
        """Render one assistant event (progress drives the bar instead of the log)."""
        phase = ev.data.get("phase")
        if ev.kind == "execution":
            self._executing = phase != "end"
            self._watch_arm(ev.data)
            label = f"executing {ev.data.get('skill', '')}" if phase == "start" else None
            self._bar(label, float(ev.data.get("fraction", 0.0)), ev.data.get("remaining"),
                      show=phase != "end")
            if phase == "progress":
                return
        if ev.kind == "progress":
            if self._executing:
                return  # the bar follows the arm; other work is named in the status bar
            message = ev.message.replace("**", "")
            label = message.split(":")[0].rstrip(".") if ev.data.get("task") == \
                "demonstrations" else message
            self._bar(label, ev.data.get("fraction"), ev.data.get("remaining"),
                      show=phase != "end")
            return
        if ev.kind in NOT_LOGGED:
            return
        if ev.kind == "decision" and ev.data.get("decision") in SAID_BY_NEXT_EVENT:
            return
        self.log_widget.add(ev.kind, ev.message)
