"""The CLASP terminal app: a chat that drives ``core.assistant.Assistant``.

The assistant is not thread-safe, so at most one *core job* runs at a time, in a thread worker;
it posts :class:`~clasp_tui.messages.CoreEvent` messages as the assistant emits events and a
:class:`~clasp_tui.messages.JobDone` at the end. Handlers on the main thread own every widget.
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import ClassVar

from textual import work
from textual.app import App, SystemCommand
from textual.binding import Binding, BindingType
from textual.screen import Screen
from textual.widgets import Input

from clasp_tui.adapters import compat_from_decision, compat_from_parts
from clasp_tui.messages import CoreEvent, JobDone
from core.assistant.events import Event
from core.assistant.preconditions import PreconditionError
from core.assistant.session import Assistant, CancelledError
from skill_library.library import SkillLibrary

__all__ = ["AppConfig", "ClaspApp", "make_app", "run_app", "short_path"]

PATH_WIDTH = 40
"""Longer library paths are shown as ``first/…/parent/name`` in the status bar."""


def short_path(path: str | Path, width: int = PATH_WIDTH) -> str:
    """``path`` with the home directory as ``~``, elided in the middle beyond ``width``."""
    p = Path(path).expanduser()
    try:
        text = "~/" + str(p.relative_to(Path.home()))
    except ValueError:
        text = str(p)
    parts = Path(text).parts
    if len(text) > width and len(parts) > 3:
        text = str(Path(parts[0], "…", *parts[-2:]))
    return text

LOADING_NOTICE = 1.0
"""Seconds after which a reasoner still loading at start is announced (a ``progress`` event of
task ``reasoner``: the status bar names it while it lasts)."""

Job = Callable[[Callable[[], bool]], object]
"""A core job: called with ``should_stop`` in a worker thread; its return value is reported."""


@dataclass
class AppConfig:
    """How to build the app (what ``clasp`` passes, or a test).

    ``assistant`` overrides everything else with a ready-made core; ``cursor_blink=False``
    makes screenshots deterministic.
    """

    library: str | Path | SkillLibrary | None = None
    scene: str = "tabletop"
    seed: int | None = None
    reasoner: str | None = None
    perception: str = "vision"
    assistant: Assistant | None = None
    cursor_blink: bool = True
    reasoner_config: str | Path | None = None


class ClaspApp(App):
    """The app; see :func:`make_app`."""

    CSS_PATH = "app.tcss"
    TITLE = "CLASP"
    SUB_TITLE = "teach a robot arm, then tell it what to do"
    BINDINGS: ClassVar[list[BindingType]] = [
        Binding("f2", "library", "Library", priority=True),
        Binding("f3", "plot", "Compat plot", priority=True),
        Binding("f4", "teach", "Teach", priority=True),
        Binding("f8", "cancel", "Cancel", priority=True),
        Binding("ctrl+q", "quit", "Quit", priority=True),
    ]

    def __init__(self, config: AppConfig | None = None) -> None:
        super().__init__()
        self.config = config or AppConfig()
        c = self.config
        if c.assistant is not None:
            self.assistant = c.assistant
            self.assistant._sink = self._emit
        else:
            self.assistant = Assistant(library=c.library, scene=c.scene, seed=c.seed,
                                       perception=c.perception, reasoner=c.reasoner,
                                       reasoner_config=c.reasoner_config, emit=self._emit)
        self.busy = False
        self.job_name = ""
        self.last_objects: list[dict] = []
        self.activity: dict[str, str] = {}
        """Long work in progress, by task (from ``progress`` events): what the status shows."""
        self._stop = threading.Event()
        self._callbacks: dict[str, Callable[[JobDone], None] | None] = {}

    # ------------------------------------------------------------------ screens
    def get_default_screen(self) -> Screen:
        from clasp_tui.screens.chat import ChatScreen

        return ChatScreen()

    @property
    def chat(self):
        """The chat screen (the bottom of the stack)."""
        return self.screen_stack[0]

    def get_system_commands(self, screen: Screen) -> Iterable[SystemCommand]:
        yield from super().get_system_commands(screen)
        yield SystemCommand("Teach a skill", "Open the demonstration capture screen",
                            self.action_teach)
        yield SystemCommand("Skill library", "List, export, rename, delete skills",
                            self.action_library)
        yield SystemCommand("Compatibility plot", "Plot the last composition's compatibility",
                            self.action_plot)
        yield SystemCommand("Cancel", "Stop the running simulation or training",
                            self.action_cancel)
        yield SystemCommand("Clear chat", "Clear the message log", self.action_clear)
        yield SystemCommand("Help", "What to type", lambda: self.submit("/help"))
        for name in self.assistant.library.names():
            yield SystemCommand(f"Plot {name}", f"Compatibility plot of {name}'s frames",
                                lambda n=name: self._plot_skill(n))
        for mode in ("truth", "vision"):
            yield SystemCommand(f"Perception: {mode}", f"Take object poses from {mode}",
                                lambda m=mode: self.submit(f"/perception {m}"))
        from core.robot.scenes import SCENES

        for scene in SCENES:
            yield SystemCommand(f"Scene: {scene}", f"Load the {scene} workcell",
                                lambda s=scene: self.submit(f"/scene {s}"))

    def on_mount(self) -> None:
        self._load_reasoner()

    @work(thread=True, group="reasoner", exit_on_error=False)
    def _load_reasoner(self) -> None:
        """Load the reasoner's model off the UI thread at start, so the first command does not
        wait for it; a load slower than LOADING_NOTICE seconds is announced."""
        reasoner = self.assistant.reasoner
        load = getattr(reasoner, "load", None)
        if load is None:
            return
        name = getattr(reasoner, "name", "reasoner")
        done, told = threading.Event(), threading.Event()

        def notice() -> None:
            if not done.is_set():
                told.set()
                self._emit(Event("progress", f"loading reasoner ({name})...",
                                 {"task": "reasoner", "phase": "start", "fraction": None,
                                  "reasoner": name}))

        timer = threading.Timer(LOADING_NOTICE, notice)
        timer.daemon = True
        timer.start()
        try:
            load()
            if hasattr(reasoner, "skill_scores"):  # the library's skill texts, embedded once
                reasoner.skill_scores("warm up", self.assistant.library.schemas())
        except Exception as exc:  # a reasoner that cannot load says why; the app stays up
            done.set()
            if told.is_set():
                self._emit(Event("progress", f"reasoner ({name}) failed",
                                 {"task": "reasoner", "phase": "end", "reasoner": name}))
            self._emit(Event("error", f"reasoner {name}: {exc}", {"reason": str(exc)}))
            return
        finally:
            done.set()
            timer.cancel()
        if told.is_set():
            self._emit(Event("progress", f"reasoner ({name}) ready",
                             {"task": "reasoner", "phase": "end", "fraction": 1.0,
                              "reasoner": name}))

    # ------------------------------------------------------------------ core jobs
    def _emit(self, event: Event) -> None:
        self.post_message(CoreEvent(event))  # thread-safe

    def run_job(self, name: str, job: Job,
                on_done: Callable[[JobDone], None] | None = None) -> bool:
        """Start ``job`` in a worker unless one is running (then warn and return False)."""
        if self.busy:
            self.notify(f"busy with {self.job_name}; F8 cancels it", severity="warning")
            return False
        self.busy, self.job_name = True, name
        self._stop.clear()
        self._callbacks[name] = on_done
        self._refresh_status()
        self._worker(name, job)
        return True

    @work(thread=True, group="core", exit_on_error=False)
    def _worker(self, name: str, job: Job) -> None:
        try:
            result = job(self._stop.is_set)
        except PreconditionError as exc:  # said plainly, with what to do
            self.assistant.refuse(exc.check, str(exc))
            self.post_message(JobDone(name, error=str(exc), cancelled=self._stop.is_set()))
            return
        except CancelledError as exc:
            self.assistant.emit("info", f"{exc}; nothing else was changed", cancelled=True)
            self.post_message(JobDone(name, error=str(exc), cancelled=True))
            return
        except Exception as exc:  # a failing job is an error event, never a crash
            self._emit(Event("error", f"{type(exc).__name__}: {exc}",
                             {"reason": str(exc), "type": type(exc).__name__}))
            self.post_message(JobDone(name, error=str(exc), cancelled=self._stop.is_set()))
            return
        self.post_message(JobDone(name, result, cancelled=self._stop.is_set()))

    def on_job_done(self, message: JobDone) -> None:
        self.busy, self.job_name = False, ""
        for task in [t for t in self.activity if t != "reasoner"]:
            del self.activity[task]  # a job's own progress ends with it
        callback = self._callbacks.pop(message.name, None)
        if message.cancelled:
            self.notify(f"{message.name} cancelled")
        if callback is not None:
            callback(message)
        self._refresh_status()

    def on_core_event(self, message: CoreEvent) -> None:
        ev = message.event
        if ev.kind == "observation":
            self.last_objects = list(ev.data.get("objects", []))
        if ev.kind == "progress":
            task = str(ev.data.get("task", ""))
            if ev.data.get("phase") == "end":
                self.activity.pop(task, None)
            else:
                self.activity[task] = ev.message.replace("**", "")
            self._refresh_status()
        if ev.kind == "error":
            self.notify(ev.message, title="error", severity="error", timeout=8)
        elif ev.kind == "compatibility":
            self.notify("F3 plots this compatibility check", timeout=4)
        elif ev.kind == "clarify" and ev.data.get("confirm"):
            self.notify("answer yes to go ahead, no to cancel", timeout=6)
        self.chat.show_event(ev)
        top = self.screen
        if top is not self.chat and hasattr(top, "show_event"):
            top.show_event(ev)
        if ev.kind == "demo_request":
            self.open_demo(ev.data.get("missing"), ev.data.get("command"), ev.message)
        if ev.kind == "info":
            self._refresh_status()

    def tune_inputs(self, screen: Screen) -> None:
        """Apply the config to a screen's inputs (called from each screen's ``on_mount``)."""
        for box in screen.query(Input):
            box.cursor_blink = self.config.cursor_blink

    def _refresh_status(self) -> None:
        if self.screen_stack:
            self.chat.refresh_status()

    # ------------------------------------------------------------------ input
    def submit(self, line: str) -> None:
        """Handle one chat line: app commands here, everything else to the assistant."""
        word = line.strip().lower()
        if word in ("teach", "/teach"):
            self.action_teach()
        elif word in ("/plot", "plot"):
            self.action_plot()
        elif word.startswith("/plot "):
            self.plot_parts(line.split()[1:])
        elif word in ("/library", "/skills library"):
            self.action_library()
        elif word in ("/quit", "/exit"):
            self.exit(0)
        elif (name := self._refine_target(line)) is not None:
            self.open_refine(name)
        elif word:
            self.run_job("command", lambda stop: self.assistant.handle(line, should_stop=stop))

    def _refine_target(self, line: str) -> str | None:
        """The skill ``line`` asks one more demonstration of (``/demo add NAME`` or a sentence:
        "add another demo to pick_and_pour"), which the teaching screen records; else None."""
        words = line.split()
        if line.strip().lower().startswith("/demo add ") and len(words) == 3:
            slash = line.strip()
        elif line.strip().startswith("/"):
            return None
        else:
            try:
                intent = self.assistant.intent(line)
            except Exception:  # a library that cannot be read: the assistant reports it
                return None
            slash = intent.slash if intent is not None else None
            if slash is None or not slash.startswith("/demo add "):
                return None
            self.chat.show_event(Event("info", f"read as `{slash}`", {"slash": slash}))
        name = slash.split()[2]
        return name if name in self.assistant.library.names() else None

    # ------------------------------------------------------------------ actions
    def action_cancel(self) -> None:
        if self.busy:
            self._stop.set()
            self.notify(f"cancelling {self.job_name}...")
        else:
            self.notify("nothing to cancel")

    def action_clear(self) -> None:
        self.chat.clear_log()

    def open_demo(self, missing: str | None = None, command: str | None = None,
                  prompt: str | None = None) -> None:
        from clasp_tui.screens.demo import DemoScreen

        if isinstance(self.screen, DemoScreen):
            return
        self.push_screen(DemoScreen(missing=missing, command=command, prompt=prompt))

    def open_refine(self, name: str) -> None:
        """The teaching screen for one more demonstration of skill ``name`` (``/demo add``):
        teleop, or F6 for the demonstrator; the skill is retrained as its next version."""
        from clasp_tui.screens.demo import DemoScreen

        if not isinstance(self.screen, DemoScreen):
            self.push_screen(DemoScreen(refine=name))

    def action_teach(self) -> None:
        p = self.assistant.pending
        if p is not None:
            self.open_demo(p.missing, self.assistant.pending_command, p.message)
        else:
            self.open_demo()

    def action_library(self) -> None:
        from clasp_tui.screens.library import LibraryScreen

        if not isinstance(self.screen, LibraryScreen):
            self.push_screen(LibraryScreen())

    def action_plot(self) -> None:
        from clasp_tui.screens.compat import CompatScreen

        try:
            data = compat_from_decision(self.assistant.last_decision, self.last_objects)
        except Exception as exc:  # plotting must never take the app down
            self.notify(f"cannot plot: {exc}", severity="error")
            return
        if data is None:
            self.notify("no composition yet: open a skill's plot from the library (F2)",
                        severity="warning")
            return
        self.push_screen(CompatScreen(data))

    def _plot_skill(self, name: str) -> None:
        from clasp_tui.adapters import compat_from_skill
        from clasp_tui.screens.compat import CompatScreen

        library, objects = self.assistant.library, list(self.last_objects)

        def opened(done: JobDone) -> None:
            if not done.error:
                self.push_screen(CompatScreen(done.result))

        self.run_job("plot", lambda stop: compat_from_skill(library.load(name), objects), opened)

    def plot_parts(self, args: list[str]) -> None:
        """``/plot SKILL.FRAME SKILL.FRAME``: the compatibility plot of two chosen local KMPs."""
        from clasp_tui.screens.compat import CompatScreen

        parts = [tuple(a.split(".", 1)) for a in args]
        if len(parts) != 2 or any(len(p) != 2 for p in parts):
            self.notify("usage: /plot SKILL.FRAME SKILL.FRAME", severity="warning")
            return
        library = self.assistant.library

        def opened(done: JobDone) -> None:
            if not done.error:
                self.push_screen(CompatScreen(done.result))

        self.run_job("plot", lambda stop: compat_from_parts(library, *parts), opened)

    def status_text(self) -> str:
        a = self.assistant
        lib = a.library
        state = f"busy: {self.job_name}" if self.busy else "idle"
        doing = [m for t, m in self.activity.items() if t != "execution"]
        if doing:
            state += " · " + " · ".join(doing)
        scene = Path(a.scene_name).name if a.scene_name.endswith((".yaml", ".yml")) \
            else a.scene_name
        n = len(lib)  # reads the library directory: once per refresh
        return (f"scene {scene} │ perception {a.perception_mode} │ reasoner "
                f"{getattr(a.reasoner, 'name', '?')} │ library {short_path(lib.root)} "
                f"({n} skill{'s' * (n != 1)}) │ {state}")


def make_app(config: AppConfig | None = None, **kwargs) -> ClaspApp:
    """Build the app a user gets (tests call this). ``kwargs`` fill an :class:`AppConfig`."""
    return ClaspApp(config if config is not None else AppConfig(**kwargs))


def run_app(library: str | Path | None = None, scene: str = "tabletop", seed: int | None = None,
            reasoner: str | None = None, perception: str = "vision",
            reasoner_config: str | Path | None = None) -> int:
    """Run the TUI until the user quits; returns the exit code."""
    import sys

    from core.vlm.reasoner import ReasonerError

    try:
        app = make_app(library=library, scene=scene, seed=seed, reasoner=reasoner,
                       perception=perception, reasoner_config=reasoner_config)
    except ReasonerError as exc:
        print(f"clasp: {exc}", file=sys.stderr)
        return 2
    try:
        code = app.run()
    finally:
        app.assistant.close()
    return int(code or 0)
