"""Composition of skills from one local KMP of each."""

import numpy as np
import pytest
import yaml

from core.tpkmp import KMP, TPKMP, Frame, compose
from core.tpkmp.poses import quat_exp, quat_log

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
    assert set(again.hyper["governance"]["weights"]) == {"x", "y"}  # not the source's
    three = compose([(model, "object"), (model, "object_2"), (pick, "spare")])
    assert three.frame_names == ["object", "object_2", "spare"]
    assert "governance" not in three.hyper  # two parts only; the source's is dropped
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


def tied_height_skill(name: str, low_first: bool, height: float) -> TPKMP:
    """Like :func:`skill`, but certain (2 mm) about the height in the whole phase, at its own
    ``height``: the table fixes every height in every frame."""
    kmp = local_kmp(low_first, 0.0)
    std = np.sqrt(np.diagonal(kmp.sigma, axis1=1, axis2=2)).copy()
    std[:, 2] = 0.002
    mu = kmp.mu.copy()
    mu[:, 2] = height
    sigma = np.eye(7)[None] * std[:, :, None] ** 2
    local = KMP.from_reference(kmp.s, mu, sigma, length_scale=0.03).calibrated()
    return TPKMP([name], {name: local}, {name: IDENTITY}, 8.0, {})


def test_a_tied_dimension_follows_the_kmp_that_governs_its_block():
    pick, place = tied_height_skill("object", True, 0.10), tied_height_skill("target", False, 0.16)
    level = {n: Frame([*FRAMES[n].position[:2], 0.0], FRAMES[n].quaternion) for n in FRAMES}
    plain = compose([(pick, "object"), (place, "target")], govern=False)
    governed = compose([(pick, "object"), (place, "target")])
    rep = governed.composition_report
    assert rep.compatible  # the height ties everywhere: Eq. 1 alone does not object
    # the regions meet at s = 0.5 without a transit: a cross-fade of about +-0.1 there
    a_rows = (rep.owner == "a") & (rep.phase < 0.38)
    b_rows = (rep.owner == "b") & (rep.phase > 0.62)
    assert a_rows.sum() > 0.3 * len(rep.phase) and b_rows.sum() > 0.3 * len(rep.phase)
    z_plain = plain.predict(level, rep.phase).position[:, 2]
    z = governed.predict(level, rep.phase).position[:, 2]
    # the plain product of two equally certain heights is their average (closed form) ...
    assert np.abs(z_plain[a_rows | b_rows] - 0.13).max() < 2e-3
    # ... governance gives each region the height of the KMP that dominates its block
    assert np.abs(z[a_rows] - 0.10).max() < 1e-3 and np.abs(z[b_rows] - 0.16).max() < 1e-3
    # and hands over as a cross-fade: no step between samples (0.005 phase) above 10 % of the
    # height difference (a switch would be one step of 100 %)
    assert np.abs(np.diff(z)).max() < 0.1 * 0.06
    back = TPKMP.from_dict(yaml.safe_load(yaml.safe_dump(governed.to_dict())))
    assert np.abs(back.predict(level, rep.phase).position - governed.predict(
        level, rep.phase).position).max() < 1e-12


def test_the_grasping_part_turns_the_hand_where_it_governs_the_position():
    pick = skill("object", True, 0.0)
    place = skill("target", False, 0.1)
    sure = place.local("target")  # certain of its turn over the whole phase, as a hand yaw
    sigma = sure.sigma.copy()     # that is world-fixed for a round object is
    sigma[:, 3:6, 3:6] = np.eye(3) * 0.002**2
    place.kmps["target"] = KMP.from_reference(sure.s, sure.mu, sigma,
                                              length_scale=0.03).calibrated()
    spare = {"spare": Frame.identity()}
    plain = compose([(pick, "object"), (place, "target")], govern=False)
    governed = compose([(pick, "object"), (place, "target")])
    rep = governed.composition_report
    rows = (rep.owner == "a") & (rep.phase < 0.38)  # clear of the cross-fade at s = 0.5
    assert rows.sum() > 0.3 * len(rep.phase)
    want = pick.predict_locals({**FRAMES, **spare}, rep.phase)["object"][0][rows, 3:6]
    other = place.predict_locals({**FRAMES, **spare}, rep.phase)["target"][0][rows, 3:6]
    assert np.linalg.norm(want - other, axis=1).min() > 1.0  # the frames' yaws differ by 1.3 rad

    def rotvec(model):
        return np.array([quat_log(q) for q in model.predict(FRAMES, rep.phase).quaternion[rows]])

    # the plain product turns the hand half-way between the two skills' yaws; governed, the
    # hand has the grasping skill's turn (to 0.01 rad)
    assert np.linalg.norm(rotvec(plain) - want, axis=1).max() > 0.4
    assert np.linalg.norm(rotvec(governed) - want, axis=1).max() < 0.01
