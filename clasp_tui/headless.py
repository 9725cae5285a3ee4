"""Headless front ends: ``clasp run FILE`` and ``clasp decide CMD``.

Text output is rendered for a terminal with rich (bold, code spans; plain text when the output is
a file or a pipe); ``--json`` gives one JSON object per line instead. ``clasp run`` exits 0 only
when every line ended without an error event or a failed outcome (a command refused by a
precondition is a failed outcome), else 1, and ends with a one-line summary.
"""

from __future__ import annotations

import json
import re
import sys
import time

from core.assistant.events import Event
from core.assistant.runner import RunSummary, read_command_lines
from core.assistant.text import MAX_LINE, QUOTE_LIMIT, clean_line, quote

__all__ = ["decide_main", "inline_markdown", "run_file"]

LABELS = {
    "info": ("info", "dim"), "observation": ("observed", "green"),
    "decision": ("decision", "bold yellow"), "compatibility": ("compatible?", "magenta"),
    "demo_request": ("request", "bold magenta"), "demo_recorded": ("recorded", "blue"),
    "skill_trained": ("trained", "blue"), "skill_added": ("library", "blue"),
    "execution": ("execute", "yellow"), "outcome": ("outcome", "bold green"),
    "reply": ("assistant", "bold"), "clarify": ("question", "bold yellow"),
    "error": ("error", "bold red"), "progress": ("working", "dim"),
}
"""Event kind -> (label, rich style) of the text output."""

_MD = re.compile(r"\*\*(.+?)\*\*|`([^`]+)`")
SAID_BY_NEXT_EVENT = ("request_demo", "reply", "clarify")
"""Decisions whose message the next event repeats (or, for a refused request, includes)."""
QUICK = ("perception", "deciding")
"""Progress that usually takes well under a few seconds: shown live in a terminal only."""
PRINT_EVERY = 0.1
"""Without a terminal, progress is printed each time it passes another tenth."""


def inline_markdown(message: str, style: str = ""):
    """A one-line message's Markdown emphasis (``**bold**``, ```code```) as a rich Text."""
    from rich.text import Text

    out = Text(style=style)
    pos = 0
    for m in _MD.finditer(message):
        out.append(message[pos:m.start()])
        if m.group(1) is not None:
            out.append(m.group(1), style="bold")
        else:
            out.append(m.group(2), style="cyan")
        pos = m.end()
    out.append(message[pos:])
    return out


class _TextPrinter:
    """Events as labelled, styled lines; progress on one live line in a terminal (erased by the
    next event), else a line each time it passes another tenth."""

    def __init__(self, out) -> None:
        from rich.console import Console

        self.console = Console(file=out, highlight=False, soft_wrap=True)
        self.live = self.console.is_terminal
        self._open = False  # a live progress line is on screen
        self._shown: dict[str, int] = {}

    def _close(self) -> None:
        """Erase the live progress line (the event that follows says how it ended)."""
        if self._open:
            self.console.file.write("\r\x1b[2K")
            self._open = False

    def line(self, label: str, style: str, message) -> None:
        from rich.text import Text

        self._close()
        text = Text(f"{label:<11} ", style=style)
        text.append_text(message if isinstance(message, Text) else inline_markdown(message))
        self.console.print(text)

    def progress(self, key: str, fraction: float | None, message: str) -> None:
        if self.live:
            from rich.text import Text

            self.console.file.write("\r\x1b[2K")
            self.console.print(Text(f"{'working':<11} ", style="dim") + inline_markdown(message),
                               end="")
            self.console.file.flush()
            self._open = True
            return
        step = -1 if fraction is None else int(fraction / PRINT_EVERY + 1e-9)
        if self._shown.get(key) != step:
            self._shown[key] = step
            self.line("working", "dim", message)

    def event(self, ev: Event) -> None:
        label, style = LABELS.get(ev.kind, (ev.kind, ""))
        phase = ev.data.get("phase")
        if ev.kind == "execution" and phase == "progress":
            self.progress("execution", ev.data.get("fraction"), ev.message)
            return
        if ev.kind == "decision" and ev.data.get("decision") in SAID_BY_NEXT_EVENT:
            return  # the next event (request, reply, question, refusal) says it
        if ev.kind == "progress":
            if phase == "end":
                self._shown.pop(str(ev.data.get("task")), None)
                return
            if self.live or phase != "start":
                self.progress(str(ev.data.get("task")), ev.data.get("fraction"), ev.message)
                return
            if ev.data.get("task") in QUICK:
                return
        if ev.kind == "outcome" and not ev.data.get("success"):
            style = "bold red"
        self.line(label, style, ev.message)

    def command(self, line: str) -> None:
        self.line(">", "bold cyan", inline_markdown(line.replace("`", "'")))

    def summary(self, s: RunSummary) -> None:
        self.line("summary", "bold red" if s.failures else "bold green", s.line())


