"""Untrusted text from command files and chat lines: invisible controls out, quotes bounded.

A right-to-left override (U+202E) makes a terminal show a line in another order than the one a
parser reads; such characters are removed before parsing, and what was removed is said, so the
command shown is the command run. Error messages quote at most :data:`QUOTE_LIMIT` characters of
what the user typed.
"""

from __future__ import annotations

import unicodedata

__all__ = ["BIDI_CONTROLS", "MAX_LINE", "QUOTE_LIMIT", "clean_line", "quote"]

BIDI_CONTROLS = frozenset("\u061c\u200e\u200f\u202a\u202b\u202c\u202d\u202e"
                          "\u2066\u2067\u2068\u2069")
"""Unicode bidirectional formatting characters (embeddings, overrides, isolates, marks)."""

QUOTE_LIMIT = 200
"""Characters of user input an error message quotes at most."""

MAX_LINE = 4096
"""Characters a command line may hold (a chat command is a sentence or two)."""


def quote(text: str, limit: int = QUOTE_LIMIT) -> str:
    """``repr`` of at most ``limit`` characters of ``text``, saying how long it really was."""
    if len(text) <= limit:
        return repr(text)
    return f"{text[:limit]!r}... ({len(text)} characters)"


def _invisible(c: str) -> bool:
    """Bidirectional controls, other format characters (zero-width, BOM) and control
    characters except the tab."""
    if c in BIDI_CONTROLS:
        return True
    cat = unicodedata.category(c)
    return cat == "Cf" or (cat == "Cc" and c != "\t")


def clean_line(text: str) -> tuple[str, str]:
    """Remove invisible and control characters from one line.

    Returns
    -------
    clean : str
        The line as it will be parsed.
    note : str
        Empty if nothing was removed, else what was (e.g. ``"removed 2 bidirectional control
        characters (U+202E, U+202C)"``).
    """
    if text.isascii() and text.isprintable():
        return text, ""
    removed = [c for c in text if _invisible(c)]
    if not removed:
        return text, ""
    clean = "".join(c for c in text if not _invisible(c))
    codes = sorted({f"U+{ord(c):04X}" for c in removed})
    bidi = sum(c in BIDI_CONTROLS for c in removed)
    what = f"{bidi} bidirectional control" if bidi == len(removed) else \
        f"{len(removed)} invisible or control"
    shown = ", ".join(codes[:6]) + (", ..." if len(codes) > 6 else "")
    return clean, f"removed {what} character{'s' * (len(removed) != 1)} ({shown})"
