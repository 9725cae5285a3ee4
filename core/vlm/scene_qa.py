"""Answers to questions about the scene and the skills, from the perceived objects.

"Is the apple on the plate?", "what is in the cracker box?", "how many cans do you see?",
"where is the apple?", "which skill can pour?": a user checks what the robot sees before asking
it to act. The answers come from the observation's poses and sizes (the same objects the skills
are bound to) and from the skills' schemas, never from a guess.

Relations, in the table's plane and by height (positions are centres, sizes axis-aligned
extents, m):

- ``on`` / ``over`` and ``in``: the preconditions' own tests, so a question and a command's
  "the goal already holds" never disagree (:func:`core.assistant.preconditions.rests_on`:
  bottom at the other's top, centre over its turned footprint;
  :func:`~core.assistant.preconditions.inside`: within an open container's walls, below its
  rim);
- ``next_to``: footprints at most :data:`NEAR` apart;
- ``left_of`` / ``right_of`` / ``behind`` / ``in_front_of``: the robot's frame (y to its left,
  x away from its base), by at least the two half-sizes' mean along that axis.
"""

from __future__ import annotations

import numpy as np

from core.assistant.preconditions import inside, rests_on
from core.perception.types import DetectedObject, Observation
from core.vlm.language import Command, relation_words
from core.vlm.schema import SkillSchema
from core.vlm.semantics import skill_goal

__all__ = ["answer", "relation_holds"]

NEAR = 0.10
GOAL_WORDS = {"place": "places", "pour": "pours", "insert": "inserts", "grasp": "grasps"}


def _radius(o: DetectedObject) -> float:
    return 0.5 * float(max(o.size[0], o.size[1]))


def relation_holds(a: DetectedObject, relation: str, b: DetectedObject) -> bool | None:
    """Whether ``a`` stands ``relation`` ``b`` (see the module docstring); None for a relation
    this module does not judge."""
    if relation in ("on", "over"):
        return rests_on(a, b)
    if relation == "in":
        return inside(a, b)
    pa, pb = np.asarray(a.position, float), np.asarray(b.position, float)
    gap = float(np.hypot(*(pa[:2] - pb[:2])))
    if relation == "next_to":
        return bool(gap - _radius(a) - _radius(b) <= NEAR)
    sides = {"left_of": (1, 1.0), "right_of": (1, -1.0), "behind": (0, 1.0),
             "in_front_of": (0, -1.0)}
    if relation in sides:
        axis, sign = sides[relation]
        half = 0.5 * (float(a.size[axis]) + float(b.size[axis])) * 0.5
        return bool(sign * (pa[axis] - pb[axis]) > half)
    return None


def answer(reading: Command, obs: Observation, skills: list[SkillSchema]) -> str | None:
    """The answer to a question about the scene or the skills, or None (not such a question)."""
    if reading.mood != "question" or not reading.clauses:
        return None
    t = reading.tokens
    c = reading.clauses[0]
    if t[:2] == ["how", "many"]:
        return _count(reading, obs)
    if "see" in t and reading.objects and t[:1] in (["can"], ["do"], ["is"], ["are"]):
        o = reading.objects[0]  # "can you see the apple?"
        if o.label in obs:
            where = _where_is(obs.get(o.label), obs)
            return "Yes: " + where[0].lower() + where[1:]
        return (f"No, I don't see {'an' if o.text[:1] in 'aeiou' else 'a'} {o.text} here. I can "
                f"see: {', '.join(obs.labels()) or 'nothing'}.")
    if c.verb is not None and c.theme is None and c.goal is None and \
            (t[:1] in (["which"], ["what"]) or t[:2] == ["how", "do"]):
        return _skills_for(c.action, skills, how=t[:1] == ["how"])
    if t[:1] == ["where"] and c.theme is not None and c.theme.label in obs:
        return _where_is(obs.get(c.theme.label), obs)
    if c.copula and c.relation is not None and c.goal is not None and c.goal.label in obs:
        goal = obs.get(c.goal.label)
        if c.theme is not None and c.theme.label in obs:  # "is the apple on the plate?"
            held = relation_holds(obs.get(c.theme.label), c.relation, goal)
            if held is None:
                return None
            rel = _at(c.relation)
            away = _cm(obs.get(c.theme.label), goal)
            return (f"{'Yes' if held else 'No'}: the {c.theme.label} is "
                    f"{'' if held else 'not '}{rel} the {goal.label}"
                    + ("" if held else f" (their centres are {away:.0f} cm apart)") + ".")
        if c.theme is None:  # "what is on the plate?", "is there anything in the box?"
            there = [o.label for o in obs.objects if o.label != goal.label
                     and relation_holds(o, c.relation, goal)]
            rel = _at(c.relation)
            if not there:
                return f"Nothing is {rel} the {goal.label}."
            told = f"{_and(there)} {'is' if len(there) == 1 else 'are'} {rel} the {goal.label}."
            return told[0].upper() + told[1:]
    return None


