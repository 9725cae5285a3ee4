"""Extrapolation-aware fusion: a frame's spread that comes from the other frames grows when they
stand where the demonstrations never put them.

With 2-5 demonstrations, a frame that does not matter in a phase (the pour target while the
source is grasped) has a local spread estimated from how far the other frames moved across the
demonstrations: a few centimetres. Placed 30 cm beyond that, its local prediction is 30 cm off
but still "certain" to a few centimetres, and even a 3 % weight in the product of Gaussians
pulls the grasp by a centimetre (measured on the seed pour in the tabletop scene: the fingers
met the can's end 11 mm off its axis and pushed it away).

The remedy keeps the model's own numbers where the demonstrations apply and inflates only what
they cannot know. For each ordered pair of frames ``(p, q)`` the fit stores how ``q`` stood in
``p`` across the demonstrations, the *arrangement* ``r = [x, y, z, L cos(yaw), L sin(yaw)]`` of
``q``'s origin and yaw in ``p``'s frame (``L`` = :data:`YAW_LENGTH` per radian), as a mean and a
covariance regularised by :data:`SPREAD_FLOOR`. At prediction the current arrangement's squared
Mahalanobis distance, per dimension, gives ``alpha_p = max(1, max_q d2_pq / 5)``. Frame ``p``'s
covariance at phase ``s`` is scaled by ``1 + (alpha_p - 1) lambda_p(s)``, where the looseness
``lambda_p(s)`` (:func:`looseness`) rises from 0 to 1 as its position std goes from 1 to 3 cm:
where ``p`` is certain (it governs), nothing changes; where it is loose because the other frames
moved, its spread grows with how far they are now. :func:`displacement` adds an absolute term
for what two demonstrations cannot show, and :func:`remoteness` lets a frame far from the hand
count as loose where the demonstrations did not vary enough to tell. Two loose frames in
transit grow alike, so their blend is unchanged. Inside the demonstrated arrangement
(``d2 <= 5``) the prediction is the plain product of Gaussians.
"""

from __future__ import annotations

import numpy as np

from core.tpkmp.data import BLOCKS
from core.tpkmp.poses import Frame

__all__ = ["LOOSE", "SPREAD_FLOOR", "YAW_LENGTH", "arrangement_stats", "displacement", "inflation",
           "looseness", "remoteness", "relative_arrangement"]

YAW_LENGTH = 0.1
"""Metres per radian of relative yaw in the arrangement vector (a quarter turn ~ 16 cm)."""
SPREAD_FLOOR = 0.02
"""Std (m) added to every direction of the demonstrated arrangement: smaller differences than
this are not an extrapolation."""
LOOSE = (0.01, 0.03)
"""Position std (m) up to which a frame counts as certain (no inflation) and from which it counts
as loose (full inflation); the same 1 cm as the composition's governance."""
_DIM = 5


def relative_arrangement(p: Frame, q: Frame) -> np.ndarray:
    """Arrangement (5,) of frame ``q`` seen from frame ``p``: ``q``'s origin in ``p``'s axes and
    its yaw relative to ``p`` on a circle of radius :data:`YAW_LENGTH`."""
    Rp = p.rotation
    x = Rp.T @ (np.asarray(q.position, float) - np.asarray(p.position, float))
    Rrel = Rp.T @ q.rotation
    yaw = float(np.arctan2(Rrel[1, 0], Rrel[0, 0]))
    return np.array([*x, YAW_LENGTH * np.cos(yaw), YAW_LENGTH * np.sin(yaw)])


def arrangement_stats(frames: list[dict[str, Frame]], names: list[str]) -> dict:
    """Mean and regularised covariance of every ordered frame pair's arrangement over the
    demonstrations (``frames[i][name]``); plain data keyed ``"p|q"``."""
    out = {}
    for p in names:
        for q in names:
            if p == q:
                continue
            r = np.stack([relative_arrangement(f[p], f[q]) for f in frames])
            mean = r.mean(axis=0)
            cov = np.cov(r.T, bias=True) if len(r) > 1 else np.zeros((_DIM, _DIM))
            cov = cov + SPREAD_FLOOR**2 * np.eye(_DIM)
            out[f"{p}|{q}"] = {"mean": mean.tolist(), "cov": cov.tolist()}
    return out


