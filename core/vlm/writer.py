"""Deterministic schema writing from a motion summary and the scene, and its self-verification.

``write_schema`` turns what the demonstrations show (grasp, release, tilt above a container,
precise descent onto a shaft) into a :class:`~core.vlm.schema.SkillSchema`; ``verify_schema``
checks any schema (written here or by a language model) against the motion and the scene and
fixes contradictions: a "pour" without a tilt, frames not in the scene, phases out of order.
"""

from __future__ import annotations

import re

from core.perception.types import Observation
from core.vlm.motion import ROLES, MotionSummary
from core.vlm.schema import Parameter, Primitive, SkillSchema

__all__ = ["held_schema", "schema_for_action", "verify_schema", "write_schema"]

_TEXT = {
    "pick_and_place": dict(
        verbs=["pick", "place", "put", "move", "set"],
        explanation="Pick up the {0} and place it on or in the {1}.",
        goal="place", goal_desc="lower the {0} onto the {1} and open the gripper",
        pre=["the {0} is graspable and reachable", "the {1} has free space on top"],
        post=["the {0} rests on or in the {1}", "the gripper is open and empty"],
        roles=("the object to pick up", "where to place it")),
    "pick_and_pour": dict(
        verbs=["pour", "empty", "tip", "fill"],
        explanation="Pick up the {0}, carry it above the {1}, tilt it to pour its contents "
                    "into the {1}, and set it back.",
        goal="pour", goal_desc="tilt the {0} above the {1} so its contents fall in",
        pre=["the {0} is an open container holding contents", "the {1} is an open container"],
        post=["the contents of the {0} are in the {1}", "the {0} is upright again"],
        roles=("the container to pour from", "the container to pour into")),
    "insert": dict(
        verbs=["insert", "mount", "fit", "slide onto"],
        explanation="Pick up the {0} and insert it onto the shaft of the {1} with a slow, "
                    "precise vertical descent.",
        goal="insert", goal_desc="align the {0} above the shaft of the {1} and descend slowly",
        pre=["the {0} is graspable", "the shaft of the {1} is free"],
        post=["the {0} is seated on the shaft of the {1}", "the gripper is open"],
        roles=("the part to insert", "the station whose shaft receives it")),
    "pick": dict(
        verbs=["pick", "lift", "grab"],
        explanation="Pick up the {0} and hold it.",
        goal=None, goal_desc="", pre=["the {0} is graspable"], post=["the {0} is held"],
        roles=("the object to pick up",)),
}


_STOP = {"and", "the", "a", "an", "of", "to", "on", "in", "into", "onto", "with", "skill", "it"}


def _size(motion: MotionSummary, observation: Observation, label: str) -> str:
    size = motion.sizes.get(label)
    if size is None and label in observation:
        size = tuple(observation.get(label).size)
    if size is None:
        return label
    return f"{label} ({' x '.join(f'{v:.3f}' for v in size)} m)"


def held_schema(action: str, held: str, target: str, name: str,
                sizes: dict[str, str] | None = None) -> SkillSchema:
    """A schema for demonstrations that start with ``held`` already in the hand.

    Only the goal phase was shown, relative to ``target``: the skill has one frame (the goal
    role) and holding the object is its precondition, so it composes with another skill's grasp.
    """
    t = _TEXT[action]
    role = ROLES[action][1]
    h, g = held.replace("_", " "), target.replace("_", " ")
    sizes = sizes or {}
    return SkillSchema(
        skill_name=name,
        explanation=f"With the {h} already in the gripper, "
                    + t["goal_desc"].format(h, g) + ".",
        example_usage=f"{name}({role}={sizes.get(target, target)})  # holding {held}",
        preconditions=[f"the {h} is held in the gripper", *(p.format(h, g) for p in t["pre"][1:])],
        postconditions=[p.format(h, g) for p in t["post"]],
        primitive_skills=[Primitive(t["goal"], 1, role, t["goal_desc"].format(h, g))],
        parameters={role: Parameter(t["roles"][1], target)},
        object_order=[role],
        action=action,
        verbs=list(t["verbs"]),
    )


