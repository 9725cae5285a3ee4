"""Perception: rendered RGB-D cameras -> detected objects with 6-D pose, size, label, confidence.

Entry point: :class:`Perception` (``mode="vision" | "manual" | "truth"``, ``cameras=1 | 2``) and its
:meth:`Perception.observe`, which returns an :class:`Observation`.

Vision works from the rendered RGB-D frames, the calibration and the arm's model: the cameras
are checked against the table and the arm (:mod:`.segmentation`, :mod:`.calibration`), what
stands on the table is split into 3-D clusters from geometry, a small CNN trained on
domain-randomized renders (:mod:`.classifier`, :mod:`.train`) proposes labels, and each is
fitted over the object's resting poses (:mod:`.fitting`) and kept only if the geometry agrees
(:mod:`.vision`); what no catalogue model explains is ``unknown``.

The observation types are imported eagerly (they are light); everything that needs pybullet or
OpenCV is imported on first use, so ``from core.perception.types import Observation`` (used by the
schema, the library and the CLI) does not load the renderer.
"""

from __future__ import annotations

import importlib

from core.perception.types import CONFIDENCE_THRESHOLD, DetectedObject, Observation

_LAZY = {
    "Camera": "core.perception.cameras",
    "RGBDImage": "core.perception.cameras",
    "back_project": "core.perception.cameras",
    "default_cameras": "core.perception.cameras",
    "depth_buffer_to_metres": "core.perception.cameras",
    "SceneFileError": "core.perception.manual",
    "load_scene_file": "core.perception.manual",
    "objects_from_dicts": "core.perception.manual",
    "MODES": "core.perception.perception",
    "Perception": "core.perception.perception",
    "canonical_quaternion": "core.perception.perception",
    "detect": "core.perception.vision",
}

__all__ = ["CONFIDENCE_THRESHOLD", "DetectedObject", "Observation", *sorted(_LAZY)]


def __getattr__(name: str):
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'core.perception' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value
