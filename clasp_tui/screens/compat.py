"""Compatibility plot: per-dimension std of two local KMPs over the phase, dominance regions,
tau and the verdict; the fused trajectory against each source's local mean."""

from __future__ import annotations

from typing import ClassVar

from rich.text import Text
from textual.app import ComposeResult
from textual.binding import Binding, BindingType
from textual.containers import Container, Horizontal
from textual.screen import Screen
from textual.widgets import Footer, Header, Static

from clasp_tui.adapters import CompatData
from clasp_tui.plots import OWNER_COLORS, SERIES_COLORS, fused_specs, std_specs
from clasp_tui.widgets.plot import PlotView

__all__ = ["CompatScreen", "verdict_text"]


def verdict_text(data: CompatData) -> Text:
    """The legend and verdict lines above the plots."""
    t = Text()
    a, b = data.labels
    t.append("a ", style="bold")
    t.append(f"━ {a}", style=SERIES_COLORS[0])
    t.append("   b ", style="bold")
    t.append(f"━ {b}", style=SERIES_COLORS[1])
    t.append("   fused ━", style="bold white")
    t.append("   regions: ")
    for owner, color in OWNER_COLORS.items():
        t.append(f" {owner} ", style=f"on {color}")
        t.append(" ")
    frac = {o: 100 * float((data.owner == o).mean())
            for o in ("a", "b", "none", "conflict", "transit")}
    t.append(f"\ntau = {data.tau:g}   a {frac['a']:.0f}% · b {frac['b']:.0f}% · none "
             f"{frac['none']:.0f}% · conflict {frac['conflict']:.0f}% · transit "
             f"{frac['transit']:.0f}%   worst margin "
             f"{data.worst_margin:.4f}\n")
    t.append(f"verdict: {data.verdict}", style="bold green" if data.compatible else "bold red")
    t.append(f" — {data.reason}")
    return t


class CompatScreen(Screen):
    """Shows one :class:`~clasp_tui.adapters.CompatData`."""

    BINDINGS: ClassVar[list[BindingType]] = [
        Binding("escape", "app.pop_screen", "Back", priority=True),
    ]

    def __init__(self, data: CompatData) -> None:
        super().__init__()
        self.data = data

    def compose(self) -> ComposeResult:
        yield Header(show_clock=False)
        yield Static(verdict_text(self.data), id="verdict")
        with Container(id="std-grid"):
            for spec in std_specs(self.data):
                yield PlotView(spec)
        fused = fused_specs(self.data)
        if fused:
            with Horizontal(id="fused-row"):
                for spec in fused:
                    yield PlotView(spec)
        else:
            yield Static("no fused trajectory: the frames of these KMPs are not in view",
                         classes="hint")
        yield Footer()
