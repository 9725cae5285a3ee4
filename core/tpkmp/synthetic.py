"""Synthetic pick-and-place demonstrations for tests, benchmarks and examples.

Keyframes are defined in the world (start), the ``object`` frame (approach, grasp, lift) and the
``target`` frame (carry, place, release), joined by minimum-jerk segments, then time-warped so
demonstrations differ in length and speed profile. Orientation is gripper-down with the yaw of
the frame the keyframe belongs to.
"""

from __future__ import annotations

import numpy as np

from core.tpkmp.data import Demonstration
from core.tpkmp.poses import Frame, continuous, quat_exp, quat_log, quat_multiply

__all__ = ["DOWN", "pick_place_demos", "random_frame"]

DOWN = np.array([1.0, 0.0, 0.0, 0.0])
"""Gripper pointing down (pi about world x), ``[x, y, z, w]``."""

# (phase, frame, local position, gripper opening)
_KEYFRAMES = [
    (0.00, "world", None, 0.08),
    (0.30, "object", (0.0, 0.0, 0.12), 0.08),
    (0.45, "object", (0.0, 0.0, 0.0), 0.08),
    (0.52, "object", (0.0, 0.0, 0.0), 0.02),
    (0.65, "object", (0.0, 0.0, 0.15), 0.02),
    (0.85, "target", (0.0, 0.0, 0.15), 0.02),
    (0.95, "target", (0.0, 0.0, 0.03), 0.02),
    (1.00, "target", (0.0, 0.0, 0.03), 0.08),
]


def random_frame(rng: np.random.Generator, center, spread: float = 0.1,
                 yaw: float | None = None) -> Frame:
    """A table-top frame near ``center`` (3,) with a random yaw (or ``yaw``, rad)."""
    pos = np.asarray(center, float) + np.array([*rng.uniform(-spread, spread, 2), 0.0])
    drawn = rng.uniform(-np.pi / 3, np.pi / 3)  # drawn either way: a seed keeps its positions
    yaw = drawn if yaw is None else yaw
    return Frame(pos, [0.0, 0.0, np.sin(yaw / 2), np.cos(yaw / 2)])


def _min_jerk(x: np.ndarray) -> np.ndarray:
    return 10 * x**3 - 15 * x**4 + 6 * x**5


def _keyframe_poses(frames: dict[str, Frame], start: np.ndarray):
    pos, quat, grip, phase = [], [], [], []
    for u, name, local, g in _KEYFRAMES:
        if name == "world":
            p, q = start, DOWN
        else:
            p, q = frames[name].to_world(np.asarray(local), DOWN)
        pos.append(p)
        quat.append(q)
        grip.append(g)
        phase.append(u)
    return np.array(phase), np.array(pos), continuous(np.array(quat)), np.array(grip)


def _interpolate(u: np.ndarray, phase, pos, quat, grip):
    seg = np.clip(np.searchsorted(phase, u, side="right") - 1, 0, len(phase) - 2)
    x = _min_jerk((u - phase[seg]) / (phase[seg + 1] - phase[seg]))[:, None]
    p = (1 - x) * pos[seg] + x * pos[seg + 1]
    rel = quat_log(quat_multiply(quat[seg + 1], quat[seg] * np.array([-1, -1, -1, 1])))
    q = quat_multiply(quat_exp(x * rel), quat[seg])
    g = (1 - x[:, 0]) * grip[seg] + x[:, 0] * grip[seg + 1]
    return p, q, g


def pick_place_demos(
    n_demos: int = 4,
    duration: float = 10.0,
    rate: float = 100.0,
    seed: int = 0,
    world: Frame | None = None,
    noise: float = 5e-4,
    spread: float = 0.1,
    yaws: dict[str, float] | None = None,
) -> list[Demonstration]:
    """Pick-and-place demonstrations with frames ``object`` and ``target``.

    Parameters
    ----------
    n_demos : int
    duration : float
        Nominal seconds; each demo is scaled by a random factor in [0.8, 1.2].
    rate : float
        Hz.
    seed : int
    world : Frame, optional
        A rigid transform applied to every pose and frame (for equivariance checks).
    noise : float
        Std of smooth position noise, metres.
    spread : float
        Half-range of the random frame placement, metres.
    yaws : dict of str to float, optional
        Frames (``object``, ``target``) whose yaw (rad) every demonstration keeps, as a teacher
        who never turns an object would; the positions still vary.
    """
    rng = np.random.default_rng(seed)
    world = world or Frame.identity()
    demos = []
    for _ in range(n_demos):
        yaws = yaws or {}
        frames = {
            "object": random_frame(rng, (0.5, -0.2, 0.02), spread, yaws.get("object")),
            "target": random_frame(rng, (0.5, 0.25, 0.02), spread, yaws.get("target")),
        }
        start = np.array([0.3, 0.0, 0.45]) + rng.uniform(-0.03, 0.03, 3)
        keys = _keyframe_poses(frames, start)
        h = round(duration * rng.uniform(0.8, 1.2) * rate) + 1
        x = np.linspace(0.0, 1.0, h)
        u = x + rng.uniform(-0.6, 0.6) * np.sin(2 * np.pi * x) / (2 * np.pi)
        pos, quat, grip = _interpolate(u, *keys)
        wobble = np.cumsum(rng.normal(0.0, 1.0, (h, 3)), axis=0)
        wobble -= np.linspace(wobble[0], wobble[-1], h)
        pos = pos + noise * wobble / max(np.abs(wobble).max(), 1e-12)
        pos, quat = world.to_world(pos, quat)
        frames = {n: world.compose(f) for n, f in frames.items()}
        demos.append(Demonstration(x * (h - 1) / rate, pos, quat, grip, frames))
    return demos
