"""TP-KMP: fitting, equivariance, product of Gaussians, single-frame reduction, serialisation."""

import copy

import numpy as np
import pytest
import yaml

from core.tpkmp import DEFAULTS, KMP, TPKMP, Demonstration, Frame
from core.tpkmp.alignment import align_indices
from core.tpkmp.fusion import fuse_gaussians
from core.tpkmp.gmm import GMM
from core.tpkmp.poses import (
    continuous,
    left_jacobian,
    quat_conjugate,
    quat_exp,
    quat_log,
    quat_mean,
    quat_multiply,
    quat_to_matrix,
)
from core.tpkmp.synthetic import pick_place_demos, random_frame

WORLD = Frame([0.3, -1.2, 0.7], quat_exp(np.array([0.9, -1.4, 0.5])))


@pytest.fixture(scope="module")
def demos():
    return pick_place_demos(4, seed=2)


@pytest.fixture(scope="module")
def model(demos):
    return TPKMP.fit(demos)


def rotation_error(a, b):
    return np.linalg.norm(quat_log(quat_multiply(quat_conjugate(a), b)), axis=-1)


def test_fit_stores_names_duration_and_generalises_to_new_frames(model, demos):
    assert model.frame_names == ["object", "target"]
    assert model.duration == pytest.approx(np.mean([d.duration for d in demos]))
    assert model.hyper["n_reference"] == 100 and model.local("object").n_reference == 100
    rng = np.random.default_rng(11)
    for _ in range(3):
        frames = {
            "object": random_frame(rng, (0.5, -0.2, 0.02)),
            "target": random_frame(rng, (0.5, 0.25, 0.02)),
        }
        traj = model.predict(frames, 501)
        assert traj.position.shape == (501, 3) and traj.covariance.shape == (501, 7, 7)
        dist = np.linalg.norm(traj.position - frames["object"].position, axis=1)
        grasp = int(np.argmin(dist))
        assert dist[grasp] < 0.003
        # the gripper closes right there (keyframes: reach at 0.45, closed at 0.52 of the demo)
        closing = np.flatnonzero(traj.gripper < 0.05)[0]
        assert abs(traj.phase[closing] - traj.phase[grasp]) < 0.05
        goal = frames["target"].position + np.array([0, 0, 0.03])
        assert np.linalg.norm(traj.position - goal, axis=1).min() < 0.003
        # gripper closed while carrying, open at the end
        carry = (traj.phase > 0.6) & (traj.phase < 0.9)
        assert np.all(np.abs(traj.gripper[carry] - 0.02) < 0.004)
        assert traj.gripper[-1] > 0.06 and traj.gripper[0] > 0.075
        # orientation: gripper down with the object's yaw at the grasp
        _, want = frames["object"].to_world(np.zeros(3), np.array([1.0, 0, 0, 0]))
        assert rotation_error(traj.quaternion[grasp], want) < 0.03
        assert np.all(np.sum(traj.quaternion[1:] * traj.quaternion[:-1], axis=1) > 0)
        assert np.all(np.linalg.eigvalsh(traj.covariance) > 0)
        # more certain at the grasp than at the (world-defined) start
        assert traj.std[grasp, :3].max() < 0.02
        assert traj.std[grasp, :2].max() < 0.4 * traj.std[0, :2].min()


def test_missing_frame_is_a_clear_key_error(model):
    with pytest.raises(KeyError, match="target"):
        model.predict({"object": Frame.identity()}, 10)
    with pytest.raises(KeyError, match="shelf"):
        model.local("shelf")
    with pytest.raises(KeyError, match="tgt"):
        TPKMP.fit(pick_place_demos(2), frames=["object", "tgt"])


def test_predictions_are_equivariant_under_a_world_transform(model, demos):
    moved = TPKMP.fit(pick_place_demos(4, seed=2, world=WORLD))
    frames = {n: f for n, f in demos[1].frames.items()}
    a = model.predict(frames, 400)
    b = moved.predict({n: WORLD @ f for n, f in frames.items()}, 400)
    assert np.abs(a.position @ WORLD.rotation.T + WORLD.position - b.position).max() < 1e-6
    assert rotation_error(quat_multiply(WORLD.quaternion, a.quaternion), b.quaternion).max() < 1e-6
    g = np.eye(7)
    g[:3, :3] = g[3:6, 3:6] = WORLD.rotation
    assert np.abs(g @ a.covariance @ g.T - b.covariance).max() < 1e-9
    np.testing.assert_allclose(a.gripper, b.gripper, atol=1e-9)


