"""GMM (EM) over (s, xi) and GMR over s."""

import numpy as np
import pytest

from core.tpkmp.gmm import GMM


@pytest.mark.parametrize("init", ["time", "kmeans"])
def test_gmr_recovers_a_known_function_and_its_noise(init):
    rng = np.random.default_rng(1)
    s = np.tile(np.linspace(0, 1, 300), 5)
    noise = 0.05
    y = np.column_stack([np.sin(2 * np.pi * s), 0.5 * s**2]) + rng.normal(0, noise, (len(s), 2))
    gmm = GMM.fit(np.column_stack([s, y]), n_components=12, init=init)
    assert gmm.means.shape == (12, 3) and abs(gmm.weights.sum() - 1) < 1e-12
    q = np.linspace(0.02, 0.98, 50)
    mean, cov = gmm.regress(q)
    truth = np.column_stack([np.sin(2 * np.pi * q), 0.5 * q**2])
    assert np.abs(mean - truth).max() < 0.05
    std = np.sqrt(np.diagonal(cov, axis1=1, axis2=2))
    assert 0.7 * noise < np.median(std) < 1.5 * noise
    assert np.all(np.linalg.eigvalsh(cov) > 0)


def test_covariance_regularisation_floors_constant_dimensions():
    s = np.linspace(0, 1, 400)
    data = np.column_stack([s, np.full_like(s, 0.08)])  # a constant gripper opening
    gmm = GMM.fit(data, n_components=5, reg=1e-6)
    _, cov = gmm.regress(s)
    assert np.all(cov[:, 0, 0] > 0.9e-6) and np.all(cov[:, 0, 0] < 1.1e-6)


def test_spread_term_only_adds_variance():
    rng = np.random.default_rng(2)
    s = np.tile(np.linspace(0, 1, 200), 3)
    y = np.sin(6 * s) + rng.normal(0, 0.02, len(s))
    gmm = GMM.fit(np.column_stack([s, y]), n_components=6)
    q = np.linspace(0, 1, 40)
    _, with_spread = gmm.regress(q, spread=True)
    _, without = gmm.regress(q, spread=False)
    assert np.all(with_spread[:, 0, 0] >= without[:, 0, 0] - 1e-15)
    assert np.all(without[:, 0, 0] > 0)
