"""A widget that draws a :class:`~clasp_tui.widgets.braille.PlotSpec` at its current size."""

from __future__ import annotations

from rich.text import Text
from textual.reactive import reactive
from textual.widget import Widget

from clasp_tui.widgets.braille import PlotSpec, render_plot

__all__ = ["PlotView"]


class PlotView(Widget):
    """Braille line plot; set :attr:`spec` to redraw."""

    DEFAULT_CSS = """
    PlotView { height: 1fr; min-height: 5; }
    """

    spec: reactive[PlotSpec] = reactive(PlotSpec, always_update=True, layout=False)

    def __init__(self, spec: PlotSpec | None = None, **kwargs) -> None:
        super().__init__(**kwargs)
        if spec is not None:
            self.set_reactive(PlotView.spec, spec)

    def render(self) -> Text:
        size = self.content_size
        return render_plot(self.spec, max(size.width, 12), max(size.height, 3))