def schema_for_action(action: str, labels: list[str], name: str,
                      sizes: dict[str, str] | None = None) -> SkillSchema:
    """A schema of a known action type with its roles bound (by default) to ``labels``.

    Parameters
    ----------
    action : str
        ``pick_and_place``, ``pick_and_pour``, ``insert`` or ``pick``.
    labels : list of str
        One label per role of the action (``ROLES[action]``), in order.
    name : str
        snake_case skill name.
    sizes : dict, optional
        Label -> "label (w x h x d m)" text for the example usage.
    """
    t = _TEXT[action]
    roles = ROLES[action][: len(labels)]
    sizes = sizes or {}
    names = [lb.replace("_", " ") for lb in labels]
    fmt = (*names, *names)[:2] if len(names) > 1 else (names[0], names[0])
    prims = [Primitive("grasp", 1, roles[0], f"grasp the {fmt[0]}")]
    if t["goal"] and len(roles) > 1:
        prims.append(Primitive(t["goal"], 2, roles[1], t["goal_desc"].format(*fmt)))
    params = {r: Parameter(desc, lb)
              for r, desc, lb in zip(roles, t["roles"], labels, strict=False)}
    call = ", ".join(f"{r}={sizes.get(lb, lb)}" for r, lb in zip(roles, labels, strict=False))
    return SkillSchema(
        skill_name=name,
        explanation=t["explanation"].format(*fmt),
        example_usage=f"{name}({call})",
        preconditions=[p.format(*fmt) for p in t["pre"]],
        postconditions=[p.format(*fmt) for p in t["post"]],
        primitive_skills=prims,
        parameters=params,
        object_order=list(roles),
        action=action,
        verbs=list(t["verbs"]),
    )


def _snake(text: str) -> str:
    s = re.sub(r"[^a-z0-9]+", "_", text.lower()).strip("_")
    if not s or not s[0].isalpha():
        s = f"skill_{s}".rstrip("_")
    return s[:64]


def write_schema(motion: MotionSummary, observation: Observation,
                 name_hint: str | None = None) -> SkillSchema:
    """Write a schema from the demonstrated motion and the scene, then self-verify it.

    Raises
    ------
    ValueError
        If the motion shows no grasp (nothing to build a skill around).
    """
    if not motion.frames:
        raise ValueError("the demonstrations show no grasp: no object to build a skill around")
    if motion.held and motion.action in _TEXT and _TEXT[motion.action]["goal"]:
        target = motion.frames[0].label
        name = _snake(name_hint) if name_hint else motion.action
        sizes = {target: _size(motion, observation, target)}
        schema = held_schema(motion.action, motion.held, target, name, sizes)
        fixed, _ = verify_schema(schema, motion, observation)
        return fixed
    action = motion.action if motion.action in _TEXT else "pick"
    labels = [f.label for f in motion.frames][: len(ROLES[action])]
    if action != "pick" and len(labels) < 2:
        action = "pick"
    labels = labels[: len(ROLES[action])]
    name = _snake(name_hint) if name_hint else action
    sizes = {lb: _size(motion, observation, lb) for lb in labels}
    schema = schema_for_action(action, labels, name, sizes)
    if name_hint:
        words = {w for w in re.findall(r"[a-z]+", name_hint.lower()) if w not in _STOP}
        schema.verbs = sorted({*schema.verbs, *words})
    if action == "pick_and_place" and motion.relation == "next_to":
        schema = _beside(schema, *labels)
    fixed, _ = verify_schema(schema, motion, observation)
    return fixed


def _beside(schema: SkillSchema, obj: str, target: str) -> SkillSchema:
    """A pick-and-place schema rewritten for a release next to the target, not on it."""
    o, t = obj.replace("_", " "), target.replace("_", " ")
    d = schema.to_dict()
    d["explanation"] = f"Pick up the {o} and place it on the table next to the {t}."
    d["postconditions"] = [f"the {o} rests on the table next to the {t}",
                           "the gripper is open and empty"]
    d["preconditions"] = [f"the {o} is graspable and reachable",
                          f"there is free space beside the {t}"]
    for p in d["primitive_skills"]:
        if p["name"] == "place":
            p["description"] = f"lower the {o} beside the {t} and open the gripper"
    d["parameters"][schema.object_order[1]]["description"] = "what to place it next to"
    d["relations"] = ["next_to"]
    return SkillSchema.from_dict(d)


