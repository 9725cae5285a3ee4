"""Perception: rendered RGB-D cameras -> detected objects with 6-D pose, size, label, confidence.

Entry point: :class:`Perception` (``mode="vision" | "manual" | "truth"``, ``cameras=1 | 2``) and its
:meth:`Perception.observe`, which returns an :class:`Observation`.
"""

from core.perception.cameras import (
    Camera,
    RGBDImage,
    back_project,
    default_cameras,
    depth_buffer_to_metres,
)
from core.perception.manual import SceneFileError, load_scene_file, objects_from_dicts
from core.perception.perception import MODES, Perception, canonical_quaternion
from core.perception.types import CONFIDENCE_THRESHOLD, DetectedObject, Observation
from core.perception.vision import detect

__all__ = [
    "CONFIDENCE_THRESHOLD",
    "MODES",
    "Camera",
    "DetectedObject",
    "Observation",
    "Perception",
    "RGBDImage",
    "SceneFileError",
    "back_project",
    "canonical_quaternion",
    "default_cameras",
    "depth_buffer_to_metres",
    "detect",
    "load_scene_file",
    "objects_from_dicts",
]
