"""The observation type shared by perception, the reasoner, the TP-KMP frames and the runner."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["DetectedObject", "Observation", "CONFIDENCE_THRESHOLD"]

CONFIDENCE_THRESHOLD = 0.7
"""kappa: detections below this confidence are dropped."""


@dataclass
class DetectedObject:
    """One object as perceived.

    Attributes
    ----------
    label : str
        snake_case label, instance-suffixed when repeated (``apple_2``); vision reports an
        object the catalogue does not know as ``unknown`` (``unknown_2``, ...), with the box
        it measured.
    position : ndarray, shape (3,)
        Centre of the object's bounding box in the world (robot base) frame, metres.
    quaternion : ndarray, shape (4,)
        Orientation ``[x, y, z, w]``; symmetric objects carry a canonical orientation.
    size : ndarray, shape (3,)
        Bounding-box extents along the object's x, y, z axes, metres.
    confidence : float
        In [0, 1].
    source : str
        ``vision``, ``manual`` or ``truth``.
    """

    label: str
    position: np.ndarray
    quaternion: np.ndarray
    size: np.ndarray
    confidence: float = 1.0
    source: str = "truth"

    def __post_init__(self) -> None:
        self.position = np.asarray(self.position, dtype=float).reshape(3)
        q = np.asarray(self.quaternion, dtype=float).reshape(4)
        n = np.linalg.norm(q)
        if not np.isfinite(n) or n < 1e-9:
            raise ValueError(f"object {self.label!r}: quaternion {q.tolist()} is not a rotation")
        self.quaternion = q / n
        self.size = np.asarray(self.size, dtype=float).reshape(3)

    def to_dict(self) -> dict:
        return {
            "label": self.label,
            "position": [round(float(v), 6) for v in self.position],
            "quaternion": [round(float(v), 6) for v in self.quaternion],
            "size": [round(float(v), 6) for v in self.size],
            "confidence": round(float(self.confidence), 4),
            "source": self.source,
        }

    @classmethod
    def from_dict(cls, d: dict) -> DetectedObject:
        return cls(
            label=str(d["label"]),
            position=d["position"],
            quaternion=d.get("quaternion", [0, 0, 0, 1]),
            size=d.get("size", [0, 0, 0]),
            confidence=float(d.get("confidence", 1.0)),
            source=str(d.get("source", "manual")),
        )


@dataclass
class Observation:
    """What perception reports at one instant: the detected objects (and maybe an image path)."""

    objects: list[DetectedObject] = field(default_factory=list)
    image_path: str | None = None

    def labels(self) -> list[str]:
        return [o.label for o in self.objects]

    def get(self, label: str) -> DetectedObject:
        for o in self.objects:
            if o.label == label:
                return o
        raise KeyError(f"object {label!r} is not detected; detected: {', '.join(self.labels())}")

    def __contains__(self, label: str) -> bool:
        return any(o.label == label for o in self.objects)

    def to_dict(self) -> dict:
        return {"objects": [o.to_dict() for o in self.objects], "image_path": self.image_path}
