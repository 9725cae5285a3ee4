"""Preconditions checked before anything moves: before executing a skill and before teaching one.

A skill's schema says what it does to which role (``grasp`` the part, ``place`` / ``pour`` /
``insert`` at the target); the observation says where the objects are. From the two:

- every bound object is in view (teaching: every catalogue object the command names is in the
  scene);
- the part a ``grasp`` takes is graspable (the catalogue says so and its narrow side fits the
  gripper), upright, and free: not inside a container, not on a station's shaft, nothing resting
  on it;
- the goal is not already reached: the part is not already on / in the place target, a ring is
  not already seated on the insert target's shaft (nor is that shaft taken by another ring).

Each failure is one sentence that says what is wrong; each comes with offers of what to do (a
scene that has the objects, another instance that is free, reloading the layout). The checks are
geometric, on the detected boxes (``DetectedObject``: centre, size, quaternion), with tolerances
wide enough for vision's pose error (about 1 cm).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from core.objects import GRASP_OPENING, OBJECTS, base_label, model_for
from core.perception.types import DetectedObject, Observation

__all__ = ["Check", "PreconditionError", "check_execution", "check_teaching"]

Z_TOL = 0.015
"""A bottom within this of a top (m) rests on it (vision's height error is under 1 cm)."""
XY_TOL = 0.01
"""Footprints are taken this much (m) wider than the boxes."""
SHAFT_TOL = 0.006
"""A ring whose centre is within its bore radius plus this (m) of a station's axis, below the
shaft's top, is on the shaft."""
MAX_TILT = np.radians(25.0)
"""An object tilted further than this from upright cannot be taken by the top grasp."""
GOALS = ("place", "pour", "insert")


@dataclass
class Check:
    """The result of a precondition check.

    Attributes
    ----------
    problems : list of str
        One sentence each; empty when every precondition holds.
    offers : list of str
        What the user could do instead (commands in backticks).
    missing : list of str
        Labels named or bound but not in view.
    scenes : list of str
        Scenes whose layout has the missing objects.
    """

    problems: list[str] = field(default_factory=list)
    offers: list[str] = field(default_factory=list)
    missing: list[str] = field(default_factory=list)
    scenes: list[str] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return not self.problems

    def message(self, lead: str = "I can't start") -> str:
        """``lead: problem; problem.`` then ``You could: offer, or offer.``"""
        if self.ok:
            return ""
        text = f"{lead}: " + "; ".join(self.problems) + "."
        if self.offers:
            text += " You could " + ", or ".join(self.offers) + "."
        return text

    def to_dict(self) -> dict:
        return {"problems": list(self.problems), "offers": list(self.offers),
                "missing": list(self.missing), "scenes": list(self.scenes)}


class PreconditionError(ValueError):
    """A precondition does not hold; ``check`` says which and what to do."""

    def __init__(self, check: Check, lead: str = "I can't start") -> None:
        super().__init__(check.message(lead))
        self.check = check


# ---------------------------------------------------------------------- geometry
def _yaw(o: DetectedObject) -> float:
    x, y, z, w = o.quaternion
    return float(np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z)))


def _tilt(o: DetectedObject) -> float:
    x, y, _z, _w = o.quaternion
    return float(np.arccos(np.clip(1 - 2 * (x * x + y * y), -1.0, 1.0)))


def _top(o: DetectedObject) -> float:
    return float(o.position[2] + o.size[2] / 2)


def _bottom(o: DetectedObject) -> float:
    return float(o.position[2] - o.size[2] / 2)


def _local_xy(p: np.ndarray, of: DetectedObject) -> np.ndarray:
    """A point's (x, y) in ``of``'s frame."""
    c, s = np.cos(_yaw(of)), np.sin(_yaw(of))
    d = np.asarray(p, float)[:2] - of.position[:2]
    return np.array([c * d[0] + s * d[1], -s * d[0] + c * d[1]])


