"""Can the arm follow a TCP path, and with which elbow? Inverse kinematics along the path.

A TP-KMP gives a Cartesian trajectory; a 7-DoF arm can follow it in many postures, or in none
(a side grasp turned the wrong way can need a wrist beyond its limits). :func:`plan_joints`
solves the inverse kinematics at samples of the path, each warm-started from the previous
solution (so the posture changes continuously, as a person's second hand would guide the
elbow), and reports where no posture within the limits reaches the pose. The evaluation of a
trajectory before it runs (:func:`core.assistant.trajectory.plan_execution`) uses it to choose
between equivalent frames of a symmetric object, and the executor's null-space posture follows
the planned joints (:func:`core.robot.execute.execute_trajectory`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from core.robot.ik import LIMIT_MARGIN, POSITION_TOL, ROTATION_TOL, solve_ik
from core.robot.model import PandaModel

__all__ = ["SAMPLES", "JointPlan", "plan_joints"]

SAMPLES = 48
"""Path samples at which the inverse kinematics is solved."""
REACH_TOL = (4 * POSITION_TOL, 4 * ROTATION_TOL)
"""A sample counts as unreachable beyond this position (m) and rotation (rad) error of the best
posture (looser than an IK solution: the impedance controller tolerates a few millimetres)."""
PINNED = 2 * LIMIT_MARGIN
"""A posture with a joint this close to its limit (rad) is *pinned*: the inverse kinematics
reached the pose by leaning on the limit (it keeps :data:`~core.robot.ik.LIMIT_MARGIN` clear),
which the impedance controller cannot follow once the path asks a little more of that joint
(the pose suite's dev run: a wrist held at its limit for 8 s, then a 100 mm tracking stop)."""
CARRY_STEPS = 4
"""Warm-started steps between two samples with which a posture that failed at the coarser step
is carried on along the path before another branch is looked for."""
BRANCH = 1.0
"""Joint change (rad) from the previous sample beyond which a posture found from fresh starts
(the previous branch could not be carried on) is another branch: a switch the arm cannot make
while the hand stays on the path (:attr:`JointPlan.jumps`)."""


@dataclass
class JointPlan:
    """Postures along a path.

    Attributes
    ----------
    time : ndarray, shape (K,)
        Times of the samples (s, the path's own).
    q : ndarray, shape (K, 7)
        The posture solved at each sample (the best found where none reaches).
    unreachable : ndarray of bool, shape (K,)
        No posture within the joint limits reaches the pose within :data:`REACH_TOL`.
    pinned : ndarray of bool, shape (K,)
        The posture has a joint within :data:`PINNED` of its limit.
    travel : float
        Summed absolute joint motion along the path (rad).
    jumps : ndarray of bool, shape (K,)
        The posture is on another inverse-kinematics branch than the previous sample's: the
        previous posture could not be carried on to this sample (warm-started, also in finer
        steps, it fails or leans on a limit), and the one found from fresh starts differs by
        more than :data:`BRANCH` (a wrist flipped from one side to the other). The arm cannot
        make such a switch while the hand stays on the path (the pose suite's dev run: joint 5
        planned from -2.59 to +2.68 rad within 0.8 s; the executed wrist ran into its limit and
        the hand fell 10 cm behind).
    """

    time: np.ndarray
    q: np.ndarray
    unreachable: np.ndarray
    travel: float
    pinned: np.ndarray | None = None
    jumps: np.ndarray | None = None

    @property
    def feasible(self) -> bool:
        """Every sample reached, none with a joint pinned at its limit, no branch switch."""
        return not bool(self.unreachable.any() or self._pinned().any()
                        or self._jumps().any())

    def _pinned(self) -> np.ndarray:
        return np.zeros_like(self.unreachable) if self.pinned is None else self.pinned

    def _jumps(self) -> np.ndarray:
        return np.zeros_like(self.unreachable) if self.jumps is None else self.jumps

    @property
    def stopping(self) -> np.ndarray:
        """Samples (K,) that stop a run: unreachable, or reached only by a branch switch."""
        return self.unreachable | self._jumps()

    def cost(self) -> float:
        """Unreachable samples and branch switches first (each as a full turn of every joint),
        then pinned ones (each as a full turn of one joint), then joint travel."""
        stop = self.stopping
        return (float(stop.sum()) * 7 * 2 * np.pi
                + float((self._pinned() & ~stop).sum()) * 2 * np.pi + self.travel)


_MODEL: PandaModel | None = None


def plan_joints(time, position, rotation, q0, samples: int = SAMPLES,
                index=None) -> JointPlan:
    """Solve the inverse kinematics along a path, warm-started from ``q0``.

    Parameters
    ----------
    time : array, shape (T,)
    position : array, shape (T, 3)
    rotation : array, shape (T, 3, 3)
        TCP orientations.
    q0 : array, shape (7,)
        The arm's current posture (the first warm start).
    samples : int
        Number of path samples solved (evenly spaced in index).
    index : array of int, optional
        The path indices to solve at instead (increasing; ``samples`` is then ignored).

    Returns
    -------
    JointPlan
    """
    global _MODEL
    if _MODEL is None:
        _MODEL = PandaModel()
    idx = (np.unique(np.asarray(index, int)) if index is not None else
           np.unique(np.linspace(0, len(time) - 1, min(samples, len(time))).round().astype(int)))
    lo, hi = _MODEL.lower + PINNED, _MODEL.upper - PINNED
    q = np.asarray(q0, float)[:7].copy()
    qs, bad, pinned, jumps = [], [], [], []
    for n, i in enumerate(idx):
        res = solve_ik(position[i], rotation[i], starts=[q], iterations=60)
        jump = False
        if not res.ok or _is_pinned(res.q, lo, hi):  # another posture may reach it, freely
            carried = _carry(position, rotation, idx[n - 1], i, q, lo, hi) if n else None
            if carried is not None:  # a finer warm-started walk keeps the branch
                res = carried
            else:
                alt = solve_ik(position[i], rotation[i], starts=[q, *_starts()], iterations=100)
                if (alt.ok and not _is_pinned(alt.q, lo, hi)) or (
                        not res.ok and alt.position_error < res.position_error):
                    res = alt
                    jump = n > 0 and bool(np.max(np.abs(alt.q - q)) > BRANCH)
        qs.append(res.q)
        bad.append(res.position_error > REACH_TOL[0] or res.rotation_error > REACH_TOL[1])
        pinned.append(_is_pinned(res.q, lo, hi))
        jumps.append(jump)
        q = res.q
    qs = np.array(qs)
    travel = float(np.abs(np.diff(np.vstack([np.asarray(q0, float)[:7], qs]), axis=0)).sum())
    return JointPlan(np.asarray(time, float)[idx], qs, np.array(bad), travel, np.array(pinned),
                     np.array(jumps))


def _carry(position, rotation, a: int, b: int, q: np.ndarray, lo: np.ndarray, hi: np.ndarray):
    """The posture at path index ``b`` reached from ``q`` (at index ``a``) by warm-started steps
    through :data:`CARRY_STEPS` path points between them, or None where a step fails or leans
    on a limit (the branch of ``q`` does not reach ``b``)."""
    res = None
    for m in np.linspace(a, b, CARRY_STEPS + 1)[1:].round().astype(int):
        res = solve_ik(position[m], rotation[m], starts=[q], iterations=60)
        if not res.ok or _is_pinned(res.q, lo, hi):
            return None
        q = res.q
    return res


def _is_pinned(q: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> bool:
    return bool(np.any(q < lo) or np.any(q > hi))


def _starts():
    from core.robot.ik import _STARTS

    return _STARTS
