"""Validation helpers for ``to_dict`` / ``from_dict``: errors name the offending field."""

from __future__ import annotations

import numpy as np

__all__ = ["check_array", "check_version"]


def check_array(name: str, value, shape: tuple) -> np.ndarray:
    """A finite float array of the given shape (``None`` entries match any length >= 1).

    Raises
    ------
    ValueError
        Naming ``name`` when the value is not numeric, not finite or has the wrong shape.
    """
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name}: not a numeric array ({exc})") from exc
    ok = arr.ndim == len(shape) and all(
        (n >= 1 if want is None else n == want) for n, want in zip(arr.shape, shape, strict=False)
    )
    if not ok:
        want = "x".join("N" if w is None else str(w) for w in shape)
        raise ValueError(f"{name}: shape {arr.shape}, expected ({want})")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name}: contains non-finite values")
    return arr


def check_version(data, version: int, where: str) -> None:
    """Raise ValueError naming ``where.version`` unless ``data['version'] == version``."""
    if not isinstance(data, dict):
        raise ValueError(f"{where}: expected a mapping, got {type(data).__name__}")
    if data.get("version") != version:
        raise ValueError(
            f"{where}.version: unsupported format version {data.get('version')!r}, "
            f"expected {version}"
        )
