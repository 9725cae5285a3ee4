"""A recorded demonstration: 100 Hz end-effector pose and gripper, plus the scene it was taken in.

Recordings are saved (atomically, ``.npz``) before anything else uses them and are never discarded:
a skill can always be retrained from its raw recordings.
"""

from __future__ import annotations

import io
import json
import os
import stat
import time as _time
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from core.atomic import atomic_write_bytes
from core.tpkmp.serial import Bound, FieldError, check_plain, show

__all__ = ["RECORDING_BOUNDS", "RECORDING_VERSION", "Recording", "RecordingError",
           "check_recording"]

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

    def validate(self) -> None:
        """Check the recording against :data:`RECORDING_BOUNDS`.

        Raises
        ------
        FieldError
            Naming the field (``position``, ``objects[1].label``, ``rate``), its value and the
            allowed range.
        """
        try:  # what the file will hold: the header as JSON
            header = json.loads(json.dumps({"rate": self.rate, "objects": self.objects,
                                            "objects_end": self.objects_end, "meta": self.meta}))
        except (TypeError, ValueError) as exc:
            raise FieldError("meta", f"cannot be stored as JSON ({str(exc)[:200]})") from exc
        check_recording({k: getattr(self, k) for k in _ARRAYS}, header)

    def save(self, path: str | os.PathLike) -> Path:
        """Write atomically to ``path`` (``.npz``)."""
        return atomic_write_bytes(path, self.to_bytes())

    @classmethod
    def load(cls, path: str | os.PathLike) -> Recording:
        """Read and validate; :class:`RecordingError` names the file and field at fault.

        Nothing is inflated before it is known to be small: the file size, the zip members and
        each member's array header (dtype and shape) are checked first, and each member is
        read only up to the size its shape states (``RECORDING_BOUNDS``).
        """
        path = Path(path)
        arrays, header = _read_npz(path)
        try:
            check_recording(arrays, header)
            return cls(**arrays, objects=header.get("objects", []),
                       objects_end=header.get("objects_end", []), meta=dict(header.get("meta", {})),
                       rate=float(header.get("rate", 100.0)))
        except FieldError as exc:
            raise RecordingError(f"{path}: field {exc.field!r} {exc.detail}") from exc


# ---------------------------------------------------------------------- validation
_ARRAYS = {"time": (), "position": (3,), "quaternion": (4,), "gripper": ()}

RECORDING_BOUNDS: dict = {
    "file_bytes": 16 * 2**20,
    "header_bytes": 2**20,
    "samples": Bound(2, 72_000, integer=True),
    "span": Bound(0.0, 3600.0, lo_open=True, unit="s"),
    "rate": Bound(1.0, 10_000.0, unit="Hz"),
    "position": Bound(-5.0, 5.0, unit="m"),
    "quaternion_norm": 1e-3,
    "gripper": Bound(-0.1, 1.1, unit="(m or 0..1)"),
    "objects": Bound(0, 64, integer=True),
    "label": 64,
    "size": Bound(0.0, 5.0, unit="m"),
}
"""Bounds of a recording (``demos/*.npz`` or an export's ``demonstrations``).

A file of at most ``file_bytes`` with a JSON header of at most ``header_bytes``; ``samples`` H
(12 minutes at 100 Hz); ``time`` finite and non-decreasing over a ``span`` in (0, 3600] s;
``rate``; every ``position`` coordinate (TCP and objects) within 5 m of the robot base;
quaternions unit to ``quaternion_norm``; the ``gripper`` opening; at most ``objects`` objects
(start and end) with printable labels of at most ``label`` characters and box ``size`` entries;
``meta`` small plain data (:func:`core.tpkmp.serial.check_plain`).
"""


def _values(field: str, a: np.ndarray, bound: Bound) -> None:
    bad = ~np.isfinite(a) | (a < bound.lo) | (a > bound.hi)
    if bad.any():
        where = tuple(int(i) for i in np.argwhere(bad)[0])
        raise FieldError(field, f"holds {show(float(a[where]))} at {list(where)}; allowed: "
                         f"{bound.text()}")


def _unit(field: str, q: np.ndarray) -> None:
    norm = np.linalg.norm(q, axis=-1)
    bad = ~(np.abs(norm - 1.0) <= RECORDING_BOUNDS["quaternion_norm"])
    if bad.any():
        i = int(np.argmax(bad))
        raise FieldError(field, f"holds a quaternion of norm {show(float(np.ravel(norm)[i]))} at "
                         f"[{i}]; allowed: unit quaternions [x, y, z, w] (norm 1 +- "
                         f"{RECORDING_BOUNDS['quaternion_norm']:g})")


