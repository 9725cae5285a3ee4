"""Kernelized movement primitive (KMP) over a scalar phase.

References
----------
Y. Huang, L. Rozo, J. Silverio, D. G. Caldwell, "Kernelized movement primitives",
IJRR 38(7), 2019: mean Eq. (17) ``k* (K + lambda Sigma)^-1 mu``, covariance Eq. (26)
``(N / lambda_c) (k** - k* (K + lambda_c Sigma)^-1 k*^T)``, via-points Sec. 4.
"""

from __future__ import annotations

import copy
import threading
from dataclasses import dataclass, field

import numpy as np
from scipy.linalg import cho_factor, cho_solve, solve_triangular, svd

from core.tpkmp.serial import check_array, check_version

__all__ = ["KERNELS", "KMP", "block_system", "kernel_matrix"]

KERNELS = ("rbf", "matern52")
KMP_VERSION = 1


def kernel_matrix(a: np.ndarray, b: np.ndarray, kernel: str, length_scale: float) -> np.ndarray:
    """Scalar kernel between phases, amplitude 1, shape (len(a), len(b)).

    ``rbf``: ``exp(-(s - s')^2 / (2 l^2))``; ``matern52``: ``(1 + sqrt5 r/l + 5 r^2/(3 l^2))
    exp(-sqrt5 r/l)`` (scikit-learn's Matern with nu = 2.5).
    """
    d = np.abs(np.asarray(a, float).reshape(-1, 1) - np.asarray(b, float).reshape(1, -1))
    if kernel == "rbf":
        return np.exp(-0.5 * (d / length_scale) ** 2)
    if kernel == "matern52":
        z = np.sqrt(5.0) * d / length_scale
        return (1.0 + z + z * z / 3.0) * np.exp(-z)
    raise ValueError(f"kernel: unknown kernel {kernel!r}, expected one of {KERNELS}")


_BASIS_CACHE: dict[tuple, tuple[np.ndarray, np.ndarray]] = {}
_BASIS_LOCK = threading.Lock()


def _row_basis(ks: np.ndarray) -> tuple[tuple, np.ndarray, np.ndarray]:
    """Numerical row space of a query kernel ``K* (T, N)``: ``K* = coeff @ basis.T``.

    Thin SVD with the usual rank tolerance ``max(T, N) * eps * s_max``. The last few results are
    cached by content, so local KMPs sharing reference phases (every frame of a fitted TP-KMP)
    and repeated phase grids pay for one SVD.

    Returns
    -------
    key : tuple
        Identifies ``ks`` (shape and content hash).
    basis : ndarray, shape (N, r)
    coeff : ndarray, shape (T, r)
    """
    key = (ks.shape, hash(ks.tobytes()))
    with _BASIS_LOCK:
        hit = _BASIS_CACHE.get(key)
    if hit is not None:
        return (key, *hit)
    u, d, vt = svd(ks, full_matrices=False, lapack_driver="gesdd", check_finite=False)
    rank = max(1, int(np.sum(d > d[0] * max(ks.shape) * np.finfo(float).eps)))
    out = (vt[:rank].T.copy(), u[:, :rank] * d[:rank])
    with _BASIS_LOCK:
        while len(_BASIS_CACHE) >= 8:
            _BASIS_CACHE.pop(next(iter(_BASIS_CACHE)))
        _BASIS_CACHE[key] = out
    return (key, *out)


def block_system(k: np.ndarray, sigma: np.ndarray, lam: float) -> np.ndarray:
    """``K (x) I_O + lam * blockdiag(Sigma)``, shape (N*O, N*O)."""
    n, o = sigma.shape[:2]
    big = k[:, None, :, None] * np.eye(o)[None, :, None, :]
    idx = np.arange(n)
    big[idx, :, idx, :] += lam * sigma
    return big.reshape(n * o, n * o)