def verify_schema(schema: SkillSchema, motion: MotionSummary,
                  observation: Observation) -> tuple[SkillSchema, list[str]]:
    """Check ``schema`` against the motion and the scene; return the fixed schema and the fixes.

    Checks, in order: the action type agrees with the motion (a "pour" with no tilt becomes a
    place, a "place" with a tilt above a container becomes a pour, an insert without a precise
    descent becomes a place); every parameter's default object is one the motion used or one in the
    scene; primitive phases are strictly increasing in the order the motion showed them.
    """
    fixes: list[str] = []
    s = SkillSchema.from_dict(schema.to_dict())
    demo_labels = [f.label for f in motion.frames]
    scene = set(observation.labels()) | set(motion.sizes)
    if s.action in ("pick_and_pour", "insert", "pick_and_place") and \
            motion.action in ("pick_and_place", "pick_and_pour", "insert") and \
            s.action != motion.action and len(demo_labels) >= 2:
        old = s.action
        why = {"pick_and_place": "no tilt above a container and no precise descent",
               "pick_and_pour": f"a {motion.max_tilt * 57.2958:.0f} deg tilt above a container",
               "insert": "a slow precise descent onto a shaft"}[motion.action]
        name = s.skill_name
        for a, b in (("pour", "place"), ("insert", "place"), ("place", "pour")):
            if a in old and b in motion.action:
                name = name.replace(a, b)
        if name == s.skill_name and old in name:
            name = name.replace(old, motion.action)
        s = schema_for_action(motion.action, demo_labels[:2], name,
                              {lb: _size(motion, observation, lb) for lb in demo_labels[:2]})
        if motion.action == "pick_and_place" and motion.relation == "next_to":
            s = _beside(s, *demo_labels[:2])
        fixes.append(f"relabelled {old} as {motion.action}: the motion shows {why}")
    if s.relations and motion.action == "pick_and_place" and motion.relation is None:
        s = SkillSchema.from_dict({**s.to_dict(), "relations": []})
        fixes.append("dropped the relations: the motion released the object on its target")
    for role, par in s.parameters.items():
        if par.object not in scene:
            k = s.object_order.index(role)
            repl = demo_labels[k] if k < len(demo_labels) else None
            if repl is None or repl not in scene:
                repl = next((lb for lb in observation.labels()
                             if lb not in {p.object for p in s.parameters.values()}), None)
            if repl is not None:
                fixes.append(f"parameters.{role}.object {par.object!r} is not in the scene: "
                             f"set to {repl!r}")
                par.object = repl
    for k, role in enumerate(s.object_order):
        if k < len(demo_labels) and s.parameters[role].object != demo_labels[k] and \
                demo_labels[k] in scene:
            fixes.append(f"parameters.{role}.object {s.parameters[role].object!r} contradicts the "
                         f"demonstration ({demo_labels[k]!r}): fixed")
            s.parameters[role].object = demo_labels[k]
    order = {"grasp": 0, "pour": 1, "insert": 1, "place": 2, "release": 3}
    prims = sorted(s.primitive_skills, key=lambda p: (order.get(p.name, 1), p.phase))
    if [p.phase for p in prims] != list(range(1, len(prims) + 1)) or prims != s.primitive_skills:
        fixes.append("renumbered primitive phases in demonstrated order: "
                     + ", ".join(p.name for p in prims))
        prims = [Primitive(p.name, i + 1, p.frame_role, p.description)
                 for i, p in enumerate(prims)]
    s = SkillSchema.from_dict({**s.to_dict(), "primitive_skills": [p.to_dict() for p in prims]})
    return s, fixes


def repair_dict(d: dict) -> dict:
    """Make a model-written schema dict constructible: renumber phases (validation would refuse)."""
    d = dict(d)
    prims = d.get("primitive_skills")
    if isinstance(prims, list):
        d["primitive_skills"] = [{**p, "phase": i + 1} if isinstance(p, dict) else p
                                 for i, p in enumerate(prims)]
    return d