def _over(p: np.ndarray, of: DetectedObject, inset: float = 0.0) -> bool:
    """Whether the point ``p`` lies above ``of``'s footprint (shrunk by ``inset``)."""
    local = _local_xy(p, of)
    half = np.asarray(of.size[:2], float) / 2 - inset
    if model_for(of.label).shape in ("cylinder", "open_cylinder", "station", "ring", "sphere"):
        return float(np.hypot(*local)) <= half[0] + XY_TOL
    return bool(np.all(np.abs(local) <= half + XY_TOL))


def rests_on(a: DetectedObject, b: DetectedObject) -> bool:
    """``a``'s bottom is at ``b``'s top and its centre above ``b``'s footprint."""
    return abs(_bottom(a) - _top(b)) <= Z_TOL and _over(a.position, b)


def inside(a: DetectedObject, c: DetectedObject) -> bool:
    """``a`` sits in the open container ``c``: centre within its walls, bottom below its rim."""
    m = model_for(c.label)
    if not m.container:
        return False
    return (_over(a.position, c, inset=m.params.get("wall", 0.004))
            and _bottom(a) < _top(c) - 0.005 and a.position[2] > _bottom(c))


def on_shaft(ring: DetectedObject, station: DetectedObject) -> bool:
    """The ring's bore is around the station's shaft (below the shaft's top)."""
    rm, sm = model_for(ring.label), model_for(station.label)
    if rm.shape != "ring" or sm.shape != "station":
        return False
    offset = float(np.hypot(*_local_xy(ring.position, station)))
    return offset <= rm.params["inner_radius"] + SHAFT_TOL and _bottom(ring) < _top(station)


def _grasp_problem(label: str) -> str | None:
    m = model_for(label)
    if not m.graspable:
        return f"the `{label}` cannot be grasped (it is not something the gripper can take)"
    rim = m.shape == "open_cylinder"
    if m.size[0] > GRASP_OPENING and not rim:
        return (f"the `{label}` cannot be grasped: its narrow side is {m.size[0] * 1000:.0f} mm "
                f"and the gripper takes at most {GRASP_OPENING * 1000:.0f} mm")
    return None


def _state(part: DetectedObject, objects: list[DetectedObject]) -> str | None:
    """Why ``part`` is not free to be grasped (None if it is)."""
    for o in objects:
        if o.label == part.label:
            continue
        if on_shaft(part, o):
            return f"the `{part.label}` is on the shaft of the `{o.label}`"
        if inside(part, o):
            return f"the `{part.label}` is inside the `{o.label}`"
    for o in objects:
        if o.label != part.label and rests_on(o, part):
            return f"the `{o.label}` rests on top of the `{part.label}`"
    if model_for(part.label).symmetry != "full" and _tilt(part) > MAX_TILT:
        return f"the `{part.label}` is tipped over ({np.degrees(_tilt(part)):.0f} deg from upright)"
    return None


def _free_alternatives(part: DetectedObject, objects: list[DetectedObject]) -> list[str]:
    """Other instances of the part's type that are free to be grasped."""
    base = base_label(part.label)
    return [o.label for o in objects if o.label != part.label and base_label(o.label) == base
            and _state(o, objects) is None]


def _reload(scene: str | None, labels: list[str]) -> str | None:
    """Reloading a named scene resets its layout; a scene file would come back the same, so
    then a named scene with these objects is offered."""
    from core.robot.scenes import SCENES, scenes_with

    if scene in SCENES:
        return f"reload the layout with `/scene {scene}`"
    fresh = scenes_with(labels)
    return f"start from a fresh layout with `/scene {fresh[0]}`" if fresh else None


