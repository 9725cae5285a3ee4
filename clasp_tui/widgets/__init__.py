"""CLASP's custom widgets: braille plots and the chat input with history."""

from clasp_tui.widgets.braille import Band, Marker, PlotSpec, Series, render_plot
from clasp_tui.widgets.history import HistoryInput
from clasp_tui.widgets.plot import PlotView

__all__ = ["Band", "HistoryInput", "Marker", "PlotSpec", "PlotView", "Series", "render_plot"]