def _at(relation: str) -> str:
    """Where something is, in words: "in", "on", "next to", "to the left of"."""
    return "in" if relation == "in" else relation_words(relation)


def _count(reading: Command, obs: Observation) -> str:
    kinds = [o for o in reading.objects if o.candidates or not o.known]
    said = reading.tokens[2] if len(reading.tokens) > 2 else "objects"
    if not kinds and said not in ("objects", "things", "items", "of", "are", "do", "?"):
        return f"No {said} (I can see: {', '.join(obs.labels()) or 'nothing'})."
    if not kinds:
        n = len(obs.objects)
        return f"{n} object{'s' if n != 1 else ''}: {_and(obs.labels()) or 'none'}."
    o = kinds[0]
    seen = [c for c in o.candidates if c in obs]
    noun = o.text if o.text.endswith("s") else o.text + "s"
    if not seen:
        return f"No {noun} (I can see: {', '.join(obs.labels()) or 'nothing'})."
    return f"{len(seen)}: {_and(seen)}." if len(seen) > 1 else f"One: the {seen[0]}."


def _skills_for(action: str | None, skills: list[SkillSchema], how: bool) -> str:
    able = [s for s in skills if action is not None and skill_goal(s) == action]
    if not able:
        names = ", ".join(s.skill_name for s in skills) or "none"
        return (f"None of my skills does that yet (I know: {names}); show me by demonstration "
                "and I will learn it.")
    if how:
        return " ".join(f"{s.skill_name}: {s.explanation}" for s in able)
    verb = GOAL_WORDS.get(action or "", action or "")
    names = [s.skill_name for s in able]
    if len(names) == 1:
        return f"{names[0]} {verb}."
    return f"{', '.join(names[:-1])} and {names[-1]} {verb[:-1]}."


def _where_is(o: DetectedObject, obs: Observation) -> str:
    text = (f"The {o.label} is at ({o.position[0]:.2f}, {o.position[1]:.2f}, "
            f"{o.position[2]:.2f}) m, size {o.size[0]:.3f} x {o.size[1]:.3f} x "
            f"{o.size[2]:.3f} m")
    under = [b.label for b in obs.objects if b.label != o.label and relation_holds(o, "on", b)]
    others = [b for b in obs.objects if b.label != o.label]
    if under:
        return text + f", on the {under[0]}."
    if others:
        near = min(others, key=lambda b: _cm(o, b))
        return text + f", {_cm(o, near):.0f} cm from the {near.label} (the nearest)."
    return text + "."


def _cm(a: DetectedObject, b: DetectedObject) -> float:
    """Horizontal distance between the centres (cm)."""
    return 100.0 * float(np.hypot(*(np.asarray(a.position[:2], float)
                                    - np.asarray(b.position[:2], float))))


def _and(items: list[str]) -> str:
    items = [f"the {x}" for x in items]
    if len(items) <= 1:
        return "".join(items)
    return ", ".join(items[:-1]) + " and " + items[-1]
