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

from core.robot.recording import RECORDING_BOUNDS, Recording, check_recording
from core.tpkmp.serial import FieldError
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


class _NoAliasDumper(_Dumper):
    """The safe dumper, never writing anchors or aliases (the loader refuses them)."""

    def ignore_aliases(self, data: Any) -> bool:
        return True


MAX_YAML_BYTES = 16 * 2**20
"""Largest skill file read (16 MiB: a seed skill is 0.2 MB, its export 1.5 MB; the C parser
reads about 3 MB/s of numbers, so this bounds a load to a few seconds)."""


def dump_yaml(data: Any) -> str:
    """Safe-dump plain data (numpy converted); innermost lists of scalars in flow style."""
    return yaml.dump(to_plain(data), Dumper=_NoAliasDumper, sort_keys=False,
                     default_flow_style=None, allow_unicode=True, width=100)


def _refuse_references(text: str, file: str | os.PathLike) -> None:
    """Refuse anchors, aliases and explicit tags (CLASP never writes them): an alias can expand
    a small file into gigabytes or a cycle, a tag into a type the library never stores."""
    if not any(c in text for c in "&*!"):
        return  # no event can carry an anchor, an alias or a tag
    for ev in yaml.parse(text, Loader=_Loader):
        what = None
        if isinstance(ev, yaml.AliasEvent):
            what = f"an alias (*{ev.anchor[:40]})"
        elif getattr(ev, "anchor", None):
            what = f"an anchor (&{ev.anchor[:40]})"
        elif getattr(ev, "tag", None):  # the parser reports a tag only when one is written
            what = f"an explicit tag ({ev.tag[:60]})"
        if what is not None:
            line = ev.start_mark.line + 1 if ev.start_mark is not None else "?"
            raise LibraryError(file, "(document)", f"not valid YAML for CLASP: uses {what} at "
                               f"line {line} (skill files have no anchors, aliases or tags)")


def parse_yaml(text: str, file: str | os.PathLike) -> Any:
    """Safe-load ``text`` (no anchors, aliases or tags); errors become a :class:`LibraryError`
    naming ``file`` (and the line of a syntax error)."""
    try:
        _refuse_references(text, file)
        return yaml.load(text, Loader=_Loader)  # = yaml.safe_load, libyaml's C loader if present
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise LibraryError(file, "(document)", f"not valid YAML{where}: {problem}") from exc
    except (RecursionError, MemoryError) as exc:
        raise LibraryError(file, "(document)", f"cannot be parsed ({type(exc).__name__})") from exc


def load_yaml(path: str | os.PathLike, max_bytes: int = MAX_YAML_BYTES) -> Any:
    """Read and safe-load a YAML file of at most ``max_bytes``; unreadable, oversized or
    malformed files raise LibraryError."""
    path = Path(path)
    try:
        if path.is_dir():
            raise IsADirectoryError(21, "Is a directory")
        with open(path, "rb") as f:  # read at most max_bytes + 1: /dev/zero is no hang
            data = f.read(max_bytes + 1)
        if len(data) > max_bytes:
            raise LibraryError(path, "(file)", f"is over {max_bytes} bytes; allowed: at most "
                               f"{max_bytes}")
    except FileNotFoundError as exc:
        raise LibraryError(path, "(file)", "does not exist") from exc
    except OSError as exc:
        raise LibraryError(path, "(file)", f"cannot be read ({exc.strerror or exc})") from exc
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data[: exc.start].count(b"\n") + 1
        raise LibraryError(path, "(file)", f"is not UTF-8 text (byte 0x{data[exc.start]:02x} at "
                           f"line {line})") from exc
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
    """Validate plain data from :func:`recording_to_plain` and build the Recording (the bounds
    of :data:`core.robot.recording.RECORDING_BOUNDS`, as for a recording file).

    Raises
    ------
    LibraryError
        Naming ``file`` and ``field.<key>`` for a missing key, a wrong shape, a value out of
        range.
    """
    prefix = f"{field}."
    if not isinstance(d, dict):
        raise LibraryError(file, field, f"must be a mapping, got {type(d).__name__}")
    limit = RECORDING_BOUNDS["samples"].hi
    arrays: dict[str, np.ndarray] = {}
    for key in _SHAPES:
        raw = require(d, key, list, file, prefix)
        if len(raw) > limit:
            raise LibraryError(file, prefix + key, f"has {len(raw)} samples; allowed: at most "
                               f"{limit}")
        try:
            arrays[key] = np.asarray(raw, dtype=float)
        except (TypeError, ValueError, OverflowError) as exc:
            raise LibraryError(file, prefix + key,
                               f"is not a numeric array ({str(exc)[:200]})") from exc
    header = {"rate": require(d, "rate", (int, float), file, prefix),
              "objects": d.get("objects", []), "objects_end": d.get("objects_end", []),
              "meta": d.get("meta", {})}
    try:
        check_recording(arrays, header)
    except FieldError as exc:
        raise LibraryError(file, prefix + exc.field, exc.detail) from exc
    return Recording(**arrays, objects=header["objects"], objects_end=header["objects_end"],
                     meta=dict(header["meta"]), rate=float(header["rate"]))
