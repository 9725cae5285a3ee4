"""Headless front ends: ``clasp run FILE`` and ``clasp decide CMD``."""

from __future__ import annotations

import json
import sys
from pathlib import Path

from core.assistant.events import Event

__all__ = ["decide_main", "format_event", "run_file"]


def format_event(ev: Event) -> str:
    """One text line for an event (Markdown emphasis stripped)."""
    return f"[{ev.kind}] {ev.message.replace('**', '').replace('`', '')}"


def run_file(path: str, library: str | None = None, as_json: bool = False,
             reasoner: str | None = None, out=None, reasoner_config: str | None = None,
             yes: bool = False) -> int:
    """Run a scripted command file; returns 0 if no error event occurred, else 1.

    One chat line per line; ``#`` comments; ``/scene NAME [--seed N]``, ``/perception MODE``,
    ``/library DIR``; a demonstration request or a question ("Shall I ...?") is answered by
    the next line (``yes=True`` runs unsure decisions without asking).
    """
    from core.assistant.plan import CONFIRM_BELOW
    from core.assistant.session import Assistant
    from core.vlm.reasoner import ReasonerError

    out = out or sys.stdout
    try:
        lines = Path(path).read_text(encoding="utf-8").splitlines()
    except OSError as exc:
        print(f"clasp run: cannot read {path}: {exc}", file=sys.stderr)
        return 2

    def emit(ev: Event) -> None:
        print(ev.to_json() if as_json else format_event(ev), file=out, flush=True)

    errors = 0
    try:
        assistant = Assistant(library=library, reasoner=reasoner, emit=emit,
                              reasoner_config=reasoner_config,
                              confirm_below=0.0 if yes else CONFIRM_BELOW)
    except ReasonerError as exc:
        print(f"clasp run: {exc}", file=sys.stderr)
        return 2
    try:
        for raw in lines:
            line = raw.strip()
            if not line or line.startswith("#"):
                continue
            if not as_json:
                print(f"> {line}", file=out, flush=True)
            errors += sum(ev.kind == "error" for ev in assistant.handle(line))
    finally:
        assistant.close()
    return 1 if errors else 0


def decide_main(command: str, scene: str, library: str | None = None, as_json: bool = False,
                reasoner: str | None = None, reasoner_config: str | None = None) -> int:
    """Print one decision for ``command`` with the objects of the scene file ``scene``."""
    from core.assistant.decision import decide
    from core.perception.manual import load_scene_file
    from core.perception.types import Observation
    from core.vlm.reasoner import ReasonerError, make_reasoner
    from skill_library.library import SkillLibrary

    try:
        obs = Observation(load_scene_file(scene))
        lib = SkillLibrary.ensure(library)
        backend = make_reasoner(reasoner or (None if reasoner_config else "embedded"),
                                config_file=reasoner_config)
        d = decide(command, obs, lib, backend)
    except (OSError, ValueError, KeyError, ReasonerError) as exc:
        msg = exc.args[0] if isinstance(exc, KeyError) and exc.args else exc
        print(f"clasp decide: {msg}", file=sys.stderr)
        return 2
    if as_json:
        print(json.dumps(d.to_dict()))
    else:
        print(f"{d.decision}: {d.message}")
    return 0