def run_file(path: str, library: str | None = None, as_json: bool = False,
             reasoner: str | None = None, out=None, scene: str = "tabletop",
             seed: int | None = None, perception: str | None = None,
             reasoner_config: str | None = None, yes: bool = False) -> int:
    """Run a scripted command file; returns 0 when no line ended in an error or a failed
    outcome, 1 otherwise (2 if the file cannot be read or the reasoner cannot be built).

    One chat line per line; ``#`` comments; ``/scene NAME [--seed N]``, ``/perception MODE``,
    ``/library DIR``; a demonstration request or a question ("Shall I ...?") is answered by
    the next line (``yes=True`` runs unsure decisions without asking).
    """
    from core.assistant.plan import CONFIRM_BELOW
    from core.assistant.session import Assistant
    from core.vlm.reasoner import ReasonerError
    from skill_library.errors import LibraryError

    out = out or sys.stdout
    try:
        lines = read_command_lines(path)
    except (OSError, ValueError) as exc:
        print(f"clasp run: {exc}", file=sys.stderr)
        return 2
    printer = None if as_json else _TextPrinter(out)

    def emit(ev: Event) -> None:
        if printer is None:
            print(ev.to_json(), file=out, flush=True)
        else:
            printer.event(ev)

    summary = RunSummary()
    t0 = time.perf_counter()
    kwargs = {} if perception is None else {"perception": perception}
    try:
        assistant = Assistant(library=library, reasoner=reasoner, emit=emit, scene=scene,
                              seed=seed, reasoner_config=reasoner_config,
                              confirm_below=0.0 if yes else CONFIRM_BELOW, **kwargs)
    except (ReasonerError, LibraryError) as exc:  # a broken library: one line, the repair named
        print(f"clasp run: {exc}", file=sys.stderr)
        return 2
    try:
        for number, raw in enumerate(lines, 1):
            line, note = clean_line(raw.strip())
            line = line.strip()
            if not line or line.startswith("#"):
                continue
            if note:  # shown, so the command read is the command seen
                emit(Event("info", f"{path}:{number}: {note}; the command read is {quote(line)}",
                           {"line": number, "removed": note, "text": line[:QUOTE_LIMIT]}))
            if len(line) > MAX_LINE:
                ev = Event("error", f"{path}:{number}: a command of {len(line)} characters; at "
                           f"most {MAX_LINE}: {quote(line)}", {"line": number})
                emit(ev)
                summary.add(quote(line, 60), [ev])
                continue
            if printer is not None:
                printer.command(line)
            summary.add(line, assistant.handle(line))
    finally:
        assistant.close()
        summary.seconds = time.perf_counter() - t0
        if printer is None:
            print(json.dumps(summary.to_dict()), file=out, flush=True)
        else:
            printer.summary(summary)
    return summary.exit_code


def decide_main(command: str, scene: str = "tabletop", library: str | None = None,
                as_json: bool = False, reasoner: str | None = None, seed: int | None = None,
                out=None, reasoner_config: str | None = None) -> int:
    """Print one decision for ``command`` with the objects of ``scene`` (a scene name or a
    YAML scene file); returns 0, or 2 when the scene, the library or the reasoner fails."""
    from core.assistant.decision import decide
    from core.assistant.scene_source import resolve_scene
    from core.vlm.reasoner import ReasonerError, make_reasoner
    from skill_library.library import SkillLibrary

    out = out or sys.stdout
    try:
        src = resolve_scene(scene)
        for note in src.warnings:
            print(f"clasp decide: warning: {note}", file=sys.stderr)
        obs = src.observation(seed)
        lib = SkillLibrary.ensure(library)
        backend = make_reasoner(reasoner or (None if reasoner_config else "embedded"),
                                config_file=reasoner_config)
        d = decide(command, obs, lib, backend)
    except (OSError, ValueError, KeyError, ReasonerError) as exc:
        msg = exc.args[0] if isinstance(exc, KeyError) and exc.args else exc
        print(f"clasp decide: {msg}", file=sys.stderr)
        return 2
    if as_json:
        print(json.dumps(d.to_dict()), file=out)
        return 0
    printer = _TextPrinter(out)
    what = d.decision + (f" {d.skill}" if d.skill else "") + \
        (f" (missing: {d.missing})" if d.missing else "")
    printer.line("decision", "bold yellow", inline_markdown(f"**{what}**"))
    if d.bindings:
        printer.line("objects", "green", ", ".join(f"{r} = `{o}`" for r, o in d.bindings.items()))
    if d.composition:
        parts = " + ".join(f"{p['skill']}.{p['frame']}" for p in d.composition["parts"])
        verdict = "holds" if d.composition.get("compatible") else "fails"
        printer.line("compatible?", "magenta", f"{parts}: **{verdict}**")
    printer.line("message", "", d.message)
    if d.decision in ("request_demo", "clarify"):
        from core.assistant.preconditions import check_teaching

        absent = check_teaching(command, obs, src.name)
        if not absent.ok:
            printer.line("note", "bold red", absent.message("not here").replace(
                "`/scene ", "`--scene "))
    return 0
