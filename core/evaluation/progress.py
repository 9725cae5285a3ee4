"""A plain stderr progress line (no rich / textual in core)."""

from __future__ import annotations

import sys
import time

__all__ = ["Progress"]


class Progress:
    """``[suite] 12/44 (27%) ok 10  eta 3m05s`` redrawn in place on stderr.

    Parameters
    ----------
    label : str
        What is running.
    total : int
        Number of items.
    stream : file, optional
        Default ``sys.stderr``.
    """

    def __init__(self, label: str, total: int, stream=None) -> None:
        self.label, self.total = label, max(int(total), 0)
        self.done = self.ok = 0
        self.stream = stream if stream is not None else sys.stderr
        self.t0 = time.perf_counter()
        self._draw()

    def update(self, success: bool | None = None) -> None:
        """One more item finished (``success`` counts towards the ok tally)."""
        self.done += 1
        self.ok += bool(success)
        self._draw()

    def close(self) -> None:
        self.stream.write("\n")
        self.stream.flush()

    def _draw(self) -> None:
        pct = 100.0 * self.done / self.total if self.total else 100.0
        elapsed = time.perf_counter() - self.t0
        eta = elapsed / self.done * (self.total - self.done) if self.done else 0.0
        width = 24
        fill = int(width * pct / 100)
        bar = "#" * fill + "-" * (width - fill)
        self.stream.write(f"\r[{self.label}] [{bar}] {self.done}/{self.total} ({pct:3.0f}%) "
                          f"ok {self.ok}  {elapsed:5.0f}s  eta {eta:4.0f}s ")
        self.stream.flush()