# ---------------------------------------------------------------------- checks
def check_execution(schema, bindings: dict[str, str], observation: Observation,
                    scene: str | None = None) -> Check:
    """Whether ``schema``'s skill can start with ``bindings`` (role -> label) in ``observation``.

    Parameters
    ----------
    schema : core.vlm.schema.SkillSchema
    bindings : dict of str to str
    observation : Observation
    scene : str, optional
        The current scene name, for the "reload the layout" offer.
    """
    from core.robot.scenes import scenes_with

    out = Check()
    objects = list(observation.objects)
    seen = {o.label: o for o in objects}
    missing = [label for label in dict.fromkeys(bindings.values()) if label not in seen]
    if missing:
        out.missing = missing
        out.scenes = scenes_with(missing)
        out.problems.append(_not_here(missing, scene, objects))
        if out.scenes:
            out.offers.append(f"load a scene that has {_them(missing)} ("
                              + " or ".join(f"`/scene {x}`" for x in out.scenes[:2]) + ")")
        return out
    phases = schema.phases()
    grasp_role = schema.role_of("grasp")
    goal = next((p for p in reversed(phases) if p in GOALS), None)
    goal_role = schema.role_of(goal) if goal else None
    part = seen.get(bindings.get(grasp_role, "")) if grasp_role else None
    target = seen.get(bindings.get(goal_role, "")) if goal_role else None
    done = False
    if part is not None:
        why = _grasp_problem(part.label)
        if why is None and target is not None and target.label != part.label:
            if goal == "insert" and on_shaft(part, target):
                why, done = f"the `{part.label}` is already seated on the `{target.label}`", True
            elif goal == "place" and (rests_on(part, target) or inside(part, target)):
                where = "in" if inside(part, target) else "on"
                why, done = f"the `{part.label}` is already {where} the `{target.label}`", True
        if why is None:
            why = _state(part, objects)
        if why is not None:
            out.problems.append(why)
            others = _free_alternatives(part, objects)
            out.offers += [f"use the `{o}` instead" for o in others[:2]]
    if goal == "insert" and target is not None:
        rings = [o for o in objects if (part is None or o.label != part.label)
                 and on_shaft(o, target)]
        if rings and part is None:
            out.problems.append(f"the `{rings[0].label}` is already seated on the "
                                f"`{target.label}`")
            done = True
        elif rings:
            out.problems.append(f"the shaft of the `{target.label}` is taken by the "
                                f"`{rings[0].label}`")
    if out.problems:
        reload = _reload(scene, list(bindings.values()))
        if reload:
            out.offers.append(reload)
        if done:
            out.problems[-1] += " (the command's goal already holds)"
    return out


def check_teaching(command: str, observation: Observation, scene: str | None = None) -> Check:
    """Whether a skill for ``command`` can be demonstrated here: every catalogue object the
    command names is in view. The check offers the scenes that have them."""
    from core.robot.scenes import scenes_with
    from core.vlm.grounding import parse_command

    objects = list(observation.objects)
    here = parse_command(command, observation.labels())
    anywhere = parse_command(command, sorted(OBJECTS))
    spans = {(m.start, m.end): m for m in anywhere.mentions}
    missing: list[str] = []
    for m in here.mentions:
        if m.known and not m.candidates:
            full = spans.get((m.start, m.end))
            names = full.candidates if full is not None else []
            missing.append(names[0] if names else m.text.replace(" ", "_"))
    out = Check()
    if missing:
        missing = list(dict.fromkeys(missing))
        out.missing = missing
        out.scenes = scenes_with([x for x in missing if base_label(x) in OBJECTS])
        out.problems.append(_not_here(missing, scene, objects))
        if out.scenes:
            out.offers.append(f"switch to a scene that has {_them(missing)} ("
                              + " or ".join(f"`/scene {x}`" for x in out.scenes[:2])
                              + ") and ask again")
        if not out.scenes:
            out.offers.append("name objects that are on the table")
    return out


def _them(labels: list[str]) -> str:
    return "it" if len(labels) == 1 else "them"


def _not_here(missing: list[str], scene: str | None, objects: list[DetectedObject]) -> str:
    names = " and ".join(f"the `{x}`" for x in missing)
    verb = "is" if len(missing) == 1 else "are"
    where = f"scene {scene}" if scene else "the scene"
    has = ", ".join(o.label for o in objects) or "nothing"
    return f"{names} {verb} not in {where} (it has {has})"
