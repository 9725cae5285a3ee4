"""Manual mode: object poses given as data (a list of dicts or a YAML scene file), validated.

A scene file is YAML with an ``objects:`` list of ``{label, position: [x, y, z],
quaternion: [x, y, z, w], size: [w, h, d]}``; ``quaternion`` defaults to identity and ``size`` to
the catalogue's. Errors name the file, the entry and the field.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import yaml

from core.objects import model_for
from core.perception.types import DetectedObject

__all__ = ["SceneFileError", "load_scene_file", "objects_from_dicts"]


class SceneFileError(ValueError):
    """A scene description is malformed; the message names the entry and the field."""


def _vector(entry: dict, key: str, n: int, where: str, default=None) -> np.ndarray:
    if key not in entry:
        if default is None:
            raise SceneFileError(f"{where}: missing field {key!r}")
        return np.asarray(default, dtype=float)
    value = entry[key]
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise SceneFileError(f"{where}: field {key!r} must be {n} numbers, got {value!r}") from None
    if arr.shape != (n,) or not np.all(np.isfinite(arr)):
        raise SceneFileError(f"{where}: field {key!r} must be {n} finite numbers, got {value!r}")
    return arr


def objects_from_dicts(
    entries: list[dict], source: str = "manual", where: str = "objects"
) -> list[DetectedObject]:
    """Validate object dicts and turn them into detections.

    Parameters
    ----------
    entries : list of dict
        Each with ``label`` (catalogue label, optionally suffixed ``apple_2``), ``position`` (3,)
        and optionally ``quaternion`` (4,), ``size`` (3,) and ``confidence``.
    source : str
        Written to each detection's ``source``.
    where : str
        Prefix of error messages (e.g. the file name).

    Returns
    -------
    list of DetectedObject
    """
    if not isinstance(entries, list):
        raise SceneFileError(f"{where}: 'objects' must be a list, got {type(entries).__name__}")
    out: list[DetectedObject] = []
    seen: set[str] = set()
    for i, entry in enumerate(entries):
        at = f"{where}[{i}]"
        if not isinstance(entry, dict):
            raise SceneFileError(f"{at}: must be a mapping, got {type(entry).__name__}")
        label = entry.get("label")
        if not isinstance(label, str) or not label:
            raise SceneFileError(f"{at}: field 'label' must be a non-empty string")
        try:
            model = model_for(label)
        except KeyError as err:
            raise SceneFileError(f"{at}: field 'label': {err.args[0]}") from None
        if label in seen:
            raise SceneFileError(f"{at}: field 'label': {label!r} appears twice; suffix repeats "
                                 f"({model.label}_2)")
        seen.add(label)
        position = _vector(entry, "position", 3, at)
        quaternion = _vector(entry, "quaternion", 4, at, default=(0.0, 0.0, 0.0, 1.0))
        if abs(np.linalg.norm(quaternion) - 1.0) > 1e-3:
            raise SceneFileError(f"{at}: field 'quaternion' must have unit norm, got "
                                 f"{quaternion.tolist()}")
        size = _vector(entry, "size", 3, at, default=model.size)
        if np.any(size <= 0):
            raise SceneFileError(f"{at}: field 'size' must be positive, got {size.tolist()}")
        conf = float(entry.get("confidence", 1.0))
        if not 0.0 <= conf <= 1.0:
            raise SceneFileError(f"{at}: field 'confidence' must be in [0, 1], got {conf}")
        out.append(DetectedObject(label, position, quaternion, size, conf, source))
    return out


def load_scene_file(path: str | os.PathLike) -> list[DetectedObject]:
    """Read a YAML scene file (``safe_load``) into manual detections; errors name the file."""
    path = Path(path)
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
    except yaml.YAMLError as err:
        raise SceneFileError(f"{path}: not valid YAML: {err}") from None
    if not isinstance(data, dict) or "objects" not in data:
        raise SceneFileError(f"{path}: expected a mapping with an 'objects' list")
    return objects_from_dicts(data["objects"], where=f"{path}: objects")
