"""What a skill does, what its roles need of an object, and how close a command is to an action.

Shared by the embedded reasoner (to decide) and the semantic gate (to check any backend's
decision), so both read skills the same way:

- a skill's *goal* is its last goal phase (``place``, ``pour``, ``insert``; ``grasp`` if none),
  its *relations* the spatial relations it was demonstrated for (a pick-and-place puts an object
  on or in its target; not under, behind or next to it);
- each role needs affordances of the object bound to it (:mod:`core.objects.affordances`): the
  grasped object ``graspable`` (and a ``container`` to pour from, a ``ring`` to insert), a pour
  target a ``container``, a place target a ``flat_top`` or a ``container``, an insert target a
  ``shaft``;
- action similarity is the cosine, in all-MiniLM-L6-v2's space, between the command with its
  object phrases masked and short prototype sentences per action.
"""

from __future__ import annotations

import numpy as np

from core.objects import OBJECTS, base_label, has_affordance
from core.vlm.schema import SkillSchema

__all__ = [
    "CHAT_MARGIN",
    "GOALS",
    "IMPLIED_CONFIDENCE",
    "PROTOTYPES",
    "T_ACTION",
    "T_CHAT",
    "action_scores",
    "affordance_problems",
    "embed",
    "fits_kind",
    "narrow",
    "role_kinds",
    "skill_goal",
    "skill_relations",
    "skill_similarity",
    "skill_verbs",
]

GOALS = ("place", "pour", "insert", "grasp")
"""The goal phases the seed phases cover (anything else is a capability no skill has)."""

T_ACTION = 0.42
"""Minimum cosine between a verb-less command and an action prototype to take that action.

Calibrated on all-MiniLM-L6-v2: paraphrases with verbs no table knows score 0.64-0.84 against
their action ("plonk the apple on the plate" 0.68, "the apple belongs on the plate" 0.76), while
commands no prototype describes score 0.19-0.38 ("bake a cake" 0.38, random letters 0.19)."""
IMPLIED_CONFIDENCE = 0.7
"""Confidence of an action read from a verbless clause's structure ("ring on the peg please":
a thing, a spatial relation, a goal; :attr:`core.vlm.language.Clause.implied`): above the
session's confirmation threshold (0.6), below a known verb's 0.9."""
T_CHAT = 0.45
"""Minimum cosine to a small-talk prototype for a command without verbs to be small talk."""
CHAT_MARGIN = 0.15
"""A verb-less command without a detected object is small talk when its chat similarity is
within this margin of its best action similarity."""

DEFAULT_RELATIONS: dict[str, frozenset[str]] = {
    "place": frozenset({"on", "in", "over", "to"}),
    "pour": frozenset({"in", "on", "over", "to"}),
    "insert": frozenset({"on", "in", "over", "to"}),
    "grasp": frozenset(),
}
"""Relations a skill covers when its schema names none: what its goal phase does."""

PROTOTYPES: dict[str, tuple[str, ...]] = {
    "place": ("pick up the object and place it on the object", "put the object on the object",
              "move the object onto the object", "set the object down on the object",
              "transfer the object to the object", "bring the object over to the object",
              "drop the object into the object", "relocate the object next to the object"),
    "pour": ("pour the object into the object", "empty the contents of the object into the object",
             "tip the object over the object so its contents fall in",
             "fill the object with the contents of the object", "decant the object"),
    "insert": ("insert the object onto the object", "mount the object on the shaft of the object",
               "fit the object over the peg", "slide the object onto the shaft",
               "thread the ring onto the post"),
    "stack": ("stack the object on top of the object", "pile the objects up"),
    "wipe": ("wipe the object clean", "clean the surface of the object with a cloth"),
    "open": ("open the object", "take the lid off the object"),
    "close": ("close the object", "put the lid back on the object"),
    "screw": ("screw the cap onto the object", "unscrew the lid of the object"),
    "push": ("push the object across the table", "slide the object to the side"),
    "pull": ("pull the object towards you", "drag the object"),
    "cut": ("cut the object into pieces", "slice the object"),
    "throw": ("throw the object", "toss the object away"),
    "shake": ("shake the object",), "stir": ("stir the contents of the object",),
    "rotate": ("rotate the object", "turn the object upside down", "flip the object over"),
    "hand over": ("hand me the object", "give the object to me"),
    "squeeze": ("squeeze the object",), "fold": ("fold the towel",),
    "observe": ("look at the object", "take a picture of the object on the object",
                "count the objects on the object", "think about the object",
                "describe the object on the object", "admire the object", "smell the object",
                "watch the object on the object", "paint a picture of the object",
                "sing a song about the object", "eat the object"),
    "chat": ("hello", "hi there, how are you doing?", "thank you very much", "good job, well done",
             "what can you do?", "which skills do you know?", "who are you?", "goodbye",
             "what do you see on the table?", "help", "nice to meet you", "tell me a joke",
             "my name is Sam", "the weather is nice today", "I am tired", "I like that",
             "that is interesting", "never mind"),
}
"""Action name -> prototype sentences (objects written as 'the object'). ``observe`` collects
what involves the objects without moving them (looking, counting, describing): a verb-less
command nearest to it is no manipulation at all, whatever its prepositions say."""

_CACHE: dict[str, np.ndarray] = {}


def embed(texts: list[str]) -> np.ndarray:
    """Unit-norm sentence embeddings (all-MiniLM-L6-v2, numpy), cached per text; (n, 384)."""
    todo = [t for t in dict.fromkeys(texts) if t not in _CACHE]
    if todo:
        from core.vlm.minilm import load

        for t, v in zip(todo, load().encode(todo), strict=True):
            _CACHE[t] = v
    return np.stack([_CACHE[t] for t in texts]) if texts else np.zeros((0, 384), np.float32)


