"""The semantic gate: every backend's decision must agree with the command before anything moves.

Structure is checked by :func:`~core.vlm.reasoner.validate_match` (the skill exists, the labels
are detected). The gate checks meaning, with the same reading of the command
(:func:`core.vlm.language.parse`) and the same embeddings the embedded reasoner decides with:

1. mood: questions, hypotheticals, statements and negated commands never execute;
2. action: the command's action fits the skill's goal (its verb, or for a verb-less command the
   nearest action prototype), and its spatial relation is one the skill was demonstrated for;
3. objects: every object the command names is bound (or explained: where the object is taken
   from), nothing the command does not name is bound, the theme is the grasped role and the goal
   the goal role;
4. roles fit affordances (a pour target is a container, a place target has a top, ...).

A match or composition that fails becomes ``clarify`` with the reason (a skill that starts with
the object in the gripper, chosen for an object on the table, becomes ``no_match`` instead, so
the decision tree can compose a grasp in front of it). Non-executing decisions pass, except that
a ``no_match`` for small talk or a question becomes a ``reply``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from core.perception.types import Observation
from core.vlm.language import WHERE, Clause, Command, ObjectRef, parse, relation_words
from core.vlm.reasoner import CompositionProposal, MatchResult
from core.vlm.schema import SkillSchema
from core.vlm.semantics import (
    CHAT_MARGIN,
    IMPLIED_CONFIDENCE,
    T_ACTION,
    T_CHAT,
    action_scores,
    affordance_problems,
    fits_kind,
    narrow,
    role_kinds,
    skill_goal,
    skill_relations,
    skill_similarity,
    skill_verbs,
)

__all__ = ["Verdict", "check_composition", "check_match", "check_roles", "command_action",
           "located", "mood_problem", "nearest_action", "pick_where"]


@dataclass
class Verdict:
    """The gate's answer: ``ok``, else the reason (and a slot the answer can fill)."""

    ok: bool
    reason: str = ""
    fit: float = 1.0
    slot: dict | None = None
    gap: bool = False


def mood_problem(reading: Command) -> str | None:
    """Why a command must not execute as a whole (question, hypothetical, ...), or None."""
    if reading.mood == "question":
        return "that is a question, not a request to act"
    if reading.mood == "hypothetical":
        return "that is hypothetical or conditional, so I will not act on it"
    if reading.mood == "statement":
        return "that is a statement, not a request to act"
    if reading.negated and not reading.clauses:
        what = "; ".join(c.text() for c in reading.negated)
        return f"you asked me not to ({what})"
    return None


def command_action(reading: Command, clause: Clause) -> tuple[str | None, float, str]:
    """(action, confidence, how) the clause asks for: its verb's, else the embedding prototypes'.

    The action is None when nothing resembles an action (small talk, gibberish).
    """
    if clause.action is not None:
        return clause.action, 1.0, f"verb {clause.verb!r}"
    if clause.implied is not None:
        return clause.implied, IMPLIED_CONFIDENCE, f"no verb: {clause.relation} a goal reads " \
                                                   f"as {clause.implied}"
    scores = action_scores(reading.masked(clause))
    chat = scores.pop("chat")
    best = nearest_action(scores, clause)
    task = max(v for k, v in scores.items() if k != "observe")
    if scores[best] < T_ACTION or chat >= max(T_CHAT, scores[best]) or \
            (not clause.objects and chat + CHAT_MARGIN >= task):
        return None, scores[best], f"no action prototype fits ({best} {scores[best]:.2f})"
    return best, scores[best], f"nearest action prototype {best} ({scores[best]:.2f})"


def nearest_action(scores: dict[str, float], clause: Clause) -> str:
    """The action with the highest prototype score among those the clause's target affords
    (an insertion needs a shaft, a pour a container): "pop the apple onto the plate" is a
    place even when the insert prototypes score higher."""
    ranked = sorted((k for k in scores if k != "chat"), key=scores.get, reverse=True)
    return next((a for a in ranked if _affords(a, clause)), ranked[0])


def _affords(action: str, clause: Clause) -> bool:
    goal = clause.goal
    if goal is None or not goal.candidates or action not in ("insert", "pour"):
        return True
    return any(fits_kind(t, action, action) for t in goal.candidates)


def _named(clause: Clause) -> list[ObjectRef]:
    return [o for o in clause.objects if not o.negated]


LOCATE_MARGIN = 0.8
"""A locator picks the candidate nearest to it only when the next is at least 1/0.8 as far."""


WHERE_MARGIN = 0.03
"""A where-word picks the extreme candidate only when the next is at least 3 cm behind it."""


