"""The compatibility check (paper Eq. 1) on the four canonical cases and its bookkeeping."""

import numpy as np
import pytest

from core.tpkmp import KMP, compatibility

S = np.linspace(0, 1, 60)


def kmp_with_std(std):
    """A calibrated KMP whose reference std per phase and dim is ``std`` (60, 7)."""
    sigma = np.zeros((60, 7, 7))
    sigma[:, np.arange(7), np.arange(7)] = std**2
    return KMP.from_reference(S, np.zeros((60, 7)), sigma, length_scale=0.03).calibrated()


def profile(first, second, dims=range(7), base=0.05):
    std = np.full((60, 7), base)
    for d in dims:
        std[:, d] = np.where(S < 0.5, first, second)
    return std


def test_complementary_variances_are_compatible():
    a = kmp_with_std(profile(0.002, 0.08))
    b = kmp_with_std(profile(0.08, 0.002))
    rep = compatibility(a, b)
    assert rep.compatible and bool(rep)
    owners = [r.owner for r in rep.regions]
    assert owners[0] == "a" and owners[-1] == "b" and "conflict" not in owners
    assert owners in (["a", "b"], ["a", "transit", "b"])  # the crossing is a hand-over
    assert rep.fraction("a") == pytest.approx(0.5, abs=0.08)
    assert rep.fraction("b") == pytest.approx(0.5, abs=0.08)
    assert rep.regions[0].start == 0.0 and rep.regions[-1].end == 1.0
    # worst margin by hand: over dominated samples, smallest winning std gap minus tau
    gaps = []
    for i, who in enumerate(rep.owner):
        if who in ("a", "b"):
            diff = rep.std_b[i] - rep.std_a[i] if who == "a" else rep.std_a[i] - rep.std_b[i]
            gaps.append(diff[diff > rep.tau].min() - rep.tau)
    assert rep.worst_margin == pytest.approx(min(gaps), abs=1e-15)
    assert rep.worst_margin > 0
    assert "regions a 0.00" in rep.reason


def test_uniformly_high_variances_are_rejected():
    rep = compatibility(kmp_with_std(np.full((60, 7), 0.08)), kmp_with_std(np.full((60, 7), 0.085)))
    assert not rep.compatible
    assert rep.fraction("none") == 1.0 and np.isnan(rep.worst_margin)
    assert "never dominates" in rep.reason


def test_uniformly_low_variances_are_rejected():
    rep = compatibility(
        kmp_with_std(np.full((60, 7), 0.002)), kmp_with_std(np.full((60, 7), 0.003))
    )
    assert not rep.compatible and rep.fraction("none") == 1.0
    assert [r.owner for r in rep.regions] == ["none"]


def test_dimension_wise_conflict_is_rejected():
    std_a = np.full((60, 7), 0.05)
    std_b = np.full((60, 7), 0.05)
    std_a[:, 0], std_b[:, 0] = 0.002, 0.08  # a is certain in x
    std_a[:, 1], std_b[:, 1] = 0.08, 0.002  # b is certain in y
    rep = compatibility(kmp_with_std(std_a), kmp_with_std(std_b))
    assert not rep.compatible and rep.fraction("conflict") == 1.0
    assert "disagree" in rep.reason
    # tolerated only if explicitly allowed (then nobody dominates)
    assert not compatibility(kmp_with_std(std_a), kmp_with_std(std_b), max_conflict=1.0).compatible


def test_ties_do_not_decide_and_the_gripper_is_ignored_by_default():
    std_a = profile(0.002, 0.08, dims=[0])  # only x differs; other dims tie
    std_b = profile(0.08, 0.002, dims=[0])
    std_a[:, 6], std_b[:, 6] = 0.001, 0.09  # the gripper would make a win everywhere
    rep = compatibility(kmp_with_std(std_a), kmp_with_std(std_b))
    assert rep.compatible and rep.dims == (0, 1, 2, 3, 4, 5)
    with_gripper = compatibility(kmp_with_std(std_a), kmp_with_std(std_b), dims=range(7))
    assert not with_gripper.compatible and with_gripper.fraction("conflict") > 0.4


def test_tau_and_max_none_decide_borderline_cases():
    a = kmp_with_std(profile(0.002, 0.018))
    b = kmp_with_std(profile(0.018, 0.002))
    assert compatibility(a, b, tau=0.01).compatible
    assert not compatibility(a, b, tau=0.02).compatible  # gap 0.016 < tau: all ties
    mostly_tied = compatibility(
        kmp_with_std(profile(0.002, 0.05, base=0.05)), kmp_with_std(np.full((60, 7), 0.05))
    )
    assert not mostly_tied.compatible  # b never dominates


