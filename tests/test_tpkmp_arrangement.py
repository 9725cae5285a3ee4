"""Extrapolation-aware fusion: nothing changes inside the demonstrated arrangement; beyond it,
the loose frame stops pulling the certain one's goal (numbers on synthetic pick-and-place)."""

import numpy as np
import pytest

from core.tpkmp import TPKMP, Frame
from core.tpkmp.arrangement import LOOSE, inflation, looseness, relative_arrangement
from core.tpkmp.synthetic import pick_place_demos

PLACE = 0.97  # the release: the target frame governs


@pytest.fixture(scope="module")
def demos():
    # frames placed within +-3 cm across the demos, 4 mm of hand noise: as narrow as a person's
    return pick_place_demos(4, seed=2, spread=0.03, noise=0.004)


@pytest.fixture(scope="module")
def models(demos):
    return TPKMP.fit(demos), TPKMP.fit(demos, extrapolation=True)


def _frames(dx: float) -> dict[str, Frame]:
    yaw = 0.3
    return {"object": Frame([0.5 - dx, -0.2 + 0.3 * dx, 0.02], [0, 0, 0, 1]),
            "target": Frame([0.5 + 0.3 * dx, 0.25 + dx, 0.02],
                            [0, 0, np.sin(yaw / 2), np.cos(yaw / 2)])}


def _place_error(model, frames) -> float:
    goal = frames["target"].position + frames["target"].rotation @ np.array([0.0, 0.0, 0.03])
    return float(np.linalg.norm(model.predict(frames, np.array([PLACE])).position[0] - goal))


def test_inside_the_demonstrated_arrangement_the_prediction_is_the_plain_product(demos, models):
    plain, ext = models
    for d in demos:
        assert set(inflation(ext.hyper["arrangement"], d.frames, ext.frame_names).values()) == {1.0}
        a, b = plain.predict(d.frames, 300), ext.predict(d.frames, 300)
        assert np.array_equal(a.position, b.position)
        assert np.array_equal(a.covariance, b.covariance)


def test_beyond_it_the_goal_no_longer_drifts_with_the_distance(models):
    plain, ext = models
    far = _frames(0.6)
    alpha = inflation(ext.hyper["arrangement"], far, ext.frame_names)
    assert alpha["object"] > 10 and alpha["target"] > 5
    # the plain product's release drifts with how far the frames are moved (the object frame is
    # "certain" to ~2 cm of a pose 60 cm off); the extrapolation-aware one stays put
    errs_plain = [_place_error(plain, _frames(dx)) for dx in (0.0, 0.3, 0.6)]
    errs_ext = [_place_error(ext, _frames(dx)) for dx in (0.0, 0.3, 0.6)]
    assert errs_plain[2] > 2.5 * errs_plain[0] and errs_plain[2] > 0.001
    assert max(errs_ext) < 0.0005
    assert errs_ext[2] < 0.3 * errs_plain[2]


def test_equivariance_under_a_world_transform_is_kept():
    world = Frame([0.1, -0.3, 0.05], [0, 0, np.sin(0.4), np.cos(0.4)])
    a = TPKMP.fit(pick_place_demos(4, seed=2, spread=0.03), extrapolation=True)
    b = TPKMP.fit(pick_place_demos(4, seed=2, spread=0.03, world=world), extrapolation=True)
    frames = _frames(0.4)
    pa = a.predict(frames, 200).position
    pb = b.predict({n: world.compose(f) for n, f in frames.items()}, 200).position
    assert np.abs(pa @ world.rotation.T + world.position - pb).max() < 1e-6


def test_arrangement_and_looseness_by_hand():
    p = Frame([0.0, 0.0, 0.0], [0, 0, np.sin(np.pi / 4), np.cos(np.pi / 4)])  # yaw 90 deg
    q = Frame([0.0, 1.0, 0.0], [0, 0, 0, 1])
    r = relative_arrangement(p, q)
    assert r[:3] == pytest.approx([1.0, 0.0, 0.0])  # +y of the world is p's +x
    assert r[3:] == pytest.approx([0.0, -0.1])  # q is turned -90 deg relative to p
    cov = np.zeros((3, 7, 7))
    for k, sd in enumerate((LOOSE[0], np.sqrt(LOOSE[0] * LOOSE[1]), LOOSE[1] * 2)):
        cov[k, :3, :3] = np.eye(3) * sd**2
    assert looseness(cov) == pytest.approx([0.0, 0.5, 1.0])