def _deviations(stats: dict, frames: dict[str, Frame], names: list[str], p: str):
    """For each other frame ``q`` with stored statistics, ``(r - mean, entry)``: how its
    arrangement (5,) in frame ``p`` now differs from the demonstrated mean, and the entry."""
    for q in names:
        entry = stats.get(f"{p}|{q}")
        if q != p and entry is not None:
            now = relative_arrangement(frames[p], frames[q])
            yield now - np.asarray(entry["mean"], float), entry


def inflation(stats: dict, frames: dict[str, Frame], names: list[str]) -> dict[str, float]:
    """``alpha_p`` per frame for the current frames (1 inside the demonstrated arrangement)."""
    out = {}
    for p in names:
        d2 = [float(d @ np.linalg.solve(np.asarray(entry["cov"], float), d))
              for d, entry in _deviations(stats, frames, names, p)]
        out[p] = max(1.0, max(d2, default=0.0) / _DIM)
    return out


def displacement(stats: dict, frames: dict[str, Frame], names: list[str]) -> dict[str, float]:
    """Per frame ``p``, the largest distance (m) between where another frame's origin stands in
    ``p``'s axes now and where it stood on average in the demonstrations.

    Why: the multiplicative inflation scales the spread the demonstrations showed, and from two
    of them that spread is one direction wide; across it a loose frame stays a few millimetres
    sure of a hand it cannot place. Frame ``p``'s prediction in a phase another frame governs
    moved with that frame in the demonstrations, so it is wrong by about how far that frame
    now stands from there: the fit (:meth:`core.tpkmp.TPKMP.fit` with ``displacement``) adds
    ``lambda_p(s) d_p**2`` to every direction of ``p``'s position variance. Measured on the
    2-demonstration pour (dev split, base seed 3, eight layouts): where the box tips past 100
    degrees the fused hand stood 15-42 mm from the can frame's own prediction, pulled by the box
    frame's; with the term, within 1 mm (with five demonstrations: 0-8 mm, then within 1 mm).
    """
    return {p: max((float(np.linalg.norm(d[:3])) for d, _ in _deviations(stats, frames, names, p)),
                   default=0.0)
            for p in names}


def looseness(local_cov: np.ndarray) -> np.ndarray:
    """``lambda(s)`` in [0, 1] (T,) from a frame's local covariance (T, 7, 7): 0 at a position
    std (root of the mean variance) of at most ``LOOSE[0]``, 1 from ``LOOSE[1]``."""
    pos = list(BLOCKS["position"])
    sd = np.sqrt(np.maximum(np.diagonal(local_cov, axis1=1, axis2=2)[:, pos].mean(axis=1), 1e-18))
    lo, hi = np.log(LOOSE[0]), np.log(LOOSE[1])
    return np.clip((np.log(sd) - lo) / (hi - lo), 0.0, 1.0)


def remoteness(local_means: dict[str, np.ndarray], ratio: float) -> dict[str, np.ndarray]:
    """``mu_p(s)`` in [0, 1] (T,) per frame: 0 up to half ``ratio`` times as far from the hand as
    the nearest frame, 1 from ``ratio`` times, log-linear between.

    ``r_p(s)`` is the norm of the hand's demonstrated position in ``p``'s axes (the local mean's
    position, ``local_means[p]`` of shape (T, >= 3)) and ``r_min(s)`` the smallest over the
    frames; ``mu_p = clip(log2(2 r_p / (ratio r_min)), 0, 1)``.

    Why: the looseness only sees what the demonstrations varied. When two of them put the can
    in about the same place relative to the box, the can frame is as sure of the grasp as the
    box frame (dev split, base seed 5, the 2-demonstration pour: 4-7 mm at the grasp), though
    it knows the grasp only through where the box stood. Fingers close on the object at hand,
    not on one 40 cm away; a frame that is remote at a phase holds the hand's place there
    through the arrangement, so when the arrangement has moved it is no surer than how far
    (:func:`displacement`, applied with ``max(lambda, mu)``). Frames at comparable distances
    (the pour: the hand above the can is about as far from the can's origin as from where the
    box stood) are left to the looseness; a ramp from 1x would give the can frame a share of
    the box's displacement there and throw the pour 10-27 cm (four demonstrations, dev).
    """
    r = {n: np.linalg.norm(np.asarray(m, float)[:, :3], axis=1) for n, m in local_means.items()}
    nearest = np.maximum(np.min(np.stack(list(r.values())), axis=0), 1e-3)
    return {n: np.clip(np.log2(2.0 * np.maximum(v, 1e-3) / (ratio * nearest)), 0.0, 1.0)
            for n, v in r.items()}
