"""Sentences about the skill library, the arm and the last run, read as what they ask for.

A user who has just watched a pour miss types "add another demonstration to pick_and_pour" or
"undo that", not ``/demo add pick_and_pour``. Read as a task, such a line is nonsense ("What
should I pick?": the skill's name splits into the verbs pick and place). :func:`library_intent`
reads it first:

- a demonstration noun ("demonstration", "demo", "example") with a verb that gives one ("add",
  "record", "show", "give", "do", "take", "teach") or with "another" / "one more": ``/demo add
  SKILL``;
- "undo", "revert", "roll back", "go back", "restore" leading the line: ``/undo SKILL``;
- "why did it fail?", "what went wrong?", "did it work?": the last run's outcome, told again;
- "move the arm up 5 cm", "lower the hand a bit", "move the gripper left": the arm dragged
  by that much from where its hand is (``/move``, :data:`JOG` when no amount is said), as a
  via-point (``/via SKILL PHASE``) is taken where the arm stands; a line that names an object
  ("lift the apple with the arm") is a task, not a jog.

The skill is the one named (its name, or its words with spaces: "pick and pour"), else the one
whose goal the line names by verb ("another demonstration of pouring" is the skill that pours,
when one does), else the skill this session used or changed last. With none of those the line
asks which skill is meant.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from itertools import pairwise

import numpy as np

from core.vlm.grounding import PHASE_VERBS
from core.vlm.language import lemma, normalise, parse

__all__ = ["Intent", "library_intent"]

DEMO_NOUNS = {"demonstration", "demonstrations", "demo", "demos", "example", "examples"}
GIVE_VERBS = {"add", "record", "show", "give", "do", "take", "teach", "provide", "make"}
MORE = {"another", "more", "extra", "new", "additional", "second", "further"}
UNDO_LEADS = (("undo",), ("revert",), ("roll", "back"), ("go", "back"), ("restore",))
LEADING = {"please", "can", "could", "would", "you", "let", "me", "i", "will", "want", "to",
           "ok", "okay", "now", "then", "so", "and", "kindly", "let's", "us", "we"}


ARM_WORDS = {"arm", "hand", "gripper", "tcp", "effector", "robot", "wrist"}
MOVE_VERBS = {"move", "raise", "lower", "lift", "shift", "bring", "drag", "jog", "nudge", "go",
              "slide", "push", "pull", "take"}
DIRECTIONS = {"up": (0, 0, 1), "upward": (0, 0, 1), "upwards": (0, 0, 1), "higher": (0, 0, 1),
              "down": (0, 0, -1), "downward": (0, 0, -1), "downwards": (0, 0, -1),
              "lower": (0, 0, -1), "left": (0, 1, 0), "right": (0, -1, 0),
              "forward": (1, 0, 0), "forwards": (1, 0, 0), "ahead": (1, 0, 0),
              "away": (1, 0, 0), "back": (-1, 0, 0), "backward": (-1, 0, 0),
              "backwards": (-1, 0, 0), "closer": (-1, 0, 0)}
"""Direction words -> unit step in the robot's base frame (x ahead of the base, y to its left,
z up): what "left" means to a user facing the arm from behind its base, as the camera looks."""
JOG = 0.05
"""Step (m) of a jog with no amount said ("move the arm up"); "a bit" / "slightly" is half."""
UNITS = {"cm": 0.01, "centimetre": 0.01, "centimetres": 0.01, "centimeter": 0.01,
         "centimeters": 0.01, "mm": 0.001, "millimetre": 0.001, "millimetres": 0.001,
         "millimeter": 0.001, "millimeters": 0.001, "m": 1.0, "metre": 1.0, "metres": 1.0,
         "meter": 1.0, "meters": 1.0}
MAX_JOG = 0.3
"""Largest jog (m) one sentence may ask: a typo ("50 cm" for "5 cm") is refused, not run."""


@dataclass
class Intent:
    """What a library sentence asks: the slash command, a question when the skill is open, a
    jog of the arm's hand (``move``, metres in the base frame: the caller adds it to where the
    hand is), or the last run's outcome told again (``explain``)."""

    slash: str | None = None
    question: str | None = None
    move: tuple[float, float, float] | None = None
    explain: bool = False


