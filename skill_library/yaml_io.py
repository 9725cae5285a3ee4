"""Safe YAML in and out, exact floats, and plain-data codecs for recordings.

Only the safe loader and dumper are used (the libyaml-accelerated ``CSafeLoader`` /
``CSafeDumper`` when present, which construct exactly the same plain types). Floats are written
with ``repr`` precision by PyYAML's safe representer, so every float64 reads back bit-identical.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from core.robot.recording import Recording
from skill_library.errors import LibraryError

__all__ = [
    "dump_yaml",
    "load_yaml",
    "parse_yaml",
    "recording_from_plain",
    "recording_to_plain",
    "require",
    "to_plain",
]

_Loader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
_Dumper = getattr(yaml, "CSafeDumper", yaml.SafeDumper)


def to_plain(obj: Any) -> Any:
    """Convert numpy arrays / scalars, tuples and paths to YAML-safe plain Python data.

    Raises
    ------
    TypeError
        For anything else that is not plain data (the message names the type).
    """
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, dict):
        return {(k.item() if isinstance(k, np.generic) else k): to_plain(v)
                for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [to_plain(v) for v in obj]
    if isinstance(obj, Path):
        return str(obj)
    if obj is None or isinstance(obj, str | bool | int | float):
        return obj
    raise TypeError(f"cannot store a {type(obj).__name__} in YAML")


def dump_yaml(data: Any) -> str:
    """Safe-dump plain data (numpy converted); innermost lists of scalars in flow style."""
    return yaml.dump(to_plain(data), Dumper=_Dumper, sort_keys=False, default_flow_style=None,
                     allow_unicode=True, width=100)


def parse_yaml(text: str, file: str | os.PathLike) -> Any:
    """Safe-load ``text``; a syntax error becomes a :class:`LibraryError` naming ``file``."""
    try:
        return yaml.load(text, Loader=_Loader)  # = yaml.safe_load, libyaml's C loader if present
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise LibraryError(file, "(document)", f"not valid YAML{where}: {problem}") from exc


def load_yaml(path: str | os.PathLike) -> Any:
    """Read and safe-load a YAML file; unreadable or malformed files raise LibraryError."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError as exc:
        raise LibraryError(path, "(file)", "does not exist") from exc
    except (OSError, UnicodeDecodeError) as exc:
        raise LibraryError(path, "(file)", f"cannot be read ({exc})") from exc
    return parse_yaml(text, path)


def require(doc: Any, key: str, kind: type | tuple[type, ...], file: str | os.PathLike,
            prefix: str = "") -> Any:
    """Return ``doc[key]`` if ``doc`` is a mapping holding a ``kind`` there, else LibraryError."""
    where = f"{prefix}{key}"
    if not isinstance(doc, dict):
        raise LibraryError(file, prefix.rstrip(".") or "(document)",
                           f"must be a mapping, got {type(doc).__name__}")
    if key not in doc:
        raise LibraryError(file, where, "is missing")
    value = doc[key]
    if not isinstance(value, kind) or (isinstance(value, bool) and bool not in _kinds(kind)):
        names = " or ".join(t.__name__ for t in _kinds(kind))
        raise LibraryError(file, where, f"must be {names}, got {type(value).__name__}")
    return value


def _kinds(kind: type | tuple[type, ...]) -> tuple[type, ...]:
    return kind if isinstance(kind, tuple) else (kind,)


# ------------------------------------------------------------------------ recordings
_SHAPES = {"time": (), "position": (3,), "quaternion": (4,), "gripper": ()}


def recording_to_plain(rec: Recording) -> dict[str, Any]:
    """A recording as plain data: arrays as (nested) lists of floats, exact."""
    return {
        "rate": float(rec.rate),
        "time": rec.time.tolist(),
        "position": rec.position.tolist(),
        "quaternion": rec.quaternion.tolist(),
        "gripper": rec.gripper.tolist(),
        "objects": to_plain(rec.objects),
        "objects_end": to_plain(rec.objects_end),
        "meta": to_plain(rec.meta),
    }


def recording_from_plain(d: Any, file: str | os.PathLike, field: str) -> Recording:
    """Validate plain data from :func:`recording_to_plain` and build the Recording.

    Raises
    ------
    LibraryError
        Naming ``file`` and ``field.<key>`` for a missing key, a wrong shape, a non-finite value.
    """
    prefix = f"{field}."
    arrays: dict[str, np.ndarray] = {}
    H = None
    for key, tail in _SHAPES.items():
        raw = require(d, key, list, file, prefix)
        try:
            a = np.asarray(raw, dtype=float)
        except (TypeError, ValueError) as exc:
            raise LibraryError(file, prefix + key, f"is not a numeric array ({exc})") from exc
        H = a.shape[0] if H is None and a.ndim >= 1 else H
        if H is None or H < 2 or a.shape != (H, *tail):
            raise LibraryError(file, prefix + key,
                               f"has shape {a.shape}, expected {(H, *tail)} with H >= 2")
        if not np.all(np.isfinite(a)):
            raise LibraryError(file, prefix + key, "holds non-finite values")
        arrays[key] = a
    rate = require(d, "rate", (int, float), file, prefix)
    objects = d.get("objects", [])
    objects_end = d.get("objects_end", [])
    meta = d.get("meta", {})
    for key, value, kind in (("objects", objects, list), ("objects_end", objects_end, list),
                             ("meta", meta, dict)):
        if not isinstance(value, kind):
            raise LibraryError(file, prefix + key,
                               f"must be {kind.__name__}, got {type(value).__name__}")
    try:
        return Recording(**arrays, objects=objects, objects_end=objects_end, meta=dict(meta),
                         rate=float(rate))
    except (KeyError, TypeError, ValueError) as exc:
        raise LibraryError(file, prefix + "objects", f"invalid object entry ({exc})") from exc
