"""Structured events: every assistant step is one, rendered by the TUI or the runner."""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

__all__ = ["EVENT_KINDS", "Event", "EventSink"]

EVENT_KINDS = (
    "info",            # anything worth telling the user (scene loaded, mode changed)
    "observation",     # data: {"objects": [DetectedObject.to_dict()], "source": ...}
    "decision",        # data: {"decision": match|compose|request_demo|clarify|reply, ...}
    "compatibility",   # data: the compatibility report as a dict
    "demo_request",    # data: {"missing": str, "message": str}
    "demo_recorded",   # data: {"index": i, "of": n, "path": str, "duration": s}
    "skill_trained",   # data: {"skill": name, "frames": [...], "seconds": t}
    "skill_added",     # data: {"skill": name, "schema": {...}}
    "execution",       # data: {"skill": name, "phase": "start"|"progress"|"end", "fraction": f}
    "outcome",         # data: {"success": bool, "checks": {...}, "reason": str}
    "reply",           # data: {"text": str}
    "clarify",         # data: {"question": str}
    "error",           # data: {"reason": str}
    "progress",        # data: {"task": str, "phase": "start"|"update"|"end", "fraction": f|None,
                       #        "remaining": s|None}: long work (perception, demos, training, ...)
)


@dataclass
class Event:
    """One assistant step.

    Attributes
    ----------
    kind : str
        One of :data:`EVENT_KINDS`.
    message : str
        One human-readable line (Markdown allowed).
    data : dict
        JSON-serialisable details (numpy values are converted on output).
    """

    kind: str
    message: str
    data: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.kind not in EVENT_KINDS:
            raise ValueError(f"unknown event kind {self.kind!r}")

    def to_dict(self) -> dict:
        return {"event": self.kind, "message": self.message, "data": _plain(self.data)}

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), sort_keys=False)


EventSink = Callable[[Event], None]


def _plain(x):
    if isinstance(x, dict):
        return {str(k): _plain(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_plain(v) for v in x]
    if isinstance(x, np.ndarray):
        return _plain(x.tolist())
    if isinstance(x, np.floating):
        return float(x)
    if isinstance(x, np.integer):
        return int(x)
    if isinstance(x, np.bool_):
        return bool(x)
    return x
