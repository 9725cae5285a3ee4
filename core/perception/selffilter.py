"""The arm's own pixels: its collision hulls at the measured joint angles.

A robot knows where its links are (joint encoders and its model); points inside a link's convex
collision hull (bounded by a 26-sided polytope), grown by :data:`MARGIN`, are the arm and not an
object. The hulls are those of the URDF's collision meshes, placed with the links' poses from the
simulator's forward kinematics (what the joint encoders give a real arm).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import numpy as np
import pybullet as p
from scipy.spatial import ConvexHull

from core.perception.calibration import ArmSurface, arm_surface

__all__ = ["MARGIN", "ArmModel", "arm_model"]

MARGIN = 0.015
"""Growth of every hull (m): the collision meshes are simplified, and depth is noisy."""


def _directions() -> np.ndarray:
    """The 26 unit directions of a 26-DOP: faces, edges and corners of a cube, shape (26, 3)."""
    d = np.array([(i, j, k) for i in (-1, 0, 1) for j in (-1, 0, 1) for k in (-1, 0, 1)
                  if (i, j, k) != (0, 0, 0)], dtype=float)
    return d / np.linalg.norm(d, axis=1, keepdims=True)


@cache
def _hull(path: str, scale: tuple[float, float, float]) -> tuple[np.ndarray, np.ndarray, float]:
    """Bounding planes (26, 4) ``n . x + d <= 0`` inside, centre (3,) and radius of a mesh file.

    The planes are the mesh's tightest 26-sided discrete-orientation polytope (a slightly larger
    enclosure than its convex hull, and 10-20 times fewer planes to test).
    """
    verts = []
    with open(path) as fh:
        for line in fh:
            if line.startswith("v "):
                verts.append([float(v) for v in line.split()[1:4]])
    pts = np.asarray(verts) * np.asarray(scale)
    pts = pts[ConvexHull(pts).vertices]
    n = _directions()
    planes = np.column_stack([n, -(pts @ n.T).max(axis=0)])
    centre = pts.mean(axis=0)
    return planes, centre, float(np.max(np.linalg.norm(pts - centre, axis=1)))


def _matrix(q) -> np.ndarray:
    return np.asarray(p.getMatrixFromQuaternion(q)).reshape(3, 3)


@dataclass
class ArmModel:
    """The arm's hulls in the world frame.

    Attributes
    ----------
    planes : list of ndarray, each shape (F, 4)
        World-frame facet planes of each hull (outward unit normals).
    spheres : ndarray, shape (L, 4)
        Bounding sphere (centre, radius) of each hull, for a quick rejection.
    surface : ArmSurface or None
        The arm's drawn surface (:mod:`~core.perception.calibration`), to check the cameras.
    """

    planes: list[np.ndarray]
    spheres: np.ndarray
    surface: ArmSurface | None = None

    def contains(self, points: np.ndarray, margin: float = MARGIN) -> np.ndarray:
        """Which of ``points`` (N, 3) lie within ``margin`` of a hull, bool (N,)."""
        pts = np.asarray(points, dtype=np.float64)
        inside = np.zeros(len(pts), dtype=bool)
        for planes, sphere in zip(self.planes, self.spheres, strict=True):
            near = np.linalg.norm(pts - sphere[:3], axis=1) < sphere[3] + margin
            if not near.any():
                continue
            q = pts[near]
            dist = (q @ planes[:, :3].T + planes[:, 3]).max(axis=1)
            idx = np.nonzero(near)[0]
            inside[idx[dist < margin]] = True
        return inside


def arm_model(world) -> ArmModel | None:
    """The hulls of ``world.arm`` at its current joint angles; None if there is no arm."""
    arm = getattr(world, "arm", None)
    if arm is None:
        return None
    body, client = arm.body, world.client
    planes, spheres = [], []
    for link in range(-1, p.getNumJoints(body, physicsClientId=client)):
        shapes = p.getCollisionShapeData(body, link, physicsClientId=client)
        if link < 0:
            pos, orn = p.getBasePositionAndOrientation(body, physicsClientId=client)
        else:
            st = p.getLinkState(body, link, computeForwardKinematics=True,
                                physicsClientId=client)
            pos, orn = st[0], st[1]  # the link's inertial frame, as the shape data is given in
        R0, t0 = _matrix(orn), np.asarray(pos)
        for s in shapes:
            if s[2] != p.GEOM_MESH:
                continue
            eqs, centre, radius = _hull(s[4].decode(), tuple(s[3]))
            R = R0 @ _matrix(s[6])
            t = R0 @ np.asarray(s[5]) + t0
            n = eqs[:, :3] @ R.T
            planes.append(np.column_stack([n, eqs[:, 3] - n @ t]))
            spheres.append([*(R @ centre + t), radius])
    return ArmModel(planes, np.asarray(spheres).reshape(-1, 4), arm_surface(world))
