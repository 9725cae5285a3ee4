"""One trial: build a fresh World, perceive, predict the skill's trajectory, execute, judge.

Everything a trial needs is in its JSON-able spec, so trials run in any process: the skill is
loaded from a library directory (trained once by the parent), the scene is rebuilt from its name,
seed and pinned poses. Success is decided only by the physics checks of :mod:`core.robot.checks`.
"""

from __future__ import annotations

import time
import traceback
from pathlib import Path

import numpy as np

__all__ = ["bind_detections", "perceive", "run_trial", "train_skill"]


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


def bind_detections(world, observation, bindings: dict[str, str]) -> tuple[dict, list[str]]:
    """Role -> perceived label for the trial's bound objects: the detection of the same kind
    nearest to the object's true position (within 5 cm), as an operator pointing at the object
    would disambiguate two of a kind. Returns the bindings and the labels not detected."""
    from core.objects import base_label

    out, lost = {}, []
    taken: set[str] = set()
    for role, label in bindings.items():
        true = np.asarray(world.object_pose(label)[0])
        best, best_d = None, 0.05
        for det in observation.objects:
            if det.label in taken or base_label(det.label) != base_label(label):
                continue
            d = float(np.linalg.norm(det.position - true))
            if d < best_d:
                best, best_d = det.label, d
        if best is None:
            lost.append(label)
        else:
            out[role] = best
            taken.add(best)
    return out, lost


