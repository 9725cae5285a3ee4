"""Task success checks judged by the physics state of the world (never by the planner).

Each check returns a :class:`CheckResult` whose ``reason`` carries the measured numbers.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pybullet as p

from core.objects import model_for
from core.robot.control import quat_to_rot
from core.robot.execute import contact_forces, excessive_force, force_message
from core.robot.world import DT, World

__all__ = ["THRESHOLDS", "CheckResult", "Thresholds", "grasped", "inserted", "placed_on",
           "poured", "safe"]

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


def grasped(world: World, obj: str, min_height: float | None = None) -> CheckResult:
    """The object is held by both fingers, lifted at least ``min_height`` off the table, and
    touches nothing else (particles inside it excepted)."""
    min_height = THRESHOLDS.grasp_height if min_height is None else min_height
    touch = _touching(world, world.bodies[obj])
    lift = _bottom(world, obj)
    others = {k: v for k, v in touch.items() if k != "finger"}
    fingers = {c[4] for c in p.getContactPoints(bodyA=world.bodies[obj], bodyB=world.arm.body,
                                                physicsClientId=world.client)} & set(_FINGERS)
    ok = len(fingers) == 2 and not others and lift >= min_height
    reason = (f"{obj}: bottom {lift * 1000:.1f} mm above the table, touching "
              f"{len(fingers)} finger(s)" + (f" and {sorted(others)}" if others else ""))
    return CheckResult(ok, reason)


@dataclass(frozen=True)
class Thresholds:
    """Every threshold of the success checks, in one place (the report lists them).

    Attributes
    ----------
    max_tilt_deg : float
        A placed object's axis may lean at most this far from the vertical (deg).
    settle_s : float
        A placement is judged again after this long at rest (s): it must still hold.
    settle_drift : float
        ...and the object must not have moved more than this meanwhile (m).
    support_gap : float
        A contact point lies on a support surface when within this height of it (m).
    thin_feature : float
        A top narrower than this radius (m) is a thin feature (the station's 14.5 mm shaft
        tip): balancing on it is not a placement.
    pour_fraction : float
        Share of the source's particles that must end inside the target.
    insert_tolerance, insert_height, insert_tilt_deg : float
        Ring on the shaft: axis offset within the clearance plus this (m), within this of its
        seat (m), at most this tilt (deg).
    grasp_height : float
        A grasped object is lifted at least this far off the table (m).
    """

    max_tilt_deg: float = 10.0
    settle_s: float = 1.0
    settle_drift: float = 0.005
    support_gap: float = 0.006
    thin_feature: float = 0.02
    pour_fraction: float = 0.8
    insert_tolerance: float = 0.0005
    insert_height: float = 0.003
    insert_tilt_deg: float = 5.7
    grasp_height: float = 0.01

    def to_dict(self) -> dict:
        return {k: getattr(self, k) for k in self.__dataclass_fields__}


THRESHOLDS = Thresholds()
"""The thresholds every check uses (see :class:`Thresholds`)."""


def _contacts_local(world: World, body: int, other: int, tpos, tquat) -> np.ndarray:
    """Contact points (n, 3) between ``body`` and ``other`` in ``other``'s frame (m)."""
    pts = [c[6] for c in p.getContactPoints(bodyA=body, bodyB=other,
                                            physicsClientId=world.client)]
    if not pts:
        return np.zeros((0, 3))
    return (np.asarray(pts) - tpos) @ quat_to_rot(tquat)


def _inside_footprint(tm, local_xy, margin: float = 0.0) -> bool:
    """Whether a point (2,) in the target's frame lies over its footprint: a disc for round
    shapes (plate, cans, station is square), a rectangle for boxes."""
    x, y = float(local_xy[0]), float(local_xy[1])
    if tm.shape in ("cylinder", "open_cylinder", "sphere", "ring"):
        return float(np.hypot(x, y)) <= tm.size[0] / 2 - margin
    return abs(x) <= tm.size[0] / 2 - margin and abs(y) <= tm.size[1] / 2 - margin


def _on_support(tm, pts: np.ndarray, th: Thresholds) -> tuple[bool, str]:
    """Whether every contact point (n, 3, target frame) lies on one of the target's support
    surfaces: its flat top; for a container, also its rim and anything inside it; for the
    station, the base's top around the shaft (its tip is a thin feature)."""
    if len(pts) == 0:
        return False, "no contact with it"
    top = tm.size[2] / 2
    if tm.shape == "station":
        base = -tm.size[2] / 2 + tm.params["base_height"]
        shaft = tm.params["shaft_radius"]
        on_base = np.abs(pts[:, 2] - base) <= th.support_gap
        if on_base.all():
            return True, "on the base around the shaft"
        if shaft < th.thin_feature and np.any(pts[:, 2] > base + th.support_gap):
            return False, f"balanced on the shaft ({shaft * 1000:.1f} mm radius, a thin feature)"
        return False, "not resting on the base's top"
    if tm.container:  # on the rim, or inside down to the floor
        return bool(np.all(pts[:, 2] >= -top - th.support_gap)), "in or on the container"
    if tm.shape in ("cylinder", "box"):
        ok = bool(np.all(np.abs(pts[:, 2] - top) <= th.support_gap))
        return ok, "on its top" if ok else (
            f"touching its side ({1000 * float(np.min(pts[:, 2] - top)):.0f} mm below the top)")
    return False, f"a {tm.shape} has no surface to rest on"


