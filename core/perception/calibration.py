"""Checking a camera's calibration against the arm, whose pose the robot knows.

After :func:`~core.perception.segmentation.level_camera` the table has fixed the camera's tilt and
height; a rotation about the vertical and a horizontal offset cannot show on a flat table. The arm
can: its surface (sampled from the meshes the robot model is drawn with) is placed at the measured
joint angles, and the camera's remaining three degrees of freedom are fitted so that the depth of
the arm's pixels lies on that surface (point-to-plane Gauss-Newton with a shrinking gate).
The correction is kept only when enough of the arm is seen and the fit agrees well; it is capped
at :data:`MAX_TURN_DEG` and :data:`MAX_SHIFT`, a few times the expected calibration error.
"""

from __future__ import annotations

from dataclasses import replace
from functools import cache

import numpy as np
import pybullet as p
from scipy.spatial import cKDTree

from core.perception.cameras import Camera

__all__ = ["MAX_SHIFT", "MAX_TURN_DEG", "ArmSurface", "arm_surface", "refine_camera"]

SPACING = 0.004
"""Surface samples per mesh: about one per this many metres squared of area, capped."""
MIN_POINTS = 400
"""Arm pixels needed to trust the check."""
MAX_TURN_DEG = 3.0
MAX_SHIFT = 0.015
POINT_STD = 0.003
"""Depth noise plus the surface sampling's error of one arm point (m)."""
EFFECTIVE_POINTS = 60
"""The arm points count as this many independent ones (their errors are correlated)."""
PRIOR_TURN_DEG = 0.6
PRIOR_SHIFT = 0.003
"""Prior standard deviations of the calibration error (about the expected error)."""
PRIOR = np.diag([1 / np.radians(PRIOR_TURN_DEG) ** 2, 1 / PRIOR_SHIFT**2, 1 / PRIOR_SHIFT**2])


def _read_obj(path: str) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (V, 3) and triangles (T, 3) of a Wavefront OBJ file (polygons fanned)."""
    verts, tris = [], []
    with open(path) as fh:
        for line in fh:
            if line.startswith("v "):
                verts.append([float(v) for v in line.split()[1:4]])
            elif line.startswith("f "):
                idx = [int(tok.split("/")[0]) - 1 for tok in line.split()[1:]]
                tris += [(idx[0], idx[k], idx[k + 1]) for k in range(1, len(idx) - 1)]
    return np.asarray(verts, dtype=float), np.asarray(tris, dtype=np.int64)


@cache
def _surface(path: str, scale: tuple[float, float, float]) -> tuple[np.ndarray, np.ndarray]:
    """Area-weighted surface samples (N, 3) with unit normals (N, 3) of a mesh file."""
    v, t = _read_obj(path)
    v = v * np.asarray(scale)
    a, b, c = v[t[:, 0]], v[t[:, 1]], v[t[:, 2]]
    cross = np.cross(b - a, c - a)
    area = 0.5 * np.linalg.norm(cross, axis=1)
    keep = area > 1e-12
    a, b, c, cross, area = a[keep], b[keep], c[keep], cross[keep], area[keep]
    n = int(np.clip(area.sum() / SPACING**2, 200, 4000))
    rng = np.random.default_rng(0)
    pick = rng.choice(len(area), n, p=area / area.sum())
    r1, r2 = rng.uniform(size=(2, n))
    s = np.sqrt(r1)
    pts = (1 - s)[:, None] * a[pick] + (s * (1 - r2))[:, None] * b[pick] + (s * r2)[:, None] * c[
        pick]
    nrm = cross[pick] / np.linalg.norm(cross[pick], axis=1, keepdims=True)
    return pts, nrm


class ArmSurface:
    """The arm's visible surface in the world frame at its current joint angles.

    Attributes
    ----------
    points, normals : ndarray, shape (N, 3)
    tree : cKDTree
    """

    def __init__(self, points: np.ndarray, normals: np.ndarray) -> None:
        self.points = points
        self.normals = normals
        self.tree = cKDTree(points)


def _matrix(q) -> np.ndarray:
    return np.asarray(p.getMatrixFromQuaternion(q)).reshape(3, 3)


def arm_surface(world) -> ArmSurface | None:
    """Sample the arm's drawn surface at its joint angles; None if the world has no arm."""
    arm = getattr(world, "arm", None)
    if arm is None:
        return None
    body, client = arm.body, world.client
    pts, nrms = [], []
    for s in p.getVisualShapeData(body, physicsClientId=client):
        link, kind, scale, path = s[1], s[2], s[3], s[4].decode()
        if kind != p.GEOM_MESH or not path:
            continue
        if link < 0:
            pos, orn = p.getBasePositionAndOrientation(body, physicsClientId=client)
            # the base's visual frame is given from its inertial frame; undo its offset
            inertial = p.getDynamicsInfo(body, -1, physicsClientId=client)
            R0 = _matrix(orn)
            Ri = _matrix(inertial[4])
            R0, t0 = R0 @ Ri.T, np.asarray(pos) - R0 @ Ri.T @ np.asarray(inertial[3])
        else:
            st = p.getLinkState(body, link, computeForwardKinematics=True,
                                physicsClientId=client)
            R0, t0 = _matrix(st[5]), np.asarray(st[4])
        R = R0 @ _matrix(s[6])
        t = R0 @ np.asarray(s[5]) + t0
        v, n = _surface(path, tuple(scale))
        pts.append(v @ R.T + t)
        nrms.append(n @ R.T)
    if not pts:
        return None
    return ArmSurface(np.vstack(pts), np.vstack(nrms))


