"""DTW alignment of demonstrations of different lengths onto a reference."""

import time

import numpy as np

from core.tpkmp.alignment import align_indices, dtw


def signal(u):
    return np.column_stack([np.sin(3 * np.pi * u) + u, np.cos(2 * np.pi * u) * u])


def test_dtw_recovers_a_known_warp_of_a_different_length():
    h_ref, h = 800, 1100
    u_ref = np.linspace(0, 1, h_ref)
    x = np.linspace(0, 1, h)
    warp = x + 0.35 * np.sin(2 * np.pi * x) / (2 * np.pi)  # monotone, fixes 0 and 1
    ref, idx = align_indices([signal(u_ref), signal(warp)], reference=0, max_samples=400)
    assert ref == 0
    np.testing.assert_array_equal(idx[0], np.arange(h_ref))
    # true matching demo index for each reference sample: warp(x) = u_ref
    true = np.interp(u_ref, warp, np.arange(h))
    assert idx[1][0] == 0 and idx[1][-1] == h - 1
    assert np.all(np.diff(idx[1]) >= 0)
    assert np.abs(idx[1] - true).max() < 0.01 * h  # within 1% of the demo length
    assert np.mean(np.abs(idx[1] - true)) < 0.003 * h


def test_dtw_path_cost_matches_brute_force():
    rng = np.random.default_rng(0)
    a, b = rng.normal(size=(30, 2)), rng.normal(size=(41, 2))
    cost, path = dtw(a, b, band=1.0)
    c = np.linalg.norm(a[:, None] - b[None], axis=2)
    acc = np.full((31, 42), np.inf)
    acc[0, 0] = 0
    for i in range(1, 31):
        for j in range(1, 42):
            acc[i, j] = c[i - 1, j - 1] + min(acc[i - 1, j - 1], acc[i - 1, j], acc[i, j - 1])
    assert abs(cost - acc[-1, -1]) < 1e-10
    assert abs(c[path[:, 0], path[:, 1]].sum() - cost) < 1e-10
    assert tuple(path[0]) == (0, 0) and tuple(path[-1]) == (29, 40)
    assert np.all(np.diff(path, axis=0) >= 0)


def test_four_demos_of_1000_samples_align_fast():
    feats = [
        signal(np.linspace(0, 1, n) ** p)
        for n, p in ((1000, 1.0), (900, 1.2), (1100, 0.85), (1000, 1.1))
    ]
    t = time.perf_counter()
    ref, idx = align_indices(feats)
    assert time.perf_counter() - t < 1.0
    assert ref in (0, 3) and [len(i) for i in idx] == [1000] * 4
