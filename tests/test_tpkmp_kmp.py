"""KMP: interpolation, via-points, the Cholesky path against a dense inverse, serialisation."""

import numpy as np
import pytest
import yaml

from core.tpkmp.kmp import KMP, kernel_matrix

O = 3


def database(n, seed=0, spread=1e-3):
    rng = np.random.default_rng(seed)
    s = np.linspace(0, 1, n)
    mu = np.column_stack([np.sin(2 * np.pi * s), np.cos(np.pi * s), s**2])
    a = rng.normal(size=(n, O, O)) * spread
    sigma = a @ a.transpose(0, 2, 1) + spread**2 * np.eye(O)
    return s, mu, sigma


def dense_reference(kmp, q):
    """Naive KMP: explicit inverses of the full systems, one query at a time."""
    n, o = kmp.mu.shape
    k = kernel_matrix(kmp.s, kmp.s, kmp.kernel, kmp.length_scale)
    blocks = np.zeros((n * o, n * o))
    for i in range(n):
        blocks[i * o : (i + 1) * o, i * o : (i + 1) * o] = kmp.sigma[i]
    big = np.kron(k, np.eye(o))
    inv_mean = np.linalg.inv(big + kmp.lambda_mean * blocks)
    inv_cov = np.linalg.inv(big + kmp.lambda_cov * blocks)
    means, covs = [], []
    for t in np.atleast_1d(q):
        kt = np.kron(kernel_matrix([t], kmp.s, kmp.kernel, kmp.length_scale), np.eye(o))
        means.append(kt @ inv_mean @ kmp.mu.reshape(-1))
        covs.append(kmp.scale * (np.eye(o) - kt @ inv_cov @ kt.T))
    return np.array(means), np.array(covs)


def test_kernels_match_their_closed_forms():
    l = 0.1
    np.testing.assert_allclose(kernel_matrix([0.0], [l], "rbf", l), np.exp(-0.5))
    z = np.sqrt(5.0)
    np.testing.assert_allclose(
        kernel_matrix([0.3], [0.3 + l], "matern52", l), (1 + z + z * z / 3) * np.exp(-z)
    )
    assert kernel_matrix([0.5], [0.5], "matern52", l)[0, 0] == 1.0
    with pytest.raises(ValueError, match="kernel"):
        kernel_matrix([0.0], [0.0], "cosine", l)


def test_small_lambda_mean_passes_through_reference_means():
    s, mu, sigma = database(40)
    kmp = KMP.from_reference(s, mu, sigma, length_scale=0.05, lambda_mean=1e-3)
    mean, _ = kmp.predict(s)
    assert np.abs(mean - mu).max() < 1e-5
    # a large lambda shrinks towards the zero prior mean instead
    far = KMP.from_reference(s, mu, sigma * 1e6, length_scale=0.05, lambda_mean=1.0)
    assert np.abs(far.predict(s)[0] - mu).max() > 0.1


def test_via_point_pulls_the_mean_and_shrinks_the_covariance():
    s, mu, sigma = database(50, spread=0.05)
    kmp = KMP.from_reference(s, mu, sigma, length_scale=0.05).calibrated()
    target = np.array([0.5, -0.3, 0.2])
    via = kmp.with_via_points([0.3775], target[None], 1e-8 * np.eye(O)[None])
    assert via.n_reference == 51  # 0.3775 is not within a quarter spacing of a grid point
    replaced = kmp.with_via_points([1.0], target[None], 1e-8 * np.eye(O)[None])
    assert replaced.n_reference == 50
    for model, at in ((via, 0.3775), (replaced, 1.0)):
        mean, cov = model.predict([at])
        assert np.abs(mean[0] - target).max() < 1e-4
        _, before = kmp.predict([at])
        assert np.trace(cov[0]) < 0.01 * np.trace(before[0])
    # away from the via-point the prediction is unchanged
    far_new, far_old = via.predict([0.9])[0], kmp.predict([0.9])[0]
    assert np.abs(far_new - far_old).max() < 1e-3


