"""Demonstration capture: keyboard teleop of the hand, or the scripted demonstrator, then
training, schema review and a retry of the command that asked for the demonstration."""

from __future__ import annotations

from typing import ClassVar

import numpy as np
from textual.app import ComposeResult
from textual.binding import Binding, BindingType
from textual.containers import Horizontal
from textual.screen import Screen
from textual.widgets import Footer, Header, ProgressBar, Static

from clasp_tui.adapters import TeachSession, take_pending
from clasp_tui.messages import JobDone
from clasp_tui.plots import marker_letters, path_specs
from clasp_tui.widgets.plot import PlotView
from core.assistant.events import Event
from core.assistant.session import SCRIPTED_TASKS

__all__ = ["DEFAULT_PROMPT", "DemoScreen"]

DEFAULT_PROMPT = ("Please demonstrate by guiding the end effector: move the hand to the objects, "
                  "close the gripper to grasp, open it to release.")
TICK = 0.05
"""Seconds of simulation per timer tick while the arm is live."""
LIVE_AFTER_KEY = 2.0
"""Seconds the simulation keeps running after the last key (the arm settles), when idle."""

KEYS = ("w/s +x/-x · a/d +y/-y · r/f up/down · u/o roll · i/k pitch · j/l yaw · g gripper · "
        "space start/stop · x discard · y keep anyway · F5 accept · F6 scripted · Esc back")


