"""TP-KMP speed: the Cholesky / batched engine against a naive dense-inverse reference.

Synthetic pick-and-place data: 4 demos of ~10 s at 100 Hz, 7 outputs, 2 frames. For each number
of reference points N, times the fit (alignment, GMM/GMR, both local KMPs) and a fused prediction
of 1000 phase samples (means and full covariances; ``predict_cold_s`` on a new phase grid,
``predict_s`` on a grid seen before, whose kernel basis is cached), then the same local KMPs
computed naively (``np.linalg.inv`` of each full system, a Python loop over queries) on the same
reference databases, fused by the same code, and reports ratios and the largest output difference.

Usage: ``python benchmarks/tpkmp.py [--sizes 100 200 500] [--queries 1000]``; prints one JSON
object. The machine is shared and 2-core: set ``OPENBLAS_NUM_THREADS=1`` for stable numbers
(oversubscribed BLAS threads make both paths several times slower and noisier).
"""

from __future__ import annotations

import argparse
import json
import os
import time

import numpy as np

from core.tpkmp import TPKMP, Frame
from core.tpkmp.fusion import fuse_poses, local_to_world
from core.tpkmp.kmp import KMP, block_system, kernel_matrix
from core.tpkmp.model import fusion_floor
from core.tpkmp.synthetic import pick_place_demos


class NaiveKMP:
    """Textbook KMP: explicit inverses, one query at a time."""

    def __init__(self, kmp: KMP):
        n, o = kmp.mu.shape
        self.kmp, self.o = kmp, o
        k = kernel_matrix(kmp.s, kmp.s, kmp.kernel, kmp.length_scale)
        blocks = np.zeros((n * o, n * o))
        for i in range(n):
            blocks[i * o : (i + 1) * o, i * o : (i + 1) * o] = kmp.sigma[i]
        big = np.kron(k, np.eye(o))
        self.inv_mean = np.linalg.inv(big + kmp.lambda_mean * blocks)
        self.inv_cov = np.linalg.inv(big + kmp.lambda_cov * blocks)
        self.weights = self.inv_mean @ kmp.mu.reshape(-1)

    def predict(self, phase: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        means, covs = [], []
        for s in phase:
            kt = np.kron(
                kernel_matrix([s], self.kmp.s, self.kmp.kernel, self.kmp.length_scale),
                np.eye(self.o),
            )
            means.append(kt @ self.weights)
            covs.append(self.kmp.scale * (np.eye(self.o) - kt @ self.inv_cov @ kt.T))
        return np.array(means), np.array(covs)


def extended_precision_cov(kmp: KMP, phase: np.ndarray) -> np.ndarray:
    """KMP covariance with a long-double Cholesky and forward substitution (ground truth)."""
    n, o = kmp.mu.shape
    ld = np.longdouble
    k = kernel_matrix(kmp.s, kmp.s, kmp.kernel, kmp.length_scale)
    a = block_system(k, kmp.sigma, kmp.lambda_cov).astype(ld)
    low = np.zeros_like(a)
    for j in range(len(a)):
        low[j, j] = np.sqrt(a[j, j] - low[j, :j] @ low[j, :j])
        low[j + 1 :, j] = (a[j + 1 :, j] - low[j + 1 :, :j] @ low[j, :j]) / low[j, j]
    rhs = np.kron(kernel_matrix(phase, kmp.s, kmp.kernel, kmp.length_scale).T, np.eye(o))
    y = np.zeros_like(low[:, : rhs.shape[1]])
    for i in range(len(low)):
        y[i] = (rhs[i] - low[i, :i] @ y[:i]) / low[i, i]
    y = y.reshape(n * o, len(phase), o)
    quad = np.einsum("nti,ntj->tij", y, y)
    return (ld(kmp.scale) * (np.eye(o) - quad)).astype(float)


def fused(locals_: dict, model: TPKMP, frames: dict[str, Frame], phase: np.ndarray):
    mapped = []
    floor = fusion_floor(model.hyper, len(model.frame_names))  # as TPKMP.predict does
    for name in model.frame_names:
        mean, cov = locals_[name].predict(phase)
        p, q, g, c = local_to_world(frames[name], model.aux[name], mean, cov)
        mapped.append((p, q, g, c + floor))
    p, q, g, c = (np.stack(x) for x in zip(*mapped, strict=True))
    return fuse_poses(p, q, g, c, int(model.hyper["fusion_iterations"]))


def timed(fn, repeat: int = 1):
    best, out = np.inf, None
    for _ in range(repeat):
        start = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - start)
    return best, out


