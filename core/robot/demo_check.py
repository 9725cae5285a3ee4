"""Is a recorded demonstration a demonstration of the task? Checked right after it was given.

A person teaching by dragging the arm can miss: close the gripper beside the object, drop it on
the way, leave it beside the target, press the hand into the table. A demonstration that does
not show the task would teach the wrong thing, so each one is checked against what it was meant
to show before it is kept: the gripper closed on the object the command names and carried it,
the object ended where the task puts it (judged by the physics checks of
:mod:`core.robot.checks`), and no contact force went past the executor's safety limits. The
verdict names the first thing that is wrong, in words the teacher can act on.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from core.objects import GRIPPER_CLOSED, model_for
from core.robot import checks
from core.robot.recording import Recording
from core.robot.world import World

__all__ = ["DemoCheck", "check_demonstration"]

CLOSE_REACH = 0.02
"""The gripper closed *on* an object when the TCP was within the object's bounding radius plus
this (m) of its centre at that moment."""
CARRIED = 0.03
"""A carried object ended at least this far (m) from where it started."""
_GOALS = {"pick_and_place": ("pick", "place"), "pick_and_pour": ("source", "target"),
          "insert": ("ring", "station"), "pick_and_insert": ("ring", "station"),
          "pick": ("pick", None)}


@dataclass(frozen=True)
class DemoCheck:
    """``ok`` and, when not, ``reason`` (what went wrong, for the teacher)."""

    ok: bool
    reason: str

    def __bool__(self) -> bool:
        return self.ok


def _closings(rec: Recording) -> list[int]:
    g = np.asarray(rec.gripper, float)
    closing = (g[:-1] > GRIPPER_CLOSED) & (g[1:] <= GRIPPER_CLOSED)
    return [int(i) + 1 for i in np.flatnonzero(closing)]


def _any_task(world: World, rec: Recording) -> DemoCheck:
    """Without a task to check against: the demonstration did something with some object (the
    gripper closed on one and it moved) and stayed within the safety limits."""
    if rec.meta.get("safety"):
        return DemoCheck(False, f"a contact went past the safety limit ({rec.meta['safety']})")
    closes = _closings(rec)
    if not closes:
        return DemoCheck(False, "the gripper never closed: nothing was grasped")
    start = {o["label"]: np.asarray(o["position"], float) for o in rec.objects}
    moved = [lb for lb in start if lb in world.bodies
             and float(np.linalg.norm(world.object_pose(lb)[0] - start[lb])) >= CARRIED]
    if not moved:
        return DemoCheck(False, "no object was moved: the gripper closed on nothing")
    return DemoCheck(True, f"moved the {', the '.join(moved)}")


def check_demonstration(world: World, rec: Recording, task: str | None, roles: dict[str, str],
                        held: bool = False) -> DemoCheck:
    """Check ``rec`` (just recorded in ``world``, which is still in its final state).

    Parameters
    ----------
    world : World
        The world the demonstration was given in, as it ended.
    rec : Recording
    task : str or None
        A scripted task name (``pick_and_place``, ``pick_and_pour``, ``insert``,
        ``pick_and_insert``, ``pick``), the skill being taught; anything else (e.g. None, a
        teleop demonstration without a request) only checks that some object was grasped and
        moved within the safety limits.
    roles : dict of str to str
        The task's role -> object label (the objects the command names).
    held : bool
        The object was put in the hand before recording (no grasp to see).

    Returns
    -------
    DemoCheck
    """
    if task not in _GOALS:
        return _any_task(world, rec)
    first, second = _GOALS[task]
    obj, target = roles.get(first), roles.get(second) if second else None
    safety = rec.meta.get("safety")
    if safety:
        return DemoCheck(False, f"a contact went past the safety limit ({safety}); the arm "
                                "would stop there if it repeated this")
    start = {o["label"]: np.asarray(o["position"], float) for o in rec.objects}
    if obj not in start or (target is not None and target not in start):
        missing = [lb for lb in (obj, target) if lb is not None and lb not in start]
        return DemoCheck(False, f"{' and '.join(missing)} not in the scene of the demonstration")
    if not held:
        closes = _closings(rec)
        if not closes:
            return DemoCheck(False, f"the gripper never closed (the {obj} was not grasped)")
        reach = 0.5 * float(np.linalg.norm(model_for(obj).size)) + CLOSE_REACH
        dist = [float(np.linalg.norm(rec.position[i] - start[obj])) for i in closes]
        if min(dist) > reach:
            near = min(start, key=lambda lb: float(np.linalg.norm(
                rec.position[closes[int(np.argmin(dist))]] - start[lb])))
            where = f" (nearest: the {near})" if near != obj else ""
            return DemoCheck(False, f"the gripper never closed near the {obj}: it closed "
                                    f"{100 * min(dist):.0f} cm from it{where}")
        moved = float(np.linalg.norm(world.object_pose(obj)[0] - start[obj]))
        if moved < CARRIED:
            return DemoCheck(False, f"the {obj} was not carried: it moved {100 * moved:.0f} cm")
    if task == "pick":
        c = checks.grasped(world, obj)
        return DemoCheck(c.ok, "ok" if c.ok else f"the {obj} is not held at the end: {c.reason}")
    if task == "pick_and_place":
        c = checks.placed_on(world, obj, target)
        return DemoCheck(c.ok, "ok" if c.ok else f"the {obj} did not end on the {target}: "
                                                 f"{c.reason}")
    if task == "pick_and_pour":
        c = checks.poured(world, obj, target)
        return DemoCheck(c.ok, "ok" if c.ok else f"the pour missed the {target}: {c.reason}")
    c = checks.inserted(world, obj, target)
    return DemoCheck(c.ok, "ok" if c.ok else f"the {obj} is not seated on the {target}: "
                                             f"{c.reason}")