class DemoScreen(Screen):
    """Capture ``n`` demonstrations of ``missing`` (what ``command`` needed), or of anything.

    With ``autostart`` the teleop session (the assistant's workcell, in gravity compensation)
    starts as soon as the assistant is idle; else on the first teleop key.
    """

    BINDINGS: ClassVar[list[BindingType]] = [
        *(Binding(k, f"move({x}, {y}, {z})", show=False) for k, x, y, z in (
            ("w", 1, 0, 0), ("s", -1, 0, 0), ("a", 0, 1, 0), ("d", 0, -1, 0),
            ("r", 0, 0, 1), ("f", 0, 0, -1))),
        *(Binding(k, f"turn({x}, {y}, {z})", show=False) for k, x, y, z in (
            ("u", 1, 0, 0), ("o", -1, 0, 0), ("i", 0, 1, 0), ("k", 0, -1, 0),
            ("j", 0, 0, 1), ("l", 0, 0, -1))),
        Binding("g", "gripper", "Gripper"),
        Binding("space", "record", "Start/stop"),
        Binding("x", "discard", "Discard"),
        Binding("y", "keep", "Keep anyway", show=False),
        Binding("f5", "accept", "Accept", priority=True),
        Binding("f6", "scripted", "Scripted demo", priority=True),
        Binding("escape", "back", "Back", priority=True),
    ]

    def __init__(self, missing: str | None = None, command: str | None = None,
                 prompt: str | None = None, n: int = 4, autostart: bool = True,
                 refine: str | None = None) -> None:
        super().__init__()
        self.refine = refine  # a learned skill to retrain with the demonstrations kept here
        if refine:
            n = 1
            prompt = prompt or (f"One more demonstration of {refine}: guide the end effector "
                                "through the task (space starts and stops), F5 retrains the "
                                "skill with it, F6 asks the demonstrator instead.")
        self.autostart = autostart  # False: no workcell until the first teleop key
        self.missing, self.command, self.n = missing, command, n
        self.prompt = prompt or DEFAULT_PROMPT
        self.session: TeachSession | None = None
        self.state = "idle"
        self.note = ""
        self.demo_paths: list[np.ndarray] = []
        self._live = 0.0

    # ------------------------------------------------------------------ layout
    def compose(self) -> ComposeResult:
        yield Header(show_clock=False)
        what = f" (missing: **{self.missing}**)" if self.missing else ""
        yield Static(self.prompt + what.replace("**", ""), id="prompt", classes="prompt")
        yield Static("", id="state")
        yield ProgressBar(total=self.n, show_eta=False, id="demo-bar")
        with Horizontal(classes="plots"):
            yield PlotView(id="top")
            yield PlotView(id="side")
        yield Static("", id="legend", classes="hint")
        yield Static(KEYS, classes="hint")
        yield Footer()

    def on_mount(self) -> None:
        self._redraw()
        self.set_interval(TICK, self._tick)
        if self.autostart:
            self.set_timer(0.01, self._try_start)

    def _try_start(self) -> None:
        """Show the workcell as soon as the assistant is free (it may still be finishing the
        command that asked for this demonstration)."""
        if self.session is not None or self.state.startswith(("training", "learned", "recording")):
            return
        if self.app.busy:
            self.set_timer(0.2, self._try_start)
            return
        if self._ensure_session() is not None:
            self._live = 0.0
            self._redraw()

    # ------------------------------------------------------------------ state
    @property
    def count(self) -> int:
        return len(self.session.accepted) if self.session else len(self.demo_paths)

    def _ensure_session(self) -> TeachSession | None:
        if self.session is None:
            if self.app.busy:
                self.notify("wait: the assistant is busy", severity="warning")
                return None
            try:
                task, roles = self._teaching_task()
                self.session = TeachSession(self.app.assistant, n=self.n, task=task,
                                            roles=roles)
            except Exception as exc:  # no workcell: say why, keep the screen
                self.notify(f"cannot start teleop: {exc}", severity="error")
                return None
        self._live = LIVE_AFTER_KEY
        return self.session

    def _tick(self) -> None:
        s = self.session
        if s is None or self.app.busy or (self._live <= 0 and not s.recording):
            return
        try:
            s.tick(TICK)
        except Exception as exc:
            self.notify(f"simulation error: {exc}", severity="error")
            self._live = 0.0
            return
        self._live -= TICK
        self._redraw()

    def _redraw(self) -> None:
        s = self.session
        if s is not None:
            st = s.status()
            objects, tcp, target = st["objects"], np.array(st["position"]), np.array(st["target"])
            path = np.array(s.path) if s.recording and s.path else None
            demos = [r.position for r in s.accepted]
            grip = "open" if st["gripper_open"] else "closed"
            rec = f"● recording ({len(s.path)} samples)" if s.recording else "not recording"
            state = f"{rec} · gripper {grip} · hand error {1000 * st['hand_error']:.0f} mm"
        else:
            objects, tcp, target, path = self._objects(), None, None, None
            demos = self.demo_paths
            state = self.state
        top, side = path_specs(objects, path, demos, tcp, target)
        self.query_one("#top", PlotView).spec = top
        self.query_one("#side", PlotView).spec = side
        letters = marker_letters([o["label"] for o in objects])
        self.query_one("#legend", Static).update(
            "  ".join(f"{ch} {label}" for label, ch in letters.items()) + "  @ TCP  + hand")
        i = min(self.count + 1, self.n)
        note = f" · {self.note}" if self.note else ""
        self.query_one("#state", Static).update(
            f"demo {i} of {self.n} · {self.count} kept · {state}{note}")
        self.query_one("#demo-bar", ProgressBar).update(progress=min(self.count, self.n))

    def _objects(self) -> list[dict]:
        return list(self.app.last_objects)

    def show_event(self, ev: Event) -> None:
        """Core events while this screen is open: scripted demos and training progress."""
        bar = self.query_one("#demo-bar", ProgressBar)
        if ev.kind == "progress" and ev.data.get("task") == "demonstrations":
            if ev.data.get("phase") == "end" or ev.data.get("fraction") is None:
                return
            n = int(ev.data.get("of") or self.n)
            within = float(ev.data.get("within", 0.0))
            left = ev.data.get("remaining")
            i = int(ev.data.get("index", 1))
            self.state = (f"scripted demonstration {i}/{n}: {100 * within:.0f}%"
                          + ("" if left is None else f" · about {float(left):.0f} s left "
                             "in all"))
            bar.update(total=n, progress=n * float(ev.data["fraction"]))
        elif ev.kind == "progress" and ev.data.get("task") == "training":
            if ev.data.get("phase") != "start":
                return
            self.state = "training the skill..."
            bar.update(total=None)
        elif ev.kind == "demo_recorded":
            self.state = f"scripted demonstration {ev.data.get('index')}/{ev.data.get('of')} " \
                         "recorded"
            self.demo_paths.append(np.zeros((0, 3)))
            bar.update(total=self.n, progress=ev.data.get("index", 0))
        elif ev.kind == "outcome" and ev.data.get("executed") is False:
            self.state = ev.message.replace("**", "").replace("`", "")
        elif ev.kind == "skill_trained":
            self.state = f"trained {ev.data.get('skill')} in {ev.data.get('seconds', 0):.1f} s"
        elif ev.kind == "error":
            self.state = "error: " + ev.message
        else:
            return
        self.note = ""
        if self.session is None:  # scripted lines say which demonstration themselves
            scripted = ev.kind in ("progress", "demo_recorded")
            self.query_one("#state", Static).update(
                self.state if scripted else
                f"demo {min(len(self.demo_paths), self.n)} of {self.n} · {self.state}")

    # ------------------------------------------------------------------ teleop actions
    def action_move(self, x: int, y: int, z: int) -> None:
        if (s := self._ensure_session()) is not None:
            s.teleop.translate(x, y, z)
            self._redraw()

    def action_turn(self, x: int, y: int, z: int) -> None:
        if (s := self._ensure_session()) is not None:
            s.teleop.rotate(x, y, z)
            self._redraw()

    def action_gripper(self) -> None:
        if (s := self._ensure_session()) is not None:
            self.note = "gripper " + ("opened" if s.teleop.toggle_gripper() else "closed")
            self._redraw()

    def action_record(self) -> None:
        s = self._ensure_session()
        if s is None:
            return
        try:
            if s.recording:
                rec = s.stop()
                if s.suspect is None:
                    self.note = (f"kept demonstration {len(s.accepted)} ({rec.duration:.1f} s; "
                                 f"checked: {s.last_check.reason})")
                else:
                    self.note = (f"not kept: {s.suspect[1].reason}. Press y to keep it anyway; "
                                 "recording the next one discards it")
            else:
                s.start()
                self.note = "recording: guide the hand, space to stop"
        except Exception as exc:
            self.notify(str(exc), severity="error")
        self._redraw()

    def action_keep(self) -> None:
        if self.session is not None:
            self.note = self.session.keep()
            self._redraw()

    def _teaching_task(self) -> tuple[str | None, dict[str, str]]:
        """The task the demonstrations should show, from the request that opened this screen
        (a person teaching by teleop grasps the ring for an insertion themselves)."""
        if self.refine:
            from core.assistant.refine import skill_task

            try:
                task, roles = skill_task(self.app.assistant.library.load(self.refine))
            except Exception:  # taught by teleop: check what can be checked
                return None, {}
            return ("pick_and_insert" if task == "insert" else task), roles
        if not self.missing or self.missing not in SCRIPTED_TASKS or not self.command:
            return None, {}
        try:
            task, roles = self.app.assistant.scripted_roles(self.missing, self.command)
        except Exception:  # the objects are not in the scene: check what can be checked
            return None, {}
        return ("pick_and_insert" if task == "insert" else task), roles

    def action_discard(self) -> None:
        if self.session is not None:
            self.note = self.session.discard()
            self._redraw()

    # ------------------------------------------------------------------ learning
    def action_accept(self) -> None:
        s = self.session
        least = 1 if self.refine else 2
        if s is None or len(s.accepted) < least or s.recording:
            self.notify(f"record at least {'one demonstration' if least == 1 else 'two'} "
                        "first (space starts and stops)", severity="warning")
            return
        recordings = list(s.accepted)
        s.close()
        self.session = None
        self.demo_paths = [r.position for r in recordings]
        if self.refine:
            from core.assistant.refine import add_recordings

            name = self.refine
            self._start_training(lambda stop: add_recordings(self.app.assistant, name,
                                                             recordings))
            return
        self._start_training(lambda stop: self.app.assistant.learn(recordings, None))

    def action_scripted(self) -> None:
        if self.refine:
            from core.assistant.refine import add_demonstration

            if self.session is not None:
                self.session.close()
                self.session = None
            name = self.refine
            self._start_training(lambda stop: add_demonstration(self.app.assistant, name),
                                 recorded=False)
            return
        if not self.missing or self.missing not in SCRIPTED_TASKS or not self.command:
            self.notify("the scripted demonstrator needs a demonstration request it knows "
                        f"({', '.join(SCRIPTED_TASKS)}); teach by teleop instead",
                        severity="warning")
            return
        if self.session is not None:
            self.session.close()
            self.session = None
        missing, command = self.missing, self.command
        if self.app.assistant.pending is not None:
            take_pending(self.app.assistant)
        self._start_training(
            lambda stop: self.app.assistant.teach_scripted(missing, command, n=self.n,
                                                           should_stop=stop),
            recorded=False)

    def _start_training(self, job, recorded: bool = True) -> None:
        """Run ``job`` (it returns the new Skill); with the demonstrations already recorded the
        bar shows "busy" until trained, else it counts the scripted demonstrations."""
        self.state = "training..." if recorded else "recording scripted demonstrations..."
        self._redraw()
        if recorded:
            self.query_one("#demo-bar", ProgressBar).update(total=None)
        else:
            self.demo_paths = []
            self.query_one("#demo-bar", ProgressBar).update(total=self.n, progress=0)
        self.app.run_job("teach", job, self._trained)

    def _trained(self, done: JobDone) -> None:
        if done.cancelled:
            self.query_one("#demo-bar", ProgressBar).update(total=self.n, progress=0)
            self.state = "cancelled: F6 records the scripted demonstrations again"
            self._redraw()
            return
        self.query_one("#demo-bar", ProgressBar).update(total=self.n, progress=self.n)
        if self.refine and done.result is None and not done.error:
            self.state = "not used: the demonstration failed its check (the chat says why); " \
                         "record another, or F6"
            self._redraw()
            return
        if done.error or done.result is None:
            if not self.state.startswith(("I ", "can't", "not started")):
                self.state = f"training failed: {done.error.replace('**', '')}" \
                    if done.error else "training failed"
            self._redraw()
            return
        skill = done.result
        self.demo_paths = [r.position for r in skill.recordings]
        if self.refine:  # a new version of a skill the user already reviewed
            version = skill.provenance.get("version", 1)
            self.app.pop_screen()
            self.app.chat.refresh_status()
            self.app.notify(f"{skill.name} version {version}: /undo {skill.name} puts the "
                            "previous one back", timeout=6)
            return
        self.state = f"learned {skill.name}: review its schema"
        self._redraw()
        from clasp_tui.screens.review import ReviewScreen

        self.app.push_screen(ReviewScreen(skill.name, skill), self._reviewed)

    def _reviewed(self, name: str | None) -> None:
        command = self.command
        if self.app.assistant.pending is not None:
            take_pending(self.app.assistant)
        self.app.pop_screen()
        self.app.chat.refresh_status()
        if command:
            self.app.chat.log_widget.add("info", f"retrying with **{name}** learned: {command}")
            self.app.run_job("command", lambda stop: _retry(self.app.assistant, command, stop))

    def action_back(self) -> None:
        if self.session is not None:
            self.session.close()
            self.session = None
        self.app.pop_screen()


def _retry(assistant, command: str, should_stop) -> object:
    """Reload the scene (demonstrations moved the objects), then run the command again."""
    assistant.load_scene(assistant.scene_name, assistant.seed)
    return assistant.handle(command, should_stop=should_stop)
