"""Where trials put the task objects: across the reachable tabletop, away from the demonstrations.

The trial region is the part of the table in front of the arm where a top grasp is reachable
(measured with :func:`core.robot.ik.solve_ik` on a 5 cm grid: every yaw reaches from 0.30 m to
0.60 m ahead at |y| <= 0.5 m, and out to 0.75 m near the middle; the region keeps 0.32-0.70 m from
the base axis and |y| <= 0.40 m). Half of the configurations of the pose, insert and composition
suites are *novel*: each task object is at least :data:`NOVEL_DISTANCE` from every demonstrated
pose of it; its yaw is drawn within +-90 degrees of the demonstrated yaws (any yaw for objects
with a rotational symmetry, for which the range covers every distinct orientation anyway). The
other half are drawn anywhere in the region. Every configuration records the distance to the
nearest demonstration (mm, deg) of each task object; the report plots success against it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from core.objects import model_for

__all__ = ["NOVEL_DISTANCE", "REGION", "DemoPose", "Layout", "arm_can_reach", "demo_poses",
           "nearest_demo", "sample_layout", "symmetry_period"]

REGION = {"x": (0.30, 0.70), "y": (-0.40, 0.40), "radius": (0.32, 0.70)}
"""Trial region on the table (m): x, y bounds and the distance from the base axis."""
NOVEL_DISTANCE = 0.10
"""A novel configuration puts every task object at least this far (m) from each of its
demonstrated poses."""
CLEARANCE = 0.02
"""Gap (m) between the footprint circles of two objects of a layout."""
HOLD_CLEAR = 0.06
"""Extra gap (m) beside an object that a hand must reach (the fingers and the palm)."""


@dataclass(frozen=True)
class DemoPose:
    """Where an object was in one demonstration: table position (m) and yaw (rad)."""

    x: float
    y: float
    yaw: float


@dataclass
class Layout:
    """Sampled poses ``label -> (x, y, yaw)`` and, per label, the distance to the nearest
    demonstration ``(mm, deg)`` (None when the object was never demonstrated)."""

    poses: dict[str, tuple[float, float, float]]
    nearest: dict[str, tuple[float | None, float | None]]
    novel: bool

    def config(self) -> dict:
        """JSON-able record of the layout."""
        out = {}
        for label, (x, y, yaw) in self.poses.items():
            mm, deg = self.nearest.get(label, (None, None))
            out[label] = {"x": round(x, 4), "y": round(y, 4),
                          "yaw_deg": round(math.degrees(yaw), 1),
                          "nearest_demo_mm": None if mm is None else round(mm, 1),
                          "nearest_demo_deg": None if deg is None else round(deg, 1)}
        return out


def symmetry_period(label: str) -> float:
    """Yaw period (rad) of an object's symmetry about z: 2 pi for none, 0 for continuous."""
    sym = model_for(label).symmetry
    return {"z2": math.pi, "z4": math.pi / 2, "z": 0.0, "full": 0.0}.get(sym, 2 * math.pi)


def _yaw_distance(label: str, a: float, b: float) -> float:
    period = symmetry_period(label)
    if period == 0.0:
        return 0.0
    d = (a - b) % period
    return min(d, period - d)


def demo_poses(recordings) -> dict[str, list[DemoPose]]:
    """Each object's start pose in each recording (label -> poses)."""
    out: dict[str, list[DemoPose]] = {}
    for rec in recordings:
        for o in rec.objects:
            x, y, z, w = o["quaternion"]
            yaw = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
            out.setdefault(o["label"], []).append(
                DemoPose(float(o["position"][0]), float(o["position"][1]), yaw))
    return out


def nearest_demo(label: str, x: float, y: float, yaw: float,
                 demos: list[DemoPose]) -> tuple[float | None, float | None]:
    """Distance (mm) to the nearest demonstrated position of the object, and the yaw difference
    (deg, modulo its symmetry) to the demonstration nearest in yaw; None without demos."""
    if not demos:
        return None, None
    mm = min(math.hypot(x - d.x, y - d.y) for d in demos) * 1000
    deg = min(math.degrees(_yaw_distance(label, yaw, d.yaw)) for d in demos)
    return mm, deg