def _object(o, field: str) -> None:
    if not isinstance(o, dict):
        raise FieldError(field, f"is {show(o)}; allowed: a mapping {{label, position, "
                         "quaternion, size}")
    label = o.get("label")
    if not isinstance(label, str) or not 0 < len(label) <= RECORDING_BOUNDS["label"] \
            or not label.isprintable():
        raise FieldError(f"{field}.label", f"is {show(label)}; allowed: a printable name of 1 to "
                         f"{RECORDING_BOUNDS['label']} characters")
    for key, n, default in (("position", 3, None), ("quaternion", 4, (0, 0, 0, 1)),
                            ("size", 3, (0, 0, 0))):
        raw = o.get(key, default)
        try:
            a = np.asarray(raw, dtype=float)
        except (TypeError, ValueError, OverflowError):
            a = None
        if a is None or a.shape != (n,):
            raise FieldError(f"{field}.{key}", f"is {show(raw)}; allowed: {n} numbers")
        if key == "position":
            _values(f"{field}.position", a, RECORDING_BOUNDS["position"])
        elif key == "size":
            _values(f"{field}.size", a, RECORDING_BOUNDS["size"])
        else:
            _unit(f"{field}.quaternion", a)


def check_recording(arrays: dict[str, np.ndarray], header: dict) -> None:
    """Check a recording's arrays (float, any shape) and header fields.

    Parameters
    ----------
    arrays : dict
        ``time`` (H,), ``position`` (H, 3), ``quaternion`` (H, 4), ``gripper`` (H,).
    header : dict
        ``rate`` and optionally ``objects``, ``objects_end`` (lists of object mappings) and
        ``meta`` (a mapping).

    Raises
    ------
    FieldError
        Naming the field, its value and the allowed range (see :data:`RECORDING_BOUNDS`).
    """
    with np.errstate(all="ignore"):  # huge values are reported, not warned about
        _check_recording(arrays, header)


def _check_recording(arrays: dict[str, np.ndarray], header: dict) -> None:
    time_ = np.asarray(arrays["time"])
    H = time_.shape[0] if time_.ndim == 1 else -1
    for key, tail in _ARRAYS.items():
        a = np.asarray(arrays[key])
        if H < 2 or a.shape != (H, *tail):
            raise FieldError(key, f"has shape {a.shape}, expected {(H, *tail)} (H >= 2)")
        if not np.all(np.isfinite(a)):
            raise FieldError(key, "holds non-finite values")
    RECORDING_BOUNDS["samples"].check("time (samples)", H)
    if np.any(np.diff(time_) < 0):
        i = int(np.argmax(np.diff(time_) < 0)) + 1
        raise FieldError("time", f"goes back at [{i}] ({time_[i - 1]:.6g} -> {time_[i]:.6g} s); "
                         "allowed: non-decreasing")
    RECORDING_BOUNDS["span"].check("time (span)", float(time_[-1] - time_[0]))
    _values("position", np.asarray(arrays["position"]), RECORDING_BOUNDS["position"])
    _unit("quaternion", np.asarray(arrays["quaternion"]))
    _values("gripper", np.asarray(arrays["gripper"]), RECORDING_BOUNDS["gripper"])
    RECORDING_BOUNDS["rate"].check("rate", header.get("rate", 100.0))
    for key in ("objects", "objects_end"):
        objs = header.get(key, [])
        if not isinstance(objs, list):
            raise FieldError(key, f"is {show(objs)}; allowed: a list of objects")
        RECORDING_BOUNDS["objects"].check(f"{key} (count)", len(objs))
        for i, o in enumerate(objs):
            _object(o, f"{key}[{i}]")
    meta = header.get("meta", {})
    if not isinstance(meta, dict):
        raise FieldError("meta", f"is {show(meta)}; allowed: a mapping")
    check_plain(meta, "meta")


# ---------------------------------------------------------------------- bounded npz reading
_MEMBERS = ("header", *_ARRAYS)


def _member_header(zf: zipfile.ZipFile, info: zipfile.ZipInfo
                   ) -> tuple[tuple, np.dtype, int, bool]:
    """(shape, dtype, offset of the data, Fortran order) from a member's ``.npy`` header (a few
    bytes)."""
    with zf.open(info) as f:
        version = np.lib.format.read_magic(f)
        if version == (1, 0):
            shape, fortran, dtype = np.lib.format.read_array_header_1_0(f)
        elif version == (2, 0):
            shape, fortran, dtype = np.lib.format.read_array_header_2_0(f)
        else:
            raise ValueError(f"unsupported .npy version {version}")
        offset = f.tell()
    if dtype.hasobject or dtype.fields is not None or dtype.subdtype is not None \
            or dtype.kind not in "fiu" or dtype.itemsize > 8:
        raise ValueError(f"dtype {dtype} is not a plain numeric array")
    return tuple(int(n) for n in shape), dtype, offset, bool(fortran)