def action_scores(masked: str) -> dict[str, float]:
    """Max cosine of ``masked`` (a command with objects masked) to each action's prototypes."""
    names = list(PROTOTYPES)
    sents = [s for n in names for s in PROTOTYPES[n]]
    e = embed([masked, *sents])
    sims = e[1:] @ e[0]
    out, k = {}, 0
    for n in names:
        m = len(PROTOTYPES[n])
        out[n] = float(sims[k:k + m].max())
        k += m
    return out


def skill_similarity(command: str, skills: list[SkillSchema]) -> dict[str, float]:
    """Cosine of ``command`` with each skill's explanation and example usage (the larger)."""
    if not skills:
        return {}
    texts = [t for s in skills for t in (s.explanation, s.example_usage.replace("_", " "))]
    e = embed([command, *texts])
    sims = e[1:] @ e[0]
    return {s.skill_name: float(max(sims[2 * i], sims[2 * i + 1])) for i, s in enumerate(skills)}


# ---------------------------------------------------------------------- skills
def skill_goal(schema: SkillSchema) -> str:
    """The skill's goal phase: its last ``place``, ``pour`` or ``insert`` (``grasp`` if none)."""
    for name in reversed(schema.phases()):
        if name in ("place", "pour", "insert"):
            return name
    return "grasp"


def skill_relations(schema: SkillSchema) -> frozenset[str]:
    """The spatial relations the skill was demonstrated for (its schema's, else its goal's)."""
    own = getattr(schema, "relations", None)
    if own:
        return frozenset(own)
    return DEFAULT_RELATIONS.get(skill_goal(schema), frozenset())


def skill_verbs(schema: SkillSchema) -> set[str]:
    """Verbs that name this skill: its schema's verbs and the verbs in its name
    (``stack_can`` owns "stack"; "can" is no verb)."""
    from core.vlm.language import OTHER_ACTIONS, VERB_CLASS

    words = set(schema.verbs) | set(schema.skill_name.split("_"))
    return {w for w in words if w in VERB_CLASS or w in OTHER_ACTIONS}


def role_kinds(schema: SkillSchema) -> dict[str, str]:
    """Role -> what the object bound to it does: ``held`` (grasped), ``place``, ``pour`` or
    ``insert`` target (first primitive naming the role wins; a grasp is ``held``)."""
    out: dict[str, str] = {}
    for p in schema.primitive_skills:
        if p.frame_role in out:
            continue
        if p.name == "grasp":
            out[p.frame_role] = "held"
        elif p.name in ("place", "pour", "insert"):
            out[p.frame_role] = p.name
    for role in schema.roles:
        out.setdefault(role, "other")
    return out


def _catalogued(label: str) -> bool:
    return base_label(label) in OBJECTS


def _name(label: str) -> str:
    return f"the {label.replace('_', ' ')}"


def affordance_problems(schema: SkillSchema, bindings: dict[str, str]) -> list[str]:
    """Why the bound objects cannot play their roles (empty if they can).

    Parameters
    ----------
    schema : SkillSchema
    bindings : dict of str to str
        Role -> detected label.
    """
    kinds = role_kinds(schema)
    goal = skill_goal(schema)
    on_top = bool(skill_relations(schema) & {"on", "in", "over"})
    out = []
    for role, label in bindings.items():
        kind = kinds.get(role, "other")
        what = _name(label)
        if not _catalogued(label):
            if kind != "other":
                out.append(f"I don't know what {what} affords, so I can't use it as the {role}")
            continue
        if kind == "held":
            if not has_affordance(label, "graspable"):
                out.append(f"I can't pick up {what} (it is not graspable)")
            elif goal == "pour" and not has_affordance(label, "container"):
                out.append(f"{what} is not a container: there is nothing to pour out of it")
            elif goal == "insert" and not has_affordance(label, "ring"):
                out.append(f"{what} has no bore to fit over a shaft")
        elif kind == "pour" and not has_affordance(label, "container"):
            out.append(f"{what} is not a container: nothing can be poured into it")
        elif kind == "insert" and not has_affordance(label, "shaft"):
            out.append(f"{what} has no shaft to insert onto")
        elif kind == "place" and on_top and not (has_affordance(label, "flat_top")
                                                 or has_affordance(label, "container")):
            out.append(f"{what} has no top to put anything on")
    return out


def fits_kind(label: str, kind: str, goal: str) -> bool:
    """Whether ``label`` can play a role of ``kind`` (see :func:`role_kinds`) in a ``goal``
    skill (the affordance rules of :func:`affordance_problems`)."""
    if not _catalogued(label):
        return kind == "other"
    if kind == "held":
        ok = has_affordance(label, "graspable")
        if goal == "pour":
            ok = ok and has_affordance(label, "container")
        if goal == "insert":
            ok = ok and has_affordance(label, "ring")
        return ok
    if kind == "pour":
        return has_affordance(label, "container")
    if kind == "insert":
        return has_affordance(label, "shaft")
    if kind == "place":
        return has_affordance(label, "flat_top") or has_affordance(label, "container")
    return True


def narrow(candidates: list[str], taken: set[str], kind: str | None = None,
           goal: str = "place") -> list[str]:
    """The candidates of an ambiguous phrase that remain: not named by another phrase
    (``taken``), and, when that leaves several, those that can play the role ``kind``."""
    left = [c for c in candidates if c not in taken] or list(candidates)
    if len(left) > 1 and kind is not None:
        fit = [c for c in left if fits_kind(c, kind, goal)]
        left = fit or left
    return left