@pytest.mark.parametrize("kernel", ["rbf", "matern52"])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_cholesky_path_matches_dense_inverse(kernel, seed):
    rng = np.random.default_rng(seed)
    n = 30 + 10 * seed
    s = np.sort(rng.uniform(0, 1, n))
    mu = rng.normal(size=(n, O))
    a = rng.normal(size=(n, O, O)) * 0.1
    sigma = a @ a.transpose(0, 2, 1) + 0.01 * np.eye(O)
    kmp = KMP.from_reference(
        s,
        mu,
        sigma,
        kernel=kernel,
        length_scale=rng.uniform(0.03, 0.2),
        lambda_mean=rng.uniform(0.1, 2),
        lambda_cov=rng.uniform(1, 10),
    )
    q = rng.uniform(-0.1, 1.1, 57)
    mean, cov = kmp.predict(q)
    ref_mean, ref_cov = dense_reference(kmp, q)
    assert np.abs(mean - ref_mean).max() < 1e-8
    assert np.abs(cov - ref_cov).max() < 1e-8
    assert np.abs(kmp.predict_mean(q) - ref_mean).max() < 1e-8
    again = kmp.predict(q)  # served from the cached basis / projection
    assert np.array_equal(again[1], cov) and np.array_equal(again[0], mean)


def test_calibrated_scale_matches_reference_variances():
    s, mu, sigma = database(100, spread=0.02)
    raw = KMP.from_reference(s, mu, sigma)
    assert raw.scale == pytest.approx(100 / raw.lambda_cov)
    cal = raw.calibrated()
    var = np.diagonal(cal.predict(s)[1], axis1=1, axis2=2)
    ref = np.diagonal(sigma, axis1=1, axis2=2)
    assert abs(np.mean(np.log(var / ref))) < 1e-9
    assert np.median(np.abs(np.log(var / ref))) < np.log(2)


def test_yaml_round_trip_and_validation():
    s, mu, sigma = database(20)
    kmp = KMP.from_reference(s, mu, sigma, kernel="matern52", cov_scale=0.7)
    back = KMP.from_dict(yaml.safe_load(yaml.safe_dump(kmp.to_dict())))
    q = np.linspace(0, 1, 33)
    for x, y in zip(kmp.predict(q), back.predict(q), strict=True):
        assert np.abs(x - y).max() <= 1e-12
    data = kmp.to_dict()
    with pytest.raises(ValueError, match=r"kmp\.version"):
        KMP.from_dict({**data, "version": 99})
    with pytest.raises(ValueError, match=r"kmp\.sigma"):
        KMP.from_dict({**data, "sigma": data["sigma"][:-1]})
    with pytest.raises(ValueError, match=r"kmp\.mu"):
        KMP.from_dict({**data, "mu": [[0.0]] * 3})
    with pytest.raises(ValueError, match=r"kmp\.length_scale"):
        KMP.from_dict({k: v for k, v in data.items() if k != "length_scale"})


def test_cholesky_path_is_accurate_against_extended_precision():
    """Long-double Cholesky as ground truth: the cached-factor path is at rounding level."""
    s, mu, sigma = database(25, spread=1e-3)
    kmp = KMP.from_reference(s, mu, sigma, length_scale=0.08)
    o, n = O, 25
    ld = np.longdouble
    a = np.kron(kernel_matrix(s, s, "rbf", 0.08), np.eye(o)).astype(ld)
    for i in range(n):
        a[i * o : (i + 1) * o, i * o : (i + 1) * o] += ld(kmp.lambda_cov) * sigma[i]
    low = np.zeros_like(a)
    for j in range(len(a)):
        low[j, j] = np.sqrt(a[j, j] - low[j, :j] @ low[j, :j])
        low[j + 1 :, j] = (a[j + 1 :, j] - low[j + 1 :, :j] @ low[j, :j]) / low[j, j]
    q = np.linspace(0, 1, 13)
    rhs = np.kron(kernel_matrix(q, s, "rbf", 0.08).T, np.eye(o)).astype(ld)
    y = np.zeros_like(rhs)
    for i in range(len(low)):
        y[i] = (rhs[i] - low[i, :i] @ y[:i]) / low[i, i]
    y = y.reshape(n * o, len(q), o)
    exact = (ld(kmp.scale) * (np.eye(o) - np.einsum("nti,ntj->tij", y, y))).astype(float)
    assert np.abs(kmp.predict(q)[1] - exact).max() < 1e-12