def pick_where(candidates: list[str], word: str, positions: dict) -> str | None:
    """The candidate a where-word picks (:data:`core.vlm.language.WHERE`): the leftmost
    (largest y), the rightmost, the farthest from the arm's base or the nearest to it (in the
    table's plane); None when two are within :data:`WHERE_MARGIN` of each other."""
    axis, sign = WHERE[word]

    def score(c: str) -> float:
        p = np.asarray(positions[c], float)
        return sign * (float(np.hypot(p[0], p[1])) if axis == 0 else float(p[1]))

    ranked = sorted(candidates, key=score, reverse=True)
    if len(ranked) > 1 and score(ranked[0]) - score(ranked[1]) < WHERE_MARGIN:
        return None
    return ranked[0]


def located(o: ObjectRef, clause: Clause, observation: Observation) -> list[str]:
    """The candidates of ``o`` left by its where-word ("the left can": :func:`pick_where`) and
    by the clause's locator: "pour the can beside the plate into the box" means the can nearest
    the plate (on the table, by centre), when it is clearly the nearest
    (:data:`LOCATE_MARGIN`); otherwise all."""
    cands = list(o.candidates)
    if len(cands) > 1 and o.where is not None and all(c in observation for c in cands):
        picked = pick_where(cands, o.where, {c: observation.get(c).position for c in cands})
        cands = [picked] if picked is not None else cands
    loc = clause.locator
    if o is not clause.theme or loc is None or loc.label is None or len(cands) < 2 or \
            loc.label not in observation or not all(c in observation for c in cands):
        return cands
    at = observation.get(loc.label).position[:2]
    d = sorted((float(np.linalg.norm(observation.get(c).position[:2] - at)), c)
               for c in cands if c != loc.label)
    if len(d) == 1 or d[0][0] <= LOCATE_MARGIN * d[1][0]:
        return [d[0][1]]
    return cands


def check_roles(clause: Clause, schema: SkillSchema, bindings: dict[str, str],
                observation: Observation) -> Verdict:
    """Objects and affordances: the named objects are the bound ones, each in its role."""
    kinds = role_kinds(schema)
    seen = ", ".join(observation.labels()) or "nothing"
    for o in _named(clause):
        if not o.candidates:
            what = "an" if o.text[:1] in "aeiou" else "a"
            return Verdict(False, f"I don't see {what} {o.text} here (I can see: {seen})",
                           slot={"type": "mention", "phrase": o.text})
    held = [r for r, k in kinds.items() if k == "held"]
    goals = [r for r, k in kinds.items() if k in ("place", "pour", "insert")]
    if clause.theme is not None and clause.theme.candidates and not held and \
            not any(c in bindings.values() for c in clause.theme.candidates):
        return Verdict(False, f"{schema.skill_name} starts with the object already in the "
                              f"gripper; the {clause.theme.text} is not held", gap=True)
    bound = set(bindings.values())
    explained = {id(o) for o in (clause.source, clause.locator) if o is not None}
    for o in _named(clause):
        if id(o) in explained:
            continue
        hit = [c for c in o.candidates if c in bound]
        if not hit:
            return Verdict(False, f"the command names the {o.text}, which the decision does "
                                  "not use", slot={"type": "mention", "phrase": o.text})
        if len(o.candidates) > 1:
            taken = {q.candidates[0] for q in _named(clause) if q is not o
                     and len(q.candidates) == 1}
            role = next(r for r, lb in bindings.items() if lb == hit[0])
            left = narrow(located(o, clause, observation), taken, kinds.get(role),
                          skill_goal(schema))
            if len(left) > 1 or not set(hit) & set(left):
                return Verdict(False, f"'{o.text}' could mean " + " or ".join(left),
                               slot={"type": "mention", "phrase": o.text,
                                     "candidates": list(left)})
    named = {c for o in _named(clause) for c in o.candidates}
    for role, label in bindings.items():
        if label not in named:
            return Verdict(False, f"the command does not name the {label.replace('_', ' ')}, "
                                  f"but the decision binds it as the {role}")
    if clause.theme is not None and clause.theme.candidates and held and \
            bindings.get(held[0]) not in clause.theme.candidates:
        return Verdict(False, f"the command moves the {clause.theme.text}, but the decision "
                              f"grasps the {str(bindings.get(held[0])).replace('_', ' ')}")
    if clause.goal is not None and clause.goal.candidates and goals and \
            bindings.get(goals[-1]) not in clause.goal.candidates:
        return Verdict(False, f"the command's target is the {clause.goal.text}, but the decision "
                              f"uses the {str(bindings.get(goals[-1])).replace('_', ' ')}")
    problems = affordance_problems(schema, bindings)
    if problems:
        return Verdict(False, "; ".join(problems))
    return Verdict(True)


