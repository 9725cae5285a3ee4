"""The assistant: one object that owns the scene, perception, library and reasoner, and turns
chat lines into events. The TUI, ``clasp run`` and the evaluation suites all drive this class.
"""

from __future__ import annotations

import shlex
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from core.assistant.decision import Decision, decide
from core.assistant.events import Event
from core.assistant.intents import Intent, library_intent
from core.assistant.learn import learn_skill
from core.assistant.plan import CONFIRM_BELOW, act, answer_pending, has_pending
from core.assistant.preconditions import Check, PreconditionError, check_execution, check_teaching
from core.assistant.refine import COMMANDS as REFINE_COMMANDS
from core.assistant.refine import USAGE as REFINE_USAGE
from core.assistant.refine import refine_command
from core.assistant.text import MAX_LINE, clean_line, quote
from core.perception.types import Observation
from core.vlm.reasoner import Reasoner, make_reasoner
from skill_library.library import SkillLibrary
from skill_library.skill import Skill

__all__ = ["SCRIPTED_TASKS", "TYPICAL_DEMO_SECONDS", "Assistant", "CancelledError"]

YES = {"yes", "y", "ok", "okay", "sure", "yes please", "go ahead", "do it", "please do"}
NO = {"no", "n", "nope", "cancel", "not now", "no thanks"}

SCRIPTED_TASKS = {
    # missing capability -> (scripted demonstrator task, its roles in mention order)
    "insert": ("insert", ("ring", "station")),
    "pour": ("pick_and_pour", ("source", "target")),
    "place": ("pick_and_place", ("pick", "place")),
    "grasp": ("pick", ("pick",)),
}
"""What the scripted demonstrator can show when the user says "yes" headless."""

TYPICAL_DEMO_SECONDS = 25.0
"""Simulated seconds of one scripted demonstration, set-up included, before any has run (the
insert and pour demos measured 20-30 s): the within-demo fraction of the first demo is
estimated against it, later ones against the mean of those done."""


PROGRESS_STEP = 0.005
"""Scripted demonstrations report progress each time another half percent of them is done."""


class CancelledError(Exception):
    """The user cancelled the running work (F8 in the app)."""


def _remaining(t0: float, fraction: float) -> float | None:
    """Wall seconds left, extrapolated from the time taken so far (None until 2% is done)."""
    if fraction < 0.02:
        return None
    return max(0.0, (time.perf_counter() - t0) * (1.0 - fraction) / fraction)


def _left(seconds: float | None) -> str:
    return "" if seconds is None else f", about {seconds:.0f} s left"


