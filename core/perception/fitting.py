"""Model-based pose fitting of upright objects: initial guess, 4-DoF ICP, projective verification.

The pose model is position plus yaw (objects rest upright): ``p_world = Rz(yaw) @ m + t``.
ICP minimises point-to-plane distances from the observed points to the camera-facing part of the
object's sampled surface (so an observed outer wall never pairs with the inner wall behind it);
the verification projects the fitted model into every camera and compares it with the measured
depth, giving how much of the model is supported, hidden behind something, or contradicted.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import cv2
import numpy as np
from scipy.spatial import cKDTree

from core.objects import model_for
from core.perception.cameras import Camera
from core.perception.models import point_model

__all__ = ["Fit", "Support", "canonical_yaw", "fit_pose", "rot_z", "verify"]

MAX_POINTS = 700
"""Observed points used by ICP per camera (random subsample)."""
DEPTH_TOL = 0.008
"""Depth agreement for a model point to count as supported (m)."""


def rot_z(yaw: float) -> np.ndarray:
    """Rotation about z, shape (3, 3)."""
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def canonical_yaw(yaw: float, symmetry: str) -> float:
    """Representative yaw of a symmetry class: [0, pi) for z2, [0, pi/2) for z4, 0 for z/full."""
    period = {"z2": np.pi, "z4": np.pi / 2, "none": 2 * np.pi}.get(symmetry)
    if period is None:
        return 0.0
    return float(np.mod(yaw, period))


@dataclass
class Fit:
    """A fitted pose.

    Attributes
    ----------
    position : ndarray, shape (3,)
    yaw : float
    cost : float
        Mean truncated squared distance of the observed points to the model (m^2).
    inliers : float
        Fraction of observed points within 1 cm of the model.
    """

    position: np.ndarray
    yaw: float
    cost: float
    inliers: float


def _facing(label: str, position, yaw, eye) -> tuple[np.ndarray, np.ndarray]:
    """World points and normals of the model surface facing a camera at ``eye``, (M, 3) each."""
    pm = point_model(label)
    R = rot_z(yaw)
    pts = pm.points @ R.T + position
    nrm = pm.normals @ R.T
    keep = np.einsum("ij,ij->i", np.asarray(eye) - pts, nrm) > 0
    return pts[keep], nrm[keep]


@cache
def _tree(label: str) -> cKDTree:
    """KD-tree of a label's model points in the object frame."""
    return cKDTree(point_model(label).points)


def _match(label, position, yaw, observed, cameras, k=12):
    """Nearest camera-facing model point for each observed point (among its k nearest).

    Returns the observed points that found one, and their model points and normals, in the
    world frame; three arrays of shape (M, 3).
    """
    pm = point_model(label)
    R = rot_z(yaw)
    out_q, out_p, out_n = [], [], []
    for cam, q in zip(cameras, observed, strict=True):
        if len(q) == 0:
            continue
        local = (q - position) @ R
        eye = (np.asarray(cam.eye) - position) @ R
        facing = np.einsum("ij,ij->i", eye - pm.points, pm.normals) > 0
        _, j = _tree(label).query(local, k=k)
        ok = facing[j]
        has = ok.any(axis=1)
        jj = j[np.arange(len(j)), np.argmax(ok, axis=1)][has]
        out_q.append(q[has])
        out_p.append(pm.points[jj] @ R.T + position)
        out_n.append(pm.normals[jj] @ R.T)
    if not out_q:
        return np.empty((0, 3)), np.empty((0, 3)), np.empty((0, 3))
    return np.vstack(out_q), np.vstack(out_p), np.vstack(out_n)


def _icp(label, position, yaw, observed, cameras, free_yaw, z_min, iterations=30) -> Fit:
    """Gauss-Newton on point-to-plane residuals ``n . (q - (Rz(yaw) m + t))``.

    Unknowns are ``(yaw, t)`` (4) or ``t`` alone (3) for z-symmetric objects; pairs farther
    apart than a shrinking gate (4 cm down to 6 mm) are ignored; steps are clipped and ``t_z``
    kept at or above ``z_min``.
    """
    t = np.array(position, dtype=float)
    for it in range(iterations):
        q, p, n = _match(label, t, yaw, observed, cameras)
        d = np.linalg.norm(q - p, axis=1)
        tau = max(0.04 * 0.85**it, 0.006)
        w = (d < tau).astype(float)
        if w.sum() < 10:
            break
        r = np.einsum("ij,ij->i", n, q - p)
        lever = np.cross(np.array([0.0, 0.0, 1.0]), p - t)
        J = np.column_stack([np.einsum("ij,ij->i", n, lever), n]) if free_yaw else n
        A = J.T @ (J * w[:, None]) + 1e-6 * np.eye(J.shape[1])
        delta = np.linalg.solve(A, J.T @ (w * r))
        if free_yaw:
            yaw += float(np.clip(delta[0], -0.3, 0.3))
            t += np.clip(delta[1:], -0.02, 0.02)
        else:
            t += np.clip(delta, -0.02, 0.02)
        t[2] = max(t[2], z_min)  # nothing sinks into the table
        if np.linalg.norm(delta[-3:]) < 2e-5 and (not free_yaw or abs(delta[0]) < 2e-4):
            break
    q, p, _ = _match(label, t, yaw, observed, cameras)
    total = sum(len(o) for o in observed)
    d = np.concatenate([np.linalg.norm(q - p, axis=1), np.full(total - len(q), 0.01)])
    cost = float(np.mean(np.minimum(d, 0.01) ** 2))
    return Fit(t, float(yaw), cost, float(np.mean(d < 0.01)))