def refine_camera(camera: Camera, points: np.ndarray, surface: ArmSurface,
                  iterations: int = 20) -> tuple[Camera, dict]:
    """Turn the camera about the vertical through its centre and shift it horizontally so that
    its arm points (N, 3, world frame, lifted with ``camera``) lie on the arm's surface.

    Returns the corrected camera (the same one when the check is not trusted) and a report:
    ``used`` (bool), ``points``, ``turn_deg``, ``shift_m`` (3,), ``inliers`` (share within 5 mm).
    """
    report = {"used": False, "points": int(len(points)), "turn_deg": 0.0,
              "shift_m": [0.0, 0.0, 0.0], "inliers": 0.0}
    if len(points) < MIN_POINTS:
        return camera, report
    rng = np.random.default_rng(0)
    q0 = points[rng.choice(len(points), min(len(points), 1500), replace=False)]
    eye = np.asarray(camera.eye, dtype=float)
    facing = np.einsum("ij,ij->i", eye - surface.points, surface.normals) > 0
    pts, nrm = surface.points[facing], surface.normals[facing]
    if len(pts) < 50:
        return camera, report
    tree = cKDTree(pts)
    psi, shift = 0.0, np.zeros(2)
    ez = np.array([0.0, 0.0, 1.0])

    def moved(q: np.ndarray) -> np.ndarray:
        c, s = np.cos(psi), np.sin(psi)
        Rz = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        return (q - eye) @ Rz.T + eye + np.array([shift[0], shift[1], 0.0])

    for it in range(iterations):
        q = moved(q0)
        d, j = tree.query(q, distance_upper_bound=0.05)
        ok = np.isfinite(d) & (d < max(0.03 * 0.8**it, 0.006))
        if ok.sum() < MIN_POINTS // 2:
            return camera, report
        n = nrm[j[ok]]
        r = np.einsum("ij,ij->i", n, pts[j[ok]] - q[ok])
        J = np.column_stack([np.einsum("ij,ij->i", n, np.cross(ez, q[ok] - eye)),
                             n[:, 0], n[:, 1]])
        # MAP step: the arm points weigh as EFFECTIVE_POINTS independent ones of POINT_STD,
        # the correction has a prior of PRIOR_TURN / PRIOR_SHIFT; a part of the arm that shows
        # one direction only (a round base) corrects that direction only
        weight = EFFECTIVE_POINTS / (ok.sum() * POINT_STD**2)
        x = np.array([psi, *shift])
        A = weight * J.T @ J + PRIOR
        delta = np.linalg.solve(A, weight * J.T @ r - PRIOR @ x)
        psi += float(np.clip(delta[0], -0.01, 0.01))
        shift += np.clip(delta[1:], -0.005, 0.005)
        if abs(delta[0]) < 1e-5 and np.linalg.norm(delta[1:]) < 2e-5:
            break
    d, _ = tree.query(moved(q0), distance_upper_bound=0.05)
    inliers = float(np.mean(d < 0.005))
    report.update(turn_deg=float(np.degrees(psi)), shift_m=[float(shift[0]), float(shift[1]), 0.0],
                  inliers=inliers)
    if (inliers < 0.5 or abs(np.degrees(psi)) > MAX_TURN_DEG
            or np.linalg.norm(shift) > MAX_SHIFT):
        return camera, report
    c, s = np.cos(psi), np.sin(psi)
    Rz = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    t = np.array([shift[0], shift[1], 0.0])

    def move(x) -> tuple[float, float, float]:
        return tuple(float(v) for v in Rz @ (np.asarray(x, dtype=float) - eye) + eye + t)

    fixed = replace(camera, eye=move(camera.eye), target=move(camera.target),
                    up=tuple(float(v) for v in Rz @ np.asarray(camera.up, dtype=float)),
                    _cache={})
    report["used"] = True
    return fixed, report
