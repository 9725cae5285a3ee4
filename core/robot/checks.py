"""Task success checks judged by the physics state of the world (never by the planner).

Each check returns a :class:`CheckResult` whose ``reason`` carries the measured numbers.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pybullet as p

from core.objects import model_for
from core.robot.control import quat_to_rot
from core.robot.execute import contact_forces, force_limit
from core.robot.world import World

__all__ = ["CheckResult", "grasped", "inserted", "placed_on", "poured", "safe"]

_FINGERS = (9, 10)


@dataclass
class CheckResult:
    """Outcome of a check: ``ok`` and a reason with numbers."""

    ok: bool
    reason: str

    def __bool__(self) -> bool:
        return self.ok


def _touching(world: World, body: int) -> dict[str, int]:
    """Names of what touches ``body`` -> number of contact points."""
    names = {v: k for k, v in world.bodies.items()}
    names[world.table] = "table"
    names[world.arm.body] = "arm"
    particles = {b for ids in world.particles.values() for b in ids}
    out: dict[str, int] = {}
    for c in p.getContactPoints(bodyA=body, physicsClientId=world.client):
        other, link = c[2], c[4]
        if other in particles:
            continue
        if other == world.arm.body:
            key = "finger" if link in _FINGERS else world.arm.link_names[link]
        else:
            key = names.get(other, f"body {other}")
        out[key] = out.get(key, 0) + 1
    return out


def _bottom(world: World, label: str) -> float:
    lo, _hi = p.getAABB(world.bodies[label], -1, physicsClientId=world.client)
    return float(lo[2])


def _tilt(quaternion) -> float:
    """Angle (rad) between the object's z axis and the world z axis."""
    return float(np.arccos(np.clip(quat_to_rot(np.asarray(quaternion))[2, 2], -1.0, 1.0)))


def grasped(world: World, obj: str, min_height: float = 0.01) -> CheckResult:
    """The object is held by both fingers, lifted at least ``min_height`` off the table, and
    touches nothing else (particles inside it excepted)."""
    touch = _touching(world, world.bodies[obj])
    lift = _bottom(world, obj)
    others = {k: v for k, v in touch.items() if k != "finger"}
    fingers = {c[4] for c in p.getContactPoints(bodyA=world.bodies[obj], bodyB=world.arm.body,
                                                physicsClientId=world.client)} & set(_FINGERS)
    ok = len(fingers) == 2 and not others and lift >= min_height
    reason = (f"{obj}: bottom {lift * 1000:.1f} mm above the table, touching "
              f"{len(fingers)} finger(s)" + (f" and {sorted(others)}" if others else ""))
    return CheckResult(ok, reason)


def placed_on(world: World, obj: str, target: str, max_tilt: float = 0.35) -> CheckResult:
    """``obj`` rests on ``target``'s top surface (or, for an open container, anywhere from its rim
    down to its floor), upright, released (no finger contact), within the target's footprint."""
    pos, quat = world.object_pose(obj)
    tpos, tquat = world.object_pose(target)
    tm = model_for(target)
    local = quat_to_rot(tquat).T @ (pos - tpos)
    inside = abs(local[0]) <= tm.size[0] / 2 and abs(local[1]) <= tm.size[1] / 2
    gap = _bottom(world, obj) - (tpos[2] + tm.size[2] / 2)
    touch = _touching(world, world.bodies[obj])
    tilt = _tilt(quat) if model_for(obj).symmetry != "full" else 0.0
    released = "finger" not in touch and not any(k.startswith("panda") for k in touch)
    level_ok = abs(gap) < 0.012
    if tm.container:  # an open container: resting on its rim or inside on its floor
        floor = -tm.size[2] + tm.params.get("wall", 0.004)
        level_ok = floor - 0.012 < gap < 0.012
    on = target in touch and level_ok and "table" not in touch
    ok = inside and on and released and tilt <= max_tilt
    reason = (f"{obj} on {target}: offset ({local[0] * 1000:.0f}, {local[1] * 1000:.0f}) mm from "
              f"its centre, bottom {gap * 1000:.1f} mm above its top, tilt "
              f"{np.degrees(tilt):.0f} deg, touching {sorted(touch) or 'nothing'}")
    return CheckResult(ok, reason)


def poured(world: World, source: str, target: str, fraction: float = 0.8) -> CheckResult:
    """At least ``fraction`` of the particles that started in ``source`` are inside ``target``."""
    pts = world.particle_positions(source)
    if len(pts) == 0:
        return CheckResult(False, f"{source} holds no particles")
    tpos, tquat = world.object_pose(target)
    tm = model_for(target)
    local = (pts - tpos) @ quat_to_rot(tquat)
    wall = tm.params.get("wall", 0.004)
    half = np.array(tm.size) / 2
    if tm.shape == "open_cylinder":
        radial = np.hypot(local[:, 0], local[:, 1]) <= half[0] - wall
        inside = radial & (np.abs(local[:, 2]) <= half[2])
    else:
        inside = np.all(np.abs(local[:, :2]) <= half[:2] - wall, axis=1) & (
            np.abs(local[:, 2]) <= half[2])
    k, n = int(inside.sum()), len(pts)
    ok = k >= fraction * n
    return CheckResult(ok, f"{k} of {n} particles ({100 * k / n:.0f}%) inside {target}; "
                           f"need {100 * fraction:.0f}%")


def inserted(world: World, ring: str, station: str, tolerance: float = 0.0005) -> CheckResult:
    """The ring is on the shaft (axis offset within the radial clearance) and seated on the base."""
    rpos, rquat = world.object_pose(ring)
    spos, squat = world.object_pose(station)
    rm, sm = model_for(ring), model_for(station)
    clearance = rm.params["inner_radius"] - sm.params["shaft_radius"]
    local = quat_to_rot(squat).T @ (rpos - spos)
    offset = float(np.hypot(local[0], local[1]))
    seat = -sm.size[2] / 2 + sm.params["base_height"] + rm.size[2] / 2
    height = float(local[2] - seat)
    tilt = _tilt(rquat)
    ok = offset <= clearance + tolerance and abs(height) <= 0.003 and tilt < 0.1
    return CheckResult(ok, f"{ring}: axis offset {offset * 1000:.2f} mm (clearance "
                           f"{clearance * 1000:.1f} mm), {height * 1000:.1f} mm above its seat, "
                           f"tilt {np.degrees(tilt):.1f} deg")


def safe(world: World) -> CheckResult:
    """No robot contact force above the safety limits right now (collision / excessive force)."""
    for f, link, other in contact_forces(world):
        limit = force_limit(link, other)
        if f > limit:
            return CheckResult(False, f"contact force {f:.1f} N between {link} and {other} "
                                      f"exceeds {limit:.0f} N")
    return CheckResult(True, "no excessive contact force")
