"""PNG figures of the evaluation (matplotlib, Agg backend): pure functions of arrays and records."""

from __future__ import annotations

import itertools
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

__all__ = ["compatibility_plot", "demo_curve", "fused_trajectory_plot", "generalisation_curve",
           "object_heatmap", "pose_scatter"]

DISTANCE_BINS = (0.0, 50.0, 100.0, 150.0, 200.0, 300.0, 1000.0)
"""Bins (mm) of the distance to the nearest demonstration in the generalisation curves."""

OWNER_COLOURS = {"a": "#4c72b0", "b": "#dd8452", "none": "#dddddd", "conflict": "#c44e52"}
DIM_NAMES = ["x", "y", "z", "rx", "ry", "rz"]


def object_heatmap(objects: list[str], matrix: list[list[float | None]], counts: list[list[str]],
                   path: str | Path) -> Path:
    """Heatmap of pick success (%) by training object (rows) and test object (columns).

    ``matrix`` (5, 5) holds rates in percent (None: not run); ``counts`` the "k/n" cell labels.
    """
    m = np.array([[np.nan if v is None else v for v in row] for row in matrix], dtype=float)
    fig, ax = plt.subplots(figsize=(6.4, 5.2))
    im = ax.imshow(m, vmin=0, vmax=100, cmap="RdYlGn")
    names = [o.replace("_", " ") for o in objects]
    ax.set_xticks(range(len(objects)), names, rotation=30, ha="right")
    ax.set_yticks(range(len(objects)), names)
    ax.set_xlabel("tested on")
    ax.set_ylabel("trained on (4 demonstrations)")
    for i in range(len(objects)):
        for j in range(len(objects)):
            ax.text(j, i, counts[i][j], ha="center", va="center", fontsize=9)
    fig.colorbar(im, ax=ax, label="success (%)")
    ax.set_title("Object generalisation: pick success")
    return _save(fig, path)


def pose_scatter(groups: dict[str, list[dict]], obj: str, path: str | Path,
                 other: str | None = None) -> Path:
    """Success (o) / failure (x) markers at ``obj``'s table position, one panel per group.

    ``groups`` maps a title to records whose ``config["layout"][obj]`` has ``x`` and ``y``
    (m); ``other`` (e.g. the pour target) is drawn as small grey dots.
    """
    fig, axes = plt.subplots(1, len(groups), figsize=(4.2 * len(groups), 4.2), squeeze=False)
    for ax, (title, recs) in zip(axes[0], groups.items(), strict=True):
        for r in recs:
            c = r["config"].get("layout", {})
            if other and other in c:
                ax.plot(c[other]["y"], c[other]["x"], ".", color="0.6", ms=4)
        ok = [r for r in recs if r.get("success") is True]
        bad = [r for r in recs if r.get("success") is not True]
        for rs, marker, colour, label in ((ok, "o", "#2ca02c", "success"),
                                          (bad, "x", "#d62728", "failure")):
            if rs:
                ax.plot([r["config"]["layout"][obj]["y"] for r in rs],
                        [r["config"]["layout"][obj]["x"] for r in rs],
                        marker, color=colour, ls="", ms=7, label=f"{label} ({len(rs)})")
        n_ok = len(ok)
        ax.set_title(f"{title}: {n_ok}/{len(recs)}")
        ax.set_xlabel("y (m)")
        ax.set_ylabel("x (m), away from the robot")
        ax.invert_xaxis()
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="best")
    fig.suptitle(f"Pose generalisation: {obj.replace('_', ' ')} positions "
                 + (f"(grey: {other.replace('_', ' ')})" if other else ""))
    return _save(fig, path)


def generalisation_curve(series: dict[str, list[tuple[float, bool]]], path: str | Path,
                         bins=DISTANCE_BINS) -> Path:
    """Success rate against the distance to the nearest demonstration.

    ``series`` maps a label to ``(distance_mm, success)`` per trial; each series is binned by
    ``bins`` (mm) and drawn with its Wilson 95 % interval per bin (the bin's trial count beside
    its point).
    """
    from core.evaluation.splits import wilson

    fig, ax = plt.subplots(figsize=(7.0, 4.2))
    edges = np.asarray(bins, float)
    for k, (label, pts) in enumerate(series.items()):
        if not pts:
            continue
        d = np.array([p[0] for p in pts], float)
        ok = np.array([p[1] for p in pts], bool)
        xs, ys, lo, hi, ns = [], [], [], [], []
        for a, b in itertools.pairwise(edges):
            sel = (d >= a) & (d < b)
            n = int(sel.sum())
            if not n:
                continue
            s = int(ok[sel].sum())
            w = wilson(s, n)
            xs.append(float(np.median(d[sel])))
            ys.append(100.0 * s / n)
            lo.append(ys[-1] - w[0])
            hi.append(w[1] - ys[-1])
            ns.append(n)
        off = (k - len(series) / 2) * 3.0
        ax.errorbar(np.array(xs) + off, ys, yerr=[lo, hi], marker="o", capsize=3, label=label)
        for x, y, n in zip(xs, ys, ns, strict=True):
            ax.annotate(str(n), (x + off, y), textcoords="offset points", xytext=(4, 4),
                        fontsize=7)
    ax.axvline(100.0, color="0.5", ls=":", lw=1)
    ax.set_xlabel("distance of the trial's task objects to the nearest demonstration (mm)")
    ax.set_ylabel("success (%) with Wilson 95% interval")
    ax.set_ylim(-5, 105)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title("Generalisation: success against distance to the demonstrations")
    return _save(fig, path)


