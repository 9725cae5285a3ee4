"""Task-parameterized kernelized movement primitives (numpy + scipy only).

``Frame`` / ``Demonstration`` in, ``TPKMP.fit`` learns one local KMP per frame,
``TPKMP.predict`` fuses them into a ``Trajectory``; ``compatibility`` and ``compose`` decide and
build compositions of skills.
"""

from core.tpkmp.compatibility import CompatibilityReport, Region, compatibility
from core.tpkmp.composition import compose, retime
from core.tpkmp.data import Demonstration, Trajectory
from core.tpkmp.kmp import KMP
from core.tpkmp.model import DEFAULTS, TPKMP
from core.tpkmp.poses import Frame

__all__ = [
    "DEFAULTS",
    "KMP",
    "TPKMP",
    "CompatibilityReport",
    "Demonstration",
    "Frame",
    "Region",
    "Trajectory",
    "compatibility",
    "compose",
    "retime",
]