def _action_fits(reading: Command, clause: Clause, goal: str, verbs: set[str],
                 relations: frozenset[str], name: str) -> Verdict:
    action, conf, how = command_action(reading, clause)
    if clause.verb is not None and clause.verb in verbs and clause.verb_class == "other":
        return Verdict(True, fit=0.9)  # a taught skill that owns its verb ("stack")
    if action is None:
        return Verdict(False, f"the command asks for no action {name} does ({how})")
    want = "place" if action == "grasp" and goal == "place" else action
    if action == "grasp" and goal in ("pour", "insert"):
        want = goal
    if want != goal:
        doing = f"to {clause.verb}" if clause.verb else f"for {action}"
        return Verdict(False, f"the command asks {doing} ({action}), but {name} does "
                              f"{goal}", fit=conf)
    if clause.relation is not None and clause.relation not in relations:
        return Verdict(False, f"{name} was demonstrated to {goal} "
                              + "/".join(relation_words(r) for r in sorted(relations))
                              + f" its target, not {relation_words(clause.relation)} it", fit=conf)
    if clause.direction is not None:
        return Verdict(False, f"{name} needs a target object, not a direction "
                              f"({clause.direction})", fit=conf)
    return Verdict(True, fit=conf)


def _single(command: str, observation: Observation) -> tuple[Command, Clause | None, str | None]:
    reading = parse(command, observation.labels())
    why = mood_problem(reading)
    if why is not None:
        return reading, None, why
    if len(reading.clauses) > 1:
        return reading, None, (f"the command has {len(reading.clauses)} steps; one decision "
                               "covers only one of them")
    if not reading.clauses:
        return reading, None, "the command asks for nothing to do"
    return reading, reading.clauses[0], None


def _clarify(result_score: float, reason: str, slot: dict | None, what: str) -> MatchResult:
    question = reason[0].upper() + reason[1:]
    if slot and slot.get("type") == "mention" and not question.endswith("?"):
        question += ". Which object do you mean?"
    elif not question.endswith("?"):
        question += ". What should I do?"
    return MatchResult("clarify", question=question, score=min(result_score, 0.5),
                       reason=f"gate: {what} rejected: {reason}", slot=slot)


def check_match(command: str, observation: Observation, skills: list[SkillSchema],
                result: MatchResult) -> MatchResult:
    """``result`` if it agrees with ``command`` (see the module docstring), else a ``clarify``
    (or ``no_match``/``reply``) naming the reason. Plans are checked step by step."""
    if result.kind == "plan":
        steps = [check_match(s.command or command, observation, skills, s) for s in result.steps]
        return MatchResult("plan", steps=steps, score=min([s.score for s in steps] or [0.0]),
                           reason=result.reason, command=result.command)
    if result.kind == "no_match":
        reading = parse(command, observation.labels())
        if reading.mood == "question" or (len(reading.clauses) == 1 and not reading.objects
                                          and command_action(reading, reading.clauses[0])[0]
                                          is None and reading.clauses[0].leading is None):
            return MatchResult("reply", text="I'm here to run skills. Tell me what to do with "
                               "the objects in view.", score=0.5,
                               reason=f"gate: no_match for a non-task ({result.reason})")
        return result
    if result.kind != "match":
        return result
    by_name = {s.skill_name: s for s in skills}
    schema = by_name.get(result.skill or "")
    if schema is None:
        return _clarify(0.0, f"unknown skill {result.skill!r}", None, "match")
    reading, clause, why = _single(command, observation)
    what = f"{schema.skill_name}({', '.join(f'{k}={v}' for k, v in result.bindings.items())})"
    if clause is None:
        return _clarify(result.score, why or "", None, what)
    v = _action_fits(reading, clause, skill_goal(schema), skill_verbs(schema),
                     skill_relations(schema), schema.skill_name)
    if v.ok:
        v2 = check_roles(clause, schema, result.bindings, observation)
        if not v2.ok:
            v2.fit = v.fit
        v = v2 if not v2.ok else v
    if not v.ok:
        if v.gap:
            return MatchResult("no_match", missing=skill_goal(schema), score=result.score,
                               reason=f"gate: {v.reason}")
        return _clarify(result.score, v.reason, v.slot, what)
    fit = v.fit
    if clause.action is None and clause.implied is None:  # a guessed action: how close
        # is the skill's own description
        sim = skill_similarity(reading.masked(clause), [schema]).get(schema.skill_name, 0.0)
        fit = min(v.fit, 0.5 + 0.5 * max(sim, 0.0))
    return MatchResult("match", skill=result.skill, bindings=dict(result.bindings),
                       score=float(min(result.score, fit)), reason=result.reason,
                       command=result.command, slot=result.slot)


def check_composition(command: str, observation: Observation, skills: list[SkillSchema],
                      proposal: CompositionProposal, schema: SkillSchema) -> Verdict:
    """Whether a composition (with its composed ``schema``) does what ``command`` asks."""
    reading, clause, why = _single(command, observation)
    if clause is None:
        return Verdict(False, why or "")
    v = _action_fits(reading, clause, skill_goal(schema), skill_verbs(schema),
                     skill_relations(schema), "the composition")
    if not v.ok:
        return v
    return check_roles(clause, schema, proposal.bindings, observation)