def library_intent(line: str, goals: dict[str, str], last: str | None = None) -> Intent | None:
    """What ``line`` asks of the library, the arm or the last run, or None (a task).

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
    if _asks_outcome(words):
        return Intent(explain=True)
    if {"not", "never", "without"} & set(words):
        return None  # "don't add a demonstration": nothing to do, and no task either
    if not any(o.known for o in parse(raw, []).objects):  # "lift the apple with the arm"
        jog = _jog(re.findall(r"\d+(?:\.\d+)?|[a-z]+", raw.replace(",", ".")))
        if jog is not None:
            return jog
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


def _jog(words: list[str]) -> Intent | None:
    """"move the arm up 5 cm", "forward 2 cm and up 1 cm": the arm's hand to move (a move verb,
    an arm word, directions each with its amount)."""
    if not set(words) & ARM_WORDS or not ({lemma(w) for w in words} & MOVE_VERBS
                                          or words[:1] in (["lower"], ["raise"])):
        return None
    step, said = np.zeros(3), False
    for i, w in enumerate(words):
        d = DIRECTIONS.get(w)
        if d is None or (w == "lower" and i == 0) or (w == "back" and
                                                      words[i + 1:i + 2] == ["to"]):
            continue
        amount = _amount(words[i + 1:i + 4]) or _amount(words[max(0, i - 3):i])
        if amount == -1.0:
            return _how_far()
        step += np.asarray(d, float) * (amount or _default(words))
        said = True
    if words[:1] in (["lower"], ["raise"]) or (words[:1] == ["lift"] and not said):
        amount = _amount(words)
        if amount == -1.0:
            return _how_far()
        step[2] += (-1.0 if words[0] == "lower" else 1.0) * (amount or _default(words))
        said = True
    if not said:
        return Intent(question="Which way should I move the arm? Say up, down, left, right, "
                               "forward or back, and how far (\"move the arm up 5 cm\"); or give "
                               "the target: `/move X Y Z`.")
    if np.linalg.norm(step) > MAX_JOG:
        return _how_far()
    return Intent(move=(float(step[0]), float(step[1]), float(step[2])))


def _how_far() -> Intent:
    return Intent(question=f"How far should I move the arm? At most {MAX_JOG * 100:.0f} cm at "
                           "a time (\"move the arm up 5 cm\"), or give the target: "
                           "`/move X Y Z`.")


def _default(words: list[str]) -> float:
    """:data:`JOG`, or half of it for "a bit", "slightly"."""
    return JOG / 2 if {"bit", "slightly", "little", "touch", "tad"} & set(words) else JOG


def _amount(words: list[str]) -> float | None:
    """The distance (m) the words say ("5 cm", "20 mm", "5cm"), None if none, -1 past
    :data:`MAX_JOG` (or not above zero)."""
    found = None
    for a, b in pairwise(words):
        if b in UNITS and _number(a) is not None:
            found = _number(a) * UNITS[b]
            break
    if found is None:
        for w in words:
            unit = next((u for u in ("mm", "cm") if w.endswith(u)), None)
            if unit and _number(w[:-len(unit)]) is not None:
                found = _number(w[:-len(unit)]) * UNITS[unit]
                break
    if found is None:
        return None
    return found if 0.0 < found <= MAX_JOG else -1.0


def _number(w: str) -> float | None:
    """A number written in digits ("2.5") or as a small word ("five")."""
    try:
        return float(w)
    except ValueError:
        return {"one": 1.0, "two": 2.0, "three": 3.0, "four": 4.0, "five": 5.0, "ten": 10.0,
                "twenty": 20.0}.get(w)


OUTCOME_QUESTIONS = (("why", "did"), ("why", "didn"), ("why", "was"), ("why", "is"),
                     ("what", "went", "wrong"), ("what", "happened"), ("did", "it", "work"),
                     ("did", "it", "succeed"), ("did", "it", "fail"), ("did", "that", "work"),
                     ("how", "did", "it", "go"), ("was", "it", "successful"))
"""Openings of a question about the last run ("why did it fail?", "what went wrong?")."""


def _asks_outcome(words: list[str]) -> bool:
    """"why did it fail?", "what went wrong", "did it work?": about the last run, when no object
    is named after the opening ("why did the apple fall" is answered the same way)."""
    return any(tuple(words[:len(p)]) == p for p in OUTCOME_QUESTIONS) and \
        not (words[:2] == ["why", "is"] and "not" not in words)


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
