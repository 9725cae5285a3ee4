"""Vision mode: objects, 6-D poses and confidences from RGB-D frames and the calibration alone.

Pipeline: :func:`~core.perception.segmentation.segment` splits each frame into colour clusters
above the measured table plane; each cluster gets a label from its colour (white and grey ones
from their tint; the robot's and the station shaft's greys are ignored) if its footprint is
plausible for that object, its pose from :func:`~core.perception.fitting.fit_pose`; fits of one
label that overlap (fragments of one object, or the same object seen by two cameras) are merged
and refitted on the union of their points. The confidence comes from the projective check of the
final model against every camera's depth: it falls when the depth contradicts the model or when
most of the model is hidden.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from scipy.spatial import cKDTree

from core.objects import model_for
from core.perception.cameras import Camera, RGBDImage
from core.perception.fitting import Fit, Support, canonical_yaw, fit_pose, rot_z, verify
from core.perception.models import point_model
from core.perception.segmentation import NEUTRAL, Cluster, segment
from core.perception.types import CONFIDENCE_THRESHOLD, DetectedObject

__all__ = ["Candidate", "confidence", "detect", "name_instances", "yaw_quaternion"]


@dataclass
class Candidate:
    """One hypothesised object before thresholding.

    Attributes
    ----------
    label : str
        Catalogue label (no instance suffix).
    clusters : list of Cluster
    fit : Fit
    support : Support or None
    """

    label: str
    clusters: list[Cluster]
    fit: Fit
    support: Support | None = None


def yaw_quaternion(yaw: float) -> np.ndarray:
    """Quaternion ``[x, y, z, w]`` of a rotation about z, shape (4,)."""
    return np.array([0.0, 0.0, np.sin(yaw / 2), np.cos(yaw / 2)])


def confidence(support: Support, fit: Fit) -> float:
    """Confidence in [0, 1] from the projective check and the ICP inlier fraction.

    Full marks need at least 80 % of the unhidden model confirmed by depth, 90 % of the observed
    points on the model, and a third of the model's camera-facing surface in view; an object seen
    only through a small gap scores low, an object whose fitted model is contradicted by the depth
    (a wrong label or a wrong pose) scores near zero.
    """
    consistent = np.clip((support.consistency - 0.5) / 0.3, 0.0, 1.0)
    seen = np.clip(support.visibility / 0.33, 0.0, 1.0)
    inliers = np.clip((fit.inliers - 0.5) / 0.4, 0.0, 1.0)
    return float(consistent * seen * inliers)


def _plausible(label: str, points: np.ndarray) -> bool:
    """Whether a cluster's footprint and height could belong to the object (at most a bit more).

    Colour alone names a cluster; this only rejects clusters that are far too big (a grey robot
    link whose tint drifts towards the ring's, say).
    """
    (_, _), (a, b), _ = cv2.minAreaRect((points[:, :2] * 1000.0).astype(np.float32))
    w, d, h = model_for(label).size
    reach = np.hypot(w, d)
    return max(a, b) / 1000.0 < 1.25 * reach and float(np.ptp(points[:, 2])) < h + 0.02


def _observed(clusters: list[Cluster], n_cameras: int) -> list[np.ndarray]:
    """Points of some clusters grouped by camera: a list of arrays (N_c, 3), one per camera."""
    return [
        np.vstack([c.points for c in clusters if c.camera == k] or [np.empty((0, 3))])
        for k in range(n_cameras)
    ]


def _explains(a: Candidate, b: Candidate) -> bool:
    """Whether most of ``a``'s points lie on ``b``'s fitted model (within 1.5 cm)."""
    pm = point_model(b.label)
    model = pm.points @ rot_z(b.fit.yaw).T + b.fit.position
    pts = np.vstack([c.points for c in a.clusters])[::7]
    dist, _ = cKDTree(model).query(pts, distance_upper_bound=0.015)
    return bool(np.mean(np.isfinite(dist)) > 0.5)


def _groups(cands: list[Candidate], reach: float) -> list[list[Candidate]]:
    """Connected groups of candidates of one label that are one object.

    Two candidates join when their fitted centres are within ``reach`` in x-y, or when one's points
    lie on the other's fitted model (a fragment fitted badly on its own).
    """
    parent = list(range(len(cands)))

    def root(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    for i in range(len(cands)):
        for j in range(i + 1, len(cands)):
            a, b = cands[i], cands[j]
            gap = np.linalg.norm(a.fit.position[:2] - b.fit.position[:2])
            if gap < reach or _explains(a, b) or _explains(b, a):
                parent[root(i)] = root(j)
    roots = sorted({root(i) for i in range(len(cands))})
    return [[c for i, c in enumerate(cands) if root(i) == r] for r in roots]


def _merge(
    cands: list[Candidate], cameras: list[Camera], table_z: float, depths: list[np.ndarray]
) -> list[Candidate]:
    """Join candidates of one label whose fitted centres are closer than the object could be."""
    out: list[Candidate] = []
    for label in sorted({c.label for c in cands}):
        group = [c for c in cands if c.label == label]
        w, d, _ = model_for(label).size
        for members in _groups(group, 0.6 * min(w, d)):
            if len(members) == 1:
                out.append(members[0])
                continue
            clusters = [c for m in members for c in m.clusters]
            fit = fit_pose(label, _observed(clusters, len(cameras)), cameras, table_z, depths)
            out.append(Candidate(label, clusters, fit))
    return out


def name_instances(objects: list[DetectedObject]) -> list[DetectedObject]:
    """Suffix repeated labels in place (``apple``, ``apple_2``, ...), ordered by x then y."""
    objects.sort(key=lambda o: (o.label, round(float(o.position[0]), 4), float(o.position[1])))
    seen: dict[str, int] = {}
    for o in objects:
        seen[o.label] = seen.get(o.label, 0) + 1
        if seen[o.label] > 1:
            o.label = f"{o.label}_{seen[o.label]}"
    return objects


def detect(
    images: list[RGBDImage],
    threshold: float = CONFIDENCE_THRESHOLD,
    table_prior: float = 0.0,
    keep_all: bool = False,
) -> list[DetectedObject]:
    """Detect, label and localise catalogue objects in calibrated RGB-D frames.

    Parameters
    ----------
    images : list of RGBDImage
        One frame per camera (their ``camera`` carries the calibration).
    threshold : float
        Detections with a lower confidence are dropped.
    table_prior : float
        Expected table height (m).
    keep_all : bool
        Keep low-confidence detections too (for diagnostics).

    Returns
    -------
    list of DetectedObject
        ``source="vision"``; instance-suffixed labels; canonical orientations for symmetric
        objects; the catalogue size of the fitted model.
    """
    cameras = [im.camera for im in images]
    clusters, table_z = segment(images, table_prior)
    depths = [im.depth for im in images]
    cands: list[Candidate] = []
    for cl in clusters:
        label = cl.colour
        if label == NEUTRAL or not _plausible(label, cl.points):
            continue
        fit = fit_pose(label, _observed([cl], len(cameras)), cameras, table_z, depths)
        cands.append(Candidate(label, [cl], fit))
    cands = _merge(cands, cameras, table_z, depths)
    found: list[DetectedObject] = []
    for c in cands:
        c.support = verify(c.label, c.fit.position, c.fit.yaw, depths, cameras)
        conf = confidence(c.support, c.fit)
        if conf < threshold and not keep_all:
            continue
        m = model_for(c.label)
        yaw = canonical_yaw(c.fit.yaw, m.symmetry)
        found.append(DetectedObject(c.label, c.fit.position, yaw_quaternion(yaw), m.size,
                                    confidence=conf, source="vision"))
    return name_instances(found)