def run(sizes: list[int], n_queries: int) -> dict:
    demos = pick_place_demos(4, duration=10.0, rate=100.0, seed=0)
    frames = pick_place_demos(1, seed=99)[0].frames
    phase = np.linspace(0.0, 1.0, n_queries)
    results = []
    for n in sizes:
        repeat = 5 if n <= 200 else 1
        fit_s, model = timed(lambda n=n: TPKMP.fit(demos, n_reference=n), repeat)
        kmps = {name: model.local(name) for name in model.frame_names}
        factor_s, _ = timed(lambda kmps=kmps: [k._factor() for k in kmps.values()], repeat)
        grids = iter([phase * (1.0 - 1e-9 * (k + 1)) for k in range(repeat)])
        cold_s, _ = timed(lambda m=model, g=grids: m.predict(frames, next(g)), repeat)
        model.predict(frames, phase)  # prime the cache: ``predict_s`` is the warm cost
        pred_s, fast = timed(lambda m=model: m.predict(frames, phase), repeat)
        naive_fit_s, naive = timed(lambda kmps=kmps: {k: NaiveKMP(v) for k, v in kmps.items()})
        naive_pred_s, slow = timed(lambda m=model, nv=naive: fused(nv, m, frames, phase))
        local_diff = 0.0
        for name, kmp in kmps.items():
            mean_f, cov_f = kmp.predict(phase[::10])
            mean_n, cov_n = naive[name].predict(phase[::10])
            local_diff = max(local_diff, np.abs(mean_f - mean_n).max(), np.abs(cov_f - cov_n).max())
        diff = max(
            np.abs(fast.position - slow[0]).max(),
            np.abs(fast.gripper - slow[2]).max(),
            np.abs(fast.covariance - slow[3]).max(),
            np.abs(np.abs(np.sum(fast.quaternion * slow[1], axis=1)) - 1.0).max(),
        )
        results.append(
            {
                "n_reference": n,
                "system_size": n * 7,
                "fit_s": round(fit_s, 4),
                "kmp_factor_s": round(factor_s, 4),
                "predict_s": round(pred_s, 4),
                "predict_cold_s": round(cold_s, 4),
                "naive_kmp_inverse_s": round(naive_fit_s, 4),
                "naive_predict_s": round(naive_pred_s, 4),
                "kmp_fit_speedup": round(naive_fit_s / factor_s, 2),
                "predict_speedup": round(naive_pred_s / pred_s, 2),
                "predict_cold_speedup": round(naive_pred_s / cold_s, 2),
                "max_abs_diff": float(diff),
                "max_abs_diff_local_kmps": float(local_diff),
            }
        )
    # who is right where they differ: both against a long-double solve (N=100, 41 queries)
    small = TPKMP.fit(demos, n_reference=100).local("object")
    check = np.linspace(0.0, 1.0, 41)
    exact = extended_precision_cov(small, check)
    accuracy = {
        "n_reference": 100,
        "fast_cov_vs_extended_precision": float(np.abs(small.predict(check)[1] - exact).max()),
        "naive_cov_vs_extended_precision": float(
            np.abs(NaiveKMP(small).predict(check)[1] - exact).max()
        ),
        "min_variance": float(np.diagonal(exact, axis1=1, axis2=2).min()),
    }
    first = results[0]
    return {
        "benchmark": "tpkmp",
        "data": {"demos": 4, "duration_s": 10.0, "rate_hz": 100.0, "outputs": 7, "frames": 2},
        "queries": n_queries,
        "blas_threads": os.environ.get("OPENBLAS_NUM_THREADS", "default"),
        "load_average": os.getloadavg()[0],
        "results": results,
        "accuracy": accuracy,
        "goals": {
            "fit_under_1s_at_N100": first["n_reference"] == 100 and first["fit_s"] < 1.0,
            "predict_under_100ms_at_N100": first["n_reference"] == 100
            and first["predict_cold_s"] < 0.1,
            "predict_3x_faster_at_N500": any(
                r["n_reference"] == 500 and r["predict_cold_speedup"] >= 3 for r in results
            ),
            "outputs_equal_1e-8": all(r["max_abs_diff"] < 1e-8 for r in results),
            "local_kmp_outputs_equal_1e-8": all(
                r["max_abs_diff_local_kmps"] < 1e-8 for r in results
            ),
        },
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[100, 200, 500])
    parser.add_argument("--queries", type=int, default=1000)
    args = parser.parse_args()
    print(json.dumps(run(args.sizes, args.queries)))


if __name__ == "__main__":
    main()
