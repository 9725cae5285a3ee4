"""Kinesthetic teaching: a hand drags the gravity-compensated arm, a recorder samples it at 100 Hz.

The :class:`Hand` is a spring-damper between a hand target pose and the TCP; the resulting force and
torque are applied to the hand link at the TCP as external forces (PyBullet ``applyExternalForce``),
while the arm runs pure gravity compensation: the arm moves only because it is pushed. The
:class:`Teleop` wraps it in keyboard-sized steps for the TUI; the :class:`Recorder` samples the TCP
pose and the gripper command into a :class:`~core.robot.recording.Recording`.
"""

from __future__ import annotations

import os
import time as _time

import numpy as np
import pybullet as p
from scipy.spatial.transform import Rotation

from core.objects import GRIPPER_CLOSED
from core.robot.arm import GRIPPER_MAX, HAND_LINK
from core.robot.control import (
    GravityCompensation,
    cartesian_inertia,
    damping_matrix,
    pose_error,
    quat_to_rot,
)
from core.robot.execute import ForceMonitor, contact_forces
from core.robot.recording import Recording
from core.robot.vec import dot, norm
from core.robot.world import DT, World
from core.tpkmp.poses import rot_to_quat

__all__ = ["Hand", "Recorder", "Teleop"]


class Hand:
    """A person's hand holding the end effector: spring-damper force and torque at the TCP.

    Parameters
    ----------
    world : World
        The simulation; :meth:`attach` switches it to gravity compensation.
    stiffness : tuple of float
        Translational (N/m) and rotational (Nm/rad) spring of the hand.
    max_force, max_torque : float
        Saturation of the hand's push (N, Nm).
    zeta : float
        Damping ratio of the hand's damper (through the Cartesian inertia).
    elbow : float
        Stiffness (Nm/rad) of the teacher's other hand on the elbow: a posture spring acting only
        in the null space of the TCP (it never moves the TCP); 0 for none.
    """

    def __init__(self, world: World, stiffness: tuple[float, float] = (600.0, 40.0),
                 max_force: float = 60.0, max_torque: float = 15.0, zeta: float = 0.5,
                 elbow: float = 0.0) -> None:
        self.world = world
        self.stiffness = np.array([stiffness[0]] * 3 + [stiffness[1]] * 3)
        self.max_force = max_force
        self.max_torque = max_torque
        self.zeta = zeta
        self.target_twist = np.zeros(6)
        pos, quat = world.arm.tcp_pose()
        self.target_position = pos
        self.target_rotation = quat_to_rot(quat)
        self.wrench = np.zeros(6)
        self._gc = GravityCompensation(posture_stiffness=elbow)
        self._damping: np.ndarray | None = None
        self._count = 0
        self.attached = False
        self.tremor = None
        """Optional ``tremor(t) -> (3,)`` offset (m) added to the hand target at time ``t`` (s):
        the small involuntary shake of a person's hand."""

    # ---------------------------------------------------------------- target
    def set_target(self, position, quaternion, twist=None) -> None:
        """Hand target pose: position (3,), quaternion ``[x, y, z, w]`` (4,), optional twist (6,)
        of the hand (the damper acts on the velocity relative to the hand)."""
        self.target_position = np.asarray(position, dtype=float).copy()
        self.target_rotation = quat_to_rot(np.asarray(quaternion, dtype=float))
        self.target_twist = np.zeros(6) if twist is None else np.asarray(twist, dtype=float)

    @property
    def target_quaternion(self) -> np.ndarray:
        return rot_to_quat(self.target_rotation)

    def move(self, dx: float = 0.0, dy: float = 0.0, dz: float = 0.0) -> None:
        """Shift the hand target by (dx, dy, dz) metres in the world frame."""
        self.target_position = self.target_position + np.array([dx, dy, dz], dtype=float)

    def rotate(self, droll: float = 0.0, dpitch: float = 0.0, dyaw: float = 0.0) -> None:
        """Turn the hand target about the world x, y, z axes (rad), keeping its position."""
        d = Rotation.from_euler("xyz", [droll, dpitch, dyaw]).as_matrix()
        self.target_rotation = d @ self.target_rotation

    def set_posture(self, q: np.ndarray) -> None:
        """Where the teacher's other hand holds the elbow: the posture spring's rest (7,) rad."""
        self._gc.posture = np.asarray(q, dtype=float).copy()

    def gripper(self, open: bool) -> None:
        """Open (0.08 m) or close (force-limited) the gripper."""
        self.world.arm.set_gripper(GRIPPER_MAX if open else 0.0)

    def error(self) -> tuple[float, float]:
        """Current TCP position (m) and orientation (rad) error to the hand target."""
        kin = self.world.arm.kinematics()
        e = pose_error(self.target_position, self.target_rotation, kin)
        return float(np.linalg.norm(e[:3])), float(np.linalg.norm(e[3:]))

    # ------------------------------------------------------------- physics
    def attach(self) -> None:
        """Put the arm in gravity compensation and start pushing it every physics step."""
        if not self.attached:
            self.world.controller = self._gc
            self.world.add_pre_step(self)
            self.attached = True

    def detach(self) -> None:
        """Let go of the arm (gravity compensation keeps running)."""
        self.world.remove_pre_step(self)
        self.attached = False

    def __call__(self, world: World) -> None:
        kin = self._gc.kin  # evaluated by the gravity compensation this very step
        if kin is None:
            return
        if kin.mass is not None or self._damping is None:
            self._damping = damping_matrix(cartesian_inertia(kin)[0], self.stiffness, self.zeta)
        target = self.target_position
        if self.tremor is not None:
            target = target + self.tremor(world.time)
        e = pose_error(target, self.target_rotation, kin)
        w = self.stiffness * e + self._damping @ (self.target_twist - kin.velocity)
        f, t = w[:3], w[3:]
        nf, nt = norm(f), norm(t)
        if nf > self.max_force:
            f = f * (self.max_force / nf)
        if nt > self.max_torque:
            t = t * (self.max_torque / nt)
        self.wrench = np.concatenate([f, t])
        c = world.client
        body = world.arm.body
        p.applyExternalForce(body, HAND_LINK, f.tolist(), kin.position.tolist(), p.WORLD_FRAME,
                             physicsClientId=c)
        p.applyExternalTorque(body, HAND_LINK, t.tolist(), p.WORLD_FRAME, physicsClientId=c)


