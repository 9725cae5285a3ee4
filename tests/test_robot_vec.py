"""The control loop's small-vector helpers give numpy's values and keep the GIL; a scripted
demonstration run in a worker thread (as the TUI does) leaves the other threads their turns."""

from __future__ import annotations

import sys
import threading
import time
from collections.abc import Callable

import numpy as np

from core.robot.demonstrator import scripted_demo
from core.robot.scenes import make_scene
from core.robot.vec import dot, norm
from core.robot.world import World

INTERVAL = 0.25
"""Switch interval (s) while measuring: a worker that never releases the GIL by itself lets the
main thread in once per interval, one that releases it at every step hundreds of times."""


def _main_turns(job: Callable[[], object], seconds: float | None = None) -> tuple[int, float]:
    """Turns the main thread gets (and the seconds it waited) while a worker runs ``job``, once,
    or over and over for ``seconds``."""
    stop = threading.Event()

    def work() -> None:
        if seconds is None:
            job()
        else:
            while not stop.is_set():
                job()

    old = sys.getswitchinterval()
    worker = threading.Thread(target=work, daemon=True)
    turns, t0 = 0, time.monotonic()
    sys.setswitchinterval(INTERVAL)
    try:
        worker.start()
        while worker.is_alive() and (seconds is None or time.monotonic() - t0 < seconds):
            time.sleep(0.0002)
            turns += 1
    finally:
        sys.setswitchinterval(old)
        stop.set()
        worker.join()
    return turns, time.monotonic() - t0


def test_norm_and_dot_are_numpys_to_the_bit():
    rng = np.random.default_rng(0)
    for n in (3, 4, 6, 7):
        for _ in range(2000):
            a, b = rng.normal(size=(2, n)) * rng.uniform(1e-6, 1e3)
            assert norm(a) == np.linalg.norm(a)
            assert dot(a, b) == np.dot(a, b)


def test_norm_and_dot_keep_the_gil():
    x, y = np.array([0.3, -0.2, 0.7]), np.array([0.1, 0.5, 0.2])
    for op in (lambda: norm(x), lambda: dot(x, y)):
        turns, waited = _main_turns(op, seconds=1.0)
        assert turns <= waited / INTERVAL + 2, turns


def test_a_scripted_demonstration_in_a_worker_keeps_the_gil_between_steps():
    """No GIL release at every physics step (numpy's BLAS dot did, thousands of times a second,
    and the waiting UI thread never got to ask for its turn)."""
    with World(seed=0) as world:
        world.load_scene(make_scene("pick", seed=0))  # texture files: releases, not measured
        turns, waited = _main_turns(lambda: scripted_demo(world, "pick",
                                                          rng=np.random.default_rng(0),
                                                          style="human"))
    assert waited > 1.0  # long enough to tell
    assert turns <= waited / INTERVAL + 3, (turns, waited)
