"""Plot specifications built from core data: the demonstration view and the compatibility plot.

Pure functions (numpy in, :class:`~clasp_tui.widgets.braille.PlotSpec` out), so the screens only
place the plots.
"""

from __future__ import annotations

import numpy as np

from clasp_tui.adapters import DIM_NAMES, CompatData
from clasp_tui.widgets.braille import Band, Marker, PlotSpec, Series

__all__ = [
    "OWNER_COLORS",
    "execution_specs",
    "SERIES_COLORS",
    "fused_specs",
    "marker_letters",
    "path_specs",
    "std_specs",
]

OWNER_COLORS = {"a": "#1f3a5a", "b": "#4a2a12", "conflict": "#5a1a1a", "transit": "#2a2a2a"}
"""Background of the phase regions each KMP dominates (``none`` is unshaded)."""
SERIES_COLORS = ("#4fa3ff", "#ffa040")
DEMO_COLORS = ("#5f7f9f", "#7f9f5f", "#9f7f5f", "#9f5f8f", "#5f9f9f")


def marker_letters(labels: list[str]) -> dict[str, str]:
    """One character per object label: its initial, or a digit when initials repeat."""
    out: dict[str, str] = {}
    used: set[str] = set()
    for i, label in enumerate(labels):
        ch = label[:1].upper() or "?"
        if ch in used:
            ch = str((i + 1) % 10)
        used.add(ch)
        out[label] = ch
    return out


def path_specs(objects: list[dict], path: np.ndarray | None = None,
               demos: list[np.ndarray] | None = None, tcp: np.ndarray | None = None,
               target: np.ndarray | None = None) -> tuple[PlotSpec, PlotSpec]:
    """Top (x-y) and side (x-z) views of end-effector paths and objects.

    Parameters
    ----------
    objects : list of dict
        ``{label, position (3,)}`` each (e.g. ``World.objects_truth()``).
    path : ndarray, shape (H, 3), optional
        The path being recorded (bright).
    demos : list of ndarray, shape (H_i, 3), optional
        Finished demonstrations (dim).
    tcp, target : ndarray, shape (3,), optional
        The TCP (``@``) and the hand target (``+``).
    """
    letters = marker_letters([o["label"] for o in objects])
    specs = []
    for axis, title in ((1, "top view (x right, y up)"), (2, "side view (x right, z up)")):
        series = [Series(d[:, 0], d[:, axis], DEMO_COLORS[i % len(DEMO_COLORS)], f"demo {i + 1}")
                  for i, d in enumerate(demos or []) if len(d)]
        if path is not None and len(path):
            series.append(Series(path[:, 0], path[:, axis], "bold yellow", "recording"))
        markers = [Marker(float(o["position"][0]), float(o["position"][axis]),
                          letters[o["label"]], "bold green") for o in objects]
        if target is not None:
            markers.append(Marker(float(target[0]), float(target[axis]), "+", "bold magenta"))
        if tcp is not None:
            markers.append(Marker(float(tcp[0]), float(tcp[axis]), "@", "bold yellow"))
        pts = [np.array([[m.x, m.y] for m in markers])] if markers else []
        pts += [np.column_stack([s.x, s.y]) for s in series]
        lim = _box(np.concatenate(pts)) if pts else ((0.0, 1.0), (0.0, 1.0))
        specs.append(PlotSpec(series, markers=markers, xlim=lim[0], ylim=lim[1], title=title,
                              xlabel="x [m]", equal=True))
    return specs[0], specs[1]


def execution_specs(objects: list[dict], plan: np.ndarray, trail: np.ndarray | None,
                    tcp: np.ndarray | None) -> tuple[PlotSpec, PlotSpec]:
    """Top and side views of a running execution: the planned TCP path (dim), the path the arm
    has followed so far (bright) and the TCP (``@``) among the objects.

    Parameters
    ----------
    objects : list of dict
        ``{label, position (3,)}`` each.
    plan : ndarray, shape (T, 3)
        The skill's trajectory for the current object poses.
    trail : ndarray, shape (K, 3), optional
        TCP positions reported so far.
    tcp : ndarray, shape (3,), optional
    """
    specs = path_specs(objects, trail, [plan], tcp)
    for spec in specs:
        for series in spec.series:
            series.label = "executed" if series.label == "recording" else "plan"
    return specs


def _box(xy: np.ndarray, pad: float = 0.05) -> tuple[tuple[float, float], tuple[float, float]]:
    lo, hi = xy.min(axis=0) - pad, xy.max(axis=0) + pad
    return (float(lo[0]), float(hi[0])), (float(lo[1]), float(hi[1]))


def _bands(data: CompatData) -> list[Band]:
    return [Band(s, e, OWNER_COLORS[o]) for s, e, o in data.regions if o in OWNER_COLORS]


def std_specs(data: CompatData) -> list[PlotSpec]:
    """One plot per compared output dimension: the std of ``a`` and ``b`` over the phase, the
    regions each dominates shaded behind them."""
    bands = _bands(data)
    specs = []
    for j, d in enumerate(data.dims):
        a, b = data.std_a[:, j], data.std_b[:, j]
        top = float(max(np.nanmax(a), np.nanmax(b), data.tau)) * 1.05
        specs.append(PlotSpec(
            [Series(data.phase, a, SERIES_COLORS[0], data.labels[0]),
             Series(data.phase, b, SERIES_COLORS[1], data.labels[1])],
            bands=bands, xlim=(0.0, 1.0), ylim=(0.0, top),
            title=f"std {DIM_NAMES[d]} [{'m' if d < 3 else 'rad'}]", xlabel="phase s"))
    return specs


def fused_specs(data: CompatData) -> list[PlotSpec]:
    """Fused trajectory (white) against each source's local mean, per position axis over phase;
    empty when the data has no fused trajectory."""
    if data.fused is None or data.fused_phase is None:
        return []
    bands = _bands(data)
    specs = []
    for k, name in enumerate(("x", "y", "z")):
        series = [Series(data.fused_phase, mean[:, k], SERIES_COLORS[i % 2], label)
                  for i, (label, mean) in enumerate(data.local_means.items())]
        series.append(Series(data.fused_phase, data.fused[:, k], "bold white", "fused"))
        specs.append(PlotSpec(series, bands=bands, xlim=(0.0, 1.0),
                              title=f"{name} [m]: fused vs local means", xlabel="phase s"))
    return specs
