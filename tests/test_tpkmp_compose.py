"""Composition of skills from one local KMP of each."""

import numpy as np
import pytest
import yaml

from core.tpkmp import KMP, TPKMP, Frame, compose
from core.tpkmp.poses import quat_exp

S = np.linspace(0, 1, 60)
IDENTITY = np.array([0.0, 0.0, 0.0, 1.0])


def local_kmp(low_first: bool, offset: float) -> KMP:
    """Precise (2 mm) in one half of the phase, vague (8 cm) in the other."""
    std = np.where((S < 0.5) == low_first, 0.002, 0.08)
    mu = np.column_stack(
        [
            offset + 0.3 * S,
            np.sin(np.pi * S) * 0.1,
            0.2 - 0.1 * S,
            0.05 * S,
            -0.02 * S,
            0.3 * S,
            0.08 - 0.06 * S,
        ]
    )
    sigma = np.eye(7)[None] * std[:, None, None] ** 2
    return KMP.from_reference(S, mu, sigma, length_scale=0.03).calibrated()


def skill(name: str, low_first: bool, offset: float) -> TPKMP:
    kmps = {name: local_kmp(low_first, offset), "spare": local_kmp(not low_first, -offset)}
    return TPKMP([name, "spare"], kmps, {name: IDENTITY, "spare": IDENTITY}, 8.0, {})


FRAMES = {
    "object": Frame([0.5, -0.2, 0.02], quat_exp(np.array([0.0, 0.0, 0.4]))),
    "target": Frame([0.4, 0.3, 0.05], quat_exp(np.array([0.0, 0.0, -0.9]))),
}


def test_composed_skill_follows_each_source_where_it_dominates():
    pick, place = skill("object", True, 0.0), skill("target", False, 0.1)
    pick.duration = 6.0
    model = compose([(pick, "object"), (place, "target")])
    assert model.frame_names == ["object", "target"] and model.duration == 7.0
    rep = model.composition_report
    assert rep.compatible and rep.regions[0].owner == "a"
    phase = rep.phase
    traj = model.predict(FRAMES, phase)
    spare = {"spare": Frame.identity()}
    want_a = pick.predict_locals({**FRAMES, **spare}, phase)["object"][0]
    want_b = place.predict_locals({**FRAMES, **spare}, phase)["target"][0]
    for who, want, ratio in (
        ("a", want_a, rep.std_b / rep.std_a),
        ("b", want_b, rep.std_a / rep.std_b),
    ):
        # dominated, and clearly: the other source is at least 20x less certain in every dim
        rows = (rep.owner == who) & (ratio.min(axis=1) > 20)
        assert rows.sum() > 0.35 * len(phase)
        assert np.abs(traj.position[rows] - want[rows, :3]).max() < 1e-3
        assert np.abs(traj.gripper[rows] - want[rows, 6]).max() < 1e-3


def test_composed_skill_serialises_and_composes_again():
    pick, place = skill("object", True, 0.0), skill("object", False, 0.1)
    model = compose([(pick, "object"), (place, "object")])
    assert model.frame_names == ["object", "object_2"]
    frames = {"object": FRAMES["object"], "object_2": FRAMES["target"]}
    back = TPKMP.from_dict(yaml.safe_load(yaml.safe_dump(model.to_dict())))
    a, b = model.predict(frames, 50), back.predict(frames, 50)
    assert np.abs(a.position - b.position).max() <= 1e-12
    assert np.abs(a.covariance - b.covariance).max() <= 1e-12
    again = compose([(back, "object_2"), (skill("shelf", True, 0.2), "shelf")], names=["x", "y"])
    assert again.frame_names == ["x", "y"] and again.composition_report.compatible
    three = compose([(model, "object"), (model, "object_2"), (pick, "spare")])
    assert three.frame_names == ["object", "object_2", "spare"]
    assert [(i, j) for i, j, _ in three.composition_report] == [
        ("object", "object_2"),
        ("object", "spare"),
        ("object_2", "spare"),
    ]
    assert three.predict({**frames, "spare": FRAMES["object"]}, 20).position.shape == (20, 3)


def test_compose_reports_but_never_refuses_an_incompatible_pair():
    pick = skill("object", True, 0.0)
    model = compose([(pick, "object"), (pick, "object")])  # same variances everywhere
    assert not model.composition_report.compatible
    assert model.predict({"object": FRAMES["object"], "object_2": FRAMES["target"]}, 10)
    with pytest.raises(ValueError, match="two or more"):
        compose([(pick, "object")])
    with pytest.raises(ValueError, match="names"):
        compose([(pick, "object"), (pick, "spare")], names=["a", "a"])
    with pytest.raises(KeyError, match="shelf"):
        compose([(pick, "object"), (pick, "shelf")])
