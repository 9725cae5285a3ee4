"""Temporal alignment of demonstrations by banded dynamic time warping (DTW).

The recursion is vectorised along each row: with ``a_j = min(D[i-1, j-1], D[i-1, j])`` and
``C`` the cumulative row cost, ``D[i, j] = C_j + min_{k <= j}(a_k + c_k - C_k)``, one
``minimum.accumulate`` per row instead of a Python loop over cells.
"""

from __future__ import annotations

import numpy as np

__all__ = ["align_indices", "dtw", "resample"]


def resample(x: np.ndarray, n: int) -> np.ndarray:
    """Linear resampling of rows to ``n`` equally spaced samples, (H, D) -> (n, D)."""
    x = np.asarray(x, dtype=float)
    old = np.linspace(0.0, 1.0, len(x))
    new = np.linspace(0.0, 1.0, n)
    return np.stack([np.interp(new, old, col) for col in x.T], axis=1)


def dtw(x: np.ndarray, y: np.ndarray, band: float = 0.25) -> tuple[float, np.ndarray]:
    """Dynamic time warping with a Sakoe-Chiba band about the normalised diagonal.

    Parameters
    ----------
    x : array, shape (N, D)
    y : array, shape (M, D)
    band : float
        Half-width of the band as a fraction of ``M`` (>= 1 disables it). The band always
        contains the diagonal, so a path exists.

    Returns
    -------
    cost : float
        Total Euclidean cost of the optimal path.
    path : ndarray of int, shape (L, 2)
        Index pairs ``(i, j)`` from ``(0, 0)`` to ``(N-1, M-1)``, monotone in both.
    """
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    n, m = len(x), len(y)
    width = max(int(np.ceil(band * m)), int(np.ceil(m / max(n, 1))) + 1)
    centre = np.round(np.arange(n) * (m - 1) / max(n - 1, 1)).astype(int)
    lo = np.clip(centre - width, 0, m - 1)
    hi = np.clip(centre + width, 0, m - 1) + 1
    lo[0], hi[-1] = 0, m
    # keep consecutive rows overlapping so every row is reachable
    lo = np.minimum(lo, np.concatenate([[0], hi[:-1] - 1]))
    acc = np.full((n, m), np.inf)
    prev = np.full(m + 1, np.inf)  # prev[j + 1] = D[i-1, j]; prev[0] is D[i-1, -1]
    prev[0] = 0.0
    for i in range(n):
        a, b = lo[i], hi[i]
        c = np.linalg.norm(x[i] - y[a:b], axis=1)
        diag_or_up = np.minimum(prev[a:b], prev[a + 1 : b + 1])
        cum = np.cumsum(c)
        row = cum + np.minimum.accumulate(diag_or_up + c - cum)
        acc[i, a:b] = row
        prev = np.full(m + 1, np.inf)
        prev[a + 1 : b + 1] = row
    path = _backtrack(acc)
    return float(acc[-1, -1]), path


def _backtrack(acc: np.ndarray) -> np.ndarray:
    i, j = acc.shape[0] - 1, acc.shape[1] - 1
    path = [(i, j)]
    while i > 0 or j > 0:
        if i == 0:
            j -= 1
        elif j == 0:
            i -= 1
        else:
            step = int(np.argmin([acc[i - 1, j - 1], acc[i - 1, j], acc[i, j - 1]]))
            i, j = (i - 1, j - 1) if step == 0 else (i - 1, j) if step == 1 else (i, j - 1)
        path.append((i, j))
    return np.array(path[::-1], dtype=int)


def align_indices(
    features: list[np.ndarray],
    reference: int | None = None,
    max_samples: int = 200,
    band: float = 0.25,
) -> tuple[int, list[np.ndarray]]:
    """Warp each sequence onto a reference sequence.

    Parameters
    ----------
    features : list of arrays, shapes (H_i, D)
        Features compared by the DTW cost (e.g. positions in every frame and the gripper).
    reference : int, optional
        Index of the reference sequence; default the one of median length.
    max_samples : int
        Sequences are linearly downsampled to at most this many samples for the DTW cost.
    band : float
        DTW band half-width as a fraction of the reference length.

    Returns
    -------
    reference : int
        The reference index used.
    indices : list of ndarray, shapes (H_ref,)
        For every sequence, the fractional sample index matched to each reference sample
        (non-decreasing, from 0 to ``H_i - 1``); the reference maps to itself. Phase of
        reference sample ``k`` is ``k / (H_ref - 1)``.
    """
    lengths = [len(f) for f in features]
    if reference is None:
        reference = int(np.argsort(lengths)[(len(lengths) - 1) // 2])
    h_ref = lengths[reference]
    n_ref = min(h_ref, max_samples)
    ref = resample(features[reference], n_ref)
    scale = np.std(np.concatenate(features), axis=0)
    scale = np.where(scale > 1e-12, scale, 1.0)
    ref_grid = np.arange(h_ref) * (n_ref - 1) / max(h_ref - 1, 1)
    out = []
    for k, feat in enumerate(features):
        if k == reference:
            out.append(np.arange(h_ref, dtype=float))
            continue
        n_k = min(len(feat), max_samples)
        _, path = dtw(resample(feat, n_k) / scale, ref / scale, band=band)
        # mean demo index matched to each reference sample (path is monotone)
        sums = np.bincount(path[:, 1], weights=path[:, 0], minlength=n_ref)
        counts = np.bincount(path[:, 1], minlength=n_ref)
        warp = sums / counts
        idx = np.interp(ref_grid, np.arange(n_ref), warp) * (len(feat) - 1) / max(n_k - 1, 1)
        out.append(np.maximum.accumulate(np.clip(idx, 0.0, len(feat) - 1)))
    return reference, out