def _placement(world: World, obj: str, target: str, th: Thresholds) -> tuple[bool, str, dict]:
    pos, quat = world.object_pose(obj)
    tpos, tquat = world.object_pose(target)
    tm = model_for(target)
    local = quat_to_rot(tquat).T @ (pos - tpos)
    touch = _touching(world, world.bodies[obj])
    released = "finger" not in touch and not any(k.startswith("panda") for k in touch)
    tilt = _tilt(quat) if model_for(obj).symmetry != "full" else 0.0
    pts = _contacts_local(world, world.bodies[obj], world.bodies[target], tpos, tquat)
    supported, how = _on_support(tm, pts, th)
    inside = _inside_footprint(tm, local[:2])
    ok = (released and target in touch and "table" not in touch and supported and inside
          and np.degrees(tilt) <= th.max_tilt_deg)
    numbers = {"offset": local, "tilt": tilt, "touch": sorted(touch), "how": how,
               "inside": inside, "released": released, "position": pos}
    return bool(ok), how, numbers


def placed_on(world: World, obj: str, target: str,
              thresholds: Thresholds = THRESHOLDS, settle: bool = True) -> CheckResult:
    """``obj`` rests on ``target``: released (no finger or arm contact), touching the target and
    not the table, every contact on one of the target's support surfaces (its flat top; for an
    open container its rim or its inside; for the station the base around the shaft, never the
    shaft's thin tip), its centre over the target's real footprint (a disc for round targets),
    tilted at most ``max_tilt_deg``, and all of that still true, without drifting, after
    ``settle_s`` of simulated time at rest (``settle=False`` skips the wait).
    """
    th = thresholds
    ok, how, n = _placement(world, obj, target, th)
    drift = 0.0
    if ok and settle:
        world.step(int(round(th.settle_s / DT)))
        ok, how, n2 = _placement(world, obj, target, th)
        drift = float(np.linalg.norm(n2["position"] - n["position"]))
        ok = ok and drift <= th.settle_drift
        n = n2
    local = n["offset"]
    reason = (f"{obj} on {target}: offset ({local[0] * 1000:.0f}, {local[1] * 1000:.0f}) mm from "
              f"its centre ({'inside' if n['inside'] else 'outside'} its footprint), {how}, tilt "
              f"{np.degrees(n['tilt']):.0f} deg, touching {n['touch'] or 'nothing'}"
              + (f", drifted {drift * 1000:.1f} mm while settling" if drift else ""))
    return CheckResult(bool(ok), reason)


def poured(world: World, source: str, target: str, fraction: float | None = None) -> CheckResult:
    """At least ``fraction`` (default :attr:`Thresholds.pour_fraction`) of the particles that
    started in ``source`` are inside ``target``."""
    fraction = THRESHOLDS.pour_fraction if fraction is None else fraction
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


def inserted(world: World, ring: str, station: str, tolerance: float | None = None) -> CheckResult:
    """The ring is on the shaft (axis offset within the radial clearance) and seated on the base."""
    th = THRESHOLDS
    tolerance = th.insert_tolerance if tolerance is None else tolerance
    rpos, rquat = world.object_pose(ring)
    spos, squat = world.object_pose(station)
    rm, sm = model_for(ring), model_for(station)
    clearance = rm.params["inner_radius"] - sm.params["shaft_radius"]
    local = quat_to_rot(squat).T @ (rpos - spos)
    offset = float(np.hypot(local[0], local[1]))
    seat = -sm.size[2] / 2 + sm.params["base_height"] + rm.size[2] / 2
    height = float(local[2] - seat)
    tilt = _tilt(rquat)
    ok = (offset <= clearance + tolerance and abs(height) <= th.insert_height
          and np.degrees(tilt) <= th.insert_tilt_deg)
    return CheckResult(ok, f"{ring}: axis offset {offset * 1000:.2f} mm (clearance "
                           f"{clearance * 1000:.1f} mm), {height * 1000:.1f} mm above its seat, "
                           f"tilt {np.degrees(tilt):.1f} deg")


def safe(world: World) -> CheckResult:
    """No robot contact force above the safety limits right now (collision / excessive force)."""
    excess = excessive_force(contact_forces(world))
    if excess:
        return CheckResult(False, force_message(excess))
    return CheckResult(True, "no excessive contact force")
