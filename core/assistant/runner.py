"""What a scripted run did: command files read safely, each command's events classified.

The front ends that print them (``clasp run FILE``, ``clasp decide CMD``) live in
:mod:`clasp_tui.headless`; nothing here renders text for a terminal.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from core.assistant.events import Event

__all__ = ["MAX_FILE", "RunSummary", "classify", "format_event", "read_command_lines"]


def format_event(ev: Event) -> str:
    """One plain text line for an event (Markdown emphasis stripped)."""
    return f"[{ev.kind}] {ev.message.replace('**', '').replace('`', '')}"


def classify(events: list[Event]) -> str:
    """``failure`` (an error event or a failed outcome), ``success`` (an outcome that
    succeeded, nothing failed) or ``none`` (no outcome: a reply, a question, a request)."""
    if any(e.kind == "error" or (e.kind == "outcome" and not e.data.get("success"))
           for e in events):
        return "failure"
    if any(e.kind == "outcome" for e in events):
        return "success"
    return "none"


@dataclass
class RunSummary:
    """What ``clasp run`` did: lines handled and their classification (see :func:`classify`)."""

    commands: int = 0
    successes: int = 0
    failures: int = 0
    failed_lines: list[str] = field(default_factory=list)
    seconds: float = 0.0

    def add(self, line: str, events: list[Event]) -> None:
        self.commands += 1
        kind = classify(events)
        self.successes += kind == "success"
        self.failures += kind == "failure"
        if kind == "failure":
            self.failed_lines.append(line)

    @property
    def exit_code(self) -> int:
        return 1 if self.failures else 0

    def line(self) -> str:
        other = self.commands - self.successes - self.failures
        text = (f"{self.commands} command{'s' * (self.commands != 1)}: {self.successes} "
                f"succeeded, {self.failures} failed, {other} without an outcome "
                f"({self.seconds:.0f} s)")
        if self.failed_lines:
            text += "; failed: " + " | ".join(self.failed_lines[:3]) + \
                (" | ..." if len(self.failed_lines) > 3 else "")
        return text

    def to_dict(self) -> dict:
        return {"event": "summary", "message": self.line(),
                "data": {"commands": self.commands, "successes": self.successes,
                         "failures": self.failures, "failed": list(self.failed_lines),
                         "seconds": round(self.seconds, 3), "exit_code": self.exit_code}}


MAX_FILE = 64 * 2**20
"""Bytes a command file may hold."""


def read_command_lines(path: str | Path) -> list[str]:
    """The lines of a command file (UTF-8, at most :data:`MAX_FILE` bytes; a byte-order mark
    is skipped).

    Raises
    ------
    ValueError
        Naming the file, the line and the column of the first byte that is not UTF-8, or the
        size (nothing of the file is run then).
    """
    with open(path, "rb") as f:  # bounded: a device or an endless pipe is no hang
        data = f.read(MAX_FILE + 1)
    if len(data) > MAX_FILE:
        raise ValueError(f"{path}: over {MAX_FILE} bytes; a command file holds at most that")
    if data.startswith(b"\xef\xbb\xbf"):
        data = data[3:]
    try:
        return data.decode("utf-8").splitlines()
    except UnicodeDecodeError as exc:
        line = data[: exc.start].count(b"\n") + 1
        column = exc.start - (data.rfind(b"\n", 0, exc.start) + 1) + 1
        raise ValueError(f"{path}: line {line}, column {column}: not UTF-8 text (byte "
                         f"0x{data[exc.start]:02x}); nothing was run") from exc