def _pose_errors(world, observation, truth: dict[str, str],
                 seen: dict[str, str]) -> dict[str, dict]:
    """Distance (mm) between the perceived and the true position of each bound object."""
    out = {}
    for role, label in truth.items():
        if role not in seen:
            continue
        det = observation.get(seen[role])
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
        ``bindings`` (role -> true label), ``perception`` (``vision``/``manual``/``truth``),
        ``cameras``, ``symmetric`` (frame choice), ``reachable`` (False: the arm reaches an object
        of the layout in no posture; the trial is recorded as unreachable, not run),
        ``config`` (what varies, recorded as is); ``kind="flow"`` types ``lines`` into the
        assistant instead (``fresh_library``: in a new copy of the seed library).

    Returns
    -------
    dict
        The spec's identifying fields plus ``decision``, ``success``, ``reason``, ``execution``
        (safety and tracking numbers), ``perception_error`` and ``wall_time``.
    """
    t0 = time.perf_counter()
    rec = {k: spec.get(k) for k in ("suite", "group", "index", "seed", "base_seed", "split",
                                    "skill", "bindings", "perception", "cameras", "symmetric",
                                    "config", "scene", "scene_kwargs")}
    rec["decision"] = spec.get("decision", "match")
    if spec.get("reachable") is False:  # no posture of the arm reaches it: not CLASP's failure
        rec.update(success=False, unreachable=True,
                   reason="unreachable: no arm posture reaches an object of this layout (IK)")
        rec["wall_time"] = round(time.perf_counter() - t0, 2)
        return rec
    try:
        rec.update(_flow(spec) if spec.get("kind") == "flow" else _execute(spec))
    except Exception as exc:  # a crash is a failed trial with its reason, never a lost one
        rec.update(success=False, reason=f"error: {type(exc).__name__}: {exc}",
                   traceback=traceback.format_exc(limit=4))
    rec["wall_time"] = round(time.perf_counter() - t0, 2)
    return rec


def _flow(spec: dict) -> dict:
    """A chat flow through :class:`core.assistant.session.Assistant`: ``spec["lines"]`` are
    typed in turn (a "Shall I ...?" confirmation is answered "yes", as the user who typed the
    command would, and counted); the outcome is the physics verdict of the last ``outcome``
    event."""
    import tempfile

    from core.assistant.session import Assistant

    tmp = tempfile.TemporaryDirectory(prefix="clasp-flow-") if spec.get("fresh_library") else None
    library = str(Path(tmp.name) / "library") if tmp else spec["library"]
    assistant = Assistant(library=library, scene=spec["scene"], seed=spec["seed"],
                          perception=spec.get("perception", "vision"),
                          demo_seed=spec.get("demo_seed"))
    events, confirmed = [], 0
    try:
        for line in spec["lines"]:
            got = assistant.handle(line)
            # "Shall I ...?": the user who typed the command says yes (counted in the record)
            while got and got[-1].kind == "clarify" and got[-1].data.get("confirm") \
                    and confirmed < 5:
                confirmed += 1
                events += [{"line": line, "kind": e.kind, "message": e.message[:300]}
                           for e in got]
                line, got = "yes", assistant.handle("yes")
            events += [{"line": line, "kind": e.kind, "message": e.message[:300]} for e in got]
    finally:
        assistant.close()
        if tmp is not None:
            tmp.cleanup()
    outcome = assistant.last_outcome or {}
    decisions = [e["message"] for e in events if e["kind"] == "decision"]
    errors = [e["message"] for e in events if e["kind"] == "error"]
    reason = outcome.get("reason") or (f"error: {errors[0]}" if errors else "no execution")
    return {"success": bool(outcome.get("success", False)), "reason": reason,
            "events": events, "decisions": decisions, "confirmations": confirmed,
            "kinds": [e["kind"] for e in events]}


def _execute(spec: dict) -> dict:
    from core.assistant.session import judge
    from core.assistant.trajectory import plan_execution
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
        obs = perceive(world, spec.get("perception", "vision"), int(spec.get("cameras", 1)))
        seen, lost = bind_detections(world, obs, bindings)
        out: dict = {"truth": {lb: {"position": [round(x, 4) for x in o["position"]],
                                    "quaternion": [round(x, 4) for x in o["quaternion"]]}
                               for lb, o in truth.items()},
                     "perception_error": _pose_errors(world, obs, bindings, seen)}
        if lost:
            return {**out, "success": False,
                    "reason": f"not detected: {', '.join(lost)} (saw {', '.join(obs.labels())})"}
        truth_bindings, bindings = bindings, seen
        symmetric = bool(spec.get("symmetric", True))
        plan = plan_execution(skill, obs, bindings, world, symmetric=symmetric)
        out["frame_yaw_deg"] = {role: round(float(np.degrees(2 * np.arctan2(
            f.quaternion[2], f.quaternion[3]))), 1) for role, f in plan.frames.items()}
        out["plan"] = {"kind": plan.kind, "choices": plan.choices,
                       "touching_samples": plan.touching,
                       "unreachable_samples": int(plan.plan.unreachable.sum()),
                       "branch_switches": int(plan.plan.jumps.sum()),
                       "samples": len(plan.plan.unreachable)}
        traj = plan.trajectory
        palm = _PalmForce()
        world.add_pre_step(palm)
        try:
            res = execute_trajectory(world, plan.time, traj.position, traj.quaternion,
                                     traj.gripper, postures=plan.postures)
        finally:
            world.remove_pre_step(palm)
        out["execution"] = {"ok": bool(res.ok), "reason": res.reason,
                            "tracking_error_max_mm": round(res.tracking_error_max * 1000, 1),
                            "max_contact_force": round(res.max_contact_force, 1),
                            "duration": round(res.duration, 2),
                            "slowest_rate": round(res.slowest_rate, 2),
                            "palm_force_max": round(palm.largest, 1)}
        verdict = judge(world, skill, truth_bindings, res)
        return {**out, "success": bool(verdict["success"]), "reason": verdict["reason"],
                "goal": verdict["goal"]}


class _PalmForce:
    """Pre-step hook: the largest normal force (N) on the hand's body (the palm, not the
    fingers) from anything it touches (an object or the table), sampled every 10 ms.

    The safety monitor lets the hand touch what it holds. A box that turns or slides in the
    fingers until it rests on the palm is pressed there at 90-400 N through the pour and throws
    its contents (dev demos suite, base seeds 6-8), so the record says how hard."""

    def __init__(self) -> None:
        self.largest = 0.0
        self._step = 0

    def __call__(self, world) -> None:
        import pybullet as p

        from core.robot.arm import HAND_LINK

        self._step += 1
        if self._step % 10:
            return
        arm = world.arm
        for c in p.getContactPoints(bodyA=arm.body, linkIndexA=HAND_LINK,
                                    physicsClientId=arm.client):
            self.largest = max(self.largest, float(c[9]))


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
    cached = job["name"] in lib  # the directory is keyed by the demos' seed and the code
    if cached:
        skill = lib.load(job["name"])
        recs = skill.recordings
    else:
        recs = demonstration_set(job["task"], n=int(job["n"]), seed=int(job["seed"]),
                                 style=job.get("style", "scripted"), **job["roles"])
        skill = learn_skill(recs, lib, make_reasoner("embedded"), name_hint=job["name"],
                            scene=f"{job.get('style', 'scripted')}:{job['task']}")
    source = skill.provenance.get("schema_source", "reasoner")
    expected = len(job["roles"]) - (job["task"] in HELD_AT_START)  # a held object is no frame
    if len(skill.schema.object_order) < expected:
        source = (f"task schema (the reasoner's schema had frames "
                  f"{list(skill.schema.object_order)}, the task has {expected} frame roles)")
        skill = _task_skill(lib, skill, recs, job, source)
    return {"name": skill.name, "frames": list(skill.schema.object_order),
            "objects": {r: skill.schema.parameters[r].object for r in skill.schema.object_order},
            "schema_source": source, "job": job, "cached": cached,
            "wall_time": round(time.perf_counter() - t0, 2)}


def _task_skill(lib, skill, recs, job: dict, source: str):
    """Retrain ``skill`` with the scripted task's own schema (the demonstrator knows its task)."""
    from core.assistant.learn import fit_model, frame_references
    from core.vlm.writer import schema_for_action
    from skill_library.skill import Skill

    schema = schema_for_action(job["task"], list(job["roles"].values()), skill.name)
    provenance = {**skill.provenance, "schema_source": source,
                  **frame_references(list(recs), schema)}
    fixed = Skill(skill.name, fit_model(list(recs), schema), schema, list(recs), provenance)
    lib.add(fixed, overwrite=True)
    return fixed
