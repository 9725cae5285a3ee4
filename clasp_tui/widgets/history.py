"""An Input that recalls earlier lines with up / down, like a shell."""

from __future__ import annotations

from typing import ClassVar

from textual.binding import Binding, BindingType
from textual.widgets import Input

__all__ = ["HistoryInput"]


class HistoryInput(Input):
    """Single-line input with a submitted-line history.

    ``up`` walks back through :attr:`history`, ``down`` forward; past the newest line the draft
    typed before browsing comes back.
    """

    BINDINGS: ClassVar[list[BindingType]] = [
        Binding("up", "history(-1)", "previous", show=False),
        Binding("down", "history(1)", "next", show=False),
    ]

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self.history: list[str] = []
        self._cursor = 0
        self._draft = ""

    def remember(self, line: str) -> None:
        """Append ``line`` (not blank, not a repeat of the last) and reset browsing."""
        if line.strip() and (not self.history or self.history[-1] != line):
            self.history.append(line)
        self._cursor = len(self.history)
        self._draft = ""

    def action_history(self, step: int) -> None:
        if not self.history:
            return
        if self._cursor == len(self.history):
            self._draft = self.value
        self._cursor = min(max(self._cursor + step, 0), len(self.history))
        self.value = self._draft if self._cursor == len(self.history) else \
            self.history[self._cursor]
        self.cursor_position = len(self.value)
