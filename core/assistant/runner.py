"""Headless front ends: ``clasp run FILE`` and ``clasp decide CMD``."""

from __future__ import annotations

import json
import sys
from pathlib import Path

from core.assistant.events import Event
from core.assistant.text import MAX_LINE, QUOTE_LIMIT, clean_line, quote

__all__ = ["decide_main", "format_event", "read_command_lines", "run_file"]


def format_event(ev: Event) -> str:
    """One text line for an event (Markdown emphasis stripped)."""
    return f"[{ev.kind}] {ev.message.replace('**', '').replace('`', '')}"


def run_file(path: str, library: str | None = None, as_json: bool = False,
             reasoner: str | None = None, out=None) -> int:
    """Run a scripted command file; returns 0 if no error event occurred, else 1.

    One chat line per line; ``#`` comments; ``/scene NAME [--seed N]``, ``/perception MODE``,
    ``/library DIR``; a demonstration request is answered by the next line.
    """
    from core.assistant.session import Assistant
    from skill_library.errors import LibraryError

    out = out or sys.stdout
    try:
        lines = read_command_lines(path)
    except (OSError, ValueError) as exc:
        print(f"clasp run: {exc}", file=sys.stderr)
        return 2

    def emit(ev: Event) -> None:
        print(ev.to_json() if as_json else format_event(ev), file=out, flush=True)

    errors = 0
    try:
        assistant = Assistant(library=library, reasoner=reasoner or "embedded", emit=emit)
    except LibraryError as exc:  # a broken library.yaml or layout: one line, the repair named
        print(f"clasp run: {exc}", file=sys.stderr)
        return 2
    try:
        for number, raw in enumerate(lines, 1):
            line, note = clean_line(raw.strip())
            line = line.strip()
            if not line or line.startswith("#"):
                continue
            if note:
                emit(Event("info", f"{path}:{number}: {note}; the command read is {quote(line)}",
                           {"line": number, "removed": note, "text": line[:QUOTE_LIMIT]}))
            if len(line) > MAX_LINE:
                emit(Event("error", f"{path}:{number}: a command of {len(line)} characters; "
                           f"at most {MAX_LINE}: {quote(line)}", {"line": number}))
                errors += 1
                continue
            if not as_json:
                print(f"> {line}", file=out, flush=True)
            errors += sum(ev.kind == "error" for ev in assistant.handle(line))
    finally:
        assistant.close()
    return 1 if errors else 0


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


def decide_main(command: str, scene: str, library: str | None = None, as_json: bool = False,
                reasoner: str | None = None) -> int:
    """Print one decision for ``command`` with the objects of the scene file ``scene``."""
    from core.assistant.decision import decide
    from core.perception.manual import load_scene_file
    from core.perception.types import Observation
    from core.vlm.reasoner import make_reasoner
    from skill_library.library import SkillLibrary

    try:
        obs = Observation(load_scene_file(scene))
        lib = SkillLibrary.ensure(library)
        d = decide(command, obs, lib, make_reasoner(reasoner or "embedded"))
    except (OSError, ValueError, KeyError) as exc:
        msg = exc.args[0] if isinstance(exc, KeyError) and exc.args else exc
        print(f"clasp decide: {msg}", file=sys.stderr)
        return 2
    if as_json:
        print(json.dumps(d.to_dict()))
    else:
        print(f"{d.decision}: {d.message}")
    return 0