class Recorder:
    """Samples the TCP pose and gripper command at 100 Hz while attached to a world.

    The gripper channel is the commanded opening (0.08 open, 0.0 closing on an object with the force
    limit), the signal a kinesthetic-teaching button produces and the executor replays. The first
    contact past the executor's safety limits (:func:`core.robot.execute.force_limit`, on forces
    filtered as the executor's :class:`~core.robot.execute.ForceMonitor` filters them) is noted
    in the recording's ``meta["safety"]`` (None if there was none).
    """

    def __init__(self, world: World, rate: float = 100.0) -> None:
        self.world = world
        self.rate = rate
        self.every = int(round(1.0 / (rate * DT)))
        self.recording = False
        self._reset()

    def _reset(self) -> None:
        self._t: list[float] = []
        self._pos: list[np.ndarray] = []
        self._quat: list[np.ndarray] = []
        self._grip: list[float] = []
        self._objects: list[dict] = []
        self._count = 0
        self._t0 = 0.0
        self._safety: str | None = None
        self._monitor = ForceMonitor()

    def start(self) -> None:
        """Begin a recording: snapshot the objects (the frames) and sample from now on."""
        self._reset()
        self._objects = self.world.objects_truth()
        self._t0 = self.world.time
        self.recording = True
        self._sample()
        self.world.add_pre_step(self)

    def __call__(self, world: World) -> None:
        k = self._count  # steps since start: world.time is start + k ms here
        self._count += 1
        if k and k % self.every == 0:
            self._sample()

    def _sample(self) -> None:
        pos, quat = self.world.arm.tcp_pose()
        if self._quat and dot(quat, self._quat[-1]) < 0:
            quat = -quat
        self._t.append(self.world.time - self._t0)
        self._pos.append(pos)
        self._quat.append(quat)
        self._grip.append(self.world.arm.gripper_command)
        if self._safety is None:  # the first contact past the executor's safety limits
            excess = self._monitor.excess(contact_forces(self.world))
            if excess:
                f, link, other, _ = excess
                self._safety = (f"{f:.0f} N between {link} and {other} at "
                                f"t = {self.world.time - self._t0:.1f} s")

    def discard(self) -> None:
        """Drop the samples taken so far and stop."""
        self.world.remove_pre_step(self)
        self.recording = False
        self._reset()

    def stop(self, path: str | os.PathLike | None = None, **meta) -> Recording:
        """Stop and return the :class:`Recording`, written to ``path`` first when given."""
        self.world.remove_pre_step(self)
        self.recording = False
        if len(self._t) < 2:
            raise ValueError("a recording needs at least two samples; record for longer")
        scene = self.world.scene
        info = {"scene": scene.name if scene else None, "seed": scene.seed if scene else None,
                "gripper_signal": "command", "safety": self._safety, **meta}
        rec = Recording(np.array(self._t) - self._t[0], np.array(self._pos), np.array(self._quat),
                        np.array(self._grip), objects=self._objects,
                        objects_end=self.world.objects_truth(), meta=info, rate=self.rate)
        if path is not None:
            rec.save(path)
        return rec


