"""Scripted kinesthetic demonstrations: a simulated person drags the arm through a task.

The person's :class:`~core.robot.teach.Hand` pulls the gravity-compensated arm along minimum-jerk
segments between object-relative waypoints, as a person would: durations vary by about +-20 %, the
path between objects bows sideways by a few centimetres, and near objects the person slows down and
corrects until the tool is within 1.5 mm of where it should be (closing the loop by eye). The
:class:`~core.robot.teach.Recorder` samples the TCP at 100 Hz.

Grasps: objects are taken from the top across their narrow side (x axis), the TCP pointing down
(a can wider than the gripper by its rim); a pour source is taken from the side at its end
(approach along its long y axis, fingers across x), and the pour is a roll of the wrist about the
approach axis or, when the mouth's long rim would spill past the target, a pitch over the short
rim (:func:`pour_mode`).
"""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import pybullet as p

from core.objects import GRASP_OPENING, GRASP_REACH, GRIPPER_MAX, grasp_anchor, model_for
from core.robot.control import rotvec
from core.robot.execute import min_jerk
from core.robot.recording import Recording
from core.robot.scenes import make_scene
from core.robot.teach import Hand, Recorder
from core.robot.vec import norm
from core.robot.world import DT, World

__all__ = ["STYLES", "TASKS", "Habits", "demonstration_set", "grasp_pose", "scripted_demo",
           "top_down"]

TASKS = {
    "pick_and_place": ("pick_place", ("pick", "place")),
    "pick_and_pour": ("pick_pour", ("source", "target")),
    "insert": ("insert", ("ring", "station")),
    "pick_and_insert": ("insert", ("ring", "station")),
    "pick": ("pick", ("pick",)),
}
"""Task name -> (scene maker name, object roles)."""

PALM_CLEARANCE = 0.038
"""Distance from the TCP up to the underside of the hand (m), with a small margin."""
LIFT = 0.15
"""Lift height (m) after a grasp."""
SIDE_HEIGHT = 0.004
"""A pour source is taken from the side, the TCP this far above its centre (m)."""
POUR_APPROACH = np.pi / 4
"""Preferred world direction (rad) of the side-grasp approach: comfortable for the Panda's wrist."""
CAN_APPROACH = np.deg2rad(100.0)
"""World direction (rad) of the approach while pouring into a can: across the reach of the arm
(at the targets' positions, 0.5 m ahead and to the left), so the wrist stays well away from the
shoulder with the source held out in front of the hand."""
POUR_TILT = 120.0
"""How far (deg) the source is tipped, by a roll about the approach axis or a pitch."""
POUR_LEAD = -0.03
"""Offset (m) of the pour lip from the target centre along the mouth's facing direction: the lip
is held short of the centre, towards the side the can body is on, so the stream lands mid-box."""
PITCH_POSTURE = np.radians([-50.0, 44.0, 0.0, -129.0, 99.0, 91.0, -128.0])
"""Where the demonstrator's other hand keeps the elbow for a pitch pour: out to the side, the
wrist turned half a turn (hand x axis up). From the home posture the arm would drift into a
folded, shoulder-at-its-limit configuration on the way to the side grasp."""
ROLL_REACH = 0.033
"""A side grasp for a roll pour takes the source this far (m) in from its end face: the palm
stays about 8 mm short of the end (at 40.5 mm the palm touched the can's end as soon as an
execution sat 2.5 mm deeper than the demonstration, and pressed on it with 70 N by the pour;
measured on dev scenes of the tabletop pour)."""
PITCH_LEAD = -0.04
PITCH_LIP = 0.02
PITCH_REACH = 0.030
PITCH_TIME = 3.0
PITCH_BRINK = 85.0
"""Pitch pour (a tall box over a can, see :func:`pour_mode`): the lip is held ``PITCH_LEAD`` (m)
short of the target's centre and ``PITCH_LIP`` (m) above its rim; the fingers take the box
``PITCH_REACH`` (m) from its end face; the person tips it quickly to ``PITCH_BRINK`` (deg, just
before anything spills), settles the lip, then tips on to ``POUR_TILT`` in ``PITCH_TIME`` (s).
Measured on 10 scenes: 9-10 of 10 particles in the can each time."""
ELBOW = 8.0
"""Null-space posture stiffness (Nm/rad) of the demonstrator's second hand on the elbow."""