@pytest.mark.parametrize("seed", [3, 9])
def test_from_two_demos_the_governing_frame_keeps_the_hand_where_the_other_moved_far(seed):
    """Two demonstrations vary the arrangement along one direction only; the target moved 32 cm
    across it leaves the object frame (loose at the place) a few millimetres sure there after
    the multiplicative inflation, and the plain product is pulled off the frame that governs.
    With the displacement term the hand stays on each governing frame's own prediction."""
    from core.tpkmp.arrangement import displacement

    demos = pick_place_demos(2, seed=seed)
    plain = TPKMP.fit(demos, extrapolation=True)
    moved = TPKMP.fit(demos, extrapolation=True, displacement=True)
    obj, tgt = demos[0].frames["object"], demos[0].frames["target"]
    frames = {"object": obj, "target": Frame(tgt.position + [-0.1, 0.3, 0.0], tgt.quaternion)}
    d = displacement(moved.hyper["arrangement"], frames, moved.frame_names)
    stood = np.asarray(moved.hyper["arrangement"]["object|target"]["mean"][:3])
    now = obj.rotation.T @ (frames["target"].position - obj.position)
    assert d["object"] == pytest.approx(np.linalg.norm(now - stood))  # the target, seen from
    assert d["object"] > 0.25  # the object's frame, stands 25 cm or more from where it stood
    phase = np.linspace(0.0, 1.0, 101)
    worst = {}
    for key, model in (("plain", plain), ("moved", moved)):
        fused, local = model.predict(frames, phase).position, model.predict_locals(frames, phase)
        worst[key] = 0.0
        for name in model.frame_names:
            mean, cov = local[name]
            governs = np.trace(cov[:, :3, :3], axis1=1, axis2=2) / 3 < 0.005**2
            off = np.linalg.norm(fused - mean[:, :3], axis=1)[governs]
            worst[key] = max(worst[key], off.max(initial=0.0))
    assert worst["plain"] > 0.0007
    assert worst["moved"] < 0.0002
    inside = {"object": obj, "target": tgt}  # within the demonstrated arrangement: unchanged
    np.testing.assert_allclose(moved.predict(inside, phase).position,
                               plain.predict(inside, phase).position)


def test_remoteness_by_hand():
    from core.tpkmp.arrangement import remoteness

    near = np.array([[0.04, 0.0, 0.0], [0.4, 0.0, 0.0], [0.1, 0.0, 0.0], [0.1, 0.0, 0.0]])
    far = np.array([[0.0, 0.6, 0.0], [0.0, 0.1, 0.0], [0.0, 0.1, 0.0], [0.0, 0.0, 0.3]])
    mu = remoteness({"a": near, "b": far}, 4.0)
    assert mu["a"] == pytest.approx([0.0, 1.0, 0.0, 0.0])  # nearest, 4x, as near, nearest
    # 15x (clipped), nearest, as near, 3x: log2(2 * 3 / 4) = 0.585
    assert mu["b"] == pytest.approx([1.0, 0.0, 0.0, np.log2(1.5)])


def test_from_two_alike_arrangements_the_far_frame_does_not_move_the_grasp():
    """Two demonstrations that put the target in about the same place relative to the object
    leave the target frame as sure of the grasp as the object frame (both a few millimetres),
    so it is not loose and the displacement term does not touch it: with the target moved
    30 cm the plain product closed the fingers 5 cm off the object. The target stands 40 cm
    from the hand at the grasp, the object 0: with ``remoteness`` the grasp is the object
    frame's; inside the demonstrated arrangement nothing changes."""
    demos = pick_place_demos(2, seed=9, spread=0.01)
    plain = TPKMP.fit(demos, extrapolation=True, displacement=True)
    remote = TPKMP.fit(demos, extrapolation=True, displacement=True, remoteness=4.0)
    obj, tgt = demos[0].frames["object"], demos[0].frames["target"]
    phase = np.linspace(0.0, 1.0, 201)
    for shift in ([-0.1, 0.3, 0.0], [0.25, 0.0, 0.0]):
        frames = {"object": obj, "target": Frame(tgt.position + shift, tgt.quaternion)}
        err = {}
        for key, model in (("plain", plain), ("remote", remote)):
            fused, local = model.predict(frames, phase), model.predict_locals(frames, phase)
            k = int(np.argmax(fused.gripper < 0.04))  # the fingers close
            err[key] = np.linalg.norm(fused.position[k] - local["object"][0][k, :3])
            sd = np.sqrt(np.diag(local["target"][1][k, :3, :3]).mean())
            assert (sd < 0.01) == (key == "plain")  # the target frame "certain" at the grasp
        assert err["plain"] > 0.04
        assert err["remote"] < 0.0002
    inside = {"object": obj, "target": tgt}
    np.testing.assert_allclose(remote.predict(inside, phase).position,
                               plain.predict(inside, phase).position)


def test_remoteness_is_dropped_by_a_composition_and_is_bounded():
    from core.tpkmp.composition import compose
    from core.tpkmp.serial import validate_hyper

    composed = compose([(TPKMP.fit(pick_place_demos(3, seed=1), extrapolation=True,
                                   displacement=True, remoteness=4.0), "object"),
                        (TPKMP.fit(pick_place_demos(3, seed=2)), "target")])
    assert "remoteness" not in composed.hyper  # governance decides there
    for ok in (None, 3.0):
        validate_hyper({"remoteness": ok}, "model.hyper")
    for bad in (1.0, 0.5, -3.0, "3", True):
        with pytest.raises(ValueError, match="remoteness"):
            validate_hyper({"remoteness": bad}, "model.hyper")