def test_product_of_gaussians_matches_closed_form():
    rng = np.random.default_rng(5)
    for p in (2, 3):
        # scalar case: precision-weighted average
        mu, var = rng.normal(size=(p, 1, 1)), rng.uniform(0.1, 2, (p, 1, 1, 1))
        m, c = fuse_gaussians(mu, var)
        prec = 1 / var[:, 0, 0, 0]
        assert c[0, 0, 0] == pytest.approx(1 / prec.sum(), rel=1e-12)
        assert m[0, 0] == pytest.approx((prec * mu[:, 0, 0]).sum() / prec.sum(), rel=1e-12)
        # full covariances, batch of 4
        a = rng.normal(size=(p, 4, 7, 7))
        covs = a @ np.swapaxes(a, -1, -2) + 0.1 * np.eye(7)
        means = rng.normal(size=(p, 4, 7))
        m, c = fuse_gaussians(means, covs)
        for t in range(4):
            info = sum(np.linalg.inv(covs[i, t]) for i in range(p))
            want_c = np.linalg.inv(info)
            want_m = want_c @ sum(np.linalg.inv(covs[i, t]) @ means[i, t] for i in range(p))
            np.testing.assert_allclose(c[t], want_c, atol=1e-10)
            np.testing.assert_allclose(m[t], want_m, atol=1e-10)