def test_too_much_undominated_phase_is_rejected():
    std_a = np.full((60, 7), 0.05)
    std_b = np.full((60, 7), 0.05)
    std_a[S < 0.3] = 0.002
    std_b[S > 0.7] = 0.002
    a, b = kmp_with_std(std_a), kmp_with_std(std_b)
    rep = compatibility(a, b)
    assert rep.fraction("none") > 0.3 and not rep.compatible and "no KMP dominates" in rep.reason
    assert compatibility(a, b, max_none=0.5).compatible


def test_transit_runs_are_short_loose_or_hand_over_stretches_only():
    """Leaving the start pose (both loose) and a short hand-over are transit; the same
    disagreement inside a governed stretch, or a long undominated stretch, is judged as usual."""
    std_a = np.full((60, 7), 0.002)
    std_b = np.full((60, 7), 0.002)
    early, late = S < 0.08, S > 0.5
    std_a[early, 0], std_b[early, 0] = 0.05, 0.08   # both loose at the start; a wins x
    std_a[early, 2], std_b[early, 2] = 0.05, 0.02   # ... and b wins z: a conflict
    std_a[~early & ~late, :] = 0.002                # a governs the middle
    std_b[~early & ~late, :] = 0.08
    std_a[late, :], std_b[late, :] = 0.08, 0.002    # b governs the end
    rep = compatibility(kmp_with_std(std_a), kmp_with_std(std_b))
    assert rep.compatible, rep.reason
    assert rep.owner[0] == "transit" and rep.fraction("conflict") == 0.0
    assert not compatibility(kmp_with_std(std_a), kmp_with_std(std_b), max_transit=0).compatible
    # the same start conflict lasting 40 % of the phase is too long to be a transit
    long_a, long_b = std_a.copy(), std_b.copy()
    first = S < 0.4
    long_a[first, 0], long_b[first, 0] = 0.05, 0.08
    long_a[first, 2], long_b[first, 2] = 0.05, 0.02
    long_a[first, 1:2], long_b[first, 1:2] = 0.05, 0.05
    assert not compatibility(kmp_with_std(long_a), kmp_with_std(long_b)).compatible


def test_one_kmp_may_govern_orientation_while_the_other_governs_position():
    """A place keeps the yaw the object was grasped with (the object frame is certain about the
    orientation) while the target frame is certain about the position: no conflict. The same
    split inside one block (x against y) stays a conflict (see the test above)."""
    std_a = profile(0.002, 0.08)
    std_b = profile(0.08, 0.002)
    late = S >= 0.5
    std_a[late, 3:6], std_b[late, 3:6] = 0.002, 0.08   # a keeps the orientation at the end
    rep = compatibility(kmp_with_std(std_a), kmp_with_std(std_b))
    assert rep.compatible, rep.reason
    assert rep.fraction("conflict") == 0.0
    assert rep.owner[-1] == "b"  # the position block names the owner
    std_a[late, 2], std_b[late, 2] = 0.002, 0.08        # ... but a also wins z: a conflict
    assert not compatibility(kmp_with_std(std_a), kmp_with_std(std_b)).compatible


def test_literal_eq1_needs_every_dimension_and_every_sample():
    from core.tpkmp.compatibility import eq1_literal

    # a dominates the first half in every pose dimension, b the second: Eq. 1 holds as written
    # except at the crossing, where neither is lower by tau (the literal rule allows no gap)
    a, b = kmp_with_std(profile(0.002, 0.08)), kmp_with_std(profile(0.08, 0.002))
    lit = eq1_literal(a, b)
    assert lit.dominated["a"] == pytest.approx(0.5, abs=0.08)
    assert lit.dominated["none"] > 0 and not lit.compatible  # the crossing is undominated
    assert compatibility(a, b).compatible  # CLASP's rule calls the crossing a hand-over
    # a ties in one dimension (the height both frames know): CLASP's rule lets a dominate the
    # block, the literal rule does not
    std_a = profile(0.002, 0.08)
    std_b = profile(0.08, 0.002)
    std_a[:, 2] = std_b[:, 2] = 0.002
    lit = eq1_literal(kmp_with_std(std_a), kmp_with_std(std_b))
    assert lit.dominated["a"] == 0.0 and lit.dominated["b"] == 0.0 and not lit.compatible
    assert lit.to_dict()["reason"].startswith("100% of the phase")
