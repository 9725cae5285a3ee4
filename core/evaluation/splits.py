"""The evaluation's splits: ``dev`` to tune on, ``test`` to report.

Every random draw of a run (the scripted demonstrations' object poses and motion, the trial
layouts, the scene seeds) comes from :func:`derive_seed` of the split, the base seed and the
draw's place in the run. The two splits salt the derivation differently, so a test run shares no
seed, demonstration or layout with any dev run, whatever base seeds either uses. Constants of the
code (thresholds, gains, the demonstrator's habits) are tuned on ``dev`` only; the committed
report is the ``test`` split over several base seeds.
"""

from __future__ import annotations

import numpy as np

__all__ = ["DEFAULT_BASES", "SPLITS", "derive_seed", "wilson"]

SPLITS = ("dev", "test")
_SALT = {"dev": 0x0DE5_0DE5, "test": 0x7E57_7E57}
DEFAULT_BASES = {"dev": (0,), "test": (0, 1, 2)}
"""Base seeds run when none are given: one for a dev iteration, three for the report."""


def derive_seed(split: str, base: int, *path: int) -> int:
    """A 31-bit seed for one draw: ``split`` (``dev`` or ``test``), ``base`` seed and the draw's
    integer path (suite index, trial index, ...)."""
    if split not in _SALT:
        raise ValueError(f"unknown split {split!r}; known: {', '.join(SPLITS)}")
    seq = np.random.SeedSequence([_SALT[split], int(base), *(int(k) for k in path)])
    return int(seq.generate_state(1, dtype=np.uint32)[0] & 0x7FFF_FFFF)


def wilson(successes: int, trials: int, z: float = 1.959964) -> tuple[float, float]:
    """Wilson score interval (95 % by default) of a success rate, in percent.

    References
    ----------
    E. B. Wilson, "Probable inference, the law of succession, and statistical inference",
    JASA 22 (1927).
    """
    if trials <= 0:
        return (0.0, 100.0)
    p = successes / trials
    d = 1 + z * z / trials
    centre = (p + z * z / (2 * trials)) / d
    half = z * np.sqrt(p * (1 - p) / trials + z * z / (4 * trials * trials)) / d
    return (round(100 * max(0.0, centre - half), 1), round(100 * min(1.0, centre + half), 1))
