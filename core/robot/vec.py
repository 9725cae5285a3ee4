"""Small-vector arithmetic for code run every 1 ms physics step, holding the GIL.

numpy's ``dot`` (so ``np.dot`` and ``np.linalg.norm`` of a vector) and ``argmax`` run with the GIL
released, even for a 3-vector. A worker thread doing so thousands of times a second starves the
other Python threads: a thread waiting for the GIL restarts its switch-interval wait at every
release and so never asks for it, and gets it only by waking within the microsecond the worker
is out, which on an idle machine it rarely does (the TUI was not redrawn for whole scripted
demonstrations). ``a @ b`` of small vectors runs in numpy's own loop with the GIL held and gives
the same value.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["dot", "norm"]


def norm(v: np.ndarray) -> float:
    """Euclidean norm of a 1-D array, as ``np.linalg.norm(v)``, without releasing the GIL."""
    return math.sqrt(float(v @ v))


def dot(a: np.ndarray, b: np.ndarray) -> float:
    """Inner product of two 1-D arrays, as ``np.dot(a, b)``, without releasing the GIL."""
    return float(a @ b)
