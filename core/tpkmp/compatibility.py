"""Can two local KMPs (from different skills) be fused? The paper's Eq. 1, made decidable.

Rules (per phase sample ``s`` and compared dimension ``d``, ``sd`` = predicted std):

* ``a`` wins ``d`` if ``sd_a < sd_b - tau``; ``b`` wins ``d`` if ``sd_b < sd_a - tau``; else a tie.
* Within a block of dimensions (position and gripper; orientation), ``a`` dominates the block
  at ``s`` iff it wins at least one of its dimensions and ``b`` wins none (ties are allowed: two
  equally certain, or equally uncertain, dimensions do not decide); symmetrically for ``b``;
  ``conflict`` iff both win some dimension of one block. The sample belongs to the KMP that
  dominates a block (the position block's if the blocks name different KMPs: one KMP may govern
  where the hand goes while the other governs how it is turned, as a place keeps the yaw the
  object was grasped with; the product of Gaussians takes each block from its governor);
  ``none`` iff every dimension ties.
* Compatible iff there is no conflict sample (``max_conflict``, default 0, relaxes this to a
  fraction of the phase), each KMP dominates at least one region, and the ``none`` samples are
  at most ``max_none`` of the phase.
* Transit: a run of undominated samples (``none`` or ``conflict``) in which *both* KMPs are
  loose (some position std above ``transit_level``, default 1 cm) is the arm travelling between
  the places where a frame governs (leaving the home pose each skill starts from, which no frame
  explains, or handing over from one part to the next); the fused motion there blends two loose
  predictions and changes nothing either skill was taught. So is a hand-over: an undominated run
  between a region of one KMP and a region of the other, where the per-dimension std curves
  cross at slightly different phases. A run of at most ``max_transit`` of the phase (default
  15 %) is labelled ``transit`` and counts neither as conflict nor as undominated; a longer run
  is judged as usual (``max_transit=0`` is the plain rule).
* The worst margin is the minimum over dominated samples of (the smallest std difference among the
  dimensions the owner wins) minus ``tau``; NaN when no sample is dominated.

By default only the pose dimensions 0..5 are compared: the gripper passes through every frame
unchanged, so it cannot tell frames apart (``dims=`` overrides).

References
----------
The CLASP paper, Eq. 1 (margin ``tau = 0.01``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from core.tpkmp.data import BLOCKS
from core.tpkmp.kmp import KMP

__all__ = ["CompatibilityReport", "Eq1Report", "Region", "compatibility", "eq1_literal"]

POSE_DIMS = (0, 1, 2, 3, 4, 5)


@dataclass(frozen=True)
class Region:
    """A maximal run of samples with one owner: a, b, none, conflict or transit."""

    start: float
    end: float
    owner: str


@dataclass
class CompatibilityReport:
    """Result of :func:`compatibility`.

    Attributes
    ----------
    phase : ndarray, shape (S,)
    owner : ndarray of str, shape (S,)
        ``"a"``, ``"b"``, ``"none"``, ``"conflict"`` or ``"transit"`` per sample.
    regions : list of Region
    worst_margin : float
    compatible : bool
    reason : str
    std_a, std_b : ndarray, shape (S, len(dims))
        Standard deviations compared.
    dims : tuple of int
    tau : float
    """

    phase: np.ndarray
    owner: np.ndarray
    regions: list[Region]
    worst_margin: float
    compatible: bool
    reason: str
    std_a: np.ndarray = field(repr=False)
    std_b: np.ndarray = field(repr=False)
    dims: tuple = POSE_DIMS
    tau: float = 0.01

    def __bool__(self) -> bool:
        return self.compatible

    def fraction(self, owner: str) -> float:
        """Fraction of phase samples with this owner."""
        return float(np.mean(self.owner == owner))


def _regions(phase: np.ndarray, owner: np.ndarray) -> list[Region]:
    cuts = np.flatnonzero(owner[1:] != owner[:-1]) + 1
    starts = np.concatenate([[0], cuts])
    ends = np.concatenate([cuts - 1, [len(owner) - 1]])
    return [
        Region(float(phase[s]), float(phase[e]), str(owner[s]))
        for s, e in zip(starts, ends, strict=True)
    ]


def compatibility(
    a: KMP,
    b: KMP,
    tau: float = 0.01,
    *,
    dims: tuple[int, ...] | None = None,
    max_none: float = 0.25,
    max_conflict: float = 0.0,
    phase: np.ndarray | int = 200,
    max_transit: float = 0.15,
    transit_level: float = 0.01,
) -> CompatibilityReport:
    """Check whether the phase splits into regions each dominated by exactly one KMP.

    Parameters
    ----------
    a, b : KMP
        Local KMPs (e.g. ``skill.local("object")``), same output dimension.
    tau : float
        Required std margin (data units: metres, radians).
    dims : tuple of int, optional
        Output dimensions compared; default the pose dimensions 0..5.
    max_none : float
        Largest allowed fraction of undominated samples.
    max_conflict : float
        Largest allowed fraction of conflict samples (0: none allowed, the paper's rule).
    phase : array (S,) or int
        Phase samples; an int means ``linspace(0, 1, S)``.
    max_transit : float
        Longest run (fraction of the phase) of loose undominated samples treated as transit.
    transit_level : float
        Position std (m) above which a KMP is loose.

    Returns
    -------
    CompatibilityReport
    """
    phase = np.linspace(0.0, 1.0, phase) if np.ndim(phase) == 0 else np.asarray(phase, float)
    dims = tuple(POSE_DIMS if dims is None else dims)
    sd = []
    for kmp in (a, b):
        _, cov = kmp.predict(phase)
        var = np.diagonal(cov, axis1=1, axis2=2)[:, list(dims)]
        sd.append(np.sqrt(np.clip(var, 0.0, None)))
    sd_a, sd_b = sd
    diff = sd_b - sd_a  # > tau: a wins; < -tau: b wins
    a_wins, b_wins = diff > tau, -diff > tau
    rot = np.isin(dims, BLOCKS["orientation"])
    owner = np.full(len(phase), "none", dtype="<U8")  # room for "conflict" and "transit"
    # each block decided on its own; where both decide, the position block names the owner
    for block in (rot, ~rot):
        if not block.any():
            continue
        any_a, any_b = a_wins[:, block].any(axis=1), b_wins[:, block].any(axis=1)
        owner[any_a & ~any_b] = "a"
        owner[any_b & ~any_a] = "b"
    for block in (rot, ~rot):
        owner[a_wins[:, block].any(axis=1) & b_wins[:, block].any(axis=1)] = "conflict"
    pos = [k for k, d in enumerate(dims) if d in BLOCKS["position"]]
    if max_transit > 0:
        loose = np.zeros(len(phase), bool) if not pos else \
            (sd_a[:, pos].max(axis=1) > transit_level) & (sd_b[:, pos].max(axis=1) > transit_level)
        candidate = np.isin(owner, ("none", "conflict")) & loose
        i = 0
        while i < len(phase):
            if not candidate[i]:
                i += 1
                continue
            j = i
            while j < len(phase) and candidate[j]:
                j += 1
            if j - i <= max_transit * len(phase):
                owner[i:j] = "transit"
            i = j
        # a hand-over: a short undominated run between a region of one KMP and one of the
        # other (the per-dimension std curves cross at slightly different phases)
        i = 0
        while i < len(phase):
            if owner[i] not in ("none", "conflict", "transit"):
                i += 1
                continue
            j = i
            while j < len(phase) and owner[j] in ("none", "conflict", "transit"):
                j += 1
            before, after = (owner[i - 1] if i else ""), (owner[j] if j < len(phase) else "")
            if {before, after} == {"a", "b"} and j - i <= max_transit * len(phase):
                owner[i:j] = "transit"
            i = j

    margins = np.full(len(phase), np.nan)
    for who, wins, sign in (("a", a_wins, 1.0), ("b", b_wins, -1.0)):
        rows = owner == who
        if rows.any():
            won = np.where(wins[rows], sign * diff[rows], np.inf)
            margins[rows] = won.min(axis=1) - tau
    worst = float(np.nanmin(margins)) if np.isfinite(margins).any() else float("nan")

    regions = _regions(phase, owner)
    n_conflict = int(np.sum(owner == "conflict"))
    none_frac = float(np.mean(owner == "none"))
    if n_conflict > max_conflict * len(phase):
        first = next(r for r in regions if r.owner == "conflict")
        ok, reason = (
            False,
            (
                f"dimensions disagree on {n_conflict} of {len(phase)} phase samples "
                f"(first conflict at s = {first.start:.2f}..{first.end:.2f})"
            ),
        )
    elif not (owner == "a").any() or not (owner == "b").any():
        missing = "a" if not (owner == "a").any() else "b"
        ok, reason = (
            False,
            (
                f"{missing} never dominates: its std is never lower than the other's by more than "
                f"tau = {tau:g}"
            ),
        )
    elif none_frac > max_none:
        ok, reason = (
            False,
            (
                f"no KMP dominates {100 * none_frac:.0f}% of the phase "
                f"(allowed {100 * max_none:.0f}%)"
            ),
        )
    else:
        spans = ", ".join(
            f"{r.owner} {r.start:.2f}..{r.end:.2f}" for r in regions if r.owner != "none"
        )
        ok, reason = True, f"regions {spans}; worst margin {worst:.4f}"
    return CompatibilityReport(phase, owner, regions, worst, ok, reason, sd_a, sd_b, dims, tau)


@dataclass
class Eq1Report:
    """The paper's Eq. 1 taken literally (see :func:`eq1_literal`).

    Attributes
    ----------
    compatible : bool
    dominated : dict of str to float
        Fraction of the phase samples dominated by ``a``, by ``b`` and by neither (``none``).
    reason : str
    tau : float
    """

    compatible: bool
    dominated: dict
    reason: str
    tau: float

    def to_dict(self) -> dict:
        return {"compatible": self.compatible, "dominated": dict(self.dominated),
                "reason": self.reason, "tau": self.tau}


def eq1_literal(a: KMP, b: KMP, tau: float = 0.01, *, dims: tuple[int, ...] | None = None,
                phase: np.ndarray | int = 200) -> Eq1Report:
    """The paper's Eq. 1 as written, with none of CLASP's relaxations.

    At each phase sample, ``a`` dominates iff its std is lower than ``b``'s by more than ``tau``
    in *every* compared pose dimension (and symmetrically for ``b``); the two are compatible iff
    every sample is dominated by exactly one of them and each dominates somewhere. There are no
    ties within a block, no transit or hand-over runs and no allowance for undominated samples:
    this is the column the report puts next to CLASP's rule (:func:`compatibility`).
    """
    phase = np.linspace(0.0, 1.0, phase) if np.ndim(phase) == 0 else np.asarray(phase, float)
    dims = list(POSE_DIMS if dims is None else dims)
    sd = []
    for kmp in (a, b):
        _, cov = kmp.predict(phase)
        sd.append(np.sqrt(np.clip(np.diagonal(cov, axis1=1, axis2=2)[:, dims], 0.0, None)))
    a_dom = np.all(sd[0] < sd[1] - tau, axis=1)
    b_dom = np.all(sd[1] < sd[0] - tau, axis=1)
    none = ~(a_dom | b_dom)
    frac = {"a": float(a_dom.mean()), "b": float(b_dom.mean()), "none": float(none.mean())}
    if none.any():
        first = phase[np.flatnonzero(none)[0]]
        ok, why = False, (f"{100 * frac['none']:.0f}% of the phase is dominated by neither in "
                          f"every dimension (first at s = {first:.2f})")
    elif not a_dom.any() or not b_dom.any():
        ok, why = False, f"{'a' if not a_dom.any() else 'b'} dominates nowhere"
    else:
        ok, why = True, "every sample dominated by exactly one KMP in every dimension"
    return Eq1Report(ok, frac, why, tau)
