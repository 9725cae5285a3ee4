"""Mapping local predictions into the world and fusing them (product of Gaussians)."""

from __future__ import annotations

import numpy as np

from core.tpkmp.poses import (
    Frame,
    left_jacobian,
    quat_conjugate,
    quat_exp,
    quat_log,
    quat_multiply,
    quat_to_matrix,
)

__all__ = ["fuse_gaussians", "fuse_poses", "local_to_world"]


def fuse_gaussians(means: np.ndarray, covs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Product of Gaussians with full covariances.

    ``Sigma = (sum_p Sigma_p^-1)^-1``, ``mu = Sigma sum_p Sigma_p^-1 mu_p``.

    Parameters
    ----------
    means : array, shape (P, T, D)
    covs : array, shape (P, T, D, D)

    Returns
    -------
    mean : ndarray, shape (T, D)
    cov : ndarray, shape (T, D, D)
    """
    eye = np.eye(means.shape[-1])
    precisions = np.linalg.solve(covs, np.broadcast_to(eye, covs.shape))
    info = np.einsum("ptij,ptj->ti", precisions, means)
    cov = np.linalg.solve(precisions.sum(axis=0), np.broadcast_to(eye, covs.shape[1:]))
    cov = 0.5 * (cov + np.swapaxes(cov, 1, 2))
    return np.einsum("tij,tj->ti", cov, info), cov


def local_to_world(
    frame: Frame, aux: np.ndarray, mean: np.ndarray, cov: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Map a local 7-D prediction with its frame, ``A mu + b`` and ``A Sigma A^T``.

    The local output is ``[p (3), r (3), g (1)]`` with orientation ``q_local = aux * exp(r)``.
    In the world ``q = (q_frame * aux) * exp(r)``; ``A`` is ``R_frame`` on position,
    ``R(q_frame * aux) J_l(r)`` on orientation (the exact linearisation into a world-aligned
    perturbation ``exp(w) * q``) and 1 on the gripper.

    Parameters
    ----------
    frame : Frame
    aux : array, shape (4,)
        The local auxiliary quaternion.
    mean : array, shape (T, 7)
    cov : array, shape (T, 7, 7)

    Returns
    -------
    position : ndarray, shape (T, 3)
    quaternion : ndarray, shape (T, 4)
    gripper : ndarray, shape (T,)
    cov : ndarray, shape (T, 7, 7)
        World-aligned: orientation perturbations ``w`` with ``q' = exp(w) * q``.
    """
    base = quat_multiply(frame.quaternion, aux)
    position = mean[:, :3] @ frame.rotation.T + frame.position
    quaternion = quat_multiply(base, quat_exp(mean[:, 3:6]))
    a = np.zeros(cov.shape)
    a[:, :3, :3] = frame.rotation
    a[:, 3:6, 3:6] = quat_to_matrix(base) @ left_jacobian(mean[:, 3:6])
    a[:, 6:, 6:] = np.eye(cov.shape[-1] - 6)
    return (
        position,
        quaternion,
        mean[:, 6:].reshape(len(mean), -1)[:, 0],
        a @ cov @ np.swapaxes(a, 1, 2),
    )


def fuse_poses(
    positions: np.ndarray,
    quaternions: np.ndarray,
    grippers: np.ndarray,
    covs: np.ndarray,
    iterations: int = 3,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Product of Gaussians of world poses, orientation in a tangent space that moves with them.

    The tangent base starts at the first frame's orientation and is moved to the fused mean
    ``iterations`` times (an iterated mean), so the result does not depend on a world orientation
    (nor, once converged, on the frame order).

    Parameters
    ----------
    positions : array, shape (P, T, 3)
    quaternions : array, shape (P, T, 4)
    grippers : array, shape (P, T)
    covs : array, shape (P, T, 7, 7)
        World-aligned covariances, as returned by :func:`local_to_world`.
    iterations : int
        >= 1.

    Returns
    -------
    position (T, 3), quaternion (T, 4), gripper (T,), cov (T, 7, 7)
    """
    base = quaternions[0]
    eye = np.eye(7)
    world_info = np.linalg.inv(covs)  # (P, T, 7, 7): small blocks, not the KMP system
    for _ in range(max(1, iterations)):
        w = quat_log(quat_multiply(quaternions, quat_conjugate(base)[None]))  # (P, T, 3)
        # covariance in w coordinates is G C G^T with G = diag(I, J_l(w)^-1, 1), so the
        # precision is G^-T C^-1 G^-1 with G^-1 = diag(I, J_l(w), 1)
        g_inv = np.broadcast_to(eye, covs.shape).copy()
        g_inv[..., 3:6, 3:6] = left_jacobian(w)
        info = np.swapaxes(g_inv, -1, -2) @ world_info @ g_inv
        means = np.concatenate([positions, w, grippers[..., None]], axis=-1)
        cov = np.linalg.inv(info.sum(axis=0))
        cov = 0.5 * (cov + np.swapaxes(cov, 1, 2))
        mean = np.einsum("tij,tj->ti", cov, np.einsum("ptij,ptj->ti", info, means))
        base = quat_multiply(quat_exp(mean[:, 3:6]), base)
    return mean[:, :3], base, mean[:, 6], cov
