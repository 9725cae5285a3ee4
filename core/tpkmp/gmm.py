"""Gaussian mixture model (EM) over ``(s, xi)`` and Gaussian mixture regression over ``s``.

References
----------
S. Calinon, "A tutorial on task-parameterized movement learning and retrieval",
Intelligent Service Robotics, 2016 (GMM/GMR, Sec. 2-3).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.special import logsumexp

__all__ = ["GMM"]


@dataclass
class GMM:
    """A Gaussian mixture whose first input column is the phase ``s``.

    Attributes
    ----------
    weights : ndarray, shape (K,)
    means : ndarray, shape (K, D)
    covariances : ndarray, shape (K, D, D)
    """

    weights: np.ndarray
    means: np.ndarray
    covariances: np.ndarray

    @classmethod
    def fit(
        cls,
        data: np.ndarray,
        n_components: int = 12,
        init: str = "time",
        reg: float = 1e-6,
        max_iter: int = 100,
        tol: float = 1e-6,
        seed: int = 0,
    ) -> GMM:
        """Expectation-maximisation.

        Parameters
        ----------
        data : array, shape (n, D)
            Rows ``[s, xi]``; column 0 is the phase used by the ``"time"`` initialisation.
        n_components : int
            K.
        init : {"time", "kmeans"}
            ``"time"`` splits the phase into K equal bins; ``"kmeans"`` runs a few Lloyd
            iterations from a deterministic farthest-point start.
        reg : float
            Added to every covariance diagonal (variance floor).
        max_iter, tol : int, float
            Stop when the mean log-likelihood improves by less than ``tol``.
        seed : int
            For the k-means start.
        """
        x = np.asarray(data, dtype=float)
        n, d = x.shape
        k = max(1, min(n_components, n // max(d + 1, 2)))
        labels = _time_labels(x[:, 0], k) if init == "time" else _kmeans_labels(x, k, seed)
        resp = np.zeros((n, k))
        resp[np.arange(n), labels] = 1.0
        model = cls(np.ones(k) / k, np.zeros((k, d)), np.zeros((k, d, d)))
        model._m_step(x, resp, reg)
        last = -np.inf
        for _ in range(max_iter):
            log_p = model._log_joint(x)
            total = logsumexp(log_p, axis=1)
            resp = np.exp(log_p - total[:, None])
            model._m_step(x, resp, reg)
            ll = float(np.mean(total))
            if ll - last < tol:
                break
            last = ll
        return model

    def _log_joint(self, x: np.ndarray) -> np.ndarray:
        """``log(pi_k N(x_n | mu_k, Sigma_k))``, shape (n, K); all components at once."""
        chol = np.linalg.cholesky(self.covariances)  # (K, D, D)
        diff = x[None, :, :] - self.means[:, None, :]  # (K, n, D)
        z = np.linalg.solve(chol, np.swapaxes(diff, 1, 2))  # (K, D, n)
        log_det = 2.0 * np.sum(np.log(np.diagonal(chol, axis1=1, axis2=2)), axis=1)
        log_pdf = -0.5 * (
            np.sum(z * z, axis=1) + (log_det + x.shape[1] * np.log(2 * np.pi))[:, None]
        )
        return (np.log(np.maximum(self.weights, 1e-300))[:, None] + log_pdf).T

    def _m_step(self, x: np.ndarray, resp: np.ndarray, reg: float) -> None:
        nk = resp.sum(axis=0) + 1e-12
        self.weights = nk / nk.sum()
        self.means = (resp.T @ x) / nk[:, None]
        diff = x[None, :, :] - self.means[:, None, :]  # (K, n, D)
        cov = np.swapaxes(diff * resp.T[:, :, None], 1, 2) @ diff / nk[:, None, None]
        self.covariances = cov + reg * np.eye(x.shape[1])

    def regress(self, s: np.ndarray, spread: bool = True) -> tuple[np.ndarray, np.ndarray]:
        """Gaussian mixture regression of ``xi`` given ``s``.

        Parameters
        ----------
        s : array, shape (N,)
        spread : bool
            Include the spread between the components' conditional means (law of total
            covariance); False gives ``sum_k h_k Sigma_k`` only.

        Returns
        -------
        mean : ndarray, shape (N, D-1)
        cov : ndarray, shape (N, D-1, D-1)
        """
        s = np.asarray(s, dtype=float).reshape(-1)
        mu_s = self.means[:, 0]
        var_s = self.covariances[:, 0, 0]
        cross = self.covariances[:, 1:, 0]  # (K, O)
        log_h = (
            np.log(np.maximum(self.weights, 1e-300))[None, :]
            - 0.5 * (s[:, None] - mu_s[None, :]) ** 2 / var_s[None, :]
            - 0.5 * np.log(2 * np.pi * var_s)[None, :]
        )
        h = np.exp(log_h - logsumexp(log_h, axis=1, keepdims=True))  # (N, K)
        cond_mean = (
            self.means[None, :, 1:]
            + ((s[:, None] - mu_s[None, :]) / var_s[None, :])[..., None] * cross[None, :, :]
        )  # (N, K, O)
        cond_cov = (
            self.covariances[:, 1:, 1:]
            - np.einsum("ki,kj->kij", cross, cross) / var_s[:, None, None]
        )
        mean = np.einsum("nk,nko->no", h, cond_mean)
        cov = np.einsum("nk,kij->nij", h, cond_cov)
        if spread:
            cov += np.einsum("nk,nki,nkj->nij", h, cond_mean, cond_mean)
            cov -= np.einsum("ni,nj->nij", mean, mean)
        return mean, 0.5 * (cov + np.swapaxes(cov, 1, 2))


def _time_labels(s: np.ndarray, k: int) -> np.ndarray:
    edges = np.linspace(s.min(), s.max(), k + 1)
    return np.clip(np.searchsorted(edges, s, side="right") - 1, 0, k - 1)


def _kmeans_labels(x: np.ndarray, k: int, seed: int, iters: int = 20) -> np.ndarray:
    scale = np.where(x.std(axis=0) > 1e-12, x.std(axis=0), 1.0)
    z = x / scale
    rng = np.random.default_rng(seed)
    centres = [z[rng.integers(len(z))]]
    for _ in range(1, k):
        dist = np.min(((z[:, None, :] - np.array(centres)[None]) ** 2).sum(-1), axis=1)
        centres.append(z[int(np.argmax(dist))])
    c = np.array(centres)
    for _ in range(iters):
        labels = np.argmin(((z[:, None, :] - c[None]) ** 2).sum(-1), axis=1)
        for j in range(k):
            if np.any(labels == j):
                c[j] = z[labels == j].mean(axis=0)
    return labels
