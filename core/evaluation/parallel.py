"""Run a function over items in worker processes (spawn), with a progress line."""

from __future__ import annotations

import multiprocessing as mp
from collections.abc import Callable, Iterator

from core.evaluation.progress import Progress

__all__ = ["run_parallel"]


def run_parallel(fn: Callable[[dict], dict], items: list[dict], workers: int, label: str,
                 stream=None, ok: Callable[[dict], bool] | None = None) -> Iterator[dict]:
    """Yield ``fn(item)`` for every item, in completion order.

    ``workers <= 1`` runs in this process; otherwise a spawn pool of ``workers`` processes (each
    trial builds its own PyBullet world, so nothing is shared but the files on disk).
    ``ok(result)`` feeds the progress line's success tally.
    """
    if not items:
        return
    bar = Progress(label, len(items), stream)
    try:
        if workers <= 1:
            for item in items:
                res = fn(item)
                bar.update(ok(res) if ok else None)
                yield res
            return
        with mp.get_context("spawn").Pool(min(workers, len(items)), maxtasksperchild=20) as pool:
            for res in pool.imap_unordered(fn, items):
                bar.update(ok(res) if ok else None)
                yield res
    finally:
        bar.close()
