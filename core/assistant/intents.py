"""Sentences about the skill library, read as the slash command they ask for.

A user who has just watched a pour miss types "add another demonstration to pick_and_pour" or
"undo that", not ``/demo add pick_and_pour``. Read as a task, such a line is nonsense ("What
should I pick?": the skill's name splits into the verbs pick and place). :func:`library_intent`
reads it first:

- a demonstration noun ("demonstration", "demo", "example") with a verb that gives one ("add",
  "record", "show", "give", "do", "take", "teach") or with "another" / "one more": ``/demo add
  SKILL``;
- "undo", "revert", "roll back", "go back", "restore" leading the line: ``/undo SKILL``.

The skill is the one named (its name, or its words with spaces: "pick and pour"), else the one
whose goal the line names by verb ("another demonstration of pouring" is the skill that pours,
when one does), else the skill this session used or changed last. With none of those the line
asks which skill is meant.
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import pairwise

from core.vlm.grounding import PHASE_VERBS
from core.vlm.language import lemma, normalise

__all__ = ["Intent", "library_intent"]

DEMO_NOUNS = {"demonstration", "demonstrations", "demo", "demos", "example", "examples"}
GIVE_VERBS = {"add", "record", "show", "give", "do", "take", "teach", "provide", "make"}
MORE = {"another", "more", "extra", "new", "additional", "second", "further"}
UNDO_LEADS = (("undo",), ("revert",), ("roll", "back"), ("go", "back"), ("restore",))
LEADING = {"please", "can", "could", "would", "you", "let", "me", "i", "will", "want", "to",
           "ok", "okay", "now", "then", "so", "and", "kindly", "let's", "us", "we"}


@dataclass
class Intent:
    """What a library sentence asks: the slash command, or a question when the skill is open."""

    slash: str | None = None
    question: str | None = None


def library_intent(line: str, goals: dict[str, str], last: str | None = None) -> Intent | None:
    """The slash command ``line`` asks for, a question, or None (not about the library).

    Parameters
    ----------
    line : str
        The chat line.
    goals : dict
        Skill name -> its goal phase (``place``, ``pour``, ``insert``, ``grasp``), the library.
    last : str or None
        The skill this session used or changed last (the default when none is named).
    """
    raw = line.strip().lower()
    if not raw or raw.startswith("/"):
        return None
    named = [n for n in goals if n.lower() in raw or n.lower().replace("_", " ") in raw]
    toks, _ = normalise(raw.replace("_", " "))
    words = [t for t in toks if t.isalnum()]
    body = _after_leading(words)
    if {"not", "never", "without"} & set(words):
        return None  # "don't add a demonstration": nothing to do, and no task either
    if any(tuple(body[:len(p)]) == p for p in UNDO_LEADS):
        kind = "undo"
    elif set(words) & DEMO_NOUNS and (set(words) & MORE or {lemma(w) for w in words}
                                     & GIVE_VERBS) and not _a_question(words) \
            and not _to_the_user(words):
        kind = "demo"
    else:
        return None
    skill = _which(named, words, goals, last)
    slash = "/undo" if kind == "undo" else "/demo add"
    if skill is None:
        what = "undo the last change to" if kind == "undo" else "add a demonstration to"
        if not goals:
            return Intent(question=f"There is no skill to {what.split(' to')[0]} yet: teach "
                                   "one first (`teach`, F4 in the app).")
        return Intent(question=f"Which skill should I {what}? "
                               + " or ".join(f"`{slash} {n}`" for n in sorted(goals)) + ".")
    return Intent(slash=f"{slash} {skill}")


def _after_leading(words: list[str]) -> list[str]:
    i = 0
    while i < len(words) and words[i] in LEADING:
        i += 1
    return words[i:]


def _a_question(words: list[str]) -> bool:
    """"how many demonstrations does it have", "what is a demonstration": not a request."""
    return bool(words) and words[0] in ("how", "what", "why", "which", "who", "when", "is",
                                        "are", "does", "did")


def _to_the_user(words: list[str]) -> bool:
    """"show me a demonstration of pouring": the robot is asked to show (a task), not shown."""
    return any(a in ("show", "give") and b in ("me", "us") for a, b in pairwise(words))


def _which(named: list[str], words: list[str], goals: dict[str, str],
           last: str | None) -> str | None:
    if named:
        return max(named, key=len)  # "pick_and_place_2" over "pick_and_place"
    said = {PHASE_VERBS.get(lemma(w)) for w in words} - {None}
    by_goal = [n for n, g in goals.items() if g in said]
    if len(by_goal) == 1:
        return by_goal[0]
    if last in goals and (not by_goal or last in by_goal):
        return last
    if len(goals) == 1:
        return next(iter(goals))
    return None
