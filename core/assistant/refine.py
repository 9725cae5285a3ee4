"""Incremental refinement of a learned skill: one more demonstration, or a via-point.

As in the seed authors' interactive incremental learning, a skill is not frozen once learned:

- ``/demo add SKILL`` records one more demonstration of the skill's task in the current scene
  (the human-style demonstrator headless; in the app the teaching screen opens for teleop, F6
  there asks the demonstrator), checks it
  (:func:`core.robot.demo_check.check_demonstration`) and retrains the skill on all of its
  recordings (at most :data:`~core.assistant.learn.MAX_DEMOS`: the oldest is dropped then);
- ``/move X Y Z`` drags the arm's TCP there (the hand in gravity compensation, as a person
  moves it), and ``/via SKILL PHASE`` pins the skill's trajectory to the TCP's current pose at
  ``PHASE`` for the objects where they are now (the pose is projected into every frame, so it
  moves with them: :meth:`core.tpkmp.TPKMP.with_via_point`);
- ``/undo SKILL`` puts the version before the last change back.

Each change is a new version of the skill in the library: the previous one is kept (moved to the
library's trash, whence ``/undo`` restores it), and the provenance says what changed
(``version``, ``changes``; a via-point with its frames, so a retrain keeps it).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from core.assistant.frames import skill_frames
from core.assistant.learn import MAX_DEMOS, fit_model, frame_references
from skill_library.skill import Skill

__all__ = ["COMMANDS", "add_demonstration", "add_recordings", "move_arm", "pin_via_point",
           "refine_command", "skill_task"]

COMMANDS = ("demo", "move", "via", "undo")
VIA_STD = (1e-4, 1e-3, 1e-3)
"""Std of a user's via-point: position (m), orientation (rad), gripper. A pin must hold where
the demonstrations are certain too: at 1 mm the nearby reference points of a confident phase
(the lift after a grasp, 3 mm) outweighed it and the pose missed by 5 cm."""
USAGE = {"demo": "/demo add SKILL", "move": "/move X Y Z (metres, the TCP's target)",
         "via": "/via SKILL PHASE (phase in [0, 1]; the arm's current pose)",
         "undo": "/undo SKILL"}


def skill_task(skill: Skill) -> tuple[str, dict[str, str]]:
    """The scripted task and its role -> object of a skill learned from scripted or human-style
    demonstrations (from its recordings' metadata); ValueError for a teleop-taught skill."""
    for rec in skill.recordings:
        task, roles = rec.meta.get("task"), rec.meta.get("roles")
        if task and task != "teleop" and isinstance(roles, dict):
            return str(task), {str(k): str(v) for k, v in roles.items()}
    raise ValueError(f"{skill.name} was not taught by the demonstrator (no task in its "
                     "recordings): add one by teleop in the app (/demo add NAME there)")


def _version(skill: Skill) -> int:
    return int(skill.provenance.get("version", 1))


def _save(assistant, skill: Skill, recordings: list, model, change: str, **extra) -> Skill:
    prov = {**skill.provenance, "version": _version(skill) + 1, **extra,
            "changes": [*skill.provenance.get("changes", []), change],
            "n_demos": len(recordings)}
    new = Skill(skill.name, model, skill.schema, recordings, prov)
    assistant.library.add(new, overwrite=True)
    assistant.emit("skill_added", f"**{skill.name}** version {prov['version']}: {change}",
                   skill=skill.name, version=prov["version"], change=change)
    return new


def _refit(skill: Skill, recordings: list, via_points: list[dict]):
    model = fit_model(recordings, skill.schema,
                      **dict(skill.provenance.get("hyperparameters") or {}))
    for v in via_points:
        model = _apply_via(model, v)
    return model


def _apply_via(model, v: dict):
    from core.tpkmp import Frame

    frames = {r: Frame(np.asarray(f[0], float), np.asarray(f[1], float))
              for r, f in v["frames"].items()}
    return model.with_via_point(frames, float(v["phase"]), np.asarray(v["position"], float),
                                np.asarray(v["quaternion"], float), std=VIA_STD)


def add_demonstration(assistant, name: str, style: str | None = None) -> Skill | None:
    """Record one more demonstration of skill ``name`` in the assistant's world, check it and
    retrain; returns the new version (None when the demonstration failed its check: it is saved
    under the library's ``captures/`` and not used)."""
    from core.robot.demo_check import check_demonstration
    from core.robot.demonstrator import HELD_AT_START, scripted_demo

    skill = assistant.library.load(name)
    task, roles = skill_task(skill)
    world = assistant.ensure_world()
    missing = [lb for lb in roles.values() if lb not in world.bodies]
    if missing:
        raise ValueError(f"to add a demonstration of {name} I need the {' and the '.join(missing)}"
                         f" in the scene (scene {assistant.scene_name} has "
                         f"{', '.join(world.bodies) or 'nothing'})")
    style = style or assistant.demo_style
    assistant.emit("info", f"recording one more {style}-style demonstration of **{task}** "
                   f"({', '.join(f'{k}={v}' for k, v in roles.items())})", task=task)
    captures = Path(assistant.library.root) / "captures"
    captures.mkdir(parents=True, exist_ok=True)
    k = len(list(captures.glob(f"{name}_refine_*.npz")))
    rec = scripted_demo(world, task, rng=np.random.default_rng(int(assistant._rng.integers(1e9))),
                        style=style, save_to=captures / f"{name}_refine_{k:03d}.npz", **roles)
    verdict = check_demonstration(world, rec, task, roles, held=task in HELD_AT_START)
    assistant.last_observation = None  # the demonstration moved things
    if not verdict.ok:
        assistant.emit("demo_refused", f"not used: {verdict.reason}", reason=verdict.reason)
        return None
    return add_recordings(assistant, name, [rec])


def add_recordings(assistant, name: str, recordings: list) -> Skill:
    """Retrain skill ``name`` on its recordings plus ``recordings`` (already checked, e.g. the
    teleop demonstrations the app kept) and save the result as its next version."""
    if not recordings:
        raise ValueError(f"no new demonstration of {name} to add")
    skill = assistant.library.load(name)
    recs = [*skill.recordings, *recordings]
    dropped = ""
    if len(recs) > MAX_DEMOS:
        recs = recs[-MAX_DEMOS:]
        dropped = f", the oldest dropped (a skill keeps at most {MAX_DEMOS})"
    model = _refit(skill, recs, skill.provenance.get("via_points", []))
    more = "one more demonstration" if len(recordings) == 1 else \
        f"{len(recordings)} more demonstrations"
    return _save(assistant, skill, recs, model,
                 f"retrained with {more} ({len(recs)} in all{dropped})",
                 **frame_references(recs, skill.schema))


def move_arm(assistant, target, seconds: float = 3.0) -> np.ndarray:
    """Drag the TCP to ``target`` (3,) keeping its orientation, as a person's hand moves the arm
    in gravity compensation; returns where the TCP ended (3,)."""
    from core.robot.execute import workspace_violation
    from core.robot.teach import Hand

    why = workspace_violation(np.asarray(target, float).reshape(1, 3))
    if why is not None:
        raise ValueError("I won't move the hand there: the target "
                         + why.split(": ", 1)[1].split(" (")[0])
    world = assistant.ensure_world()
    hand = Hand(world)
    hand.attach()
    try:
        hand.target_position = np.asarray(target, float).reshape(3)
        world.step(int(seconds * 1000))
    finally:
        hand.detach()
    pos = world.arm.tcp_pose()[0]
    assistant.emit("info", f"arm at ({pos[0]:.3f}, {pos[1]:.3f}, {pos[2]:.3f}) m",
                   tcp=pos.round(4).tolist())
    return pos


def pin_via_point(assistant, name: str, phase: float,
                  bindings: dict[str, str] | None = None) -> Skill:
    """Pin skill ``name`` to the arm's current TCP pose at ``phase`` for the bound objects'
    current frames (default bindings: the skill's own objects, as perceived)."""
    if not 0.0 <= phase <= 1.0:
        raise ValueError(f"the phase must be in [0, 1], not {phase}")
    skill = assistant.library.load(name)
    obs = assistant.last_observation or assistant.observe()
    if bindings is None:
        bindings = {r: skill.schema.parameters[r].object for r in skill.schema.object_order}
    lost = [lb for lb in bindings.values() if lb not in obs]
    if lost:
        raise ValueError(f"cannot place the via-point: I do not see the {', the '.join(lost)}")
    frames = skill_frames(skill, obs, bindings)
    pos, quat = assistant.ensure_world().arm.tcp_pose()
    via = {"phase": float(phase), "position": [float(x) for x in pos],
           "quaternion": [float(x) for x in quat],
           "frames": {r: [f.position.tolist(), f.quaternion.tolist()] for r, f in frames.items()}}
    model = _apply_via(skill.model, via)
    return _save(assistant, skill, list(skill.recordings), model,
                 f"via-point at phase {phase:.2f}: ({pos[0]:.3f}, {pos[1]:.3f}, {pos[2]:.3f}) m",
                 via_points=[*skill.provenance.get("via_points", []), via])


def _parse(cmd: str, args: list[str]) -> tuple:
    if cmd == "demo" and len(args) == 2 and args[0] == "add":
        return (args[1],)
    if cmd == "move" and len(args) == 3:
        return ([float(a) for a in args],)
    if cmd == "via" and len(args) == 2:
        return (args[0], float(args[1]))
    if cmd == "undo" and len(args) == 1:
        return (args[0],)
    raise ValueError


def refine_command(assistant, cmd: str, args: list[str]) -> None:
    """The slash commands of this module (``/demo add``, ``/move``, ``/via``, ``/undo``)."""
    try:
        parsed = _parse(cmd, args)
    except ValueError:
        raise ValueError(f"usage: {USAGE[cmd]}") from None
    if cmd == "demo":
        add_demonstration(assistant, *parsed)
    elif cmd == "move":
        move_arm(assistant, *parsed)
    elif cmd == "via":
        pin_via_point(assistant, *parsed)
    else:
        restored = assistant.library.restore(parsed[0])
        assistant.emit("skill_added", f"**{parsed[0]}** back to version {_version(restored)}",
                       skill=parsed[0], version=_version(restored))
