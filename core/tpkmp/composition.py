"""Compose a new TP-KMP from one local KMP of each source skill."""

from __future__ import annotations

import numpy as np

from core.tpkmp.compatibility import compatibility
from core.tpkmp.model import TPKMP

__all__ = ["compose"]


def _unique(names: list[str]) -> list[str]:
    out: list[str] = []
    for n in names:
        candidate, k = n, 2
        while candidate in out:
            candidate, k = f"{n}_{k}", k + 1
        out.append(candidate)
    return out


def compose(parts: list[tuple[TPKMP, str]], names: list[str] | None = None) -> TPKMP:
    """A TP-KMP whose frames are one chosen frame of each source.

    The result is an ordinary TP-KMP (predicts, serialises, composes again). Compatibility is
    checked and attached, never enforced: ``model.composition_report`` is the
    :class:`~core.tpkmp.compatibility.CompatibilityReport` of the two parts (for more than two
    parts, a list of ``(name_i, name_j, report)`` for every pair); the caller decides.

    Parameters
    ----------
    parts : list of (TPKMP, str)
        Two or more ``(source model, frame name in that model)``.
    names : list of str, optional
        Frame names of the result; default the source frame names, made unique (``object``,
        ``object_2``).

    Returns
    -------
    TPKMP
        ``duration`` is the mean of the sources'; ``hyper["composed_from"]`` records the parts.
    """
    if len(parts) < 2:
        raise ValueError("parts: compose needs two or more (model, frame) pairs")
    kmps = [model.local(frame) for model, frame in parts]
    names = _unique([f for _, f in parts]) if names is None else list(names)
    if len(names) != len(parts) or len(set(names)) != len(names):
        raise ValueError(f"names: need {len(parts)} distinct names, got {names}")
    hyper = dict(parts[0][0].hyper)
    hyper["composed_from"] = [
        {"frame": frame, "duration": float(model.duration)} for model, frame in parts
    ]
    model = TPKMP(
        frame_names=names,
        kmps=dict(zip(names, kmps, strict=True)),
        aux={n: m.aux[f].copy() for n, (m, f) in zip(names, parts, strict=True)},
        duration=float(np.mean([m.duration for m, _ in parts])),
        hyper=hyper,
    )
    if len(parts) == 2:
        model.composition_report = compatibility(kmps[0], kmps[1])
    else:
        model.composition_report = [
            (names[i], names[j], compatibility(kmps[i], kmps[j]))
            for i in range(len(parts))
            for j in range(i + 1, len(parts))
        ]
    return model