def _rz(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def top_down(yaw: float) -> np.ndarray:
    """TCP rotation (3, 3) pointing down, fingers closing along ``Rz(yaw) (0, -1, 0)``."""
    return _rz(yaw) @ np.diag([1.0, -1.0, -1.0])


def _yaw_of(quaternion) -> float:
    x, y, z, w = quaternion
    return float(np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z)))


def _wrap_half(a: float) -> float:
    """Wrap a grasp yaw into [-pi/4, 3 pi/4) (a two-finger grasp is symmetric under pi).

    The TCP points down, so joint 7 turns opposite to the yaw: ``q7 ~ pi/4 - yaw``; this window
    keeps joint 7 within about +-pi/2 of zero, far from its +-2.9 rad limits.
    """
    return (a + np.pi / 4) % np.pi - np.pi / 4


def grasp_pose(label: str, position, quaternion,
               depth: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Top grasp of an upright object: TCP position (3,) and rotation (3, 3).

    The fingers close along the object's x axis (its narrow side; for round objects the world y
    axis, their frame's x axis, :data:`core.assistant.frames.ROUND_YAW`); the TCP sits ``depth``
    (default :data:`~core.objects.GRASP_REACH`, 30 mm) below the top of tall objects (the
    palm clears the top) and just above the centre of low ones. An open can wider than the
    gripper is taken by its wall on the rim's -y side (:func:`core.objects.grasp_anchor`).
    """
    m = model_for(label)
    opening = GRASP_OPENING
    rim = m.shape == "open_cylinder" and m.size[0] > opening
    if not m.graspable or (m.size[0] > opening and not rim):
        why = (f"its narrow side is {m.size[0] * 1000:.0f} mm and the gripper opens to "
               f"{GRIPPER_MAX * 1000:.0f} mm" if m.graspable else "it is not graspable")
        raise ValueError(f"{label!r} cannot be grasped: {why}")
    h = m.size[2]
    c = np.asarray(position, dtype=float)
    if m.shape == "sphere":
        dz, yaw = 0.006, 0.0  # the palm just clears the top, the fingers reach the equator
    elif m.shape == "ring":
        dz, yaw = 0.004, 0.0
    elif rim:  # on the world -y side: a round object's frame x axis (see ROUND_YAW)
        y = -grasp_anchor(m, opening)[0]
        return c + np.array([0.0, y, h / 2 - (GRASP_REACH if depth is None else depth)]), \
            top_down(0.0)
    else:
        dz = max(h / 2 - (GRASP_REACH if depth is None else depth), -h / 2 + 0.012)
        yaw = _wrap_half(_yaw_of(quaternion) + np.pi / 2)
    return c + np.array([0.0, 0.0, dz]), top_down(yaw)


def _side(a: np.ndarray, up: bool = False) -> np.ndarray:
    """TCP rotation (3, 3) of a side grasp: approach ``a`` (horizontal), hand x axis down (or up:
    the hand turned half a turn about the approach, which keeps joint 7 clear of its limit
    while the hand pitches down)."""
    x = np.array([0.0, 0.0, 1.0 if up else -1.0])
    return np.column_stack([x, np.cross(a, x), a])


STYLES = ("scripted", "human")
TREMOR_RESPONSE = 2.0
"""How far the TCP follows a shake of the hand target at frequency ``f``: ``TREMOR_RESPONSE /
f**2`` (Hz^2; the dragged arm is a mass on the hand's spring well above its 1.4 Hz resonance).
Measured: 0.031, 0.020 and 0.014 mm of TCP per mm of hand at 8, 10 and 12 Hz."""


@dataclass(frozen=True)
class Habits:
    """How one person gives one demonstration (drawn per demonstration by :meth:`draw`).

    Attributes
    ----------
    speed : (float, float)
        Each motion segment runs at a speed factor drawn uniformly from this range (its duration
        is the nominal one divided by it).
    warp : float
        Within a segment the speed is not the minimum-jerk profile: the phase is warped by
        ``u + a sin(2 pi u) / (2 pi)`` with ``a`` uniform in ``[-warp, warp]`` (monotone).
    pauses : tuple of (int, float)
        (segment index, seconds): the person stops after these segments.
    overshoot : float
        Probability that a precise approach first overshoots the goal (by 5-12 mm along the
        horizontal part of the motion, never down into what lies below) and then corrects
        back.
    tremor : (float, float, (3,) float)
        Amplitude (m, at the TCP: what the recording shows), frequency (Hz) and per-axis phases
        of the hand's tremor (amplitude 0: none).
    grip_delay : float
        The gripper button is pressed up to this long (s, uniform) after the hand arrives.
    grasp_shift : float
        The grasp point lies up to this far (m, uniform) along the object's long axis from
        where the scripted style takes it (clipped to what still grasps).
    grasp_turn : float
        The hand is turned up to this much (rad, uniform) about the vertical from the square
        grasp.
    approach : (float, float)
        Height (m) above the grasp from which a top grasp descends, uniform in this range.
    release_shift : float
        The release point lies up to this far (m, uniform per axis) from the target's centre
        (clipped so the object still lands on it).
    pour_jitter : float
        The pour lip and the side grasp's depth and height vary by up to this much (m).
    """

    speed: tuple[float, float] = (1 / 1.2, 1 / 0.85)
    warp: float = 0.0
    pauses: tuple = ()
    overshoot: float = 0.0
    tremor: tuple = (0.0, 10.0, (0.0, 0.0, 0.0))
    grip_delay: float = 0.0
    grasp_shift: float = 0.0
    grasp_turn: float = 0.0
    approach: tuple[float, float] = (0.12, 0.12)
    release_shift: float = 0.0
    pour_jitter: float = 0.0

    @classmethod
    def draw(cls, style: str, rng: np.random.Generator) -> Habits:
        """The habits of one demonstration in ``style``.

        ``scripted``: the nominal motion with a +-20 % duration per segment and a bowed transit
        (nothing else varies). ``human``: speed 0.6-1.6x per segment, warped within it
        (``warp`` 0.5), one or two pauses of 0.2-1 s after random segments among the first
        eight, a 35 % chance of overshoot-and-correct at each precise approach, a tremor of
        1-2 mm at 8-12 Hz, the gripper pressed 0-0.4 s after arriving, the grasp point up to
        +-10 mm along the object and the hand up to +-10 deg off square, the top grasp
        descending from 8-16 cm, the release up to +-8 mm off centre and the pour's lip and
        side grasp varied by up to 4 mm.
        """
        if style == "scripted":
            return cls()
        if style != "human":
            raise ValueError(f"unknown demonstration style {style!r}; known: {', '.join(STYLES)}")
        k = int(rng.integers(1, 3))
        pauses = tuple(sorted((int(i), float(rng.uniform(0.2, 1.0)))
                              for i in rng.choice(8, size=k, replace=False)))
        return cls(speed=(0.6, 1.6), warp=0.5, pauses=pauses, overshoot=0.35,
                   tremor=(float(rng.uniform(0.001, 0.002)), float(rng.uniform(8.0, 12.0)),
                           tuple(float(x) for x in rng.uniform(0, 2 * np.pi, 3))),
                   grip_delay=0.4, grasp_shift=0.010, grasp_turn=np.radians(10.0),
                   approach=(0.08, 0.16), release_shift=0.008, pour_jitter=0.004)


class _Person:
    """Drives the hand along segments and records; the verbs of a demonstration."""

    def __init__(self, world: World, rng: np.random.Generator, tempo: float = 1.0,
                 habits: Habits | None = None) -> None:
        self.world = world
        self.rng = rng
        self.habits = habits or Habits()
        self.hand = Hand(world, elbow=ELBOW)
        amp, hz, phases = self.habits.tremor
        if amp > 0:  # the TCP's tremor amplitude, through the arm's response at that frequency
            ph = np.asarray(phases)
            push = amp * hz**2 / TREMOR_RESPONSE / np.sqrt(3.0)
            self.hand.tremor = lambda t: push * np.sin(2 * np.pi * hz * t + ph)
        self.hand.attach()
        self.recorder = Recorder(world)
        self.tempo = tempo
        self.segments = 0
        self.pos, _ = world.arm.tcp_pose()
        self.rot = self.hand.target_rotation.copy()

    def t(self, seconds: float) -> float:
        return seconds * self.tempo / self.rng.uniform(*self.habits.speed)

    def pause(self, seconds: float) -> None:
        self.hand.target_twist = np.zeros(6)
        self.world.step(int(self.t(seconds) / DT))

    def path(self, f: Callable[[float], tuple[np.ndarray, np.ndarray]], duration: float) -> None:
        """Follow ``f(b) -> (position, rotation)`` for a min-jerk phase ``b`` in [0, 1] (warped
        by the person's habits)."""
        n = max(2, int(duration / DT))
        every = 5
        a = self.rng.uniform(-self.habits.warp, self.habits.warp) if self.habits.warp else 0.0
        prev = f(0.0)
        for k in range(0, n, every):
            u = min(1.0, (k + every) / n)
            u = u + a * np.sin(2 * np.pi * u) / (2 * np.pi)
            b, _ = min_jerk(np.array(u))
            pos, R = f(float(b))
            v = (pos - prev[0]) / (every * DT)
            w = rotvec(R @ prev[1].T) / (every * DT)
            self.hand.target_position, self.hand.target_rotation = pos, R
            self.hand.target_twist = np.concatenate([v, w])
            self.world.step(every)
            prev = (pos, R)
        self.pos, self.rot = prev
        self.hand.target_twist = np.zeros(6)

    def go(self, pos, R, speed: float = 0.25, via: float = 0.0, precise: bool = False,
           tol: float = 0.0015) -> None:
        """Move to ``(pos, R)`` at about ``speed`` m/s; ``via`` bows the path sideways (m)."""
        p0, R0 = self.pos.copy(), self.rot.copy()
        pos = np.asarray(pos, dtype=float)
        d = pos - p0
        rv = rotvec(R @ R0.T)
        ang = norm(rv)
        duration = self.t(max(0.6, 1.875 * norm(d) / speed, 1.875 * ang / 1.2))
        side = np.cross(d, [0.0, 0.0, 1.0])
        ns = norm(side)
        bow = side / ns * via * self.rng.uniform(-1, 1) if ns > 1e-6 and via else np.zeros(3)
        lift = np.array([0, 0, via * self.rng.uniform(0, 1)]) if via else np.zeros(3)

        def f(b: float):
            return (p0 + b * d + np.sin(np.pi * b) * (bow + lift),
                    _exp(b * rv) @ R0)

        flat = np.array([d[0], d[1], 0.0])  # never deeper into what is below the goal
        overshoot = (precise and norm(flat) > 0.005
                     and self.rng.uniform() < self.habits.overshoot)
        if overshoot:  # past the goal along the motion, then back by eye
            beyond = flat / norm(flat) * self.rng.uniform(0.005, 0.012)
            self.path(lambda b: (f(b)[0] + b * beyond, f(b)[1]), duration)
        else:
            self.path(f, duration)
        if precise:
            self.correct(pos, R, tol)
        for i, seconds in self.habits.pauses:
            if i == self.segments:
                self.hand.target_twist = np.zeros(6)
                self.world.step(int(seconds / DT))
        self.segments += 1

    def correct(self, pos, R, tol: float, timeout: float = 2.5) -> None:
        """Close the loop by eye: nudge the hand until the TCP is within ``tol`` of ``pos``."""
        bias = np.zeros(3)
        for _ in range(int(timeout / 0.02)):
            self.world.step(20)
            kin = self.world.arm.kinematics()
            e = pos - kin.position
            speed = norm(kin.velocity[:3])
            if norm(e) < tol and speed < 0.005:
                break
            if speed < 0.01:  # settled but off (a held object's weight): nudge the hand
                bias += 0.1 * e
                self.hand.target_position = pos + bias
        self.hand.target_rotation = R
        self.pos, self.rot = self.hand.target_position.copy(), R

    def grip(self, open_: bool, wait: float = 0.5) -> None:
        if self.habits.grip_delay:
            self.world.step(int(self.rng.uniform(0.0, self.habits.grip_delay) / DT))
        self.hand.gripper(open_)
        self.pause(wait)

    def vary_grasp(self, label: str, g: np.ndarray, R: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The grasp ``(g, R)`` as this person takes it: shifted along the hand's x axis (the
        object's long side, across the closing direction) and turned about the vertical, within
        what still grasps (the fingers stay 15 mm inside the object's extent that way)."""
        h = self.habits
        if not (h.grasp_shift or h.grasp_turn):
            return g, R
        m = model_for(label)
        along = R[:, 0]  # across the closing direction: the object's long (y) side
        room = max(0.0, min(h.grasp_shift, m.size[1] / 2 - 0.015))
        if m.shape == "open_cylinder":  # the rim grasp: only the turn (a slide along the rim)
            room = 0.0
        shift = self.rng.uniform(-room, room) * along
        turn = _rz(self.rng.uniform(-h.grasp_turn, h.grasp_turn))
        return g + shift, turn @ R

    def finish(self, path, meta: dict) -> Recording:
        rec = self.recorder.stop(path, **meta)
        self.hand.detach()
        return rec


def _plain(x):
    """Tuples and numpy scalars as plain lists and floats (for the recording's JSON header)."""
    if isinstance(x, dict):
        return {k: _plain(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_plain(v) for v in x]
    return float(x) if isinstance(x, np.floating | float) else x


def _exp(v: np.ndarray) -> np.ndarray:
    a = norm(v)
    if a < 1e-12:
        return np.eye(3)
    k = v / a
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(a) * K + (1 - np.cos(a)) * K @ K


def _top(world: World, label: str) -> float:
    pos, _ = world.object_pose(label)
    return float(pos[2] + model_for(label).size[2] / 2)


def _pick_top(person: _Person, world: World, label: str, depth: float | None = None) -> float:
    """Approach, descend, close and lift; returns the TCP height above the object centre."""
    pos, quat = world.object_pose(label)
    g, R = person.vary_grasp(label, *grasp_pose(label, pos, quat, depth))
    person.go(g + [0, 0, person.rng.uniform(*person.habits.approach)], R, via=0.04)
    person.go(g + [0, 0, 0.04], R, speed=0.12, precise=True, tol=0.002)
    person.go(g, R, speed=0.05, precise=True)
    person.grip(False, 0.6)
    person.go(g + [0, 0, LIFT], R, speed=0.15)
    return float(g[2] - pos[2])


CARRY_CLEARANCE = 0.05
"""Height (m) by which a carried object's underside clears the tallest other object on the
table: a person lifts what they carry over everything before moving it across."""


def _carry_height(world: World, held: str) -> float:
    """TCP height (m) at which ``held`` (in the hand) clears every other object by
    :data:`CARRY_CLEARANCE`."""
    tops = [_top(world, lb) for lb in world.bodies if lb != held]
    lo, _hi = p.getAABB(world.bodies[held], -1, physicsClientId=world.client)
    hang = float(world.arm.tcp_pose()[0][2] - lo[2])
    return max(tops, default=0.0) + CARRY_CLEARANCE + hang


def _carry(person: _Person, world: World, held: str, pos, R, via: float = 0.05) -> None:
    """Carry ``held`` to the TCP pose ``(pos, R)``: up to the carry height, across (turning the
    hand on the way, the path bowed by up to ``via``), then down onto ``pos``."""
    z = _carry_height(world, held)
    pos = np.asarray(pos, dtype=float)
    if person.pos[2] < z - 0.01:
        person.go([*person.pos[:2], z], person.rot, speed=0.15)
    person.go([pos[0], pos[1], max(z, pos[2])], R, via=via)
    if pos[2] < z - 0.005:
        person.go(pos, R, speed=0.12)


def _held_offset(world: World, label: str) -> np.ndarray:
    """Where the held object's centre is relative to the TCP, in world axes (3,): what a person
    sees and corrects for when aligning it."""
    tcp, _ = world.arm.tcp_pose()
    return world.object_pose(label)[0] - tcp


def _pick_and_place(person: _Person, world: World, pick: str, place: str) -> None:
    _pick_top(person, world, pick)
    R = person.rot
    off = _held_offset(world, pick)
    target, _ = world.object_pose(place)
    h = model_for(pick).size[2]
    bottom = np.array([target[0], target[1], _top(world, place) + 0.008])
    room = 0.5 * (min(model_for(place).size[:2]) - max(model_for(pick).size[:2]))
    shift = min(person.habits.release_shift, max(0.0, room))
    bottom[:2] += person.rng.uniform(-shift, shift, 2)
    release = bottom + [0, 0, h / 2] - off
    _carry(person, world, pick, release + [0, 0, 0.10], R)
    person.go(release, R, speed=0.08, precise=True, tol=0.003)
    person.grip(True, 0.5)
    person.go(release + [0, 0, 0.12], R, speed=0.15)


def _approach_axis(quaternion) -> np.ndarray:
    """The object's y axis (3,), signed to lie within 90 degrees of :data:`POUR_APPROACH`."""
    yaw = _yaw_of(quaternion)
    a = np.array([-np.sin(yaw), np.cos(yaw), 0.0])
    return a if a @ [np.cos(POUR_APPROACH), np.sin(POUR_APPROACH), 0.0] >= 0 else -a


def _ry(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _inner_extent(label: str, axis: np.ndarray, quaternion) -> float:
    """Inner length (m) of a container's opening along the horizontal world ``axis`` (3,)."""
    m = model_for(label)
    wall = m.params.get("wall", 0.004)
    if m.shape == "open_cylinder":
        return m.size[0] - 2 * wall
    yaw = _yaw_of(quaternion)
    ex, ey = np.array([np.cos(yaw), np.sin(yaw), 0.0]), np.array([-np.sin(yaw), np.cos(yaw), 0.0])
    # the opening's chord through the centre along the axis
    cx, cy = abs(axis @ ex), abs(axis @ ey)
    hx, hy = m.size[0] / 2 - wall, m.size[1] / 2 - wall
    return 2 * min(hx / cx if cx > 1e-9 else np.inf, hy / cy if cy > 1e-9 else np.inf)


def _pour_axis(target: str, quaternion) -> np.ndarray:
    """Horizontal approach (3,) of the hand while pouring into ``target``: along the target's long
    axis, or :data:`CAN_APPROACH` for a can (the same from every side)."""
    if model_for(target).symmetry in ("z", "full"):
        return np.array([np.cos(CAN_APPROACH), np.sin(CAN_APPROACH), 0.0])
    return _approach_axis(quaternion)


def pour_mode(source: str, target: str, target_quaternion) -> str:
    """How a side-held source is tipped: ``"roll"`` about the approach axis (the lip is the mouth's
    long rim, a stream as wide as the source is long) when that stream fits the target's opening
    along the approach, else ``"pitch"`` about the fingers' closing axis (the lip is the far short
    rim, a stream as wide as the source's narrow side), as a person tips a tall box over a can."""
    a2 = _pour_axis(target, target_quaternion)
    fits = model_for(source).size[1] <= _inner_extent(target, a2, target_quaternion)
    return "roll" if fits else "pitch"


def _pick_and_pour(person: _Person, world: World, source: str, target: str) -> None:
    """Side grasp of the source at its end, then a roll of the wrist about the approach axis
    (aligned with the target's long axis) or a pitch about the closing axis (see
    :func:`pour_mode`), the mouth's lip held over the target opening."""
    m = model_for(source)
    pos, quat = world.object_pose(source)
    tpos, tquat = world.object_pose(target)
    mode = pour_mode(source, target, tquat)
    a = _approach_axis(quat)
    # the fingers take the end of the source, the palm short of its end face (further short for
    # a pitch, which tips the end face towards the palm)
    j = person.habits.pour_jitter
    reach = (ROLL_REACH if mode == "roll" else PITCH_REACH) + person.rng.uniform(-j, 0.0)
    if mode == "pitch":
        person.hand.set_posture(PITCH_POSTURE)
    g = pos + [0.0, 0.0, SIDE_HEIGHT + person.rng.uniform(-j, j)] - max(
        0.008, m.size[1] / 2 - reach) * a
    R = _side(a, up=mode == "pitch")
    person.go(g - 0.10 * a + [0, 0, 0.05], R, via=0.04)
    person.go(g - 0.10 * a, R, speed=0.1, precise=True, tol=0.002)
    person.go(g, R, speed=0.05, precise=True)
    person.grip(False, 0.6)
    person.go(g + [0, 0, 0.05], R, speed=0.1)
    a2 = _pour_axis(target, tquat)
    R2 = _side(a2, up=mode == "pitch")
    tilt = np.deg2rad(POUR_TILT)
    # the source in the TCP frame: its centre, up axis, and the candidate lips of its mouth
    centre = R.T @ (pos - g)
    up = R.T @ np.array([0.0, 0.0, 1.0])
    if mode == "roll":
        turn = lambda angle: _rz(-angle)  # noqa: E731
        half, across = m.size[0] / 2, np.array([0.0, 1.0, 0.0])
    else:
        turn = lambda angle: _ry(-angle)  # noqa: E731  (hand x up: top forward is -y)
        half, across = m.size[1] / 2, np.array([0.0, 0.0, 1.0])
    rims = [centre + up * m.size[2] / 2 + s * half * across for s in (1.0, -1.0)]
    full = R2 @ turn(tilt)
    lip_local = min(rims, key=lambda r: (full @ r)[2])
    up_w = full @ up
    mouth_dir = np.array([up_w[0], up_w[1], 0.0]) / max(np.hypot(up_w[0], up_w[1]), 1e-9)
    lead, height = (POUR_LEAD, 0.045) if mode == "roll" else (PITCH_LEAD, PITCH_LIP)
    lip = np.array([tpos[0], tpos[1], _top(world, target) + height]) + lead * mouth_dir
    lip[:2] += person.rng.uniform(-j, j, 2)

    def tilted(b: float) -> tuple[np.ndarray, np.ndarray]:
        """Tip by ``b * tilt`` with the lip descending onto its pour point as the source turns."""
        Rt = R2 @ turn(b * tilt)
        return lip + [0, 0, (1 - b) * (m.size[2] + 0.03)] - Rt @ lip_local, Rt

    start, _ = tilted(0.0)
    _carry(person, world, source, start + [0, 0, 0.03], R2)
    person.go(start, R2, speed=0.08, precise=True, tol=0.003)
    if mode == "roll":
        person.path(tilted, person.t(3.0))
    else:  # tip to the brink quickly, settle the lip over the opening, then tip slowly
        brink = PITCH_BRINK / POUR_TILT
        person.path(lambda b: tilted(brink * b), person.t(2.5))
        person.correct(*tilted(brink), 0.003, timeout=2.0)
        person.path(lambda b: tilted(brink + (1 - brink) * b), person.t(PITCH_TIME))
    end, Rt = tilted(1.0)
    person.correct(end, Rt, 0.004, timeout=1.5)
    person.pause(1.0)
    person.path(lambda b: tilted(1.0 - b), person.t(2.0))
    person.go(person.pos + [0, 0, 0.06] - 0.06 * mouth_dir, R2, speed=0.15)


def _insert(person: _Person, world: World, ring: str, station: str, pick: bool = True) -> None:
    if pick:
        _pick_top(person, world, ring)
    spos, squat = world.object_pose(station)
    # the person squares the hand with the station's faces on the way, turning it the least
    hand = float(np.arctan2(person.rot[1, 0], person.rot[0, 0]))
    face = _yaw_of(squat)
    R = top_down(face + np.pi / 2 * round((hand - face) / (np.pi / 2)))
    off = _held_offset(world, ring)
    off[2] = 0.0
    top = _top(world, station)
    above = np.array([spos[0], spos[1], top + 0.035 + model_for(ring).size[2] / 2 + 0.004]) - off
    _carry(person, world, ring, above + [0, 0, 0.05], R)
    person.go(above, R, speed=0.08, precise=True, tol=0.001)
    release = np.array([spos[0], spos[1], top - PALM_CLEARANCE + 0.006]) - off
    person.go(release, R, speed=0.04, precise=True, tol=0.0015)
    person.grip(True, 0.8)
    person.go(release + [0, 0, 0.12], R, speed=0.12)


_SCRIPTS = {"pick_and_place": _pick_and_place, "pick_and_pour": _pick_and_pour,
            "insert": lambda person, world, **kw: _insert(person, world, pick=False, **kw),
            "pick_and_insert": _insert, "pick": lambda person, world, pick: None}
HELD_AT_START = {"insert": "ring"}
"""Tasks whose demonstration starts with an object already in the hand (the role), as when a
person hands the ring to the arm and then shows only the insertion: the missing capability."""


def scripted_demo(world: World, task: str, *, rng: np.random.Generator,
                  save_to: str | os.PathLike | None = None, style: str = "scripted",
                  **objects: str) -> Recording:
    """Perform one demonstration of ``task`` in ``world`` (whose scene holds the objects).

    Parameters
    ----------
    world : World
        A world with the task's objects loaded and the arm at rest.
    task : str
        ``pick_and_place`` (pick=, place=), ``pick_and_pour`` (source=, target=),
        ``insert`` (ring=, station=; the ring is put in the hand before recording starts and
        only the insertion is shown), ``pick_and_insert`` (the same, grasping the ring first) or
        ``pick`` (pick=).
    rng : numpy.random.Generator
        Source of the timing and path variation.
    save_to : path, optional
        Where the recording is written (``.npz``) before it is returned.
    style : str
        ``scripted`` (near-copies: tests) or ``human`` (a person's variation: see
        :meth:`Habits.draw`).
    **objects : str
        The object of each role; defaults as in :func:`core.robot.scenes.make_scene`.

    Returns
    -------
    Recording
        100 Hz TCP pose and gripper command, with the objects at the start and at the end.
    """
    if task not in TASKS:
        raise KeyError(f"unknown task {task!r}; known: {', '.join(TASKS)}")
    scene_name, roles = TASKS[task]
    defaults = {r: make_scene(scene_name).objects[i].label for i, r in enumerate(roles)}
    unknown = set(objects) - set(roles)
    if unknown:
        raise TypeError(f"task {task!r} takes roles {roles}, not {sorted(unknown)}")
    binding = {**defaults, **objects}
    person = _Person(world, rng, habits=Habits.draw(style, rng))
    world.arm.set_gripper(GRIPPER_MAX)
    if task in HELD_AT_START:  # unrecorded set-up: the object is put in the hand at home
        home = person.pos.copy(), person.rot.copy()
        _pick_top(person, world, binding[HELD_AT_START[task]])
        person.go(*home, speed=0.3)
        person.pause(0.3)
    person.recorder.start()
    person.pause(0.4)
    if task == "pick":
        _pick_top(person, world, binding["pick"])
        person.pause(0.5)
    else:
        _SCRIPTS[task](person, world, **binding)
    person.pause(0.3)
    meta = {"task": task, "demonstrator": f"{style}:{task}", "roles": binding, "style": style,
            "habits": _plain(asdict(person.habits))}
    return person.finish(save_to, meta)


PROGRESS_EVERY = 0.1
"""Simulated seconds between two ``progress`` calls of :func:`demonstration_set`."""


RETRIES = 3
"""A demonstration that fails its check (:func:`core.robot.demo_check.check_demonstration`) is
given again, at most this many times, in the same scene (as a person would redo it)."""


def demonstration_set(task: str, n: int = 4, seed: int = 0,
                      directory: str | os.PathLike | None = None,
                      progress: Callable[[int, float, Recording | None], None] | None = None,
                      style: str = "scripted", **objects: str) -> list[Recording]:
    """``n`` demonstrations of ``task``, each in a fresh world with newly randomised object poses.

    Each is checked (:func:`core.robot.demo_check.check_demonstration`) and given again, with
    new motion, when it did not show the task (at most :data:`RETRIES` times; then the set
    fails with the reason). The recording's ``meta["attempts"]`` says how many it took.

    Parameters
    ----------
    task : str
        See :func:`scripted_demo`.
    n : int
        Number of demonstrations.
    seed : int
        Demo ``i`` uses scene seed ``seed + i`` and a motion rng seeded the same way.
    style : str
        ``scripted`` or ``human`` (see :meth:`Habits.draw`).
    directory : path, optional
        Each recording is saved there as ``<task>_<i>.npz`` before the next one starts.
    progress : callable, optional
        ``progress(i, seconds, recording)``: while demonstration ``i`` (0-based) runs, every
        :data:`PROGRESS_EVERY` simulated seconds with the simulated ``seconds`` so far (set-up
        included) and ``recording`` None; once when it is done, with its recording. An exception
        it raises stops the set (e.g. to cancel); the world is closed.
    **objects : str
        Role -> object label.

    Returns
    -------
    list of Recording
    """
    from core.robot.demo_check import check_demonstration

    scene_name, _roles = TASKS[task]
    out = []
    every = max(1, round(PROGRESS_EVERY / DT))
    for i in range(n):
        spec = make_scene(scene_name, seed=seed + i, **objects)
        why = []
        for attempt in range(RETRIES + 1):
            with World(seed=seed + i) as world:
                world.load_scene(spec)
                t0 = world.time
                if progress is not None:
                    steps = [0]

                    def tick(w: World, i: int = i, steps: list = steps, t0: float = t0) -> None:
                        steps[0] += 1
                        if steps[0] % every == 0:
                            progress(i, w.time - t0, None)

                    world.add_pre_step(tick)
                path = None if directory is None else Path(directory) / f"{task}_{i}.npz"
                rng = np.random.default_rng(10_000 + seed + i + 7919 * attempt)
                rec = scripted_demo(world, task, rng=rng, save_to=path, style=style, **objects)
                seconds = world.time - t0
                verdict = check_demonstration(world, rec, task, rec.meta["roles"],
                                              held=task in HELD_AT_START)
            if verdict.ok:
                break
            why.append(verdict.reason)
        else:
            raise RuntimeError(f"demonstration {i + 1} of {task} failed its check "
                               f"{RETRIES + 1} times: " + "; ".join(why))
        rec.meta["attempts"] = attempt + 1
        rec.meta["check"] = verdict.reason
        rec.meta["rejected"] = why
        if path is not None:
            rec.save(path)
        out.append(rec)
        if progress is not None:
            progress(i, seconds, rec)
    return out