class Assistant:
    """CLASP's headless core.

    Parameters
    ----------
    library : SkillLibrary, path or None
        The skill library (None: the default one, created with the seed skills if missing).
    scene : str
        Workcell scene name (``tabletop``, ``ring_station``).
    seed : int or None
        Scene randomisation seed (None: the nominal layout).
    perception : str
        ``vision`` (default: the rendered cameras), ``truth`` or ``manual``.
    reasoner : str or Reasoner
        Backend name or instance.
    emit : callable(Event) or None
        Receives every event as it happens (the TUI posts them as messages).
    demo_seed : int or None
        Seeds the scripted demonstrations (default: the scene seed, or 0).
    demo_style : str
        How the demonstrator shows a missing skill when the user says "yes": ``human`` (a
        person's variation, the default) or ``scripted`` (near-copies, for tests).
    confirm_below : float
        Decisions to move with a lower confidence are confirmed first ("Shall I ...?"); 0 never
        asks (``clasp run --yes``).
    reasoner_config : path or None
        A reasoner YAML (:func:`core.vlm.reasoner.make_reasoner`), used when ``reasoner`` is not
        an instance.
    """

    def __init__(self, library: SkillLibrary | str | Path | None = None, scene: str = "tabletop",
                 seed: int | None = None, perception: str = "vision",
                 reasoner: str | Reasoner | None = "embedded",
                 emit: Callable[[Event], None] | None = None, cameras: int = 1,
                 scene_file: str | None = None, demo_seed: int | None = None,
                 demo_style: str = "human", confirm_below: float = CONFIRM_BELOW,
                 reasoner_config: str | Path | None = None) -> None:
        self.library = library if isinstance(library, SkillLibrary) else \
            SkillLibrary.ensure(library)
        self.reasoner: Reasoner = reasoner if hasattr(reasoner, "match") else \
            make_reasoner(reasoner or (None if reasoner_config else "embedded"),
                          config_file=reasoner_config)
        self.confirm_below = float(confirm_below)
        self.pending_confirm: Decision | None = None
        self.pending_clarify: dict | None = None
        from core.assistant.scene_source import resolve_scene

        resolve_scene(scene)  # an unknown scene name fails here, listing the known ones
        self.scene_name = scene
        self.seed = seed
        self.perception_mode = perception
        self.cameras = cameras
        self.scene_file = scene_file
        self.symmetric_frames = True
        self.world = None
        self.pending: Decision | None = None
        self.pending_command: str | None = None
        self.last_decision: Decision | None = None
        self.last_observation: Observation | None = None
        self.last_outcome: dict | None = None
        self.events: list[Event] = []
        self._sink = emit
        self._rng = np.random.default_rng(
            demo_seed if demo_seed is not None else (0 if seed is None else seed))
        self.demo_style = demo_style

    # ------------------------------------------------------------------ events
    def emit(self, kind: str, message: str, /, **data) -> Event:
        """Record an event and pass it to the sink."""
        ev = Event(kind, message, data)
        self._emit_event(ev)
        return ev

    def _emit_event(self, ev: Event) -> None:
        self.events.append(ev)
        if self._sink is not None:
            self._sink(ev)

    def progress(self, task: str, message: str, phase: str = "update",
                 fraction: float | None = None, remaining: float | None = None, **data) -> Event:
        """Emit a ``progress`` event: ``task`` (perception, deciding, demonstrations, training,
        reasoner, ...), ``phase`` start / update / end, ``fraction`` in [0, 1] or None when
        unknown, ``remaining`` wall seconds or None."""
        return self.emit("progress", message, task=task, phase=phase,
                         fraction=None if fraction is None else float(fraction),
                         remaining=None if remaining is None else float(remaining), **data)

    @staticmethod
    def _check_stop(should_stop: Callable[[], bool] | None, what: str) -> None:
        if should_stop is not None and should_stop():
            raise CancelledError(f"{what} cancelled")

    # ------------------------------------------------------------------ world
    def ensure_world(self):
        """The simulated workcell, built on first use."""
        if self.world is None:
            self.load_scene(self.scene_name, self.seed)
        return self.world

    def load_scene(self, name: str, seed: int | None = None) -> None:
        """Load a scene by name or from a YAML scene file (``seed`` moves a named scene's
        objects; a file's stay where it puts them)."""
        from core.assistant.scene_source import resolve_scene
        from core.robot.world import World

        source = resolve_scene(name)
        spec = source.spec(seed)
        for note in source.warnings:
            self.emit("info", f"scene file: {note}", warning=note)
        if self.world is not None:
            self.world.close()
        self.world = World(seed=0 if seed is None else seed)
        self.world.load_scene(spec)
        self.scene_name, self.seed = name, seed
        self.emit("info", f"scene **{name}**" + (f" (seed {seed})" if seed is not None else "")
                  + ": " + ", ".join(spec.labels()), scene=name, seed=seed,
                  objects=spec.labels())

    def close(self) -> None:
        if self.world is not None:
            self.world.close()
            self.world = None

    # ------------------------------------------------------------------ perception
    def observe(self) -> Observation:
        """Perceive the scene in the current mode and emit an ``observation`` event."""
        from core.perception import Perception

        self.progress("perception", f"perceiving the scene ({self.perception_mode})...",
                      phase="start")
        if self.perception_mode == "manual":
            if not self.scene_file:
                raise ValueError("manual perception needs a scene file: /perception manual FILE")
            import warnings

            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always")
                obs = Perception(mode="manual").observe(scene_file=self.scene_file)
            for w in caught:  # e.g. a quaternion normalised: told in the chat, not on stderr
                self.emit("info", f"scene file: {w.message}", warning=str(w.message))
        else:
            world = self.ensure_world()
            obs = Perception(mode=self.perception_mode, cameras=self.cameras).observe(world=world)
        self.progress("perception", "perceived", phase="end", fraction=1.0)
        self.last_observation = obs
        self.emit("observation", "I see " + (", ".join(
            f"`{o.label}`" for o in obs.objects) or "no objects") + f" ({self.perception_mode}).",
            objects=[o.to_dict() for o in obs.objects], source=self.perception_mode,
            image_path=obs.image_path)
        return obs

    # ------------------------------------------------------------------ chat
    def handle(self, text: str, should_stop: Callable[[], bool] | None = None) -> list[Event]:
        """Process one chat line (a command, a slash command, or the answer to a request).

        Returns the events emitted while handling it (they also went to ``emit``).
        """
        start = len(self.events)
        line = text.strip()
        try:
            if not line or line.startswith("#"):
                return []
            if line.startswith("/"):
                self._slash(line)
            elif has_pending(self):
                answer_pending(self, line, should_stop)
            elif self.pending is not None:
                self._answer(line, should_stop)
            elif (intent := self.intent(line)) is not None:  # "add a demo to pick_and_pour"
                self._intent(intent)
            else:
                self.command(line, should_stop)
        except PreconditionError as exc:  # said plainly, with what to do: not an internal error
            self.refuse(exc.check, str(exc))
        except CancelledError as exc:
            self.emit("info", f"{exc}; nothing else was changed", cancelled=True)
        except Exception as exc:  # every failure becomes an error event, nothing is lost
            self.emit("error", f"{type(exc).__name__}: {exc}", reason=str(exc),
                      type=type(exc).__name__)
        return self.events[start:]

    def intent(self, line: str) -> Intent | None:
        """The slash command a sentence about the library or the arm asks for ("add another
        demonstration to pick_and_pour", "undo that", "move the arm up 5 cm"), a question when
        it leaves something open, or None (a task): :func:`~core.assistant.intents.library_intent`.
        """
        from core.vlm.semantics import skill_goal

        goals = {s.skill_name: skill_goal(s) for s in self.library.schemas()}
        return library_intent(line, goals, self.last_skill())

    def _intent(self, intent: Intent) -> None:
        """Do what a library or arm sentence asks: its slash command, a jog, or its question."""
        slash = intent.slash
        if intent.explain:  # "why did it fail?": the last outcome, said again
            last = next((ev for ev in reversed(self.events) if ev.kind == "outcome"), None)
            told = "Nothing has run yet in this session." if last is None else \
                f"The last run: {last.message}"
            self.emit("reply", told, text=told)
            return
        if intent.move is not None:  # a jog: from where the hand is now
            target = self.ensure_world().arm.tcp_pose()[0] + np.asarray(intent.move)
            slash = "/move " + " ".join(f"{x:.4f}" for x in target)
        if slash is None:
            self.emit("reply", intent.question or "", text=intent.question)
            return
        self.emit("info", f"read as `{slash}`", slash=slash)
        self._slash(slash)

    def last_skill(self) -> str | None:
        """The skill this session last ran or changed (learned, refined, restored), or None."""
        for ev in reversed(self.events):
            if ev.kind in ("execution", "skill_added") and ev.data.get("skill"):
                return str(ev.data["skill"])
        return None

    def refuse(self, check: Check, message: str) -> None:
        """A command that cannot start: a failed outcome that says why and what to do."""
        self.last_outcome = {"success": False, "executed": False,
                             "reason": "not started: " + "; ".join(check.problems),
                             "precondition": check.to_dict(), "checks": {}}
        self.emit("outcome", message, **self.last_outcome)

    def decide(self, command: str, observation: Observation | None = None) -> Decision:
        obs = observation if observation is not None else self.observe()
        self.progress("deciding", "choosing a skill...", phase="start")
        try:
            d = decide(command, obs, self.library, self.reasoner)
        finally:
            self.progress("deciding", "decided", phase="end", fraction=1.0)
        for warning in getattr(self.reasoner, "drain_warnings", list)():
            self.emit("info", f"reasoner: {warning}", warning=warning)
        self.last_decision = d
        data = d.to_dict()
        self.emit("decision", d.message, **data)
        if d.composition is not None:
            self.emit("compatibility", _verdict_line(d.composition), **d.composition)
        return d

    def command(self, command: str, should_stop: Callable[[], bool] | None = None) -> Decision:
        """Decide and act: execute a match, a composition or a plan (confirmed first when
        unsure), ask, or request a demonstration (see :mod:`core.assistant.plan`)."""
        d = self.decide(command)
        self._check_stop(should_stop, "command")
        act(self, d, command, should_stop)
        return d

    def clarify_message(self, d: Decision, command: str) -> str:
        """A clarifying question, with where to find an object that is not here."""
        message = d.message
        absent = check_teaching(command, self.last_observation, self.scene_name)
        if absent.scenes:  # "I don't see an apple here": say where there is one
            message += (f" A scene with the `{'`, `'.join(absent.missing)}`: "
                        + " or ".join(f"`/scene {x}`" for x in absent.scenes[:2]) + ".")
        return message

    def can_learn(self, d: Decision, command: str) -> bool:
        """Whether a demonstration of what ``d`` asks for can be given here; else refuse (what
        is missing is said before any demonstration screen opens)."""
        check = check_teaching(command, self.last_observation, self.scene_name)
        if not check.ok:
            first = d.message.split(". ")[0].rstrip(".")
            self.refuse(check, check.message(f"{first}, and I **can't learn it here**"))
        return check.ok

    def _require(self, skill: Skill, bindings: dict[str, str]) -> None:
        """Raise :class:`PreconditionError` unless ``skill`` can start with ``bindings`` in the
        last observation."""
        obs = self.last_observation or self.observe()
        check = check_execution(skill.schema, bindings, obs, self.scene_name)
        if not check.ok:
            raise PreconditionError(check, "**not started**")

    def _answer(self, line: str, should_stop) -> None:
        request, command = self.pending, self.pending_command
        answer = line.lower().strip(" .!")
        if answer in NO:
            self.pending = self.pending_command = None
            self.emit("reply", "OK, I won't learn it now.", text="cancelled")
            return
        if answer not in YES:
            self.pending = self.pending_command = None
            self.command(line, should_stop)
            return
        self.pending = self.pending_command = None
        shown = (request.steps[0].command if request.steps else request.command) or command
        self.teach_scripted(request.missing or "", shown or "", should_stop=should_stop)
        self.emit("info", f"retrying: {command}", command=command)
        self.command(command, should_stop)

    # ------------------------------------------------------------------ learning
    def scripted_roles(self, missing: str, command: str) -> tuple[str, dict[str, str]]:
        """The scripted demonstrator task and its objects for a missing capability."""
        from core.vlm.grounding import parse_command

        if missing not in SCRIPTED_TASKS:
            raise ValueError(f"the scripted demonstrator cannot show {missing!r}; "
                             "teach it by teleoperation in the app")
        task, roles = SCRIPTED_TASKS[missing]
        obs = self.last_observation or self.observe()
        check = check_teaching(command, obs, self.scene_name)
        if not check.ok:
            raise PreconditionError(check, "**can't learn it here**")
        p = parse_command(command, obs.labels())
        labels = [m.candidates[0] for m in p.mentions if m.candidates]
        if len(labels) < len(roles):
            raise PreconditionError(Check(
                [f"to demonstrate {missing} I need {len(roles)} objects named in the command; "
                 f"found {', '.join(labels) or 'none'}"],
                [f"name the {' and the '.join(roles)} in the command"]), "**can't learn it here**")
        return task, dict(zip(roles, labels, strict=False))

    def teach_scripted(self, missing: str, command: str, n: int = 4,
                       should_stop: Callable[[], bool] | None = None) -> Skill:
        """Record ``n`` scripted demonstrations of the missing capability and learn the skill.

        Emits ``progress`` (task ``demonstrations``: the fraction over all demos, estimated
        within each from the simulated time, and the wall time left) and a ``demo_recorded``
        per demonstration as it finishes; ``should_stop`` cancels between simulation steps.
        """
        from core.robot.demonstrator import demonstration_set

        task, objects = self.scripted_roles(missing, command)
        self.emit("info", f"recording {n} {self.demo_style}-style demonstrations of **{task}** "
                  f"({', '.join(f'{k}={v}' for k, v in objects.items())}), each checked",
                  task=task, n=n, style=self.demo_style)
        recs: list = []
        spent: list[float] = []
        shown = [0.0]  # the last fraction reported (updates at least PROGRESS_STEP apart)
        t0 = time.perf_counter()
        self.progress("demonstrations", f"demonstration 1/{n}...", phase="start", fraction=0.0,
                      index=1, of=n)

        def progress(i: int, seconds: float, rec) -> None:
            self._check_stop(should_stop, "demonstrations")
            if rec is not None:
                spent.append(seconds)
                recs.append(rec)
                redo = rec.meta.get("rejected") or []
                again = (f"; given again after: {'; '.join(redo)}" if redo else "")
                self.emit("demo_recorded", f"demonstration {i + 1}/{n} recorded "
                          f"({rec.duration:.1f} s, checked{again})", index=i + 1, of=n,
                          duration=rec.duration, rejected=redo)
                within = 1.0
            else:
                typical = float(np.mean(spent)) if spent else TYPICAL_DEMO_SECONDS
                within = min(0.95, seconds / typical)
            f = (i + within) / n
            if rec is None and f - shown[0] < PROGRESS_STEP:
                return
            shown[0] = f
            left = _remaining(t0, f)
            self.progress("demonstrations", f"demonstration {min(i + 1 + (rec is not None), n)}"
                          f"/{n}: {100 * f:.0f}% of all{_left(left)}", fraction=f,
                          remaining=left, index=i + 1, of=n, within=within)

        seed = int(self._rng.integers(1_000_000))
        try:
            demonstration_set(task, n=n, seed=seed, progress=progress, style=self.demo_style,
                              **objects)
        finally:
            self.progress("demonstrations", f"{len(recs)} of {n} demonstrations recorded",
                          phase="end", fraction=len(recs) / n)
        self._check_stop(should_stop, "teaching")
        return self.learn(recs, name_hint=missing or None)

    def learn(self, recordings, name_hint: str | None = None) -> Skill:
        self.progress("training", f"training a skill on {len(recordings)} demonstrations...",
                      phase="start")
        try:
            return learn_skill(recordings, self.library, self.reasoner, name_hint=name_hint,
                               scene=self.scene_name, emit=self._emit_event)
        finally:
            self.progress("training", "trained", phase="end", fraction=1.0)

    # ------------------------------------------------------------------ execution
    def trajectory(self, skill: Skill, bindings: dict[str, str], observation: Observation,
                   samples_per_second: float = 50.0):
        """The skill's trajectory for the bound objects' current poses, from the arm's pose."""
        from core.assistant.trajectory import skill_trajectory

        start = self.world.arm.tcp_pose() if self.world is not None else None
        return skill_trajectory(skill, observation, bindings, start,
                                symmetric=self.symmetric_frames,
                                samples_per_second=samples_per_second)

    def execute(self, skill: Skill, bindings: dict[str, str],
                should_stop: Callable[[], bool] | None = None) -> dict:
        """Generate the trajectory for the current poses, run it, judge it by physics."""
        from core.assistant.trajectory import plan_execution
        from core.robot.execute import execute_trajectory

        obs = self.last_observation or self.observe()
        world = self.ensure_world()
        self.progress("planning", "planning the motion (the arm's reach along the path)...",
                      phase="start")
        plan = plan_execution(skill, obs, bindings, world, symmetric=self.symmetric_frames)
        self.progress("planning", "planned", phase="end", fraction=1.0,
                      unreachable=int(plan.plan.stopping.sum()), choices=plan.choices,
                      touching=plan.touching)
        traj = plan.trajectory
        step = max(1, len(traj.position) // 100)
        self.emit("execution", f"executing **{skill.name}** ({traj.duration:.1f} s)",
                  skill=skill.name, phase="start", fraction=0.0, bindings=bindings,
                  path=np.round(traj.position[::step], 4).tolist(),
                  objects=[{"label": o.label, "position": o.position.round(4).tolist()}
                           for o in obs.objects])
        last = [0.0]
        t0 = time.perf_counter()

        def progress(f: float) -> None:  # called from the control loop: report the TCP too
            if f - last[0] >= 0.02 or f >= 1.0:
                last[0] = f
                tcp = world.arm.tcp_pose()[0]
                left = _remaining(t0, f)
                self.emit("execution", f"{skill.name}: {100 * f:.0f}%{_left(left)}",
                          skill=skill.name, phase="progress", fraction=float(f),
                          remaining=left, tcp=np.round(tcp, 4).tolist())

        result = execute_trajectory(world, plan.time, traj.position, traj.quaternion,
                                    traj.gripper, progress=progress, should_stop=should_stop,
                                    postures=plan.postures)
        self.emit("execution", f"{skill.name} finished in {time.perf_counter() - t0:.1f} s "
                  f"wall ({result.reason})", skill=skill.name, phase="end", fraction=1.0,
                  ok=bool(result.ok), reason=result.reason)
        outcome = judge(world, skill, bindings, result)
        self.last_outcome = outcome
        self.last_observation = None  # the world moved
        word = "succeeded" if outcome["success"] else "failed"
        self.emit("outcome", f"**{word}**: {outcome['reason']}", **outcome)
        return outcome

    # ------------------------------------------------------------------ slash commands
    def _slash(self, line: str) -> None:
        line, _ = clean_line(line)
        if len(line) > MAX_LINE:
            raise ValueError(f"a command of {len(line)} characters (at most {MAX_LINE}): "
                             f"{quote(line)}")
        try:
            argv = shlex.split(line[1:])
        except ValueError as exc:  # e.g. an unclosed quote
            raise ValueError(f"cannot read {quote(line)} ({exc}); try /help") from None
        if not argv:
            raise ValueError("usage: /COMMAND [ARGS], one of " + ", ".join(SLASH_USAGE.values()))
        cmd, args = argv[0].lower(), argv[1:]
        usage = SLASH_USAGE.get(cmd, "")
        if cmd == "scene":
            seed = None
            if "--seed" in args:
                i = args.index("--seed")
                if i + 1 >= len(args):
                    raise ValueError(f"usage: {usage} (--seed needs a number)")
                try:
                    seed = int(args[i + 1])
                except ValueError:
                    raise ValueError(f"usage: {usage} (the seed {quote(args[i + 1])} is not an "
                                     "integer)") from None
                del args[i:i + 2]
            if len(args) != 1 or len(args[0]) > 64:
                raise ValueError(f"usage: {usage}" + (f" (not a scene: {quote(args[0], 64)})"
                                                      if len(args) == 1 else ""))
            self.load_scene(args[0], seed)
        elif cmd == "perception":
            if not args or args[0] not in ("vision", "manual", "truth"):
                raise ValueError(f"usage: {usage}")
            cameras = self.cameras
            if len(args) > 1 and args[0] == "vision":
                if not args[1].isdigit() or not 1 <= int(args[1]) <= 8:
                    raise ValueError(f"usage: {usage} (cameras: a number from 1 to 8, not "
                                     f"{quote(args[1], 64)})")
                cameras = int(args[1])
            self.perception_mode, self.cameras = args[0], cameras
            if args[0] == "manual" and len(args) > 1:
                self.scene_file = args[1]
            self.emit("info", f"perception: {self.perception_mode}", mode=self.perception_mode)
        elif cmd == "library":
            if len(args) != 1 or len(args[0]) > 1024:
                raise ValueError(f"usage: {usage}" + (f" (a path of at most 1024 characters, "
                                                      f"not {quote(args[0])})"
                                                      if len(args) == 1 else ""))
            try:
                self.library = SkillLibrary.ensure(args[0])
            except OSError as exc:
                raise ValueError(f"cannot open the library {quote(args[0])}: "
                                 f"{exc.strerror or exc}") from None
            self.emit("info", f"library: {self.library.root} ({len(self.library)} skills)",
                      library=str(self.library.root))
        elif cmd == "symmetry":
            self.symmetric_frames = not args or args[0] in ("on", "true", "1")
            self.emit("info", f"symmetric frame choice: {self.symmetric_frames}",
                      symmetric=self.symmetric_frames)
        elif cmd in REFINE_COMMANDS:
            refine_command(self, cmd, args)
        elif cmd in ("skills", "help"):
            names = ", ".join(self.library.names()) or "none"
            self.emit("reply", f"skills: {names}. Commands: /scene NAME [--seed N], "
                      "/perception vision|manual|truth, /library DIR, /symmetry on|off, "
                      "/demo add SKILL, /move X Y Z, /via SKILL PHASE, /undo SKILL. Sentences "
                      "work too: \"add another demonstration to SKILL\", \"undo that\", "
                      "\"move the arm up 5 cm\".",
                      text=names)
        else:
            shown = f"/{cmd}" if len(cmd) <= 64 else quote(f"/{cmd}", 64)
            raise ValueError(f"unknown command {shown}; try /help")


SLASH_USAGE = {
    "scene": "/scene NAME [--seed N]",
    "perception": "/perception vision [CAMERAS]|manual [SCENE_FILE]|truth",
    "library": "/library DIR",
    "symmetry": "/symmetry on|off",
    "skills": "/skills",
    "help": "/help",
    **REFINE_USAGE,
}
"""The slash commands and their arguments (what a usage error says)."""


def judge(world, skill: Skill, bindings: dict[str, str], result) -> dict:
    """Physics-judged success of an execution, by the skill's goal phase."""
    from core.robot import checks

    phases = skill.schema.phases()
    goal = next((p for p in reversed(phases) if p in ("place", "pour", "insert")), "grasp")
    roles = [p.frame_role for p in skill.schema.primitive_skills]
    first, last = bindings[roles[0]], bindings[roles[-1]]
    if not result.ok:
        return {"success": False, "reason": f"execution stopped: {result.reason}", "goal": goal,
                "checks": {}}
    if goal == "place":
        c = checks.placed_on(world, first, last)
    elif goal == "pour":
        c = checks.poured(world, first, last)
    elif goal == "insert":
        held = bindings.get(roles[0]) if len(set(roles)) > 1 else _held_part(world, last)
        c = checks.inserted(world, held, last)
    else:
        c = checks.grasped(world, first)
    return {"success": bool(c.ok), "reason": c.reason, "goal": goal,
            "checks": {goal: {"ok": bool(c.ok), "reason": c.reason}}}


def _held_part(world, station: str) -> str:
    """For a skill that starts with the part in the hand: the ring-shaped object nearest the
    station (the part it was to insert)."""
    from core.objects import model_for

    rings = [o for o in world.objects_truth() if model_for(o["label"]).shape == "ring"]
    if not rings:
        raise ValueError("no ring-shaped object in the scene to check the insertion of")
    target = np.asarray(world.object_pose(station)[0])
    return min(rings, key=lambda o: float(np.linalg.norm(np.asarray(o["position"]) - target)))[
        "label"]


def _verdict_line(comp: dict) -> str:
    parts = " + ".join(f"{p['skill']}.{p['frame']}" for p in comp["parts"])
    rep = comp.get("report", {})
    why = rep.get("reason", "")
    return f"compatibility of {parts}: **{'holds' if comp['compatible'] else 'fails'}**. {why}"