def translated_demos(n_frames, seed=0):
    """Demos with a constant identity orientation and translation-only frames."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(3):
        offsets = {f"f{i}": rng.uniform(-0.2, 0.2, 3) for i in range(n_frames)}
        t = np.linspace(0, 8, 801)
        u = t / 8
        path = np.column_stack([np.sin(np.pi * u), u, 0.2 * u**2])
        pos = (
            sum(
                (1 - abs(u - i / max(n_frames - 1, 1)))[:, None] * offsets[f"f{i}"]
                for i in range(n_frames)
            )
            + path
            + rng.normal(0, 1e-3, (801, 3))
        )
        quat = np.tile([0.0, 0.0, 0.0, 1.0], (801, 1))
        frames = {n: Frame(o, [0, 0, 0, 1]) for n, o in offsets.items()}
        out.append(Demonstration(t, pos, quat, 0.08 - 0.06 * u, frames))
    return out


@pytest.mark.parametrize("n_frames", [2, 3])
def test_fused_prediction_is_the_product_of_the_local_gaussians(n_frames):
    model = TPKMP.fit(translated_demos(n_frames), gmm_samples=100)
    frames = {f"f{i}": Frame([0.1 * i, -0.05, 0.02 * i], [0, 0, 0, 1]) for i in range(n_frames)}
    local = model.predict_locals(frames, 50)
    means = np.stack([local[n][0] for n in model.frame_names])
    covs = np.stack([local[n][1] for n in model.frame_names])
    info = np.linalg.inv(covs)
    want_cov = np.linalg.inv(info.sum(axis=0))
    want_mean = np.einsum("tij,tj->ti", want_cov, np.einsum("ptij,ptj->ti", info, means))
    traj = model.predict(frames, 50)
    assert np.abs(traj.position - want_mean[:, :3]).max() < 1e-9
    assert np.abs(traj.gripper - want_mean[:, 6]).max() < 1e-9
    assert np.abs(traj.covariance - want_cov).max() < 1e-9 * np.abs(want_cov).max()
    # the fused covariance is tighter than every local one
    for n in model.frame_names:
        assert np.all(
            np.trace(traj.covariance, axis1=1, axis2=2) < np.trace(local[n][1], axis1=1, axis2=2)
        )


def test_single_identity_frame_equals_plain_kmp_on_the_same_data():
    demos = [
        Demonstration(d.time, d.position, d.quaternion, d.gripper, {"world": Frame.identity()})
        for d in pick_place_demos(3, seed=4)
    ]
    model = TPKMP.fit(demos, gmm_samples=150)
    # the plain pipeline by hand: align, log map about the mean orientation, GMM, GMR, KMP
    ref, idx = align_indices(
        [
            np.column_stack([np.linalg.norm(d.position, axis=1), d.position[:, 2], d.gripper])
            for d in demos
        ]
    )
    grid = np.linspace(0, len(idx[ref]) - 1, 150)
    rows, quats = [], []
    for d, ix in zip(demos, idx, strict=True):
        at = np.interp(grid, np.arange(len(ix)), ix)
        lo = np.floor(at).astype(int).clip(0, len(d.time) - 1)
        hi, w = np.minimum(lo + 1, len(d.time) - 1), (at - np.floor(at))[:, None]
        q = (1 - w) * continuous(d.quaternion)[lo] + w * continuous(d.quaternion)[hi]
        quats.append(q / np.linalg.norm(q, axis=1, keepdims=True))
        rows.append(
            np.column_stack(
                [
                    grid / grid[-1],
                    (1 - w) * d.position[lo] + w * d.position[hi],
                    (1 - w[:, 0]) * d.gripper[lo] + w[:, 0] * d.gripper[hi],
                ]
            )
        )
    aux = quat_mean(np.concatenate(quats))
    rot = quat_log(quat_multiply(quat_conjugate(aux)[None], np.concatenate(quats)))
    data = np.concatenate(rows)
    data = np.column_stack([data[:, :4], rot, data[:, 4]])
    mu, sigma = GMM.fit(data, DEFAULTS["n_components"]).regress(
        np.linspace(0, 1, 100), spread=DEFAULTS["gmr_spread"]
    )
    beta = DEFAULTS["shrinkage"]
    sigma = (1 - beta) * sigma + beta * np.eye(7) * np.diagonal(sigma, axis1=1, axis2=2)[:, None]
    block = np.zeros((7, 7), bool)  # DEFAULTS["block_covariance"]: no cross-block terms
    for lo, hi in ((0, 3), (3, 6), (6, 7)):
        block[lo:hi, lo:hi] = True
    sigma = np.where(block, sigma, 0.0)
    kmp = KMP.from_reference(
        np.linspace(0, 1, 100), mu, sigma + 1e-9 * np.eye(7), length_scale=DEFAULTS["length_scale"]
    ).calibrated()
    phase = np.linspace(0, 1, 300)
    mean, cov = kmp.predict(phase)
    traj = model.predict({"world": Frame.identity()}, phase)
    assert np.abs(traj.position - mean[:, :3]).max() < 1e-9
    assert np.abs(traj.gripper - mean[:, 6]).max() < 1e-9
    want_q = quat_multiply(aux, quat_exp(mean[:, 3:6]))
    assert rotation_error(traj.quaternion, want_q).max() < 1e-9
    a = np.broadcast_to(np.eye(7), cov.shape).copy()
    a[:, 3:6, 3:6] = quat_to_matrix(aux) @ left_jacobian(mean[:, 3:6])
    assert np.abs(traj.covariance - a @ cov @ np.swapaxes(a, 1, 2)).max() < 1e-12
    np.testing.assert_allclose(traj.covariance[:, :3, :3], cov[:, :3, :3], atol=1e-15)


def test_yaml_round_trip_gives_identical_predictions(model, demos):
    text = yaml.safe_dump(model.to_dict())
    back = TPKMP.from_dict(yaml.safe_load(text))
    assert back.frame_names == model.frame_names and back.duration == model.duration
    a, b = model.predict(demos[0].frames, 200), back.predict(demos[0].frames, 200)
    for field in ("position", "quaternion", "gripper", "covariance"):
        assert np.abs(getattr(a, field) - getattr(b, field)).max() <= 1e-12


def test_from_dict_rejects_bad_versions_and_shapes(model):
    data = model.to_dict()
    with pytest.raises(ValueError, match=r"tpkmp\.version"):
        TPKMP.from_dict({**data, "version": 2})
    bad = copy.deepcopy(data)
    bad["locals"]["target"]["aux_quaternion"] = [0.0, 1.0]
    with pytest.raises(ValueError, match=r"tpkmp\.locals\.target\.aux_quaternion"):
        TPKMP.from_dict(bad)
    bad = copy.deepcopy(data)
    bad["locals"]["object"]["kmp"]["mu"] = bad["locals"]["object"]["kmp"]["mu"][:5]
    with pytest.raises(ValueError, match=r"tpkmp\.locals\.object\.kmp\.mu"):
        TPKMP.from_dict(bad)
    bad = copy.deepcopy(data)
    del bad["locals"]["object"]
    with pytest.raises(ValueError, match=r"tpkmp\.locals\.object"):
        TPKMP.from_dict(bad)


def test_via_points_adapt_start_and_goal_in_the_world(model, demos):
    frames = demos[3].frames
    # gripper down, yawed by 0.4 rad (the demos start gripper-down at yaw 0)
    start_p = np.array([0.25, 0.05, 0.40])
    start_q = quat_multiply(quat_exp(np.array([0.0, 0.0, 0.4])), np.array([1.0, 0, 0, 0]))
    goal_p = frames["target"].position + np.array([0.02, -0.01, 0.06])
    _, goal_q = frames["target"].to_world(np.zeros(3), np.array([1.0, 0, 0, 0]))
    adapted = model.with_via_point(frames, 0.0, start_p, start_q).with_via_point(
        frames, 1.0, goal_p, goal_q, gripper=0.07
    )
    before, after = model.predict(frames, 201), adapted.predict(frames, 201)
    assert np.linalg.norm(after.position[0] - start_p) < 2e-3
    assert np.linalg.norm(after.position[-1] - goal_p) < 2e-3
    assert rotation_error(after.quaternion[0], start_q) < 0.02
    assert abs(after.gripper[-1] - 0.07) < 2e-3
    assert after.std[0, :3].max() < 0.5 * before.std[0, :3].max()
    # the middle of the motion (the grasp) is unchanged
    mid = np.abs(before.phase - 0.5) < 0.1
    assert np.abs(after.position[mid] - before.position[mid]).max() < 2e-3
    assert model.local("object").n_reference == 100  # the original is untouched

