"""One trial: build a fresh World, perceive, predict the skill's trajectory, execute, judge.

Everything a trial needs is in its JSON-able spec, so trials run in any process: the skill is
loaded from a library directory (trained once by the parent), the scene is rebuilt from its name,
seed and pinned poses. Success is decided only by the physics checks of :mod:`core.robot.checks`.
"""

from __future__ import annotations

import time
import traceback

import numpy as np

__all__ = ["perceive", "placed", "run_trial", "train_skill"]


def perceive(world, mode: str, cameras: int = 1):
    """Observation of ``world``: ``vision`` (rendered cameras), ``manual`` (the simulator's poses
    entered as a scene would be by hand), ``truth`` or ``truth_raw`` (orientations not reduced by
    the objects' symmetry, as a marker-based pose would give)."""
    from core.perception import Perception

    if mode == "manual":
        return Perception(mode="manual").observe(objects=world.objects_truth())
    if mode == "truth_raw":  # the simulator's orientation as is, not reduced by symmetry
        return Perception(mode="truth", canonical_truth=False).observe(world=world)
    return Perception(mode=mode, cameras=cameras).observe(world=world)


def placed(world, obj: str, target: str):
    """Released ``obj`` rests on or in ``target``.

    Either :func:`core.robot.checks.placed_on` holds, or (open containers, the station's base)
    the object's centre is inside the target's footprint, it touches the target and not the
    table, and no part of the arm touches it.
    """
    from core.objects import model_for
    from core.robot import checks
    from core.robot.control import quat_to_rot

    on = checks.placed_on(world, obj, target)
    tm = model_for(target)
    if on.ok:
        return on
    pos, _ = world.object_pose(obj)
    tpos, tquat = world.object_pose(target)
    local = quat_to_rot(tquat).T @ (pos - tpos)
    if tm.shape == "open_cylinder":
        inside = float(np.hypot(local[0], local[1])) <= tm.size[0] / 2
    else:
        inside = abs(local[0]) <= tm.size[0] / 2 and abs(local[1]) <= tm.size[1] / 2
    touch = checks._touching(world, world.bodies[obj])
    released = not any(k == "finger" or k.startswith("panda") for k in touch)
    resting = target in touch and "table" not in touch
    ok = bool(inside and released and resting)
    return checks.CheckResult(ok, f"{obj} in {target}: offset ({local[0] * 1000:.0f}, "
                                  f"{local[1] * 1000:.0f}) mm from its axis, touching "
                                  f"{sorted(touch) or 'nothing'}")


def _pose_errors(world, observation, labels: list[str]) -> dict[str, dict]:
    """Distance (mm) between the perceived and the true position of each bound object."""
    out = {}
    for label in labels:
        if label not in observation:
            continue
        det = observation.get(label)
        pos, _ = world.object_pose(label)
        out[label] = {"position_mm": round(float(np.linalg.norm(det.position - pos)) * 1000, 2)}
    return out


def run_trial(spec: dict) -> dict:
    """Run one trial from its spec and return its record (never raises).

    Parameters
    ----------
    spec : dict
        ``suite``, ``group``, ``index``, ``seed``, ``library`` (directory), ``skill`` (name),
        ``scene`` (scene name), ``scene_kwargs`` (roles, pinned ``label: [x, y, yaw]``),
        ``bindings`` (role -> label), ``perception`` (``vision``/``manual``/``truth``),
        ``cameras``, ``symmetric`` (frame choice), ``check`` (``judge`` or ``placed``),
        ``config`` (what varies, recorded as is).

    Returns
    -------
    dict
        The spec's identifying fields plus ``decision``, ``success``, ``reason``, ``execution``
        (safety and tracking numbers), ``perception_error`` and ``wall_time``.
    """
    t0 = time.perf_counter()
    rec = {k: spec.get(k) for k in ("suite", "group", "index", "seed", "skill", "bindings",
                                    "perception", "cameras", "symmetric", "config")}
    rec["decision"] = spec.get("decision", "match")
    try:
        rec.update(_flow(spec) if spec.get("kind") == "flow" else _execute(spec))
    except Exception as exc:  # a crash is a failed trial with its reason, never a lost one
        rec.update(success=False, reason=f"error: {type(exc).__name__}: {exc}",
                   traceback=traceback.format_exc(limit=4))
    rec["wall_time"] = round(time.perf_counter() - t0, 2)
    return rec


def _flow(spec: dict) -> dict:
    """The Fig. 1 chat flow through :class:`core.assistant.session.Assistant`: ``spec["lines"]``
    are typed in turn; the outcome is the physics verdict of the last ``outcome`` event."""
    from core.assistant.session import Assistant

    assistant = Assistant(library=spec["library"], scene=spec["scene"], seed=spec["seed"],
                          perception=spec.get("perception", "truth"))
    events = []
    try:
        for line in spec["lines"]:
            events += [{"line": line, "kind": e.kind, "message": e.message[:300]}
                       for e in assistant.handle(line)]
    finally:
        assistant.close()
    outcome = assistant.last_outcome or {}
    decisions = [e["message"] for e in events if e["kind"] == "decision"]
    errors = [e["message"] for e in events if e["kind"] == "error"]
    reason = outcome.get("reason") or (f"error: {errors[0]}" if errors else "no execution")
    return {"success": bool(outcome.get("success", False)), "reason": reason,
            "events": events, "decisions": decisions,
            "kinds": [e["kind"] for e in events]}