def demo_curve(curve: dict[str, dict], path: str | Path) -> Path:
    """Success (%) with its Wilson 95 % interval against the number of demonstrations.

    ``curve`` maps the count (as a string) to ``{"successes", "trials", "ci95"}``.
    """
    ks = sorted(curve, key=int)
    x = np.array([int(k) for k in ks])
    y = np.array([curve[k]["rate"] if curve[k]["trials"] else np.nan for k in ks], float)
    lo = np.array([curve[k]["ci95"][0] for k in ks], float)
    hi = np.array([curve[k]["ci95"][1] for k in ks], float)
    fig, ax = plt.subplots(figsize=(5.6, 4.0))
    ax.errorbar(x, y, yerr=[y - lo, hi - y], marker="o", capsize=4, label="CLASP (simulation)")
    for xi, k in zip(x, ks, strict=True):
        ax.annotate(f"{curve[k]['successes']}/{curve[k]['trials']}", (xi, y[ks.index(k)]),
                    textcoords="offset points", xytext=(6, -12), fontsize=8)
    ax.plot([5], [0], "x", color="#d62728", ms=9, label="paper's VLA baseline (5 demos)")
    ax.set_xticks(x)
    ax.set_xlabel("demonstrations per skill")
    ax.set_ylabel("success (%) with Wilson 95% interval")
    ax.set_ylim(-5, 105)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="best")  # placed off the points and the baseline's marker
    ax.set_title("Data efficiency: pick-and-pour, vision")
    return _save(fig, path)


def _shade(ax, phase: np.ndarray, owner: np.ndarray) -> None:
    """Shade phase intervals by owner."""
    edges = np.concatenate([[phase[0]], (phase[1:] + phase[:-1]) / 2, [phase[-1]]])
    start = 0
    for k in range(1, len(owner) + 1):
        if k == len(owner) or owner[k] != owner[start]:
            ax.axvspan(edges[start], edges[k], color=OWNER_COLOURS.get(str(owner[start]), "w"),
                       alpha=0.18, lw=0)
            start = k


def compatibility_plot(phase: np.ndarray, std_a: np.ndarray, std_b: np.ndarray,
                       owner: np.ndarray, tau: float, names: tuple[str, str], verdict: str,
                       path: str | Path) -> Path:
    """Std per output dimension over the phase for two local KMPs, shaded by the dominant one.

    Parameters
    ----------
    phase : ndarray, shape (S,)
    std_a, std_b : ndarray, shape (S, D)
        Standard deviations of the compared dimensions (D <= 6: x, y, z, rx, ry, rz).
    owner : ndarray of str, shape (S,)
        ``a``, ``b``, ``none`` or ``conflict`` per sample.
    """
    d = std_a.shape[1]
    fig, axes = plt.subplots(2, 3, figsize=(12, 6), sharex=True, squeeze=False)
    for k, ax in enumerate(axes.ravel()):
        if k >= d:
            ax.axis("off")
            continue
        _shade(ax, phase, owner)
        ax.plot(phase, std_a[:, k], color=OWNER_COLOURS["a"], label=names[0])
        ax.plot(phase, std_b[:, k], color=OWNER_COLOURS["b"], label=names[1])
        ax.set_title(f"{DIM_NAMES[k]} ({'m' if k < 3 else 'rad'})")
        ax.set_yscale("log")
        ax.grid(alpha=0.3)
        if k >= 3:
            ax.set_xlabel("phase s")
    axes[0, 0].legend(fontsize=8)
    fig.suptitle(f"Compatibility, tau = {tau}: {verdict}\nshading: blue = {names[0]} dominates, "
                 f"orange = {names[1]}, grey = none, red = conflict", fontsize=10)
    return _save(fig, path)


def fused_trajectory_plot(phase: np.ndarray, position: np.ndarray, gripper: np.ndarray,
                          std: np.ndarray, owner: np.ndarray, names: tuple[str, str],
                          path: str | Path) -> Path:
    """The fused TCP trajectory over the phase with the frame-dominance shading.

    Parameters
    ----------
    phase : ndarray, shape (T,)
    position : ndarray, shape (T, 3)
    gripper : ndarray, shape (T,)
    std : ndarray, shape (T, 3)
        Fused position standard deviation (m), drawn as a band.
    owner : ndarray of str, shape (T,)
        Dominant frame per sample (``a`` / ``b`` / ``none`` / ``conflict``).
    """
    fig, axes = plt.subplots(4, 1, figsize=(8, 8), sharex=True)
    for k, ax in enumerate(axes[:3]):
        _shade(ax, phase, owner)
        ax.plot(phase, position[:, k], "k")
        ax.fill_between(phase, position[:, k] - 2 * std[:, k], position[:, k] + 2 * std[:, k],
                        color="k", alpha=0.15, lw=0)
        ax.set_ylabel(f"{'xyz'[k]} (m)")
        ax.grid(alpha=0.3)
    _shade(axes[3], phase, owner)
    axes[3].plot(phase, gripper, "k")
    axes[3].set_ylabel("gripper (m)")
    axes[3].set_xlabel("phase s")
    fig.suptitle(f"Fused trajectory (mean +- 2 std); blue: {names[0]} frame dominates, "
                 f"orange: {names[1]}", fontsize=10)
    return _save(fig, path)


def _save(fig, path: str | Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
