"""Execute a Cartesian trajectory with the impedance controller, with safety monitoring.

The trajectory samples (any rate, typically 100 Hz) are interpolated to the 1 kHz control rate:
position linearly, orientation by slerp, with the target velocity (finite differences of the dense
reference) fed forward. The arm first moves from its current pose to the first sample along a
minimum-jerk path. Execution stops safely (the arm holds where it is) when a contact force, a joint
velocity or the tracking error exceeds its limit, or when ``should_stop()`` returns True; the
result says why, with numbers.
"""

from __future__ import annotations

import math
import time as _time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pybullet as p
from scipy.spatial.transform import Rotation, Slerp

from core.objects import GRIPPER_CLOSED
from core.robot.control import CartesianImpedance, rotvec
from core.robot.world import DT, World

__all__ = ["FORCE_LIMIT", "MAX_RATE", "MAX_SPEED", "WORKSPACE", "ExecutionResult",
           "ForceMonitor", "contact_forces", "excessive_force", "execute_trajectory", "force_limit",
           "force_message", "held_bodies", "min_jerk", "path_steps", "speed_limited",
           "waypoint_trajectory", "workspace_violation"]

WORKSPACE = {"x": (0.15, 0.85), "y": (-0.65, 0.65), "z": (0.0, 0.80), "reach": 0.86}
"""TCP workspace limits: a box in the world frame (m), a reach from the shoulder (0, 0, 0.333)."""
FORCE_LIMIT = 70.0
"""Largest allowed contact normal force (N) between a robot link and one other body."""
FINGER_FORCE_LIMIT = 200.0
"""Same for a finger on an object the hand does not hold (one finger closing on it first; they
squeeze with 30 N each plus the 20 N finger coupling). On the held object: no limit
(:func:`force_limit`)."""
TRACKING_LIMIT = 0.10
"""Largest allowed TCP position error (m) before the execution stops."""
_MONITOR_EVERY = 10


@dataclass
class ExecutionResult:
    """Outcome of :func:`execute_trajectory`.

    Attributes
    ----------
    ok : bool
        The trajectory ran to its end without a safety stop or cancellation.
    reason : str
        ``"completed"`` or why it stopped, with numbers.
    tracking_error_max : float
        Largest TCP position error against the reference during the trajectory (m).
    tracking_error_final : float
        Position error against the last sample after settling (m).
    orientation_error_max : float
        Largest orientation error (rad).
    duration : float
        Simulated seconds spent (approach, trajectory and settling).
    wall_time : float
        Wall-clock seconds.
    max_contact_force : float
        Largest robot contact force seen (N).
    cancelled : bool
        ``should_stop()`` ended the execution.
    slowest_rate : float
        Lowest rate of the joint-speed override (1: never engaged; see :func:`override_rate`).
    """

    ok: bool
    reason: str
    tracking_error_max: float = 0.0
    tracking_error_final: float = 0.0
    orientation_error_max: float = 0.0
    duration: float = 0.0
    wall_time: float = 0.0
    max_contact_force: float = 0.0
    cancelled: bool = False
    slowest_rate: float = 1.0

    @property
    def real_time_factor(self) -> float:
        return self.duration / self.wall_time if self.wall_time > 0 else float("inf")