def _footprint(points: np.ndarray) -> tuple[np.ndarray, float]:
    """Centre (2,) and yaw (mod pi/2) of the minimum-area rectangle around the points' footprint.

    From an oblique view the visible points crowd the near side of an object, so the rectangle's
    centre is a better start than their centroid.
    """
    xy = (points[:, :2] * 1000.0).astype(np.float32)
    (cx, cy), (_, _), angle = cv2.minAreaRect(xy)
    return np.array([cx, cy]) / 1000.0, float(np.radians(angle))


def fit_pose(
    label: str,
    observed: list[np.ndarray],
    cameras: list[Camera],
    table_z: float,
    depths: list[np.ndarray] | None = None,
    rng: np.random.Generator | None = None,
) -> Fit:
    """Fit a catalogue object's pose to its observed points.

    Parameters
    ----------
    label : str
        Catalogue label.
    observed : list of ndarray, each shape (N_c, 3)
        World points of the object seen by each camera (empty arrays allowed).
    cameras : list of Camera
        The cameras, same order as ``observed``.
    table_z : float
        Table height (m): the initial guess rests the object on it unless its top is higher.
    depths : list of ndarray, each shape (H, W), optional
        The cameras' depth images; when given, the yaw hypotheses are ranked by how well the
        depth confirms them (:func:`verify`) before their ICP cost, which alone can prefer a wrong
        orientation that leaves the visible points explained.
    rng : numpy Generator, optional
        For the subsampling (default seeded 0: fits are deterministic).

    Returns
    -------
    Fit
        The best of the yaw hypotheses (two for 180-degree symmetric boxes, ...).
    """
    rng = rng or np.random.default_rng(0)
    m = model_for(label)
    sub = [q[rng.choice(len(q), MAX_POINTS, replace=False)] if len(q) > MAX_POINTS else q
           for q in observed]
    allp = np.vstack([q for q in observed if len(q)])
    h = m.size[2]
    top = float(np.percentile(allp[:, 2], 98))
    z0 = max(table_z + h / 2, top - h / 2)
    centre, y0 = _footprint(allp)
    start = np.array([centre[0], centre[1], z0])
    free_yaw = m.symmetry not in ("z", "full")
    if not free_yaw:
        hyps = [0.0]
    else:
        step = np.pi / 2 if m.symmetry in ("z2", "none") else np.pi / 4
        count = 4 if m.symmetry == "none" else 2
        hyps = [y0 + k * step for k in range(count)]
    z_min = table_z + h / 2 - 0.003
    fits = [_icp(label, start, y, sub, cameras, free_yaw, z_min) for y in hyps]
    if depths is None or len(fits) == 1:
        return min(fits, key=lambda f: f.cost)

    def score(f: Fit) -> float:
        return round(verify(label, f.position, f.yaw, depths, cameras).consistency * f.inliers, 2)

    return max(fits, key=lambda f: (score(f), -f.cost))


@dataclass
class Support:
    """Projective check of a fitted model against the measured depth, summed over cameras.

    Attributes
    ----------
    supported : int
        Visible model points whose measured depth agrees (within :data:`DEPTH_TOL`).
    occluded : int
        Model points with something measured in front of them.
    contradicted : int
        Model points where the camera sees past the model (free space where the model is).
    """

    supported: int = 0
    occluded: int = 0
    contradicted: int = 0

    @property
    def consistency(self) -> float:
        """Fraction of the non-occluded model points that the depth confirms."""
        return self.supported / max(1, self.supported + self.contradicted)

    @property
    def visibility(self) -> float:
        """Fraction of the (self-unoccluded) model points actually seen."""
        return self.supported / max(1, self.supported + self.occluded + self.contradicted)


def verify(
    label: str, position: np.ndarray, yaw: float, depths: list[np.ndarray], cameras: list[Camera]
) -> Support:
    """Compare a fitted model with every camera's depth image.

    Model points facing a camera are projected; those hidden by the model itself (more than 1 cm
    behind the nearest model point in a 4x4-pixel cell) are ignored; the rest are supported,
    occluded or contradicted by the measured depth at their pixel.

    Parameters
    ----------
    label : str
    position : ndarray, shape (3,)
    yaw : float
    depths : list of ndarray, each shape (H, W)
        Metric depth images.
    cameras : list of Camera

    Returns
    -------
    Support
    """
    s = Support()
    for depth, cam in zip(depths, cameras, strict=True):
        pts, _ = _facing(label, position, yaw, cam.eye)
        uv, z = cam.world_to_pixels(pts)
        u = np.round(uv[:, 0]).astype(int)
        v = np.round(uv[:, 1]).astype(int)
        inside = (u >= 0) & (u < cam.width) & (v >= 0) & (v < cam.height) & (z > 0)
        u, v, z = u[inside], v[inside], z[inside]
        if len(z) == 0:
            continue
        cell = (v // 4) * (cam.width // 4 + 1) + (u // 4)
        nearest = np.full(cell.max() + 1, np.inf)
        np.minimum.at(nearest, cell, z)
        front = z <= nearest[cell] + 0.01
        u, v, z = u[front], v[front], z[front]
        measured = depth[v, u]
        tol = DEPTH_TOL * np.maximum(1.0, z)
        s.supported += int(np.sum(np.abs(measured - z) < tol))
        s.occluded += int(np.sum(measured <= z - tol))
        s.contradicted += int(np.sum(measured >= z + tol))
    return s
