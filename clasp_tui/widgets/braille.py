"""Line plots drawn with Unicode braille cells (2 x 4 dots per character), as rich Text.

Pure functions, no widget state: :func:`render_plot` turns data into lines of styled text, which
:class:`~clasp_tui.widgets.plot.PlotView` shows. Each character cell holds 2 x 4 dots; a cell's
colour is that of the last series drawn through it; bands shade whole columns (the background).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from rich.style import Style
from rich.text import Text

__all__ = ["Band", "Marker", "PlotSpec", "Series", "render_plot"]

_BITS = np.array([[0x01, 0x08], [0x02, 0x10], [0x04, 0x20], [0x40, 0x80]], dtype=np.int32)
"""Braille dot bit for (row 0..3, column 0..1) inside a cell."""


@dataclass
class Series:
    """One polyline: ``x`` (N,), ``y`` (N,) in data units, drawn in ``color``."""

    x: np.ndarray
    y: np.ndarray
    color: str = "white"
    label: str = ""


@dataclass
class Band:
    """A shaded x interval ``[x0, x1]`` (data units) with background ``color``."""

    x0: float
    x1: float
    color: str


@dataclass
class Marker:
    """A character drawn at data point ``(x, y)``, e.g. an object's initial."""

    x: float
    y: float
    char: str
    color: str = "bold white"


@dataclass
class PlotSpec:
    """Everything one plot shows; limits default to the data's range."""

    series: list[Series] = field(default_factory=list)
    bands: list[Band] = field(default_factory=list)
    markers: list[Marker] = field(default_factory=list)
    hlines: list[tuple[float, str]] = field(default_factory=list)
    xlim: tuple[float, float] | None = None
    ylim: tuple[float, float] | None = None
    title: str = ""
    xlabel: str = ""
    equal: bool = False

    def limits(self) -> tuple[tuple[float, float], tuple[float, float]]:
        """The ``(xlim, ylim)`` used: given, or the data's range with a small margin."""
        xs = [np.asarray(s.x, float) for s in self.series] + [np.array([m.x for m in self.markers])]
        ys = [np.asarray(s.y, float) for s in self.series] + [np.array([m.y for m in self.markers])]
        ys += [np.array([h for h, _ in self.hlines])]
        return (self.xlim or _span(xs)), (self.ylim or _span(ys))


def _span(arrays: list[np.ndarray]) -> tuple[float, float]:
    vals = np.concatenate([a.ravel() for a in arrays]) if arrays else np.zeros(0)
    vals = vals[np.isfinite(vals)]
    if vals.size == 0:
        return 0.0, 1.0
    lo, hi = float(vals.min()), float(vals.max())
    pad = 0.05 * (hi - lo) if hi > lo else max(abs(hi) * 0.1, 1e-3)
    return lo - pad, hi + pad