@dataclass
class KMP:
    """A KMP fitted to a reference database ``{s_n, mu_n, Sigma_n}``.

    Build with :meth:`from_reference`; the Cholesky factors of both systems are computed once
    there (and on :meth:`from_dict`) and reused by every prediction.

    Attributes
    ----------
    s : ndarray, shape (N,)
    mu : ndarray, shape (N, O)
    sigma : ndarray, shape (N, O, O)
    kernel : str
    length_scale : float
        In phase units.
    lambda_mean, lambda_cov : float
        Regularisation of the mean and covariance systems.
    cov_scale : float or None
        Multiplies the covariance; ``None`` means ``N / lambda_cov``.
    """

    s: np.ndarray
    mu: np.ndarray
    sigma: np.ndarray
    kernel: str = "rbf"
    length_scale: float = 0.05
    lambda_mean: float = 1.0
    lambda_cov: float = 50.0
    cov_scale: float | None = None
    _alpha: np.ndarray = field(init=False, repr=False)
    _chol_cov: tuple = field(init=False, repr=False)
    _projected: dict = field(init=False, repr=False, default_factory=dict)

    @classmethod
    def from_reference(
        cls,
        s: np.ndarray,
        mu: np.ndarray,
        sigma: np.ndarray,
        kernel: str = "rbf",
        length_scale: float = 0.05,
        lambda_mean: float = 1.0,
        lambda_cov: float = 50.0,
        cov_scale: float | None = None,
    ) -> KMP:
        """Fit to a reference database.

        Parameters
        ----------
        s : array, shape (N,)
            Reference phases.
        mu : array, shape (N, O)
            Reference means.
        sigma : array, shape (N, O, O)
            Reference covariances (symmetric positive definite).
        kernel, length_scale, lambda_mean, lambda_cov, cov_scale
            See the class attributes.
        """
        s = check_array("s", s, (None,))
        n = len(s)
        mu = check_array("mu", mu, (n, None))
        sigma = check_array("sigma", sigma, (n, mu.shape[1], mu.shape[1]))
        if kernel not in KERNELS:
            raise ValueError(f"kernel: unknown kernel {kernel!r}, expected one of {KERNELS}")
        for name, value in (
            ("length_scale", length_scale),
            ("lambda_mean", lambda_mean),
            ("lambda_cov", lambda_cov),
        ):
            if not value > 0:
                raise ValueError(f"{name}: must be > 0, got {value}")
        model = cls(
            s,
            mu,
            sigma,
            kernel,
            float(length_scale),
            float(lambda_mean),
            float(lambda_cov),
            None if cov_scale is None else float(cov_scale),
        )
        model._factor()
        return model

    def _factor(self) -> None:
        k = kernel_matrix(self.s, self.s, self.kernel, self.length_scale)
        chol_mean = cho_factor(
            block_system(k, self.sigma, self.lambda_mean),
            lower=True,
            overwrite_a=True,
            check_finite=False,
        )
        self._alpha = cho_solve(chol_mean, self.mu.reshape(-1)).reshape(self.mu.shape)
        self._chol_cov = cho_factor(
            block_system(k, self.sigma, self.lambda_cov),
            lower=True,
            overwrite_a=True,
            check_finite=False,
        )

    @property
    def n_reference(self) -> int:
        """N, the number of reference points."""
        return len(self.s)

    @property
    def n_outputs(self) -> int:
        """O, the output dimension."""
        return self.mu.shape[1]

    @property
    def scale(self) -> float:
        """The covariance factor, ``cov_scale`` or ``N / lambda_cov``."""
        return self.cov_scale if self.cov_scale is not None else self.n_reference / self.lambda_cov

    def predict_mean(self, s: np.ndarray) -> np.ndarray:
        """Mean only, shape (T, O), for phases ``s`` (T,)."""
        ks = kernel_matrix(s, self.s, self.kernel, self.length_scale)
        return ks @ self._alpha

    def predict(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Mean and covariance at phases ``s``.

        The quadratic form ``k*_t (K + lambda_c Sigma)^-1 k*_t^T`` of all T queries is computed at
        once: the query kernel ``K* (T, N)`` is split by a thin SVD into its numerical row space
        (rank r <= N), the cached Cholesky factor is solved against that basis only (r * O
        right-hand sides) and the T small ``O x O`` forms follow by matrix products. The basis and
        its projected form are cached for repeated phase grids.

        Parameters
        ----------
        s : array, shape (T,)

        Returns
        -------
        mean : ndarray, shape (T, O)
        cov : ndarray, shape (T, O, O)
        """
        s = np.asarray(s, dtype=float).reshape(-1)
        ks = kernel_matrix(s, self.s, self.kernel, self.length_scale)
        mean = ks @ self._alpha
        o = self.n_outputs
        key, basis, coeff = _row_basis(ks)
        rank = basis.shape[1]
        h = self._projected.get(key)
        if h is None:
            rhs = (basis[:, None, :, None] * np.eye(o)[None, :, None, :]).reshape(-1, rank * o)
            v = solve_triangular(self._chol_cov[0], rhs, lower=True, check_finite=False)
            h = (v.T @ v).reshape(rank, o, rank, o)
            if len(self._projected) >= 4:
                self._projected.clear()
            self._projected[key] = h
        z = (coeff @ h.reshape(rank, -1)).reshape(len(s), o, rank, o)
        quad = np.einsum("tojp,tj->top", z, coeff)
        cov = self.scale * (np.eye(o)[None] - quad)  # k** = 1 for both kernels
        return mean, 0.5 * (cov + np.swapaxes(cov, 1, 2))

    def calibrated(self) -> KMP:
        """This KMP with ``cov_scale`` set so predicted variances match the reference ones.

        The factor is the geometric mean, over reference points and output dimensions, of
        ``Sigma_n[d, d] / (k** - k* (K + lambda_c Sigma)^-1 k*^T)[d, d]``; it replaces
        ``N / lambda_c``, whose calibration depends on how densely the reference points cover a
        kernel length scale. Shares the cached factors with ``self``.
        """
        raw = self.scale
        _, cov = self.predict(self.s)
        ratio = np.diagonal(self.sigma, axis1=1, axis2=2) / np.diagonal(cov, axis1=1, axis2=2)
        out = copy.copy(self)
        out.cov_scale = float(raw * np.exp(np.mean(np.log(ratio))))
        return out

    def with_via_points(
        self,
        s: np.ndarray,
        mu: np.ndarray,
        sigma: np.ndarray,
        tol: float | None = None,
    ) -> KMP:
        """A new KMP with via-points in its reference database.

        Each via-point replaces the nearest reference point within ``tol`` in phase (default a
        quarter of the median reference spacing), else it is appended. A via-point at phase 0 or 1
        on a uniform grid replaces the start or goal (start / goal adaptation).

        Parameters
        ----------
        s : array, shape (V,)
        mu : array, shape (V, O)
        sigma : array, shape (V, O, O)
            Small covariances make the mean pass through the via-point.
        tol : float, optional
        """
        s = np.atleast_1d(np.asarray(s, dtype=float))
        mu = np.asarray(mu, dtype=float).reshape(len(s), self.n_outputs)
        sigma = np.asarray(sigma, dtype=float).reshape(len(s), self.n_outputs, self.n_outputs)
        if tol is None:
            tol = 0.25 * float(np.median(np.diff(np.sort(self.s)))) if self.n_reference > 1 else 0.0
        ref_s, ref_mu, ref_sigma = self.s.copy(), self.mu.copy(), self.sigma.copy()
        for sv, mv, cv in zip(s, mu, sigma, strict=True):
            near = int(np.argmin(np.abs(ref_s - sv)))
            if abs(ref_s[near] - sv) <= tol:
                ref_s[near], ref_mu[near], ref_sigma[near] = sv, mv, cv
            else:
                ref_s = np.append(ref_s, sv)
                ref_mu = np.vstack([ref_mu, mv[None]])
                ref_sigma = np.concatenate([ref_sigma, cv[None]])
        order = np.argsort(ref_s, kind="stable")
        return KMP.from_reference(
            ref_s[order], ref_mu[order], ref_sigma[order], **self.hyperparameters()
        )

    def hyperparameters(self) -> dict:
        """Kernel and regularisation settings as a plain dict."""
        return {
            "kernel": self.kernel,
            "length_scale": self.length_scale,
            "lambda_mean": self.lambda_mean,
            "lambda_cov": self.lambda_cov,
            "cov_scale": self.cov_scale,
        }

    def to_dict(self) -> dict:
        """Plain data (lists of floats) with a format version."""
        return {
            "version": KMP_VERSION,
            **self.hyperparameters(),
            "s": self.s.tolist(),
            "mu": self.mu.tolist(),
            "sigma": self.sigma.tolist(),
        }

    @classmethod
    def from_dict(cls, data: dict, where: str = "kmp") -> KMP:
        """Inverse of :meth:`to_dict`; refits the Cholesky factors.

        Raises
        ------
        ValueError
            Unknown version or a missing / wrongly shaped field, naming it (prefixed by ``where``).
        """
        check_version(data, KMP_VERSION, where)
        try:
            s = check_array(f"{where}.s", data["s"], (None,))
            mu = check_array(f"{where}.mu", data["mu"], (len(s), None))
            o = mu.shape[1]
            sigma = check_array(f"{where}.sigma", data["sigma"], (len(s), o, o))
            hyper = {k: data[k] for k in ("kernel", "length_scale", "lambda_mean", "lambda_cov")}
        except KeyError as exc:
            raise ValueError(f"{where}.{exc.args[0]}: missing field") from exc
        try:
            return cls.from_reference(s, mu, sigma, cov_scale=data.get("cov_scale"), **hyper)
        except ValueError as exc:
            raise ValueError(f"{where}.{exc}") from exc
