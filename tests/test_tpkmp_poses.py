"""Quaternion algebra, log/exp maps, sign continuity and frame projections."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from core.tpkmp.poses import (
    Frame,
    continuous,
    left_jacobian,
    left_jacobian_inv,
    quat_exp,
    quat_log,
    quat_mean,
    quat_multiply,
    quat_normalize,
    quat_to_matrix,
    rot_to_quat,
)

RNG = np.random.default_rng(3)


def random_quats(n):
    q = RNG.normal(size=(n, 4))
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def same_rotation(a, b):
    return np.minimum(np.abs(a - b).max(axis=-1), np.abs(a + b).max(axis=-1))


def test_exp_log_round_trip_and_sign_invariance():
    q = random_quats(500)
    assert same_rotation(quat_exp(quat_log(q)), q).max() < 1e-12
    np.testing.assert_allclose(quat_log(q), quat_log(-q), atol=1e-12)
    assert np.linalg.norm(quat_log(q), axis=1).max() <= np.pi + 1e-12


def test_log_matches_scipy_rotvec_and_matrix():
    q = random_quats(200)
    ref = Rotation.from_quat(q)
    np.testing.assert_allclose(quat_log(q), ref.as_rotvec(), atol=1e-10)
    np.testing.assert_allclose(quat_to_matrix(q), ref.as_matrix(), atol=1e-12)
    a, b = random_quats(200), random_quats(200)
    prod = (Rotation.from_quat(a) * Rotation.from_quat(b)).as_quat()
    assert same_rotation(quat_multiply(a, b), prod).max() < 1e-12


def test_small_angles_and_near_pi():
    tiny = np.array([[1e-12, -2e-12, 3e-13], [0.0, 0.0, 0.0]])
    np.testing.assert_allclose(quat_log(quat_exp(tiny)), tiny, atol=1e-20)
    axis = np.array([0.3, -0.5, 0.8]) / np.linalg.norm([0.3, -0.5, 0.8])
    for angle in (np.pi - 1e-6, np.pi - 1e-9, np.pi):
        r = angle * axis
        back = quat_log(quat_exp(r))
        # at exactly pi, r and -r are the same rotation
        assert min(np.abs(back - r).max(), np.abs(back + r).max()) < 1e-7
        assert abs(np.linalg.norm(back) - angle) < 1e-7
    # just past pi wraps to the short way round
    r = (np.pi + 0.1) * axis
    np.testing.assert_allclose(quat_log(quat_exp(r)), -(np.pi - 0.1) * axis, atol=1e-12)


def test_continuity_removes_sign_flips():
    r = np.linspace(0, 6 * np.pi, 400)[:, None] * np.array([0.0, 0.0, 1.0])
    q = quat_exp(r)
    flipped = q * np.where(RNG.random(400) < 0.5, -1.0, 1.0)[:, None]
    fixed = continuous(flipped)
    assert np.all(np.sum(fixed[1:] * fixed[:-1], axis=1) > 0.99)
    assert same_rotation(fixed, q).max() < 1e-14
    assert np.abs(fixed - q * np.sign(fixed[0, 3] * q[0, 3])).max() < 1e-14


def test_quat_mean_is_sign_invariant():
    base = quat_exp(np.array([0.2, -0.4, 1.0]))
    q = quat_multiply(base, quat_exp(RNG.normal(scale=0.02, size=(100, 3))))
    q[::2] *= -1
    mean = quat_mean(q)
    assert np.linalg.norm(quat_log(quat_multiply(mean * [-1, -1, -1, 1], base))) < 0.01


def test_left_jacobian_first_order_and_inverse():
    for r in (np.array([0.3, -1.2, 2.0]), np.array([1e-6, 0.0, 2e-6])):
        d = 1e-6 * np.array([0.7, 0.2, -0.4])
        lhs = quat_exp(r + d)
        rhs = quat_multiply(quat_exp(left_jacobian(r) @ d), quat_exp(r))
        assert same_rotation(lhs, rhs) < 1e-11
        np.testing.assert_allclose(left_jacobian_inv(r) @ left_jacobian(r), np.eye(3), atol=1e-10)


def test_frame_projection_round_trip_and_composition():
    f = Frame([0.4, -0.2, 0.1], quat_exp(np.array([0.1, 0.5, -0.8])))
    g = Frame([-1.0, 0.3, 2.0], quat_exp(np.array([-1.0, 0.2, 0.4])))
    p = RNG.normal(size=(50, 3))
    q = random_quats(50)
    lp, lq = f.to_local(p, q)
    np.testing.assert_allclose(lp, (p - f.position) @ f.rotation, atol=1e-14)
    wp, wq = f.to_world(lp, lq)
    np.testing.assert_allclose(wp, p, atol=1e-12)
    assert same_rotation(wq, q).max() < 1e-12
    ident = f.compose(f.inverse())
    np.testing.assert_allclose(ident.position, 0.0, atol=1e-14)
    assert same_rotation(ident.quaternion, np.array([0, 0, 0, 1.0])) < 1e-14
    # (g * f) applied to a point = g applied to (f applied to it)
    gp, _ = (g @ f).to_world(p, q)
    np.testing.assert_allclose(gp, g.to_world(*f.to_world(p, q))[0], atol=1e-12)
    back = Frame.from_dict(f.to_dict())
    assert np.array_equal(back.position, f.position)
    assert np.array_equal(back.quaternion, f.quaternion)


def test_frame_rejects_bad_shapes():
    with pytest.raises(ValueError, match="position"):
        Frame([0.0, 1.0], [0, 0, 0, 1])
    with pytest.raises(ValueError, match="frame"):
        Frame.from_dict({"position": [0, 0, 0]})


def test_rot_to_quat_inverts_quat_to_matrix_on_every_branch():
    """Random turns and half turns about each axis (the trace <= 0 branch): the same rotation
    back, with w >= 0."""
    rng = np.random.default_rng(3)
    qs = list(quat_normalize(rng.normal(size=(200, 4))))
    qs += [quat_exp(np.pi * np.eye(3)[i] * s) for i in range(3) for s in (0.999, 1.0)]
    for q in qs:
        back = rot_to_quat(quat_to_matrix(q))
        assert back[3] >= 0.0
        assert np.isclose(np.linalg.norm(back), 1.0)
        np.testing.assert_allclose(quat_to_matrix(back), quat_to_matrix(q), atol=1e-12)
