"""A recorded demonstration: 100 Hz end-effector pose and gripper, plus the scene it was taken in.

Recordings are saved (atomically, ``.npz``) before anything else uses them and are never discarded:
a skill can always be retrained from its raw recordings.
"""

from __future__ import annotations

import io
import json
import os
import time as _time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from core.atomic import atomic_write_bytes

__all__ = ["RECORDING_VERSION", "Recording", "RecordingError"]

RECORDING_VERSION = 1


class RecordingError(ValueError):
    """A recording file is unreadable or invalid; the message names the file and the field."""


@dataclass
class Recording:
    """One kinesthetic demonstration.

    Attributes
    ----------
    time : ndarray, shape (H,)
        Seconds from the start of recording, sampled at ``rate`` Hz.
    position : ndarray, shape (H, 3)
        End-effector (TCP) position in the world frame, metres.
    quaternion : ndarray, shape (H, 4)
        End-effector orientation ``[x, y, z, w]``, sign-continuous.
    gripper : ndarray, shape (H,)
        Finger opening width in metres (0 closed, 0.08 fully open).
    objects : list of dict
        The objects at the start of the demonstration (the candidate frames): each
        ``{label, position (3,), quaternion (4,), size (3,)}``.
    objects_end : list of dict
        The same objects at the end of the demonstration (same layout), if known.
    meta : dict
        Provenance: ``scene``, ``seed``, ``demonstrator`` (``scripted:<task>`` or ``teleop``),
        ``task``, ``created`` (unix time), anything else JSON-serialisable.
    """

    time: np.ndarray
    position: np.ndarray
    quaternion: np.ndarray
    gripper: np.ndarray
    objects: list[dict] = field(default_factory=list)
    objects_end: list[dict] = field(default_factory=list)
    meta: dict = field(default_factory=dict)
    rate: float = 100.0

    def __post_init__(self) -> None:
        self.time = np.asarray(self.time, dtype=float).reshape(-1)
        H = self.time.shape[0]
        self.position = np.asarray(self.position, dtype=float).reshape(H, 3)
        self.quaternion = np.asarray(self.quaternion, dtype=float).reshape(H, 4)
        self.gripper = np.asarray(self.gripper, dtype=float).reshape(H)
        self.objects = [_clean_object(o) for o in self.objects]
        self.objects_end = [_clean_object(o) for o in self.objects_end]
        self.meta.setdefault("created", _time.time())

    @property
    def duration(self) -> float:
        return float(self.time[-1] - self.time[0]) if len(self.time) else 0.0

    def __len__(self) -> int:
        return int(self.time.shape[0])

    def object(self, label: str, end: bool = False) -> dict:
        for o in self.objects_end if end else self.objects:
            if o["label"] == label:
                return o
        raise KeyError(f"object {label!r} not in recording")

    # ------------------------------------------------------------------ files
    def to_bytes(self) -> bytes:
        header = {
            "version": RECORDING_VERSION,
            "rate": self.rate,
            "objects": self.objects,
            "objects_end": self.objects_end,
            "meta": self.meta,
        }
        buf = io.BytesIO()
        np.savez_compressed(
            buf,
            header=np.frombuffer(json.dumps(header).encode(), dtype=np.uint8),
            time=self.time,
            position=self.position,
            quaternion=self.quaternion,
            gripper=self.gripper,
        )
        return buf.getvalue()

    def save(self, path: str | os.PathLike) -> Path:
        """Write atomically to ``path`` (``.npz``)."""
        return atomic_write_bytes(path, self.to_bytes())

    @classmethod
    def load(cls, path: str | os.PathLike) -> Recording:
        """Read and validate; :class:`RecordingError` names the file and field at fault."""
        path = Path(path)
        try:
            with np.load(path, allow_pickle=False) as z:
                arrays = {k: z[k] for k in z.files}
        except Exception as exc:  # zip or npy corruption
            raise RecordingError(f"{path}: not a readable recording ({exc})") from exc
        for key in ("header", "time", "position", "quaternion", "gripper"):
            if key not in arrays:
                raise RecordingError(f"{path}: field {key!r} is missing")
        try:
            header = json.loads(arrays["header"].tobytes().decode())
        except Exception as exc:
            raise RecordingError(f"{path}: field 'header' is not valid JSON ({exc})") from exc
        version = header.get("version")
        if version != RECORDING_VERSION:
            raise RecordingError(
                f"{path}: field 'version' is {version!r}, this CLASP reads {RECORDING_VERSION}"
            )
        H = arrays["time"].shape[0] if arrays["time"].ndim == 1 else -1
        expect = {"time": (H,), "position": (H, 3), "quaternion": (H, 4), "gripper": (H,)}
        for key, shape in expect.items():
            a = arrays[key]
            if H < 2 or a.shape != shape:
                raise RecordingError(
                    f"{path}: field {key!r} has shape {a.shape}, expected {shape} (H >= 2)"
                )
            if not np.all(np.isfinite(a)):
                raise RecordingError(f"{path}: field {key!r} holds non-finite values")
        return cls(
            time=arrays["time"],
            position=arrays["position"],
            quaternion=arrays["quaternion"],
            gripper=arrays["gripper"],
            objects=header.get("objects", []),
            objects_end=header.get("objects_end", []),
            meta=header.get("meta", {}),
            rate=float(header.get("rate", 100.0)),
        )


def _clean_object(o: dict) -> dict:
    return {
        "label": str(o["label"]),
        "position": [float(v) for v in np.asarray(o["position"], float).reshape(3)],
        "quaternion": [float(v) for v in np.asarray(o.get("quaternion", (0, 0, 0, 1)), float)
                       .reshape(4)],
        "size": [float(v) for v in np.asarray(o.get("size", (0, 0, 0)), float).reshape(3)],
    }