def _execute(spec: dict) -> dict:
    from core.assistant.frames import skill_frames
    from core.assistant.session import judge
    from core.robot.execute import execute_trajectory
    from core.robot.scenes import make_scene
    from core.robot.world import World
    from skill_library.library import SkillLibrary

    skill = SkillLibrary(spec["library"]).load(spec["skill"])
    kwargs = {k: (tuple(v) if isinstance(v, list) else v)
              for k, v in spec.get("scene_kwargs", {}).items()}
    scene = make_scene(spec["scene"], seed=spec["seed"], **kwargs)
    bindings = dict(spec["bindings"])
    with World(seed=int(spec["seed"])) as world:
        world.load_scene(scene)
        truth = {o["label"]: o for o in world.objects_truth()}
        obs = perceive(world, spec.get("perception", "truth"), int(spec.get("cameras", 1)))
        out: dict = {"truth": {lb: {"position": [round(x, 4) for x in o["position"]],
                                    "quaternion": [round(x, 4) for x in o["quaternion"]]}
                               for lb, o in truth.items()},
                     "perception_error": _pose_errors(world, obs, list(bindings.values()))}
        lost = [lb for lb in bindings.values() if lb not in obs]
        if lost:
            return {**out, "success": False,
                    "reason": f"not detected: {', '.join(lost)} (saw {', '.join(obs.labels())})"}
        frames = skill_frames(skill, obs, bindings, symmetric=bool(spec.get("symmetric", True)))
        out["frame_yaw_deg"] = {role: round(float(np.degrees(2 * np.arctan2(
            f.quaternion[2], f.quaternion[3]))), 1) for role, f in frames.items()}
        T = max(100, int(skill.duration * 50))
        traj = skill.model.predict(frames, np.linspace(0.0, 1.0, T))
        res = execute_trajectory(world, traj.phase * traj.duration, traj.position,
                                 traj.quaternion, traj.gripper)
        out["execution"] = {"ok": bool(res.ok), "reason": res.reason,
                            "tracking_error_max_mm": round(res.tracking_error_max * 1000, 1),
                            "max_contact_force": round(res.max_contact_force, 1),
                            "duration": round(res.duration, 2),
                            "slowest_rate": round(res.slowest_rate, 2)}
        if spec.get("check") == "placed":
            roles = list(bindings)
            if not res.ok:
                return {**out, "success": False, "reason": f"execution stopped: {res.reason}"}
            c = placed(world, bindings[roles[0]], bindings[roles[-1]])
            return {**out, "success": bool(c.ok), "reason": c.reason}
        verdict = judge(world, skill, bindings, res)
        return {**out, "success": bool(verdict["success"]), "reason": verdict["reason"],
                "goal": verdict["goal"]}


def train_skill(job: dict) -> dict:
    """Record scripted demonstrations and learn one skill into its own library directory.

    Parameters
    ----------
    job : dict
        ``library`` (directory), ``task`` (scripted task), ``roles`` (role -> object),
        ``n`` (demonstrations), ``seed``, ``name`` (name hint).

    Returns
    -------
    dict
        ``name`` (the learned skill's name, None if training failed), ``frames``, ``objects``,
        ``schema_source``, ``job``, ``wall_time`` and, on failure, ``error``.
    """

    t0 = time.perf_counter()
    try:
        return _train(job, t0)
    except Exception as exc:  # e.g. an object the demonstrator cannot grasp: the trials say so
        return {"name": None, "frames": [], "objects": {}, "schema_source": None, "job": job,
                "error": f"{type(exc).__name__}: {exc}",
                "wall_time": round(time.perf_counter() - t0, 2)}


def _train(job: dict, t0: float) -> dict:
    from core.assistant.learn import learn_skill
    from core.robot.demonstrator import HELD_AT_START, demonstration_set
    from core.vlm.reasoner import make_reasoner
    from skill_library.library import SkillLibrary

    lib = SkillLibrary.init(job["library"], empty=True)
    if job["name"] in lib:
        skill = lib.load(job["name"])
        recs = skill.recordings
    else:
        recs = demonstration_set(job["task"], n=int(job["n"]), seed=int(job["seed"]),
                                 **job["roles"])
        skill = learn_skill(recs, lib, make_reasoner("embedded"), name_hint=job["name"],
                            scene=f"scripted:{job['task']}")
    source = skill.provenance.get("schema_source", "reasoner")
    expected = len(job["roles"]) - (job["task"] in HELD_AT_START)  # a held object is no frame
    if len(skill.schema.object_order) < expected:
        source = (f"task schema (the reasoner's schema had frames "
                  f"{list(skill.schema.object_order)}, the task has {expected} frame roles)")
        skill = _task_skill(lib, skill, recs, job, source)
    return {"name": skill.name, "frames": list(skill.schema.object_order),
            "objects": {r: skill.schema.parameters[r].object for r in skill.schema.object_order},
            "schema_source": source, "job": job,
            "wall_time": round(time.perf_counter() - t0, 2)}


def _task_skill(lib, skill, recs, job: dict, source: str):
    """Retrain ``skill`` with the scripted task's own schema (the demonstrator knows its task)."""
    from core.assistant.learn import fit_model
    from core.vlm.writer import schema_for_action
    from skill_library.skill import Skill

    schema = schema_for_action(job["task"], list(job["roles"].values()), skill.name)
    provenance = {**skill.provenance, "schema_source": source}
    fixed = Skill(skill.name, fit_model(list(recs), schema), schema, list(recs), provenance)
    lib.add(fixed, overwrite=True)
    return fixed
