"""Compose a new TP-KMP from one local KMP of each source skill."""

from __future__ import annotations

import numpy as np

from core.tpkmp.compatibility import compatibility
from core.tpkmp.kmp import KMP
from core.tpkmp.model import TPKMP

__all__ = ["compose", "retime"]

FREE_STD = 1.0
"""Std (m, rad) given to a retimed KMP where it holds still: it expresses no constraint there."""


def retime(kmp: KMP, u_knots, s_knots, free: tuple[float, float] | None = None) -> KMP:
    """The same KMP on a new phase ``u``: its reference database read at ``s(u)``.

    ``s(u)`` is the piecewise-linear, non-decreasing map through ``(u_knots, s_knots)``. Where
    ``u`` lies in ``free = (u0, u1)`` the source phase is held still (not demonstrated motion), so
    the reference covariance there is replaced by ``FREE_STD**2 I``: the part is uninformative
    and the other parts of a composition govern. The result is an ordinary KMP with the same
    hyperparameters (and the same covariance scale).

    Parameters
    ----------
    kmp : KMP
    u_knots, s_knots : array, shape (K,)
        Knots of the phase map, both from 0 to 1, non-decreasing.
    free : (float, float), optional
        The ``u`` interval in which the part expresses no constraint.
    """
    u_knots, s_knots = np.asarray(u_knots, float), np.asarray(s_knots, float)
    if np.any(np.diff(u_knots) < 0) or np.any(np.diff(s_knots) < 0):
        raise ValueError("retime: knots must be non-decreasing")
    u = np.linspace(0.0, 1.0, len(kmp.s))
    s = np.interp(u, u_knots, s_knots)
    mu = np.column_stack([np.interp(s, kmp.s, kmp.mu[:, d]) for d in range(kmp.mu.shape[1])])
    o = kmp.mu.shape[1]
    flat = kmp.sigma.reshape(len(kmp.s), -1)
    sigma = np.column_stack([np.interp(s, kmp.s, flat[:, k]) for k in range(o * o)])
    sigma = sigma.reshape(len(u), o, o)
    if free is not None:
        hold = (u >= free[0]) & (u <= free[1])
        sigma[hold] = FREE_STD**2 * np.eye(o)
    return KMP.from_reference(u, mu, sigma, kernel=kmp.kernel, length_scale=kmp.length_scale,
                              lambda_mean=kmp.lambda_mean, lambda_cov=kmp.lambda_cov,
                              cov_scale=kmp.cov_scale)


def _unique(names: list[str]) -> list[str]:
    out: list[str] = []
    for n in names:
        candidate, k = n, 2
        while candidate in out:
            candidate, k = f"{n}_{k}", k + 1
        out.append(candidate)
    return out


def compose(parts: list[tuple[TPKMP, str]], names: list[str] | None = None,
            warps: list | None = None, duration: float | None = None) -> TPKMP:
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
    warps : list, optional
        Per part ``None`` (the common phase, the paper's composition) or ``(u_knots, s_knots,
        free)`` for :func:`retime`: lets a part act in its own window of the composed phase,
        e.g. a skill demonstrated with the object already in the hand after another's grasp.
    duration : float, optional
        Execution time of the result; default the mean of the sources'.

    Returns
    -------
    TPKMP
        ``duration`` is the mean of the sources'; ``hyper["composed_from"]`` records the parts.
    """
    if len(parts) < 2:
        raise ValueError("parts: compose needs two or more (model, frame) pairs")
    kmps = [model.local(frame) for model, frame in parts]
    if warps is not None:
        if len(warps) != len(parts):
            raise ValueError(f"warps: need one entry per part ({len(parts)}), got {len(warps)}")
        kmps = [k if w is None else retime(k, *w) for k, w in zip(kmps, warps, strict=True)]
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
        duration=float(np.mean([m.duration for m, _ in parts]) if duration is None else duration),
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
