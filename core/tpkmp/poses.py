"""Quaternion algebra (``[x, y, z, w]``), SO(3) log/exp maps and rigid frames.

All functions broadcast over leading axes. Quaternions are unit norm; ``q`` and ``-q`` are the same
rotation, and the log maps pick the shortest representative (``w >= 0``), so rotation vectors have
norm in ``[0, pi]``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = [
    "Frame",
    "continuous",
    "left_jacobian",
    "left_jacobian_inv",
    "quat_conjugate",
    "quat_exp",
    "quat_log",
    "quat_mean",
    "quat_multiply",
    "quat_normalize",
    "quat_to_matrix",
    "rot_to_quat",
    "skew",
]

_SMALL = 1e-8


def quat_normalize(q: np.ndarray) -> np.ndarray:
    """Unit quaternions, shape (..., 4)."""
    q = np.asarray(q, dtype=float)
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def quat_conjugate(q: np.ndarray) -> np.ndarray:
    """Conjugate (the inverse of a unit quaternion), shape (..., 4)."""
    q = np.asarray(q, dtype=float)
    return np.concatenate([-q[..., :3], q[..., 3:]], axis=-1)


def quat_multiply(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product ``a * b`` (rotate by ``b`` first, then ``a``), shape (..., 4)."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    av, aw = a[..., :3], a[..., 3:]
    bv, bw = b[..., :3], b[..., 3:]
    vec = aw * bv + bw * av + np.cross(av, bv)
    w = aw * bw - np.sum(av * bv, axis=-1, keepdims=True)
    return np.concatenate([vec, w], axis=-1)


def quat_to_matrix(q: np.ndarray) -> np.ndarray:
    """Rotation matrices, shape (..., 3, 3), of unit quaternions (..., 4)."""
    x, y, z, w = np.moveaxis(quat_normalize(q), -1, 0)
    rows = [
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ]
    return np.stack([np.stack(r, axis=-1) for r in rows], axis=-2)


def rot_to_quat(R: np.ndarray) -> np.ndarray:
    """Rotation matrix (3, 3) -> unit quaternion ``[x, y, z, w]`` (4,) with ``w >= 0``.

    Scalar code on purpose: it runs in the 1 ms control step, where numpy's ``argmax`` and
    ``norm`` would release the GIL (see :mod:`core.robot.vec`).
    """
    tr = R[0, 0] + R[1, 1] + R[2, 2]
    if tr > 0:
        s = 2.0 * math.sqrt(tr + 1.0)
        q = np.array([(R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s,
                      (R[1, 0] - R[0, 1]) / s, 0.25 * s])
    else:
        diag = [R[0, 0], R[1, 1], R[2, 2]]
        i = diag.index(max(diag))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * math.sqrt(max(1.0 + R[i, i] - R[j, j] - R[k, k], 1e-12))
        q = np.zeros(4)
        q[i] = 0.25 * s
        q[j] = (R[j, i] + R[i, j]) / s
        q[k] = (R[k, i] + R[i, k]) / s
        q[3] = (R[k, j] - R[j, k]) / s
    q /= math.sqrt(float(q @ q))
    return q if q[3] >= 0 else -q


def quat_exp(r: np.ndarray) -> np.ndarray:
    """Quaternion of a rotation vector ``r`` (axis * angle), shape (..., 3) -> (..., 4)."""
    r = np.asarray(r, dtype=float)
    theta = np.linalg.norm(r, axis=-1, keepdims=True)
    small = theta < _SMALL
    safe = np.where(small, 1.0, theta)
    factor = np.where(small, 0.5 - theta**2 / 48.0, np.sin(0.5 * safe) / safe)
    return np.concatenate([factor * r, np.cos(0.5 * theta)], axis=-1)


def quat_log(q: np.ndarray) -> np.ndarray:
    """Rotation vector of a unit quaternion, shortest representative, shape (..., 4) -> (..., 3).

    The result has norm in ``[0, pi]``; ``q`` and ``-q`` give the same vector (except exactly at
    ``pi``, where both ``r`` and ``-r`` are valid).
    """
    q = quat_normalize(q)
    q = np.where(q[..., 3:] < 0.0, -q, q)
    v, w = q[..., :3], q[..., 3:]
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    small = n < _SMALL
    safe = np.where(small, 1.0, n)
    factor = np.where(small, 2.0 / np.maximum(w, _SMALL), 2.0 * np.arctan2(safe, w) / safe)
    return factor * v


def continuous(q: np.ndarray) -> np.ndarray:
    """Flip signs so consecutive quaternions have a non-negative dot product, shape (H, 4)."""
    q = quat_normalize(q)
    if len(q) < 2:
        return q.copy()
    flips = np.sum(q[1:] * q[:-1], axis=-1) < 0.0
    sign = np.concatenate([[1.0], np.where(np.cumsum(flips) % 2 == 1, -1.0, 1.0)])
    return q * sign[:, None]


def quat_mean(q: np.ndarray) -> np.ndarray:
    """Sign-invariant average orientation (principal eigenvector of the scatter), (n, 4) -> (4,).

    References
    ----------
    F. L. Markley et al., "Averaging quaternions", J. Guidance, Control, and Dynamics, 2007.
    """
    q = quat_normalize(np.asarray(q, dtype=float).reshape(-1, 4))
    _, vecs = np.linalg.eigh(q.T @ q)
    mean = vecs[:, -1]
    return mean if mean[3] >= 0.0 else -mean


def skew(v: np.ndarray) -> np.ndarray:
    """Cross-product matrices ``[v]x``, shape (..., 3) -> (..., 3, 3)."""
    v = np.asarray(v, dtype=float)
    x, y, z = np.moveaxis(v, -1, 0)
    zero = np.zeros_like(x)
    return np.stack(
        [np.stack([zero, -z, y], -1), np.stack([z, zero, -x], -1), np.stack([-y, x, zero], -1)],
        axis=-2,
    )


def left_jacobian(r: np.ndarray) -> np.ndarray:
    """SO(3) left Jacobian, ``exp(r + d) ~ exp(J_l(r) d) exp(r)``; (..., 3) -> (..., 3, 3)."""
    r = np.asarray(r, dtype=float)
    theta = np.linalg.norm(r, axis=-1)[..., None, None]
    small = theta < 1e-4
    t = np.where(small, 1.0, theta)
    a = np.where(small, 0.5 - theta**2 / 24.0, (1.0 - np.cos(t)) / t**2)
    b = np.where(small, 1.0 / 6.0 - theta**2 / 120.0, (t - np.sin(t)) / t**3)
    k = skew(r)
    return np.eye(3) + a * k + b * (k @ k)


def left_jacobian_inv(r: np.ndarray) -> np.ndarray:
    """Inverse of :func:`left_jacobian`, shape (..., 3) -> (..., 3, 3); angles clamped below pi."""
    r = np.asarray(r, dtype=float)
    theta = np.linalg.norm(r, axis=-1)[..., None, None]
    small = theta < 1e-4
    t = np.clip(np.where(small, 1.0, theta), 0.0, np.pi - 1e-6)
    c = np.where(
        small, 1.0 / 12.0 + theta**2 / 720.0, 1.0 / t**2 - (1.0 + np.cos(t)) / (2 * t * np.sin(t))
    )
    k = skew(r)
    return np.eye(3) - 0.5 * k + c * (k @ k)


@dataclass(frozen=True, eq=False)
class Frame:
    """A rigid frame (task parameter): origin and orientation in the world.

    Parameters
    ----------
    position : array, shape (3,)
        Origin in the world frame, metres.
    quaternion : array, shape (4,)
        Orientation ``[x, y, z, w]``; normalised on construction.
    """

    position: np.ndarray
    quaternion: np.ndarray

    def __post_init__(self) -> None:
        position = np.asarray(self.position, dtype=float).reshape(-1)
        quaternion = np.asarray(self.quaternion, dtype=float).reshape(-1)
        if position.shape != (3,) or quaternion.shape != (4,):
            raise ValueError("Frame needs position (3,) and quaternion (4,)")
        if not np.all(np.isfinite(position)) or not np.all(np.isfinite(quaternion)):
            raise ValueError("Frame position and quaternion must be finite")
        object.__setattr__(self, "position", position)
        object.__setattr__(self, "quaternion", quat_normalize(quaternion))

    @classmethod
    def identity(cls) -> Frame:
        """The world frame itself."""
        return cls(np.zeros(3), np.array([0.0, 0.0, 0.0, 1.0]))

    @property
    def rotation(self) -> np.ndarray:
        """Rotation matrix, shape (3, 3)."""
        return quat_to_matrix(self.quaternion)

    def inverse(self) -> Frame:
        """The world expressed in this frame."""
        q_inv = quat_conjugate(self.quaternion)
        return Frame(-(self.rotation.T @ self.position), q_inv)

    def compose(self, other: Frame) -> Frame:
        """``self * other``: ``other`` expressed in this frame's parent."""
        return Frame(
            self.position + self.rotation @ other.position,
            quat_multiply(self.quaternion, other.quaternion),
        )

    __matmul__ = compose

    def to_local(
        self, position: np.ndarray, quaternion: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Project world poses into this frame, ``A^-1 (xi - b)``.

        Parameters
        ----------
        position : array, shape (..., 3)
        quaternion : array, shape (..., 4)

        Returns
        -------
        position, quaternion : arrays, shapes (..., 3), (..., 4)
        """
        local_p = (np.asarray(position, dtype=float) - self.position) @ self.rotation
        local_q = quat_multiply(quat_conjugate(self.quaternion), quaternion)
        return local_p, local_q

    def to_world(
        self, position: np.ndarray, quaternion: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Map poses given in this frame back to the world, ``A xi + b``; shapes as ``to_local``."""
        world_p = np.asarray(position, dtype=float) @ self.rotation.T + self.position
        world_q = quat_multiply(self.quaternion, quaternion)
        return world_p, world_q

    def to_dict(self) -> dict:
        """Plain data: ``{position: [3 floats], quaternion: [4 floats]}``."""
        return {"position": self.position.tolist(), "quaternion": self.quaternion.tolist()}

    @classmethod
    def from_dict(cls, data: dict) -> Frame:
        """Inverse of :meth:`to_dict`; ValueError naming the field on bad input."""
        try:
            return cls(data["position"], data["quaternion"])
        except (KeyError, TypeError, ValueError) as exc:
            raise ValueError(f"frame: invalid position/quaternion ({exc})") from exc