class Teleop:
    """Keyboard-level teaching API for the TUI: small hand steps, gripper toggle, recording.

    Parameters
    ----------
    world : World
        The simulation (must outlive the teleop).
    step : float
        Translation per key press (m).
    angle_step : float
        Rotation per key press (rad).
    """

    def __init__(self, world: World, step: float = 0.01, angle_step: float = 0.05) -> None:
        self.world = world
        self.hand = Hand(world)
        self.hand.attach()
        self.recorder = Recorder(world)
        self.step_size = step
        self.angle_step = angle_step
        self.gripper_open = world.arm.gripper_command >= GRIPPER_CLOSED

    def translate(self, x: int = 0, y: int = 0, z: int = 0) -> None:
        """Move the hand target by ``(x, y, z)`` key steps (each -1, 0 or 1, or any int)."""
        s = self.step_size
        self.hand.move(x * s, y * s, z * s)

    def rotate(self, roll: int = 0, pitch: int = 0, yaw: int = 0) -> None:
        """Rotate the hand target by key steps about the world x, y, z axes."""
        a = self.angle_step
        self.hand.rotate(roll * a, pitch * a, yaw * a)

    def toggle_gripper(self) -> bool:
        """Open a closed gripper or close an open one; returns True when now open."""
        self.gripper_open = not self.gripper_open
        self.hand.gripper(self.gripper_open)
        return self.gripper_open

    def start_recording(self) -> None:
        self.recorder.start()

    def stop_recording(self, path: str | os.PathLike | None = None, **meta) -> Recording:
        """Stop; the recording is saved to ``path`` (if given) before it is returned."""
        return self.recorder.stop(path, demonstrator="teleop", **meta)

    def discard(self) -> None:
        self.recorder.discard()

    @property
    def recording(self) -> bool:
        return self.recorder.recording

    def step(self, seconds: float) -> float:
        """Simulate ``seconds`` of time; returns the wall-clock seconds it took."""
        t = _time.perf_counter()
        self.world.step(int(round(seconds / DT)))
        return _time.perf_counter() - t

    def status(self) -> dict:
        """TCP pose, hand error, gripper and recording state, for display."""
        pos, quat = self.world.arm.tcp_pose()
        e_pos, e_rot = self.hand.error()
        return {"position": pos.tolist(), "quaternion": quat.tolist(),
                "hand_error": e_pos, "hand_error_rotation": e_rot,
                "gripper_open": self.gripper_open,
                "gripper_width": self.world.arm.gripper_width, "recording": self.recording,
                "samples": len(self.recorder._t)}

    def close(self) -> None:
        """Stop recording (discarding) and let go of the arm."""
        if self.recording:
            self.discard()
        self.hand.detach()