def _footprint(label: str) -> float:
    w, d, _ = model_for(label).size
    return 0.5 * math.hypot(w, d)


def _in_region(x: float, y: float, label: str) -> bool:
    r = math.hypot(x, y)
    margin = _footprint(label) * 0.5
    return (REGION["x"][0] <= x <= REGION["x"][1] and REGION["y"][0] + margin <= y
            <= REGION["y"][1] - margin and REGION["radius"][0] <= r <= REGION["radius"][1])


def _yaw_range(label: str, demos: list[DemoPose]) -> tuple[float, float]:
    if symmetry_period(label) < 2 * math.pi or not demos:
        return (-math.pi, math.pi)
    c = math.atan2(sum(math.sin(d.yaw) for d in demos), sum(math.cos(d.yaw) for d in demos))
    return (c - math.pi / 2, c + math.pi / 2)


def sample_layout(rng: np.random.Generator, labels: list[str], demos: dict[str, list[DemoPose]],
                  novel: bool, others: dict[str, tuple[float, float, float]] | None = None,
                  tries: int = 5000) -> Layout:
    """Draw the poses of ``labels`` in :data:`REGION` without overlaps.

    Parameters
    ----------
    rng : numpy.random.Generator
    labels : list of str
        The task objects to place.
    demos : dict of str to list of DemoPose
        Demonstrated poses per label (a label absent from it has none).
    novel : bool
        Require every label to be at least :data:`NOVEL_DISTANCE` from each of its demonstrated
        poses.
    others : dict, optional
        Poses already fixed (other objects of the scene) to keep clear of.

    Returns
    -------
    Layout

    Raises
    ------
    RuntimeError
        When no layout satisfies the constraints in ``tries`` draws.
    """
    fixed = dict(others or {})
    for _ in range(tries):
        poses: dict[str, tuple[float, float, float]] = {}
        for label in labels:
            x = float(rng.uniform(*REGION["x"]))
            y = float(rng.uniform(*REGION["y"]))
            lo, hi = _yaw_range(label, demos.get(label, []))
            yaw = float(rng.uniform(lo, hi))
            if not _in_region(x, y, label):
                break
            if novel and any(math.hypot(x - d.x, y - d.y) < NOVEL_DISTANCE
                             for d in demos.get(label, [])):
                break
            gap = _footprint(label) + CLEARANCE + HOLD_CLEAR
            if any(math.hypot(x - o[0], y - o[1]) < gap + _footprint(k)
                   for k, o in {**fixed, **poses}.items()):
                break
            poses[label] = (x, y, math.atan2(math.sin(yaw), math.cos(yaw)))
        if len(poses) == len(labels):
            nearest = {lb: nearest_demo(lb, *poses[lb], demos.get(lb, [])) for lb in labels}
            return Layout(poses, nearest, novel)
    raise RuntimeError(f"no layout of {labels} fits the trial region (novel={novel})")


def arm_can_reach(label: str, pose: tuple[float, float, float]) -> bool:
    """Whether the arm reaches the object at all: a top-down TCP pose at its grasp anchor (an
    object that can be grasped) or 15 cm above its top (one that cannot), for some hand yaw."""
    from core.objects import GRASP_OPENING, grasp_anchor
    from core.robot.ik import solve_ik

    m = model_for(label)
    x, y, yaw = pose
    if m.graspable:
        ax, ay, az = grasp_anchor(m, GRASP_OPENING)
        c, s = math.cos(yaw), math.sin(yaw)
        target = np.array([x + c * ax - s * ay, y + s * ax + c * ay, m.size[2] / 2 + az])
    else:
        target = np.array([x, y, m.size[2] + 0.15])
    for hand in np.linspace(0.0, 2 * math.pi, 8, endpoint=False):
        c, s = math.cos(hand), math.sin(hand)
        R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]) @ np.diag([1.0, -1.0, -1.0])
        if solve_ik(target, R).ok:
            return True
    return False
