"""UI-free helpers between the app and ``core.assistant``: plot data, library rows, schema edits.

Nothing here imports textual; each function is a thin read (or one small write) over the core's
public API, so the screens only format what these return.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from core.assistant.frames import skill_frames, skill_recording_frames
from core.perception.types import DetectedObject, Observation
from core.tpkmp import KMP, TPKMP, compatibility
from core.vlm.schema import SkillSchema
from skill_library.library import SkillLibrary
from skill_library.skill import Skill

__all__ = [
    "DIM_NAMES",
    "CompatData",
    "SkillRow",
    "TeachSession",
    "compat_from_decision",
    "compat_from_kmps",
    "compat_from_parts",
    "compat_from_skill",
    "edit_skill",
    "observation_from_dicts",
    "skill_rows",
    "take_pending",
]

DIM_NAMES = ("x", "y", "z", "rx", "ry", "rz", "grip")
"""Names of the seven TP-KMP output dimensions."""


@dataclass
class CompatData:
    """What the compatibility plot shows for two local KMPs ``a`` and ``b``.

    Attributes
    ----------
    labels : tuple of str
        Display names of ``a`` and ``b`` (``skill.frame``).
    phase : ndarray, shape (S,)
    std_a, std_b : ndarray, shape (S, D)
        Predicted standard deviation of each compared output dimension.
    dims : tuple of int, length D
        Output dimensions compared (indices into :data:`DIM_NAMES`).
    owner : ndarray of str, shape (S,)
        ``a``, ``b``, ``none``, ``conflict`` or ``transit`` per phase sample.
    regions : list of (float, float, str)
        Maximal runs ``(start, end, owner)``.
    tau, worst_margin : float
    compatible : bool
    reason : str
    fused_phase : ndarray, shape (T,) or None
    fused : ndarray, shape (T, 3) or None
        World position of the fused trajectory.
    local_means : dict of str to ndarray, shape (T, 3)
        Each source's local mean mapped into the world, by label.
    """

    labels: tuple[str, str]
    phase: np.ndarray
    std_a: np.ndarray
    std_b: np.ndarray
    dims: tuple[int, ...]
    owner: np.ndarray
    regions: list[tuple[float, float, str]]
    tau: float
    worst_margin: float
    compatible: bool
    reason: str
    fused_phase: np.ndarray | None = None
    fused: np.ndarray | None = None
    local_means: dict[str, np.ndarray] = field(default_factory=dict)

    @property
    def verdict(self) -> str:
        return "compatible" if self.compatible else "not compatible"


def _from_report(report, labels: tuple[str, str]) -> CompatData:
    return CompatData(
        labels=labels, phase=np.asarray(report.phase, float),
        std_a=np.asarray(report.std_a, float), std_b=np.asarray(report.std_b, float),
        dims=tuple(int(d) for d in report.dims), owner=np.asarray(report.owner).astype(str),
        regions=[(float(r.start), float(r.end), str(r.owner)) for r in report.regions],
        tau=float(report.tau), worst_margin=float(report.worst_margin),
        compatible=bool(report.compatible), reason=str(report.reason))


def _add_fused(data: CompatData, model: TPKMP, frames: dict, names: tuple[str, str],
               samples: int = 120) -> CompatData:
    phase = np.linspace(0.0, 1.0, samples)
    traj = model.predict(frames, phase)
    locs = model.predict_locals(frames, phase)
    data.fused_phase, data.fused = phase, np.asarray(traj.position)
    data.local_means = {label: np.asarray(locs[n][0][:, :3])
                        for label, n in zip(data.labels, names, strict=True)}
    return data


def compat_from_kmps(a: KMP, b: KMP, labels: tuple[str, str] = ("a", "b"),
                     tau: float = 0.01) -> CompatData:
    """The compatibility plot data of two local KMPs (``core.tpkmp.compatibility``)."""
    return _from_report(compatibility(a, b, tau=tau), labels)


def observation_from_dicts(objects: list[dict]) -> Observation:
    """An observation rebuilt from ``observation`` event data (``DetectedObject.to_dict``)."""
    return Observation([DetectedObject.from_dict(o) for o in objects])


def compat_from_decision(decision, objects: list[dict] | None = None) -> CompatData | None:
    """The plot data of the last composition (``Assistant.last_decision``), or None.

    ``objects`` (the last observation's objects) give the frames for the fused trajectory.
    """
    comp = getattr(decision, "composition", None)
    report = getattr(decision, "report", None)
    if not comp or report is None or not hasattr(report, "std_a"):
        return None
    labels = tuple(f"{p['skill']}.{p['frame']}" for p in comp["parts"])
    data = _from_report(report, labels)
    skill = getattr(decision, "composed", None)
    if skill is not None and objects and decision.bindings:
        try:
            frames = skill_frames(skill, observation_from_dicts(objects), decision.bindings)
            _add_fused(data, skill.model, frames, tuple(skill.model.frame_names[:2]))
        except (KeyError, ValueError):
            pass  # an object left the view: the std plot still stands
    return data


def _default_roles(skill: Skill) -> dict[str, str]:
    """Frame role -> the object its schema names, for the roles the schema has."""
    return {r: skill.schema.parameters[r].object for r in skill.frame_names
            if r in skill.schema.parameters}


def compat_from_skill(skill: Skill, objects: list[dict] | None = None) -> CompatData:
    """The plot data of one skill's first two local KMPs (its frames against each other).

    The fused trajectory uses the frames of the skill's first demonstration, or ``objects``
    (e.g. for a composed skill, which has none).

    Raises
    ------
    ValueError
        If the skill has fewer than two frames.
    """
    names = skill.frame_names
    if len(names) < 2:
        raise ValueError(f"{skill.name} has one frame ({names[0]}): nothing to compare")
    a, b = names[:2]
    data = compat_from_kmps(skill.model.local(a), skill.model.local(b),
                            (f"{skill.name}.{a}", f"{skill.name}.{b}"))
    roles = _default_roles(skill)
    try:
        if skill.recordings and len(roles) == len(names):
            frames = skill_recording_frames(skill, skill.recordings[0].objects, roles)
        elif objects:
            frames = skill_frames(skill, observation_from_dicts(objects), roles)
        else:
            return data
        _add_fused(data, skill.model, frames, (a, b))
    except (KeyError, ValueError):
        pass
    return data


def compat_from_parts(library: SkillLibrary, a: tuple[str, str], b: tuple[str, str],
                      tau: float = 0.01) -> CompatData:
    """The plot data of two chosen local KMPs, ``(skill, frame)`` each, as a composition would
    use them; the fused trajectory puts each frame where its skill's first demonstration had
    its object.

    Raises
    ------
    KeyError, LibraryError
        For an unknown frame or skill (the message names it).
    """
    from core.tpkmp import compose

    skills = [library.load(name) for name, _ in (a, b)]
    kmps = [s.model.local(f) for s, (_, f) in zip(skills, (a, b), strict=True)]
    data = compat_from_kmps(kmps[0], kmps[1], (f"{a[0]}.{a[1]}", f"{b[0]}.{b[1]}"), tau)
    names = ("a", "b")
    frames = {}
    for key, s, (_, f) in zip(names, skills, (a, b), strict=True):
        if not s.recordings or f not in s.schema.parameters:
            return data
        roles = _default_roles(s)
        try:
            frames[key] = skill_recording_frames(s, s.recordings[0].objects, roles)[f]
        except KeyError:
            return data
    model = compose([(skills[0].model, a[1]), (skills[1].model, b[1])], names=list(names))
    return _add_fused(data, model, frames, names)


@dataclass
class SkillRow:
    """One line of the library screen."""

    name: str
    schema: str
    frames: str
    demos: int
    provenance: str
    error: str = ""


def _provenance(p: dict) -> str:
    parents = p.get("parents") or []
    if parents:
        who = "composed from " + " + ".join(f"{q.get('skill')}.{q.get('frame')}"
                                            for q in parents)
    else:
        who = str(p.get("demonstrator") or "unknown")
        if p.get("scene"):
            who += f" in {p['scene']}"
    created = str(p.get("created") or "")[:10]
    return f"{who}, {created}" if created else who


def skill_rows(library: SkillLibrary) -> list[SkillRow]:
    """One row per skill name; a skill that fails to load shows its error instead."""
    rows = []
    for name in library.names():
        try:
            s = library.load(name)
        except Exception as exc:  # a broken skill is listed, not hidden
            rows.append(SkillRow(name, "", "", 0, "", error=str(exc)))
            continue
        phases = " > ".join(s.schema.phases())
        rows.append(SkillRow(name, f"{phases}: {s.explanation}" if phases else s.explanation,
                             ", ".join(s.frame_names), len(s.recordings),
                             _provenance(s.provenance)))
    return rows


def edit_skill(library: SkillLibrary, name: str, new_name: str | None = None,
               explanation: str | None = None) -> str:
    """Apply the review screen's edits: a new explanation, then a rename. Returns the name."""
    if explanation is not None:
        skill = library.load(name)
        if explanation.strip() and explanation.strip() != skill.explanation:
            schema = SkillSchema.from_dict({**skill.schema.to_dict(),
                                            "explanation": explanation.strip()})
            library.add(Skill(skill.name, skill.model, schema, skill.recordings,
                              dict(skill.provenance)), overwrite=True)
    if new_name and new_name != name:
        library.rename(name, new_name)
        return new_name
    return name


def take_pending(assistant) -> tuple[str, str] | None:
    """Take the assistant's open demonstration request: ``(missing, command)``, or None.

    The app answers the request itself (teleop or the scripted demonstrator, then a retry), so
    the request is cleared here.
    """
    if assistant.pending is None:
        return None
    missing, command = assistant.pending.missing or "", assistant.pending_command or ""
    assistant.pending = assistant.pending_command = None
    return missing, command


class TeachSession:
    """Keyboard teleop demonstrations in the assistant's workcell (``core.robot.teach``).

    Each demonstration after the first starts from a freshly loaded scene with another seed, so
    the objects (the frames) move between demonstrations, as a task-parameterized model needs.
    Recordings are saved under ``LIB/captures/`` as soon as they stop.

    Parameters
    ----------
    assistant : Assistant
        Its world is used (built if needed) and reloaded between demonstrations.
    n : int
        Demonstrations asked for (the screen's "demo i of n").
    """

    def __init__(self, assistant, n: int = 4, task: str | None = None,
                 roles: dict[str, str] | None = None) -> None:
        from core.robot.teach import Teleop

        self._teleop_cls = Teleop
        self.assistant = assistant
        self.n = n
        self.task, self.roles = task, dict(roles or {})
        self.accepted: list = []
        self.suspect = None
        """(recording, DemoCheck) of the last demonstration when it failed its check: not kept
        unless :meth:`keep` is called before the next one starts."""
        self.last_check = None
        self.path: list[np.ndarray] = []
        self.base_seed = 0 if assistant.seed is None else int(assistant.seed)
        self.teleop = Teleop(assistant.ensure_world())

    # ------------------------------------------------------------------ state
    @property
    def recording(self) -> bool:
        return self.teleop.recording

    def status(self) -> dict:
        """``core.robot.teach.Teleop.status()`` plus ``objects`` and ``target`` (3,)."""
        st = self.teleop.status()
        st["objects"] = self.teleop.world.objects_truth()
        st["target"] = np.asarray(self.teleop.hand.target_position, float).tolist()
        return st

    def tick(self, seconds: float) -> None:
        """Advance the simulation; while recording, the TCP path grows."""
        self.teleop.step(seconds)
        if self.recording:
            self.path.append(np.asarray(self.teleop.world.arm.tcp_pose()[0], float))

    # ------------------------------------------------------------------ recording
    def start(self) -> None:
        """Start a demonstration (reloading the scene with a new seed after the first)."""
        if self.recording:
            return
        self.suspect = None  # not kept: discarded by default
        if self.accepted:
            self._reload(self.base_seed + len(self.accepted))
        self.path = [np.asarray(self.teleop.world.arm.tcp_pose()[0], float)]
        self.teleop.start_recording()

    def stop(self):
        """Stop, save to ``LIB/captures/`` and check the recording against the task being taught
        (:func:`core.robot.demo_check.check_demonstration`; without a task, that some object was
        grasped and moved): kept when it passes, else held as :attr:`suspect` (discarded unless
        :meth:`keep`). Returns the recording."""
        import time

        from core.robot.demo_check import check_demonstration

        folder = Path(self.assistant.library.root) / "captures"
        folder.mkdir(parents=True, exist_ok=True)
        stamp = time.strftime("%Y%m%dT%H%M%S")
        rec = self.teleop.stop_recording(folder / f"teleop_{stamp}_{len(self.accepted):02d}.npz",
                                         task="teleop")
        self.last_check = check_demonstration(self.teleop.world, rec, self.task, self.roles)
        if self.last_check.ok:
            self.accepted.append(rec)
        else:
            self.suspect = (rec, self.last_check)
        return rec

    def keep(self) -> str:
        """Keep the demonstration that failed its check after all; says what happened."""
        if self.suspect is None:
            return "nothing to keep"
        rec, _ = self.suspect
        self.suspect = None
        self.accepted.append(rec)
        return f"kept demonstration {len(self.accepted)} although it failed its check"

    def discard(self) -> str:
        """Drop the demonstration being recorded, else the last kept one; says which."""
        if self.recording:
            self.teleop.discard()
            self.path = []
            return "discarded the demonstration in progress"
        if self.accepted:
            self.accepted.pop()
            return f"discarded demonstration {len(self.accepted) + 1}"
        return "nothing to discard"

    def _reload(self, seed: int) -> None:
        self.teleop.close()
        self.assistant.load_scene(self.assistant.scene_name, seed)
        self.teleop = self._teleop_cls(self.assistant.world)

    def close(self) -> None:
        """Let go of the arm (a recording in progress is discarded)."""
        self.teleop.close()