def _read_npz(path: Path) -> tuple[dict[str, np.ndarray], dict]:
    """The arrays and the header of a recording file, sizes checked before anything is read."""
    limit = RECORDING_BOUNDS["file_bytes"]
    try:
        st = path.stat()
    except OSError as exc:
        raise RecordingError(f"{path}: not a readable recording ({exc})") from exc
    size = st.st_size
    if not stat.S_ISREG(st.st_mode):
        raise RecordingError(f"{path}: field '(file)' is not a regular file")
    if size > limit:
        raise RecordingError(f"{path}: field '(file)' is {size} bytes; allowed: at most {limit}")
    try:
        with zipfile.ZipFile(path) as zf:
            infos = {i.filename: i for i in zf.infolist()}
            if len(infos) > 2 * len(_MEMBERS) or len(infos) != len(zf.infolist()):
                raise RecordingError(f"{path}: field '(file)' holds {len(zf.infolist())} members;"
                                     f" allowed: {', '.join(_MEMBERS)}")
            for key in _MEMBERS:
                if f"{key}.npy" not in infos:
                    raise RecordingError(f"{path}: field {key!r} is missing")
            extra = sorted(set(infos) - {f"{k}.npy" for k in _MEMBERS})
            if extra:
                raise RecordingError(f"{path}: field {extra[0]!r} is not part of a recording "
                                     f"(members: {', '.join(_MEMBERS)})")
            metas = {}
            for key in _MEMBERS:
                shape, dtype, offset, fortran = _member_header(zf, infos[f"{key}.npy"])
                n = int(np.prod(shape, dtype=np.int64)) if shape else 1
                if key == "header":
                    cap = RECORDING_BOUNDS["header_bytes"]
                    if len(shape) != 1 or dtype.itemsize != 1 or n > cap:
                        raise RecordingError(f"{path}: field 'header' has shape {shape} of "
                                             f"{dtype}; allowed: at most {cap} bytes of JSON")
                else:
                    H = metas["time"][0][0] if key != "time" and metas["time"][0] else None
                    want = (H if H is not None else (shape[0] if shape else -1), *_ARRAYS[key])
                    cap = RECORDING_BOUNDS["samples"]
                    if len(shape) != len(want) or shape != want or not cap.lo <= shape[0] <= cap.hi:
                        raise RecordingError(
                            f"{path}: field {key!r} has shape {shape}, expected "
                            f"{('H', *_ARRAYS[key])} with H = {H or 'len(time)'} in "
                            f"[{cap.lo}, {cap.hi}]")
                expected = offset + n * dtype.itemsize
                if infos[f"{key}.npy"].file_size != expected:
                    raise RecordingError(
                        f"{path}: field {key!r}: the zip says {infos[f'{key}.npy'].file_size} "
                        f"bytes, its array header {expected}")
                metas[key] = (shape, dtype, offset, n, fortran)
            arrays = {}
            for key, (shape, dtype, offset, n, fortran) in metas.items():
                with zf.open(infos[f"{key}.npy"]) as f:
                    f.read(offset)
                    data = f.read(n * dtype.itemsize)
                if len(data) != n * dtype.itemsize:
                    raise RecordingError(f"{path}: field {key!r} is truncated")
                arrays[key] = np.frombuffer(data, dtype=dtype).reshape(
                    shape, order="F" if fortran else "C")
    except RecordingError:
        raise
    except Exception as exc:  # zip, npy or I/O corruption of any kind
        raise RecordingError(f"{path}: not a readable recording ({exc})") from exc
    try:
        header = json.loads(arrays.pop("header").tobytes().decode("utf-8"))
    except Exception as exc:  # bad UTF-8, bad JSON, nested too deep
        raise RecordingError(f"{path}: field 'header' is not valid JSON "
                             f"({type(exc).__name__}: {str(exc)[:200]})") from exc
    if not isinstance(header, dict):
        raise RecordingError(f"{path}: field 'header' is {show(header)}; allowed: a JSON "
                             "object {version, rate, objects, objects_end, meta}")
    version = header.get("version")
    if version != RECORDING_VERSION:
        raise RecordingError(
            f"{path}: field 'version' is {show(version)}, this CLASP reads {RECORDING_VERSION}"
        )
    return {k: a.astype(float) for k, a in arrays.items()}, header


def _clean_object(o: dict) -> dict:
    return {
        "label": str(o["label"]),
        "position": [float(v) for v in np.asarray(o["position"], float).reshape(3)],
        "quaternion": [float(v) for v in np.asarray(o.get("quaternion", (0, 0, 0, 1)), float)
                       .reshape(4)],
        "size": [float(v) for v in np.asarray(o.get("size", (0, 0, 0)), float).reshape(3)],
    }
