"""Demonstrations in, trajectories out."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from core.tpkmp.poses import Frame, continuous

__all__ = ["BLOCKS", "Demonstration", "Trajectory"]

BLOCKS = {"position": (0, 1, 2), "orientation": (3, 4, 5), "gripper": (6,)}
"""Indices of each block of the 7-vector ``[position, orientation (rotation vector), gripper]``
that every local and fused prediction uses."""


@dataclass
class Demonstration:
    """One demonstration of a skill with the task frames it was recorded in.

    Parameters
    ----------
    time : array, shape (H,)
        Seconds, increasing.
    position : array, shape (H, 3)
        End-effector position in the world, metres.
    quaternion : array, shape (H, 4)
        End-effector orientation ``[x, y, z, w]``; made sign-continuous on construction.
    gripper : array, shape (H,)
        Finger opening, metres (0..0.08); passes through every frame unchanged.
    frames : dict of str to Frame
        Task frames by role name (e.g. ``"object"``, ``"target"``), fixed during the demo.
    """

    time: np.ndarray
    position: np.ndarray
    quaternion: np.ndarray
    gripper: np.ndarray
    frames: dict[str, Frame] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.time = np.asarray(self.time, dtype=float).reshape(-1)
        h = len(self.time)
        self.position = np.asarray(self.position, dtype=float)
        self.quaternion = np.asarray(self.quaternion, dtype=float)
        self.gripper = np.asarray(self.gripper, dtype=float).reshape(-1)
        for name, arr, shape in (
            ("position", self.position, (h, 3)),
            ("quaternion", self.quaternion, (h, 4)),
            ("gripper", self.gripper, (h,)),
        ):
            if arr.shape != shape:
                raise ValueError(f"Demonstration.{name}: shape {arr.shape}, expected {shape}")
        if h < 2:
            raise ValueError("Demonstration.time: need at least 2 samples")
        self.quaternion = continuous(self.quaternion)
        self.frames = dict(self.frames)

    @property
    def duration(self) -> float:
        """Seconds from first to last sample."""
        return float(self.time[-1] - self.time[0])


@dataclass
class Trajectory:
    """A predicted trajectory indexed by phase.

    Attributes
    ----------
    phase : ndarray, shape (T,)
        Phase in [0, 1].
    position : ndarray, shape (T, 3)
        Mean position in the world, metres.
    quaternion : ndarray, shape (T, 4)
        Mean orientation ``[x, y, z, w]``, sign-continuous.
    gripper : ndarray, shape (T,)
        Mean finger opening, metres.
    covariance : ndarray, shape (T, 7, 7)
        Covariance of ``[position (3), orientation (3), gripper (1)]``; the orientation block is
        in world-aligned rotation-vector coordinates about the mean, ``q = exp(w) * q_mean``.
    duration : float
        Suggested execution time, seconds (the model's mean demonstration duration).
    """

    phase: np.ndarray
    position: np.ndarray
    quaternion: np.ndarray
    gripper: np.ndarray
    covariance: np.ndarray
    duration: float = 0.0

    @property
    def std(self) -> np.ndarray:
        """Per-dimension standard deviation, shape (T, 7)."""
        return np.sqrt(np.clip(np.diagonal(self.covariance, axis1=1, axis2=2), 0.0, None))

    @property
    def time(self) -> np.ndarray:
        """Execution time of each sample, ``phase * duration``, shape (T,)."""
        return self.phase * self.duration
