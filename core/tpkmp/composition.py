"""Compose a new TP-KMP from one local KMP of each source skill."""

from __future__ import annotations

import numpy as np

from core.tpkmp.compatibility import compatibility
from core.tpkmp.data import BLOCKS
from core.tpkmp.kmp import KMP
from core.tpkmp.model import TPKMP

__all__ = ["compose", "governance", "retime"]

FREE_STD = 1.0
"""Std (m, rad) given to a retimed KMP where it holds still: it expresses no constraint there."""

GOVERN_SPREAD = 0.04
"""Phase width of the ramp with which a KMP's governance of a block fades in and out (0.02
lifted the ring to the insert skill's approach height so abruptly that joint 4 of the folded
arm hit its velocity limit in 3 of 5 trials of the insert suite's no-symmetry variant; 0.04: 1
of 5; the composition suite is 16/16 with both)."""

SMOOTH = 1.0
"""Width, in units of the spread, of the smoothing that turns a direct hand-over into a
cross-fade."""

CERTAIN = {"position": 0.01, "orientation": 0.1}
"""Largest std (m, rad) of a block a KMP governs: a loose KMP winning against a looser one
(0.4 against 2 rad, in transit) says nothing worth enforcing."""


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


def governance(report, names: tuple[str, str], spread: float = GOVERN_SPREAD) -> dict:
    """Where each of two fused KMPs governs a block, as weights in [0, 1] over the phase.

    The compatibility rule (:mod:`core.tpkmp.compatibility`) lets one KMP dominate a block when
    it wins some dimension and the other wins none: the other may *tie*, e.g. both certain about
    the height because the table fixes it in every frame. A plain product of Gaussians then
    averages the tied dimension between the two skills (the grasp height of one skill's object
    and the other's); governance settles such ties:

    * inside a block that ``a`` dominates and is certain of (:data:`CERTAIN`), ``a`` decides
      every dimension (the gripper goes with the position block);
    * the orientation is the grasping part's (``a``, the first) wherever ``a`` governs the
      position, and wherever both are certain of it and neither dominates: the hand turns to
      the object it is sent to, and from the grasp on its turn is what holds the object; the
      placing skill's turn was taught for another object in another grasp. (A cracker-box grasp
      fused with an apple skill, whose hand yaw is world-fixed and so as "certain" in the plate
      frame, otherwise closed the fingers at the average of the two yaws, on the box's top, or
      turned the hand only as it arrived.) ``b`` keeps the orientation where it governs the
      position and dominates the orientation.

    The weight of ``a`` on a block is 1 where ``a`` governs it, falls off with a Gaussian of
    width ``spread`` (phase) into the samples nobody governs and is 0 where ``b`` does; a light
    smoothing makes a direct hand-over a cross-fade.

    Parameters
    ----------
    report : CompatibilityReport
        Of the two KMPs, in this order.
    names : (str, str)
        Frame names of ``a`` and ``b`` in the composed model.

    Returns
    -------
    dict
        ``{"phase": [S], "weights": {name: {"position": [S], "orientation": [S]}}}`` (plain
        lists: it is stored in the model's ``hyper``).
    """
    s = np.asarray(report.phase, float)
    diff = report.std_b - report.std_a
    wins = {0: diff > report.tau, 1: -diff > report.tau}
    dims = list(report.dims)
    sd = (report.std_a, report.std_b)
    own: dict[str, list[np.ndarray]] = {}
    for block in ("position", "orientation"):  # the gripper is compared with neither
        cols = [k for k, d in enumerate(dims) if d in BLOCKS[block]]
        if not cols:
            own[block] = [np.zeros(len(s), bool)] * 2
            continue
        sure = [sd[me][:, cols].max(axis=1) <= CERTAIN[block] for me in (0, 1)]
        won = [wins[me][:, cols].any(axis=1) for me in (0, 1)]
        own[block] = [won[me] & ~won[1 - me] & sure[me] for me in (0, 1)]
        if block == "orientation":
            tie = ~won[0] & ~won[1]
            grasping = own["position"][0] | (tie & sure[0] & sure[1])
            own[block] = [own[block][0] | grasping, own[block][1] & ~grasping]
    out: dict = {"phase": s.tolist(), "weights": {n: {} for n in names}}
    for block, mine in own.items():
        for me, name in enumerate(names):
            out["weights"][name][block] = _weight(s, mine[me], mine[1 - me], spread).tolist()
    return out


def _weight(s: np.ndarray, mine: np.ndarray, theirs: np.ndarray, spread: float) -> np.ndarray:
    """1 on ``mine``, a Gaussian fall-off into the samples nobody governs, 0 on ``theirs``;
    smoothed (:data:`SMOOTH`) so that a direct hand-over is a cross-fade, not a step."""
    w = np.zeros(len(s))
    if not mine.any():
        return w
    gap = np.abs(s[:, None] - s[mine][None, :]).min(axis=1)
    w = np.where(theirs, 0.0, np.exp(-0.5 * (gap / spread) ** 2))
    kernel = np.exp(-0.5 * ((s[:, None] - s[None, :]) / (SMOOTH * spread)) ** 2)
    return kernel @ w / kernel.sum(axis=1)


def _unique(names: list[str]) -> list[str]:
    out: list[str] = []
    for n in names:
        candidate, k = n, 2
        while candidate in out:
            candidate, k = f"{n}_{k}", k + 1
        out.append(candidate)
    return out


def compose(parts: list[tuple[TPKMP, str]], names: list[str] | None = None,
            warps: list | None = None, duration: float | None = None,
            govern: bool = True) -> TPKMP:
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
    govern : bool
        For two parts, record :func:`governance` in ``hyper["governance"]``: the prediction
        then settles ties inside a block in favour of the KMP that dominates it. False keeps
        the plain product of Gaussians.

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
    own = ("governance", "arrangement", "coupling", "orientation_lever", "remoteness")
    for key in own:  # the source's own
        hyper.pop(key, None)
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
        if govern:
            model.hyper["governance"] = governance(model.composition_report, tuple(names))
    else:
        model.composition_report = [
            (names[i], names[j], compatibility(kmps[i], kmps[j]))
            for i in range(len(parts))
            for j in range(i + 1, len(parts))
        ]
    return model
