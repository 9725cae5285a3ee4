"""Manual mode: object poses given as data (a list of dicts or a YAML scene file), validated.

A scene file is YAML with an ``objects:`` list of ``{label, position: [x, y, z],
quaternion: [x, y, z, w], size: [w, h, d]}``; ``quaternion`` defaults to identity and ``size`` to
the catalogue's. Errors name the file, the entry and the field.
"""

from __future__ import annotations

import os
import warnings
from pathlib import Path

import numpy as np
import yaml

from core.objects import model_for
from core.perception.types import DetectedObject

__all__ = ["QUATERNION_TOLERANCE", "SceneFileError", "SceneFileWarning", "load_scene_file",
           "normalize_quaternion", "objects_from_dicts"]

QUATERNION_TOLERANCE = 1e-2
"""A quaternion whose norm is within this of 1 is normalised (with a warning), as when a person
types four rounded numbers (``[0, 0, 0.38, 0.92]`` has norm 0.995); others are refused."""


SILENT_NORM_ERROR = 1e-3
"""Below this norm error (four typed decimals) a quaternion is normalised without a warning."""


class SceneFileError(ValueError):
    """A scene description is malformed; the message names the entry and the field."""


class SceneFileWarning(UserWarning):
    """A scene description was accepted after a small repair (a quaternion normalised)."""


def normalize_quaternion(q, where: str = "quaternion",
                         tolerance: float = QUATERNION_TOLERANCE) -> np.ndarray:
    """``q`` (4,) ``[x, y, z, w]`` scaled to unit norm.

    A norm off 1 by at most ``tolerance`` is normalised and a :class:`SceneFileWarning` names
    ``where``; a larger error raises :class:`SceneFileError` (it is not a rounding).
    """
    q = np.asarray(q, dtype=float).reshape(4)
    norm = float(np.linalg.norm(q))
    if not np.isfinite(norm) or abs(norm - 1.0) > tolerance:
        raise SceneFileError(f"{where}: field 'quaternion' must have unit norm (within "
                             f"{tolerance:g}), got {q.tolist()} (norm {norm:.4f})")
    if abs(norm - 1.0) > SILENT_NORM_ERROR:
        warnings.warn(f"{where}: quaternion {q.tolist()} has norm {norm:.4f}; normalised",
                      SceneFileWarning, stacklevel=2)
    return q / norm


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
        quaternion = normalize_quaternion(quaternion, at)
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
