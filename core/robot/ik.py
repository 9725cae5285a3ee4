"""Inverse kinematics of the Panda's TCP: can the arm take a pose at all?

Damped least squares on the pinocchio model (``dq = J^T (J J^T + lambda^2 I)^-1 e``) with the
joint limits enforced by clipping, restarted from a few postures. It answers the evaluation's
question "is this object reachable for the arm at all?" before a trial runs: a trial whose task
poses no posture reaches is unreachable and reported as such, not counted as CLASP's failure.

References
----------
S. R. Buss, "Introduction to inverse kinematics with Jacobian transpose, pseudoinverse and damped
least squares methods", 2004 (damped least squares).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import numpy as np

from core.robot.arm import HOME
from core.robot.model import N_ARM, PandaModel

__all__ = ["IKResult", "reachable", "solve_ik"]

POSITION_TOL = 0.002
"""Largest TCP position error (m) of a solution."""
ROTATION_TOL = 0.02
"""Largest TCP rotation error (rad) of a solution."""
LIMIT_MARGIN = 0.05
"""Joint-limit margin (rad) a solution keeps (the controller needs room to move)."""
_STARTS = (HOME,
           np.array([0.6, -0.3, 0.0, -2.0, 0.0, 1.7, 0.8]),
           np.array([-0.6, -0.3, 0.0, -2.0, 0.0, 1.7, 0.8]),
           np.array([0.0, 0.3, 0.0, -1.6, 0.0, 2.0, 0.8]))


@dataclass(frozen=True)
class IKResult:
    """``ok``: a posture within the limits reaches the pose; ``q`` (7,) the best one found;
    ``position_error`` (m) and ``rotation_error`` (rad) of it."""

    ok: bool
    q: np.ndarray
    position_error: float
    rotation_error: float


@cache
def _model() -> PandaModel:
    return PandaModel()


def _log3(R: np.ndarray) -> np.ndarray:
    c = np.clip((np.trace(R) - 1.0) / 2.0, -1.0, 1.0)
    a = float(np.arccos(c))
    w = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    if a < 1e-9:
        return 0.5 * w
    if np.pi - a < 1e-6:  # half a turn: the axis from the symmetric part
        k = np.sqrt(np.clip((np.diag(R) + 1.0) / 2.0, 0.0, None))
        k *= np.sign(w) + (w == 0)
        return a * k / max(np.linalg.norm(k), 1e-12)
    return a / (2.0 * np.sin(a)) * w


def solve_ik(position, rotation, *, starts=None, iterations: int = 150,
             damping: float = 0.05) -> IKResult:
    """A joint posture whose TCP is at ``position`` (3,) with ``rotation`` (3, 3).

    Parameters
    ----------
    position : array, shape (3,)
        TCP position in the world (robot base) frame, m.
    rotation : array, shape (3, 3)
        TCP orientation (columns: TCP axes in world).
    starts : sequence of array (7,), optional
        Initial postures (default: home and three others); the first solution is returned.
    iterations : int
        Damped least-squares steps per start.
    damping : float
        Damping ``lambda``.

    Returns
    -------
    IKResult
    """
    m = _model()
    lo, hi = m.lower + LIMIT_MARGIN, m.upper - LIMIT_MARGIN
    target_p = np.asarray(position, float)
    target_R = np.asarray(rotation, float)
    best: IKResult | None = None
    q9 = np.zeros(m.nq)
    for q0 in starts if starts is not None else _STARTS:
        q = np.clip(np.asarray(q0, float).copy(), lo, hi)
        for _ in range(iterations):
            q9[:N_ARM] = q
            p, R = m.fk(q9)
            e = np.concatenate([target_p - p, _log3(target_R @ R.T)])
            if (np.linalg.norm(e[:3]) < POSITION_TOL / 4
                    and np.linalg.norm(e[3:]) < ROTATION_TOL / 4):
                break
            J = m.jacobian(q9)[:, :N_ARM]
            dq = J.T @ np.linalg.solve(J @ J.T + damping ** 2 * np.eye(6), e)
            step = np.linalg.norm(dq)
            if step > 0.3:
                dq *= 0.3 / step
            q = np.clip(q + dq, lo, hi)
        q9[:N_ARM] = q
        p, R = m.fk(q9)
        pe = float(np.linalg.norm(target_p - p))
        re = float(np.linalg.norm(_log3(target_R @ R.T)))
        res = IKResult(pe <= POSITION_TOL and re <= ROTATION_TOL, q.copy(), pe, re)
        if res.ok:
            return res
        if best is None or pe + 0.1 * re < best.position_error + 0.1 * best.rotation_error:
            best = res
    assert best is not None
    return best


def reachable(poses) -> IKResult:
    """Whether every ``(position, rotation)`` of ``poses`` is reachable; the first failure (or the
    last solution) is returned, each solve starting from the previous solution first."""
    prev = None
    res = IKResult(True, HOME.copy(), 0.0, 0.0)
    for pos, R in poses:
        starts = _STARTS if prev is None else (prev, *_STARTS)
        res = solve_ik(pos, R, starts=starts)
        if not res.ok:
            return res
        prev = res.q
    return res
