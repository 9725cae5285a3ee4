"""Splits, intervals, novel layouts and the literal Eq. 1: the numbers the report rests on."""

import math

import numpy as np
import pytest

from core.evaluation.splits import derive_seed, wilson
from core.evaluation.workspace import (
    NOVEL_DISTANCE,
    REGION,
    DemoPose,
    nearest_demo,
    sample_layout,
)


def test_dev_and_test_never_share_a_seed():
    dev = {derive_seed("dev", b, s, k) for b in range(3) for s in range(6) for k in range(60)}
    test = {derive_seed("test", b, s, k) for b in range(3) for s in range(6) for k in range(60)}
    assert len(dev) == len(test) == 3 * 6 * 60  # no collisions within a split either
    assert not dev & test
    assert derive_seed("test", 1, 2, 3) == derive_seed("test", 1, 2, 3)  # reproducible
    with pytest.raises(ValueError, match="unknown split"):
        derive_seed("train", 0)


@pytest.mark.parametrize(("k", "n", "expected"), [
    (0, 10, (0.0, 27.8)), (10, 10, (72.2, 100.0)), (5, 10, (23.7, 76.3)),
    (40, 44, (78.8, 96.4)), (0, 0, (0.0, 100.0))])
def test_wilson_interval_matches_the_closed_form(k, n, expected):
    assert wilson(k, n) == pytest.approx(expected, abs=0.05)


def test_novel_layouts_keep_away_from_every_demonstration_and_record_the_distance():
    demos = {"cracker_box": [DemoPose(0.46, -0.16, -0.8), DemoPose(0.50, -0.12, -0.6)],
             "master_chef_can": [DemoPose(0.50, 0.16, 0.0), DemoPose(0.53, 0.12, 0.0)]}
    rng = np.random.default_rng(0)
    near = []
    for k in range(40):
        lay = sample_layout(rng, list(demos), demos, novel=k % 2 == 0)
        for label, (x, y, _yaw) in lay.poses.items():
            assert REGION["x"][0] <= x <= REGION["x"][1]
            assert REGION["radius"][0] <= math.hypot(x, y) <= REGION["radius"][1]
            mm, _deg = lay.nearest[label]
            true = min(math.hypot(x - d.x, y - d.y) for d in demos[label]) * 1000
            assert mm == pytest.approx(true)
            if lay.novel:
                assert mm >= NOVEL_DISTANCE * 1000
            else:
                near.append(mm)
        (xa, ya, _), (xb, yb, _) = lay.poses.values()
        assert math.hypot(xa - xb, ya - yb) > 0.15  # footprints and a hand's room apart
    assert min(near) < NOVEL_DISTANCE * 1000  # the other half may land anywhere


def test_yaw_distance_respects_the_symmetry():
    demos = [DemoPose(0.5, 0.0, 0.0)]
    assert nearest_demo("cracker_box", 0.5, 0.0, math.pi, demos)[1] == pytest.approx(0.0)
    assert nearest_demo("cracker_box", 0.5, 0.0, math.pi / 2, demos)[1] == pytest.approx(90.0)
    assert nearest_demo("master_chef_can", 0.5, 0.0, 2.0, demos)[1] == 0.0
    assert nearest_demo("apple", 0.5, 0.0, 0.0, []) == (None, None)


def test_trials_take_one_size_or_sizes_per_suite():
    import argparse

    from core.evaluation.cli import _trials

    assert _trials("7") == 7
    assert _trials("pose=10,user=5") == {"pose": 10, "user": 5}
    with pytest.raises(argparse.ArgumentTypeError, match="names among"):
        _trials("poses=10")
    with pytest.raises(argparse.ArgumentTypeError):
        _trials("pose=ten")


def test_clean_turns_randomized_appearance_off_for_the_run(monkeypatch, tmp_path):
    from clasp_tui.cli import main
    from core.robot.appearance import ENVIRONMENT, default_appearance

    monkeypatch.setenv(ENVIRONMENT, "randomized")  # restored (unset) after the test
    assert default_appearance() == "randomized"
    assert main(["run", str(tmp_path / "absent.txt"), "--library", str(tmp_path / "lib")]) == 2
    assert default_appearance() == "randomized"
    assert main(["run", str(tmp_path / "absent.txt"), "--clean",
                 "--library", str(tmp_path / "lib")]) == 2  # the file is missing: exit 2
    assert default_appearance() == "clean"
