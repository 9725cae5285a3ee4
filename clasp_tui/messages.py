"""Messages the app's workers post; handlers (never workers) touch widgets."""

from __future__ import annotations

from textual.message import Message

from core.assistant.events import Event

__all__ = ["CoreEvent", "JobDone"]


class CoreEvent(Message):
    """One ``core.assistant`` event, posted from whichever thread emitted it."""

    def __init__(self, event: Event) -> None:
        super().__init__()
        self.event = event


class JobDone(Message):
    """A core job finished: ``result`` is its return value, ``error`` its failure (or None)."""

    def __init__(self, name: str, result: object = None, error: str | None = None,
                 cancelled: bool = False) -> None:
        super().__init__()
        self.name = name
        self.result = result
        self.error = error
        self.cancelled = cancelled
