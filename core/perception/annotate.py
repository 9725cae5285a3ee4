"""The workspace image: a camera frame annotated with each object's label, frame axes and box."""

from __future__ import annotations

import os
from pathlib import Path

import cv2
import numpy as np

from core.atomic import atomic_write_bytes
from core.perception.cameras import RGBDImage
from core.perception.types import DetectedObject

__all__ = ["annotate", "save_png"]

AXIS_LENGTH = 0.05
_AXIS_BGR = [(0, 0, 230), (0, 190, 0), (230, 60, 0)]  # x red, y green, z blue
_EDGES = [(0, 1), (1, 3), (3, 2), (2, 0), (4, 5), (5, 7), (7, 6), (6, 4), (0, 4), (1, 5),
          (2, 6), (3, 7)]


def _rotation(q: np.ndarray) -> np.ndarray:
    x, y, z, w = q
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def annotate(image: RGBDImage, objects: list[DetectedObject]) -> np.ndarray:
    """Draw every object's bounding box, axes and ``label (confidence)`` on the frame.

    Parameters
    ----------
    image : RGBDImage
    objects : list of DetectedObject

    Returns
    -------
    ndarray, shape (H, W, 3), uint8
        BGR image, ready for ``cv2.imencode``.
    """
    cam = image.camera
    out = np.ascontiguousarray(image.rgb[:, :, ::-1])
    corners = np.array([[sx, sy, sz] for sx in (-0.5, 0.5) for sy in (-0.5, 0.5)
                        for sz in (-0.5, 0.5)])
    for o in objects:
        R = _rotation(o.quaternion)
        box = (corners * o.size) @ R.T + o.position
        axes = np.vstack([o.position, o.position + AXIS_LENGTH * R.T])
        uv, z = cam.world_to_pixels(np.vstack([box, axes]))
        if np.any(z <= cam.near):
            continue
        pix = np.round(uv).astype(int)
        for a, b in _EDGES:
            cv2.line(out, tuple(pix[a]), tuple(pix[b]), (40, 40, 40), 1, cv2.LINE_AA)
        origin = tuple(pix[8])
        for k in range(3):
            cv2.line(out, origin, tuple(pix[9 + k]), _AXIS_BGR[k], 2, cv2.LINE_AA)
        text = f"{o.label} {o.confidence:.2f}" if o.source == "vision" else o.label
        top = pix[:8][np.argmin(pix[:8, 1])]
        (tw, th), base = cv2.getTextSize(text, cv2.FONT_HERSHEY_SIMPLEX, 0.42, 1)
        x0, y0 = int(np.mean(pix[:8, 0])) - tw // 2, max(th + 4, int(top[1]) - 6)
        cv2.rectangle(out, (x0 - 2, y0 - th - 3), (x0 + tw + 2, y0 + base), (35, 35, 35), -1)
        cv2.putText(out, text, (x0, y0), cv2.FONT_HERSHEY_SIMPLEX, 0.42, (255, 255, 255), 1,
                    cv2.LINE_AA)
    return out


def save_png(path: str | os.PathLike, bgr: np.ndarray) -> Path:
    """Encode a BGR image as PNG and write it atomically; returns the path."""
    ok, buf = cv2.imencode(".png", bgr)
    if not ok:
        raise RuntimeError(f"could not encode the workspace image for {path}")
    return atomic_write_bytes(path, buf.tobytes())
