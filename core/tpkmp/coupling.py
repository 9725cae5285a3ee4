"""The hand turns with the frame that places it: orientation ties settled by the position block.

From two to five demonstrations a frame can look certain of the hand's orientation only because
the demonstrations did not vary it. Two pours whose cracker box stood at the same world yaw give
the can's frame (world-fixed, the can is round) the same hand yaw at the grasp in both, so at
the grasp both frames are "certain" of the orientation (1-3 degrees); for a box turned
elsewhere the plain product then closed the fingers 9 degrees off the box's axis, and the
end-on grasp pushed the box away (dev split, base seed 3: every 2-demonstration pour). The
position block is not fooled the same way: the can's frame is 15-40 cm unsure of where the
grasp is, the box's 3-5 mm.

The rule (the composition's governance, :func:`core.tpkmp.composition.governance`, applied to
one skill's frames): where one frame governs the position (its worst position std at most
:data:`CERTAIN` and every other frame's at least :data:`TAU` looser), the other frames yield it
the orientation (their orientation covariance grows by ``GAIN ** w``), unless one of them is
clearly surer of the orientation (by :data:`TAU_ROT`): a frame that wins the orientation keeps
it, as a place keeps the yaw the object was grasped with. Each condition is a linear ramp over
one margin width, the weight is smoothed over the phase, and the factor is geometric in it, so
the hand never switches its orientation source abruptly: a linear factor ``1 + GAIN w`` already
hands the orientation over at ``w = 0.01``, which turned the synthetic pick-and-place hand up to
30 degrees away from the plain product in transit, where neither frame governs.

It is an option (``TPKMP.fit(coupling=True)``), off in CLASP's learning: measured on the
evaluation it did not pay (see ``coupling`` in :data:`core.tpkmp.model.DEFAULTS`).
"""

from __future__ import annotations

import numpy as np

__all__ = ["CERTAIN", "GAIN", "TAU", "TAU_ROT", "coupling_scale"]

CERTAIN = 0.01
"""Largest worst-direction position std (m) of a frame that governs the position (the
composition's :data:`~core.tpkmp.composition.CERTAIN`); the weight ramps to 0 at twice it."""
TAU = 0.01
"""Position std margin (m) by which every other frame must be looser (Eq. 1's ``tau``); the
weight ramps from 0 at ``TAU`` to 1 at ``2 TAU``."""
TAU_ROT = 0.01
"""Orientation std margin (rad) by which another frame must be surer of the orientation to keep
it; the exemption ramps from 0 at ``TAU_ROT`` to 1 at ``2 TAU_ROT``."""
GAIN = 1.0e4
"""Variance factor of a fully yielding frame's orientation block (std x 100), as in governance."""
SMOOTH = 0.02
"""Phase width of the Gaussian smoothing of the weights."""
GRID = 201
"""Phase samples on which the weights are computed (then interpolated)."""


def _ramp(x: np.ndarray) -> np.ndarray:
    return np.clip(x, 0.0, 1.0)


def _worst_std(cov: np.ndarray, block: slice) -> np.ndarray:
    """Square root of the largest eigenvalue of a block, (P, T, 7, 7) -> (P, T)."""
    return np.sqrt(np.maximum(np.linalg.eigvalsh(cov[..., block, block])[..., -1], 0.0))


def coupling_weights(cov: np.ndarray) -> np.ndarray:
    """How strongly frame ``q`` yields its orientation to frame ``p``, unsmoothed.

    Parameters
    ----------
    cov : array, shape (P, T, 7, 7)
        World-aligned covariances of the frames' predictions (as fused).

    Returns
    -------
    ndarray, shape (P, P, T)
        ``w[p, q]`` in [0, 1]: ``p`` governs the position and ``q`` does not win the
        orientation; the diagonal is 0.
    """
    n = cov.shape[0]
    pos = _worst_std(cov, slice(0, 3))
    rot = _worst_std(cov, slice(3, 6))
    w = np.zeros((n, n, cov.shape[1]))
    for p in range(n):
        others = [q for q in range(n) if q != p]
        margin = pos[others].min(axis=0) - pos[p]
        governs = _ramp(margin / TAU - 1.0) * _ramp(2.0 - pos[p] / CERTAIN)
        for q in others:
            keeps = _ramp((rot[p] - rot[q]) / TAU_ROT - 1.0)
            w[p, q] = governs * (1.0 - keeps)
    return w


def coupling_scale(phase: np.ndarray, grid_cov: np.ndarray, grid: np.ndarray) -> np.ndarray:
    """Per frame and phase, the factor by which its orientation covariance grows.

    Parameters
    ----------
    phase : array, shape (T,)
        Phases at which the prediction is fused.
    grid_cov : array, shape (P, S, 7, 7)
        The frames' world covariances on ``grid``.
    grid : array, shape (S,)
        Increasing phases covering [0, 1].

    Returns
    -------
    ndarray, shape (P, T)
        ``GAIN ** min(1, sum_p w[p, q])`` (the weight smoothed over the phase), >= 1.
    """
    w = coupling_weights(grid_cov).sum(axis=0)  # (P, S): how much each frame yields
    kernel = np.exp(-0.5 * ((grid[:, None] - grid[None, :]) / SMOOTH) ** 2)
    w = w @ kernel.T / kernel.sum(axis=1)[None, :]
    w = np.clip(np.stack([np.interp(phase, grid, row) for row in w]), 0.0, 1.0)
    return GAIN**w