def _polyline(dx: np.ndarray, dy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Integer dot coordinates along the polyline through ``(dx, dy)`` (N,), densely enough
    that consecutive dots touch."""
    if len(dx) < 2:
        return dx, dy
    steps = np.maximum(np.abs(np.diff(dx)), np.abs(np.diff(dy))) + 1
    seg = np.repeat(np.arange(len(steps)), steps)
    start = np.concatenate([[0], np.cumsum(steps)[:-1]])
    t = (np.arange(int(steps.sum())) - start[seg]) / np.maximum(steps[seg] - 1, 1)
    x = np.rint(dx[seg] + t * (dx[seg + 1] - dx[seg])).astype(int)
    y = np.rint(dy[seg] + t * (dy[seg + 1] - dy[seg])).astype(int)
    return x, y


def _fmt(v: float) -> str:
    return f"{v:.2g}" if abs(v) < 0.01 else f"{v:.3g}"


def render_plot(spec: PlotSpec, width: int, height: int) -> Text:
    """Render ``spec`` into ``height`` lines of ``width`` characters (axis labels included).

    Parameters
    ----------
    spec : PlotSpec
    width, height : int
        Size in character cells; at least 12 x 4 is useful.

    Returns
    -------
    rich.text.Text
        Title line, plot rows (y labels on the left), one x-axis label row.
    """
    (x_lo, x_hi), (y_lo, y_hi) = spec.limits()
    gutter = max(len(_fmt(y_lo)), len(_fmt(y_hi))) + 1
    rows = max(1, height - 1 - (1 if spec.title else 0))
    cols = max(1, width - gutter)
    W, H = 2 * cols, 4 * rows
    if spec.equal:  # braille dots are about square: the same data units per dot on both axes
        s = max((x_hi - x_lo) / W, (y_hi - y_lo) / H)
        cx, cy = (x_lo + x_hi) / 2, (y_lo + y_hi) / 2
        x_lo, x_hi, y_lo, y_hi = cx - s * W / 2, cx + s * W / 2, cy - s * H / 2, cy + s * H / 2
    bits = np.zeros((rows, cols), dtype=np.int32)
    colors: list[str] = [""]
    color_of = np.zeros((rows, cols), dtype=np.int32)  # index into colors, 0 = default

    def to_dot(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        dx = (np.asarray(x, float) - x_lo) / max(x_hi - x_lo, 1e-12) * (W - 1)
        dy = (y_hi - np.asarray(y, float)) / max(y_hi - y_lo, 1e-12) * (H - 1)
        return np.rint(dx).astype(int), np.rint(dy).astype(int)

    def plot_dots(px: np.ndarray, py: np.ndarray, col: str) -> None:
        keep = (px >= 0) & (px < W) & (py >= 0) & (py < H)
        px, py = px[keep], py[keep]
        np.bitwise_or.at(bits, (py // 4, px // 2), _BITS[py % 4, px % 2])
        colors.append(col)
        color_of[py // 4, px // 2] = len(colors) - 1

    for value, col in spec.hlines:
        px = np.arange(0, W, 2)
        _, py = to_dot(np.zeros(1), np.array([value]))
        plot_dots(px, np.full(px.shape, py[0]), col)
    for s in spec.series:
        x, y = np.asarray(s.x, float), np.asarray(s.y, float)
        ok = np.isfinite(x) & np.isfinite(y)
        plot_dots(*_polyline(*to_dot(x[ok], y[ok])), s.color)
    chars: dict[tuple[int, int], tuple[str, str]] = {}
    for m in spec.markers:
        mx, my = to_dot(np.array([m.x]), np.array([m.y]))
        cx, cy = int(mx[0]) // 2, int(my[0]) // 4
        if 0 <= cx < cols and 0 <= cy < rows:
            chars[(cy, cx)] = (m.char[:1], m.color)

    band_of: list[str | None] = [None] * cols
    for b in spec.bands:
        c0 = int(np.floor((b.x0 - x_lo) / max(x_hi - x_lo, 1e-12) * cols))
        c1 = int(np.ceil((b.x1 - x_lo) / max(x_hi - x_lo, 1e-12) * cols))
        for c in range(max(c0, 0), min(c1, cols)):
            band_of[c] = b.color

    styles: dict[tuple[str, str | None], Style] = {}

    def style(fg: str, bg: str | None) -> Style:
        key = (fg, bg)
        if key not in styles:
            st = Style.parse(fg) if fg else Style()
            styles[key] = st + Style(bgcolor=bg) if bg else st
        return styles[key]

    glyphs = np.vectorize(lambda v: chr(0x2800 + int(v)), otypes=[object])(bits)
    out = Text(no_wrap=True, overflow="crop")
    if spec.title:
        out.append(spec.title[:width] + "\n", style="bold")
    for r in range(rows):
        label = _fmt(y_hi) if r == 0 else _fmt(y_lo) if r == rows - 1 else ""
        out.append(f"{label:>{gutter - 1}}│", style="dim")
        run, run_style = [], None
        for c in range(cols):
            if (r, c) in chars:
                ch, fg = chars[(r, c)]
            else:
                ch, fg = glyphs[r, c], colors[color_of[r, c]]
            st = style(fg, band_of[c])
            if st is not run_style and run:
                out.append("".join(run), style=run_style)
                run = []
            run.append(ch)
            run_style = st
        if run:
            out.append("".join(run), style=run_style)
        out.append("\n")
    left, right = _fmt(x_lo), _fmt(x_hi)
    mid = spec.xlabel[: max(0, cols - len(left) - len(right) - 2)]
    pad = max(0, cols - len(left) - len(right) - len(mid))
    out.append(" " * gutter + left + " " * (pad // 2) + mid + " " * (pad - pad // 2) + right,
               style="dim")
    return out