def min_jerk(s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Minimum-jerk blend ``b(s)`` and ``db/ds`` for ``s`` in [0, 1], shapes like ``s``."""
    s = np.clip(s, 0.0, 1.0)
    return 10 * s**3 - 15 * s**4 + 6 * s**5, 30 * s**2 - 60 * s**3 + 30 * s**4


SHOULDER = np.array([0.0, 0.0, 0.333])
"""The point (m, world) from which :data:`WORKSPACE`'s reach is measured."""


def outside_workspace(position: np.ndarray) -> np.ndarray:
    """Which positions (T, 3) :func:`workspace_violation` refuses, shape (T,) bool."""
    pos = np.asarray(position, dtype=float).reshape(-1, 3)
    out = np.linalg.norm(pos - SHOULDER, axis=1) > WORKSPACE["reach"]
    for k, axis in enumerate("xyz"):
        lo, hi = WORKSPACE[axis]
        out |= (pos[:, k] < lo) | (pos[:, k] > hi)
    return out


def workspace_violation(position: np.ndarray) -> str | None:
    """A reason string if any position (T, 3) leaves :data:`WORKSPACE`, else None."""
    pos = np.asarray(position, dtype=float).reshape(-1, 3)
    for k, axis in enumerate("xyz"):
        lo, hi = WORKSPACE[axis]
        past = np.maximum(lo - pos[:, k], pos[:, k] - hi)
        bad = np.flatnonzero(past > 0)
        if bad.size:  # the deepest sample: the first one can be a fraction of a millimetre out
            i = int(np.argmax(past))
            return (f"sample {i} leaves the workspace: {axis} = {pos[i, k]:.4f} m, "
                    f"{past[i] * 1000:.1f} mm outside [{lo:.2f}, {hi:.2f}] ({bad.size} samples "
                    f"outside from sample {int(bad[0])})")
    reach = np.linalg.norm(pos - SHOULDER, axis=1)
    if reach.max() > WORKSPACE["reach"]:
        i = int(np.argmax(reach))
        over = reach[i] - WORKSPACE["reach"]
        return (f"sample {i} is out of reach: {reach[i]:.4f} m from the shoulder, "
                f"{over * 1000:.1f} mm beyond the {WORKSPACE['reach']:.2f} m reach")
    return None


HELD = "held "
"""Prefix of the pseudo-link under which :func:`contact_forces` lists a held object's contacts."""


def contact_forces(world: World) -> list[tuple[float, str, str]]:
    """Summed normal force per (robot link, other body) pair: ``[(force, link, other), ...]``.

    An object the hand holds (both fingers on it, :func:`held_bodies`) is part of the robot while
    held: its own contacts with the table and the other objects are listed too, as the link
    ``"held <label>"`` (the box in the hand pressed on the can's rim is the robot touching the can).
    Largest first.
    """
    arm = world.arm
    names = {v: k for k, v in world.bodies.items()}
    names.update({v: k for k, v in world.distractors.items()})
    names[world.table] = "table"
    sums: dict[tuple[str, str], float] = {}
    for c in p.getContactPoints(bodyA=arm.body, physicsClientId=world.client):
        key = (arm.link_names[c[3]], names.get(c[2], f"body {c[2]}"))
        sums[key] = sums.get(key, 0.0) + c[9]
    robot = [(f, link, other) for (link, other), f in sums.items()]
    for label in held_bodies(robot):
        if label not in world.bodies:
            continue
        for c in p.getContactPoints(bodyA=world.bodies[label], physicsClientId=world.client):
            if c[2] in names:  # the table, objects and distractors; not the arm, not particles
                key = (HELD + label, names[c[2]])
                sums[key] = sums.get(key, 0.0) + c[9]
    return sorted(((f, link, other) for (link, other), f in sums.items()), reverse=True)


HAND_LINKS = ("panda_hand", "panda_leftfinger", "panda_rightfinger")
"""The links that hold an object: the palm and the two fingers."""


def held_bodies(forces: list[tuple[float, str, str]]) -> frozenset[str]:
    """Bodies both fingers touch at once in ``forces`` (:func:`contact_forces`): what the hand
    holds."""
    left = {other for _, link, other in forces if link == "panda_leftfinger"}
    right = {other for _, link, other in forces if link == "panda_rightfinger"}
    return frozenset((left & right) - {"table"})


def force_limit(link: str, other: str, held: frozenset[str] = frozenset()) -> float:
    """Contact force limit (N) of a robot link (or a held object) against another body.

    The model is a joint-torque collision monitor's: it sees the external wrench on the robot and
    what it carries, not the grasp's internal forces. So the palm and fingers on the object the
    fingers hold (``held``, from :func:`held_bodies`) have no limit (a box tipped in the hand
    wedges against the palm: the simulated contact spikes to 100-220 N while the box pours
    without touching anything); the held object's own contacts with the world (``"held ..."``
    links) have :data:`FORCE_LIMIT`, like any link. A finger on an object it does not hold has
    :data:`FINGER_FORCE_LIMIT`; everything else, the hand on the table included,
    :data:`FORCE_LIMIT`.
    """
    if other == "table":
        return FORCE_LIMIT
    if link in HAND_LINKS and other in held:
        return math.inf
    if "finger" in link:
        return FINGER_FORCE_LIMIT
    return FORCE_LIMIT


def excessive_force(forces: list[tuple[float, str, str]]) -> tuple[float, str, str, float] | None:
    """The first contact in ``forces`` above its :func:`force_limit`: ``(force, link, other,
    limit)``, or None."""
    held = held_bodies(forces)
    for f, link, other in forces:
        limit = force_limit(link, other, held)
        if f > limit:
            return f, link, other, limit
    return None


def force_message(excess: tuple[float, str, str, float]) -> str:
    """The stop reason for an :func:`excessive_force` result."""
    f, link, other, limit = excess
    return f"contact force {f:.1f} N between {link} and {other} exceeds {limit:.0f} N"


class ForceMonitor:
    """The safety monitor's view of :func:`contact_forces`: a held object's contact with the
    world seen in one sample only is not a contact.

    A box squeezed in the closed fingers while it still stands on the table rocks against it:
    the solver reports spikes of 70-90 N lasting 2-5 ms every 0.1 s (its weight is 4 N), and
    whether the 10 ms monitor caught one was chance (the dev split's demonstrations: 4 of 4
    attempts of one pour demonstration). Each :meth:`update` (one per monitor sample) gives a
    held object's every contact pair the median of its last three samples (0 where it was not in
    contact): an impulse in one sample is dropped; a contact seen in two of three samples counts
    at its middle value, so pressing the held object on something stops one sample (10 ms)
    later than unfiltered. The robot's own links are driven rigidly and pass unfiltered: the
    hand striking the table is a one-sample impulse too (97 N, then 45 N), and a collision.
    """

    WINDOW = 3

    def __init__(self) -> None:
        self._seen: dict[tuple[str, str], list[float]] = {}
        """Held-object pair -> its last :data:`WINDOW` samples (N), oldest first."""

    def update(self, forces: list[tuple[float, str, str]]) -> list[tuple[float, str, str]]:
        """Filter one sample of :func:`contact_forces`; the forces in the same form (held
        objects' pairs whose filtered force is 0 left out; the hand's own pairs, which say what
        is held, unchanged)."""
        out = [x for x in forces if not x[1].startswith(HELD)]
        new = {(link, other): f for f, link, other in forces if link.startswith(HELD)}
        for key in set(self._seen) | set(new):
            last = [*self._seen.get(key, [0.0] * self.WINDOW)[1:], new.get(key, 0.0)]
            if not any(last):
                self._seen.pop(key, None)
                continue
            self._seen[key] = last
            f = sorted(last)[self.WINDOW // 2]
            if f > 0.0:
                out.append((f, *key))
        return sorted(out, reverse=True)

    def excess(self, forces: list[tuple[float, str, str]]) -> tuple[float, str, str, float] | None:
        """:meth:`update` with a new sample, then :func:`excessive_force` of the filtered
        forces."""
        return excessive_force(self.update(forces))


def _continuous(quaternion: np.ndarray) -> np.ndarray:
    q = np.array(quaternion, dtype=float)
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    for i in range(1, len(q)):
        if np.dot(q[i], q[i - 1]) < 0:
            q[i] = -q[i]
    return q


def _dense_reference(world: World, time: np.ndarray, position: np.ndarray,
                     quaternion: np.ndarray, gripper: np.ndarray, approach_speed: float):
    """1 kHz reference: approach from the current pose, then the trajectory (interpolated)."""
    t = np.asarray(time, dtype=float) - float(time[0])
    kin = world.arm.kinematics()
    r0 = Rotation.from_matrix(kin.rotation)
    rots = Rotation.from_quat(quaternion)
    dist = float(np.linalg.norm(position[0] - kin.position))
    ang = float(np.linalg.norm((rots[0] * r0.inv()).as_rotvec()))
    t_app = max(0.3, 1.875 * dist / approach_speed, 1.875 * ang / 1.0) if dist + ang > 1e-4 else 0.0
    n_app = int(round(t_app / DT))
    n_traj = int(round(t[-1] / DT)) + 1
    s = np.arange(n_app) / max(n_app, 1)
    b, _ = min_jerk(s)
    app_pos = kin.position + b[:, None] * (position[0] - kin.position)
    app_rot = Slerp([0.0, 1.0], Rotation.concatenate([r0, rots[0]]))(b) if n_app else None
    tt = np.arange(n_traj) * DT
    traj_pos = np.stack([np.interp(tt, t, position[:, k]) for k in range(3)], axis=1)
    traj_rot = Slerp(t, rots)(np.clip(tt, 0.0, t[-1]))
    traj_grip = np.interp(tt, t, gripper)
    if n_app:
        pos = np.vstack([app_pos, traj_pos])
        rot = Rotation.concatenate([app_rot, traj_rot])
        grip = np.concatenate([np.full(n_app, world.arm.gripper_command), traj_grip])
    else:
        pos, rot, grip = traj_pos, traj_rot, traj_grip
    vel = np.gradient(pos, DT, axis=0)
    omega = np.zeros_like(pos)
    omega[:-1] = (rot[1:] * rot[:-1].inv()).as_rotvec() / DT
    return pos, rot.as_matrix(), vel, omega, grip, n_app


MAX_SPEED = 0.6
"""TCP speed (m/s) above which a trajectory is slowed down before execution (a demonstrated
minimum-jerk move at 0.25 m/s peaks at 0.47 m/s, so demonstrations are not touched)."""
MAX_RATE = 2.0
"""TCP rotation rate (rad/s) above which a trajectory is slowed down before execution."""


def path_steps(position: np.ndarray, quaternion: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """How far the TCP moves between consecutive samples of a path: the distance (T-1,) in m
    and the turn (T-1,) in rad, from positions (T, 3) and quaternions (T, 4)."""
    dp = np.linalg.norm(np.diff(position, axis=0), axis=1)
    dots = np.abs(np.sum(quaternion[1:] * quaternion[:-1], axis=1))
    return dp, 2.0 * np.arccos(np.clip(dots, 0.0, 1.0))


def speed_limited(time: np.ndarray, position: np.ndarray, quaternion: np.ndarray,
                  max_speed: float = MAX_SPEED, max_rate: float = MAX_RATE) -> np.ndarray:
    """Sample times (T,) stretched wherever the path between two samples would be faster than
    ``max_speed`` (m/s) or ``max_rate`` (rad/s); never compressed. The path is unchanged: a
    generated trajectory that jumps (e.g. where the product of Gaussians hands over between
    frames) is followed slowly instead of overspeeding a joint."""
    dt = np.diff(time)
    dp, da = path_steps(position, quaternion)
    need = np.maximum.reduce([dt, dp / max_speed, da / max_rate])
    return np.concatenate([[time[0]], time[0] + np.cumsum(need)])


def execute_trajectory(world: World, time, position, quaternion, gripper, *, settle: float = 0.5,
                       progress: Callable[[float], None] | None = None,
                       should_stop: Callable[[], bool] | None = None,
                       approach_speed: float = 0.25,
                       controller: CartesianImpedance | None = None,
                       max_speed: float | None = MAX_SPEED,
                       max_rate: float = MAX_RATE,
                       override: bool = True,
                       postures: tuple[np.ndarray, np.ndarray] | None = None) -> ExecutionResult:
    """Follow a TCP trajectory with Cartesian impedance control.

    Parameters
    ----------
    world : World
        The simulation; its controller is replaced by the impedance controller (which stays
        active, holding the last pose, afterwards).
    time : array_like, shape (T,)
        Sample times (s), increasing.
    position : array_like, shape (T, 3)
        TCP positions (m).
    quaternion : array_like, shape (T, 4)
        TCP orientations ``[x, y, z, w]``.
    gripper : array_like, shape (T,)
        Gripper command (m): below 0.04 closes with the force limit, otherwise opens to the width.
    settle : float
        Seconds to hold the last sample at the end.
    progress : callable, optional
        ``progress(fraction)``, called about 10 times per wall-clock second.
    should_stop : callable, optional
        Polled every 10 ms of simulated time; True cancels (the arm holds still).
    approach_speed : float
        Mean speed (m/s) of the minimum-jerk move to the first sample.
    controller : CartesianImpedance, optional
        Gains to use; default Kp 750 N/m, 250 Nm/rad.
    max_speed, max_rate : float
        Speed limits (m/s, rad/s) enforced by slowing the trajectory down
        (:func:`speed_limited`); ``max_speed=None`` follows the timing as given.
    override : bool
        Slow the reference down online while a joint nears its speed limit
        (:func:`override_rate`); False follows the timing regardless.
    postures : (array (K,), array (K, 7)), optional
        Joint postures at times of the given trajectory (e.g. planned by
        :func:`core.robot.plan.plan_joints`): the controller's null-space posture follows them
        (interpolated, their velocity fed forward) instead of staying at home, so the elbow goes
        the way the plan found reachable. Without the feed-forward the posture lagged by up to
        1 rad where the plan swung the elbow across (dev pose suite, base seed 3, configuration
        4): the arm took another branch, held its wrist at the limit 24 mm off the grasp and
        pushed the box away; with it the arm stays on the plan (0 mm) and pours.

    Returns
    -------
    ExecutionResult
    """
    wall0 = _time.perf_counter()
    sim0 = world.time
    time = np.asarray(time, dtype=float).reshape(-1)
    T = time.shape[0]
    position = np.asarray(position, dtype=float).reshape(T, 3)
    quaternion = _continuous(np.asarray(quaternion, dtype=float).reshape(T, 4))
    gripper = np.asarray(gripper, dtype=float).reshape(T)
    if T < 2 or np.any(np.diff(time) <= 0) or not np.all(np.isfinite(position)):
        return ExecutionResult(False, "invalid trajectory: need >= 2 finite samples and "
                                      "increasing time")
    bad = workspace_violation(position)
    if bad:
        return ExecutionResult(False, f"refused: {bad}")
    given = time
    if max_speed is not None:
        time = speed_limited(time, position, quaternion, max_speed, max_rate)
    imp = controller or CartesianImpedance()
    imp.hold_current(world)
    world.controller = imp
    pos, rot, vel, omega, grip, n_app = _dense_reference(world, time, position, quaternion,
                                                         gripper, approach_speed)
    posture = None
    if postures is not None:  # onto the executed (speed-limited) clock, per 1 kHz step
        pt, pq = postures
        on_clock = np.interp(pt, given, time) - time[0]
        tt = (np.arange(len(pos)) - n_app) * DT
        posture = np.column_stack([np.interp(tt, on_clock, pq[:, j]) for j in range(7)])
        # fed forward up to the speed at which the override steps in: a branch switch in the
        # plan (a posture jump the arm cannot make) must not fling the elbow across
        cap = OVERRIDE_FROM * world.arm.velocity_limit[:7]
        posture_velocity = np.zeros_like(posture)
        if len(posture) > 1:
            posture_velocity = np.clip(np.gradient(posture, DT, axis=0), -cap, cap)
    arm = world.arm
    n = len(pos)
    twist = np.hstack([vel, omega])
    err_max = ang_max = f_max = 0.0
    monitor = ForceMonitor()
    last_grip = None
    last_report = _time.perf_counter()
    reason = "completed"
    ok = True
    cancelled = False
    vlim = arm.velocity_limit[:7]
    rate, r, step, slowest, load = 1.0, 0.0, 0, 1.0, 0.0
    while r < n:
        k = int(r)
        imp.target_position = pos[k]
        imp.target_rotation = rot[k]
        imp.target_twist = rate * twist[k]
        if posture is not None:
            imp.posture = posture[k]
            imp.posture_velocity = rate * posture_velocity[k]
        g = grip[k]
        switched = last_grip is not None and (g < GRIPPER_CLOSED) != (last_grip < GRIPPER_CLOSED)
        if last_grip is None or switched or abs(g - last_grip) > 1e-3:
            arm.set_gripper(g)
            last_grip = g
        world.step(1)
        step += 1
        if override:
            if step % 4 == 1:  # the joint speeds change over tens of ms: read every 4 ms
                load = float(np.max(np.abs(arm.dq[:7]) / vlim))
            if rate < 1.0 or load > OVERRIDE_FROM:  # else nothing to do (the usual case)
                rate = override_rate(rate, load)
        slowest = rate if rate < slowest else slowest
        r += rate
        ex, ey, ez, ea, eb, ec = imp.error
        e = math.sqrt(ex * ex + ey * ey + ez * ez)
        if k >= n_app:
            err_max = max(err_max, e)
            ang_max = max(ang_max, math.sqrt(ea * ea + eb * eb + ec * ec))
        if step % _MONITOR_EVERY:
            continue
        forces = contact_forces(world)
        fault = _check_safety(world, e, forces, monitor)
        if forces:
            f_max = max(f_max, forces[0][0])
        if fault:
            reason, ok = f"safety stop at t = {step * DT:.2f} s: {fault}", False
            break
        if should_stop is not None and should_stop():
            reason, ok, cancelled = f"cancelled at t = {step * DT:.2f} s", False, True
            break
        if progress is not None and _time.perf_counter() - last_report >= 0.1:
            progress(k / n)
            last_report = _time.perf_counter()
    imp.posture_velocity = np.zeros(7)  # the posture holds still from here on
    if not ok:
        imp.hold_current(world)
        world.step(int(0.2 / DT))
        final = float(np.linalg.norm(world.arm.tcp_pose()[0] - pos[min(k, n - 1)]))
    else:
        world.step(int(settle / DT))
        final = float(np.linalg.norm(world.arm.tcp_pose()[0] - position[-1]))
        if progress is not None:
            progress(1.0)
    return ExecutionResult(ok, reason, err_max, final, ang_max, world.time - sim0,
                           _time.perf_counter() - wall0, f_max, cancelled, slowest)


OVERRIDE_FROM, OVERRIDE_TO = 0.75, 0.95
"""Joint speed (fraction of the joint's limit) at which the reference starts to slow down, and
at which it is slowed to :data:`OVERRIDE_MIN`."""
OVERRIDE_MIN = 0.2
"""Slowest reference rate of the speed override (fraction of real time)."""


def override_rate(rate: float, load: float) -> float:
    """Next rate (fraction of real time) at which the reference advances, given the fastest
    joint's speed as a fraction ``load`` of its limit.

    A speed override, as on an industrial controller: the Cartesian limits of
    :func:`speed_limited` cannot see a folded elbow that needs 2 rad/s for 0.5 m/s at the hand,
    so the reference slows down (within 20 ms) while a joint runs above 75 % of its limit, to
    20 % of real time at 95 %, and recovers to full speed over about half a second. The path is
    unchanged; only its timing stretches.
    """
    want = 1.0 - (1.0 - OVERRIDE_MIN) * (load - OVERRIDE_FROM) / (OVERRIDE_TO - OVERRIDE_FROM)
    want = min(1.0, max(OVERRIDE_MIN, want))  # plain floats: this runs at every 1 ms step
    return max(want, rate - 0.05) if want < rate else min(want, rate + 0.002)


def _check_safety(world: World, tracking_error: float, forces: list[tuple[float, str, str]],
                  monitor: ForceMonitor) -> str | None:
    arm = world.arm
    excess = monitor.excess(forces)
    if excess:
        return force_message(excess)
    dq = np.abs(arm.dq[:7])
    over = np.flatnonzero(dq > arm.velocity_limit)
    if over.size:
        j = int(over[0])
        return (f"joint {j + 1} velocity {dq[j]:.2f} rad/s exceeds its limit "
                f"{arm.velocity_limit[j]:.2f} rad/s")
    if tracking_error > TRACKING_LIMIT:
        return (f"tracking error {tracking_error * 1000:.0f} mm exceeds "
                f"{TRACKING_LIMIT * 1000:.0f} mm")
    return None


def orientation_error(R_a: np.ndarray, R_b: np.ndarray) -> float:
    """Angle (rad) between two rotation matrices (3, 3)."""
    return float(np.linalg.norm(rotvec(R_a @ R_b.T)))


def waypoint_trajectory(start_position, start_quaternion, waypoints, rate: float = 100.0,
                        start_gripper: float = 0.08):
    """Sampled minimum-jerk trajectory through TCP waypoints (for scripted motions and tests).

    Parameters
    ----------
    start_position, start_quaternion : array_like, shapes (3,), (4,)
        Where the trajectory begins.
    waypoints : list of tuple
        ``(position (3,), quaternion (4,), gripper, duration)``: each segment moves to the pose in
        ``duration`` seconds along a minimum-jerk profile (slerp for orientation) and commands
        ``gripper`` from its start (a segment to the same pose is a pause).
    rate : float
        Samples per second.
    start_gripper : float
        Gripper command before the first waypoint.

    Returns
    -------
    time : ndarray, shape (T,)
    position : ndarray, shape (T, 3)
    quaternion : ndarray, shape (T, 4)
    gripper : ndarray, shape (T,)
    """
    ts, gs = [0.0], [start_gripper]
    ps = [np.asarray(start_position, dtype=float)]
    qs = [np.asarray(start_quaternion, dtype=float)]
    t0 = 0.0
    for pos, quat, grip, duration in waypoints:
        n = max(1, int(round(duration * rate)))
        s = np.arange(1, n + 1) / n
        b, _ = min_jerk(s)
        r = Slerp([0.0, 1.0], Rotation.from_quat([qs[-1], quat]))(b).as_quat()
        p0 = ps[-1]
        for k in range(n):
            ts.append(t0 + s[k] * duration)
            ps.append(p0 + b[k] * (np.asarray(pos, float) - p0))
            qs.append(r[k])
            gs.append(float(grip))
        t0 += duration
    return np.array(ts), np.array(ps), _continuous(np.array(qs)), np.array(gs)
