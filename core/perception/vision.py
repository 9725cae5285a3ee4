"""Vision mode: objects, 6-D poses and confidences from RGB-D frames and the calibration alone.

Pipeline:

1. :func:`~core.perception.segmentation.segment` levels each camera on the table, removes the
   arm and splits what stands on the table into 3-D clusters, from geometry only;
2. the classifier (:mod:`~core.perception.classifier`, trained on domain-randomized renders)
   gives each cluster class probabilities from its crop and its size and shape;
3. each likely catalogue label is fitted to the cluster over the object's resting poses
   (:func:`~core.perception.fitting.fit_pose`) and scored by how much of the cluster the fitted
   model explains and how well the depth confirms it; the label is the one the image and the
   geometry agree on. What the accepted model does not explain (an apple on the plate, a ring on
   the station's shaft, a neighbour touching it) is segmented again and goes through the same
   steps;
4. a cluster no catalogue model explains is ``unknown`` (an object the catalogue does not know)
   or dropped as background (sensor debris, particles); one that the fitted model of an accepted
   object explains (the inside of an open box, split off at its rim) joins that object;
5. fits of one label that are one object (fragments, or the same object seen by two cameras) are
   merged and refitted on the union of their points; a smaller candidate or unknown cluster that
   a refitted model explains joins it; the confidence comes from the projective check of the
   final model against every camera's depth.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import cv2
import numpy as np
from scipy.spatial import cKDTree

from core.objects import OBJECTS, model_for
from core.perception.cameras import Camera, RGBDImage
from core.perception.classifier import BACKGROUND, UNKNOWN, Classifier, default_classifier
from core.perception.features import cluster_features
from core.perception.fitting import Fit, Support, canonical_quaternion, fit_pose, verify
from core.perception.models import point_model
from core.perception.segmentation import MIN_PIXELS, Cluster, Frame, region_clusters, segment
from core.perception.types import CONFIDENCE_THRESHOLD, DetectedObject

__all__ = ["Candidate", "confidence", "detect", "name_instances", "required_fit",
           "yaw_quaternion"]

EXPLAINED = 0.006
"""A point within this distance of a fitted model's surface is explained by it (m): three
standard deviations of the depth noise at 1.2 m."""
MIN_FIT = 0.6
"""Least fit score (explained share x depth consistency) to accept a catalogue label."""
SURE_FIT = 0.95
"""A fit this good accepts a label the classifier gives at least :data:`MIN_PROB_FIT` (an object
of a colour never trained on is still found by its shape)."""
MIN_PROB = 0.2
MIN_PROB_FIT = 0.03
CANDIDATES = 3
"""Catalogue labels tried per cluster at most (the likeliest)."""
MAX_DEPTH = 2
"""How many times what a model leaves unexplained is segmented again."""
MIN_UNKNOWN = 0.3
"""A cluster no catalogue model explains is ``unknown`` when the classifier gives ``unknown``
at least this probability (or more than any catalogue label); otherwise it is taken for part of
a catalogue object seen too little to fit, and dropped."""
SMALL_FRAGMENT = 600
"""An unknown cluster of fewer pixels joins a larger unknown one up to 3 cm away."""
UNKNOWN_MIN_SIZE = 0.025
"""An unknown object is reported when its footprint's long side and its top reach this (m)."""


@dataclass
class Candidate:
    """One hypothesised catalogue object before thresholding.

    Attributes
    ----------
    label : str
        Catalogue label (no instance suffix).
    clusters : list of Cluster
    fit : Fit
    probability : float
        The classifier's probability of ``label`` (the largest over the clusters).
    support : Support or None
    refit : bool
        The clusters changed since the fit (fragments joined, unexplained points removed).
    score : float
        Fit score of the fit (share of the points explained x depth consistency).
    """

    label: str
    clusters: list[Cluster]
    fit: Fit
    probability: float = 1.0
    support: Support | None = None
    refit: bool = False
    score: float = 0.0


@dataclass
class _Unknown:
    clusters: list[Cluster] = field(default_factory=list)
    probability: float = 0.0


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


def required_fit(p_label: float, p_unknown: float) -> float:
    """Least fit score that accepts a catalogue label of probability ``p_label``.

    :data:`MIN_FIT` when the classifier does not think the cluster is an unknown object, rising
    to :data:`SURE_FIT` as it does (an object of a colour never trained on, say, can still be
    taken for what its shape says, but only on near-perfect geometric evidence); below
    :data:`MIN_PROB_FIT` a label is not tried at all.
    """
    if p_label < MIN_PROB_FIT:
        return np.inf
    doubt = p_unknown / max(p_unknown + p_label, 1e-9)
    if p_label < MIN_PROB:
        doubt = 1.0
    return MIN_FIT + (SURE_FIT - MIN_FIT) * doubt


def _observed(clusters: list[Cluster], n_cameras: int) -> list[np.ndarray]:
    """Points of some clusters grouped by camera: a list of arrays (N_c, 3), one per camera."""
    return [
        np.vstack([c.points for c in clusters if c.camera == k] or [np.empty((0, 3))])
        for k in range(n_cameras)
    ]


_TREES: dict[str, cKDTree] = {}


def _model_tree(label: str) -> cKDTree:
    if label not in _TREES:
        _TREES[label] = cKDTree(point_model(label).points)
    return _TREES[label]


def _distance(label: str, fit: Fit, points: np.ndarray) -> np.ndarray:
    """Distance of each point (N, 3) to a fitted model's surface samples (inf beyond 5 cm)."""
    local = (points - fit.position) @ fit.rotation
    d, _ = _model_tree(model_for(label).label).query(local, distance_upper_bound=0.05)
    return d


def _on_model(label: str, fit: Fit, points: np.ndarray) -> np.ndarray:
    """Which points (N, 3) lie on a fitted model's surface, bool (N,).

    Within :data:`EXPLAINED` of the nearest sample's tangent plane and 1 cm of the sample (or
    within 4 mm of it outright, at edges where the nearest sample belongs to the other face).
    """
    pm = point_model(label)
    local = (points - fit.position) @ fit.rotation
    d, j = _model_tree(model_for(label).label).query(local, distance_upper_bound=0.05)
    ok = np.isfinite(d)
    plane = np.full(len(points), np.inf)
    jj = j[ok]
    plane[ok] = np.abs(np.einsum("ij,ij->i", local[ok] - pm.points[jj], pm.normals[jj]))
    return (d < 0.004) | ((d < 0.010) & (plane < EXPLAINED))


def _explains(a: Candidate, b: Candidate) -> bool:
    """Whether most of ``a``'s points lie on ``b``'s fitted model (within 1.5 cm)."""
    pts = np.vstack([c.points for c in a.clusters])[::7]
    return bool(np.mean(_distance(b.label, b.fit, pts) < 0.015) > 0.5)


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


def _merge(cands: list[Candidate], cameras: list[Camera], table_z: float,
           depths: list[np.ndarray]) -> list[Candidate]:
    """Join candidates of one label whose fits are one object, refit on their union."""
    out: list[Candidate] = []
    for label in sorted({c.label for c in cands}):
        group = [c for c in cands if c.label == label]
        w, d, _ = model_for(label).size
        for members in _groups(group, 0.6 * min(w, d)):
            if len(members) == 1 and not members[0].refit:
                out.append(members[0])
                continue
            clusters = [c for m in members for c in m.clusters]
            best = max(members, key=lambda m: sum(len(c.points) for c in m.clusters))
            fit = fit_pose(label, _observed(clusters, len(cameras)), cameras, table_z, depths,
                           init=best.fit if len(members) == 1 or best.score >= 0.8 else None)
            out.append(Candidate(label, clusters, fit, max(m.probability for m in members),
                                 score=best.score))
    return out


def _points(c) -> np.ndarray:
    return np.vstack([cl.points for cl in c.clusters])


def _suppress(cands: list[Candidate], unknowns: list[_Unknown], cameras: list[Camera],
              table_z: float, depths: list[np.ndarray], share: float = 0.5):
    """Fragments that an object's refitted model explains join it.

    Once objects are fitted on all their points (both cameras, fragments joined), a smaller
    candidate or an unknown cluster whose points mostly lie on a larger object's model is a piece
    of that object seen apart (the end of a can lying on its side, the edge of a box behind the
    arm), not an object of its own; the grown objects are refined once more.
    """
    order = sorted(cands, key=lambda c: -len(_points(c)))
    kept: list[Candidate] = []
    grown: set[int] = set()
    for c in order:
        pts = _points(c)[::3]
        host = next((k for k in kept if np.mean(_on_model(k.label, k.fit, pts)) > share), None)
        if host is None:
            kept.append(c)
        else:
            host.clusters += c.clusters
            grown.add(id(host))
    left: list[_Unknown] = []
    for u in unknowns:
        pts = np.vstack([cl.points for cl in u.clusters])[::3]
        host = next((k for k in kept if np.mean(_on_model(k.label, k.fit, pts)) > share), None)
        if host is None:
            left.append(u)
        else:
            host.clusters += u.clusters
            grown.add(id(host))
    for k in kept:
        if id(k) in grown:
            k.fit = fit_pose(k.label, _observed(k.clusters, len(cameras)), cameras, table_z,
                             depths, init=k.fit)
    return kept, left


def name_instances(objects: list[DetectedObject]) -> list[DetectedObject]:
    """Suffix repeated labels in place (``apple``, ``apple_2``, ...), ordered by x then y."""
    objects.sort(key=lambda o: (o.label, round(float(o.position[0]), 4), float(o.position[1])))
    seen: dict[str, int] = {}
    for o in objects:
        seen[o.label] = seen.get(o.label, 0) + 1
        if seen[o.label] > 1:
            o.label = f"{o.label}_{seen[o.label]}"
    return objects


class _Detector:
    """One detection run over a set of frames."""

    def __init__(self, frames: list[Frame], classifier: Classifier, table_z: float,
                 trace: list | None = None) -> None:
        self.trace = trace
        self.frames = frames
        self.cameras = [f.camera for f in frames]
        self.depths = [f.image.depth for f in frames]
        self.table_z = table_z
        self.clf = classifier
        self.known = [c for c in classifier.classes if c in OBJECTS]

    def probabilities(self, clusters: list[Cluster]) -> list[dict[str, float]]:
        if not clusters:
            return []
        pairs = [cluster_features(self.frames[c.camera], c) for c in clusters]
        probs = self.clf.probabilities(np.stack([p[0] for p in pairs]),
                                       np.stack([p[1] for p in pairs]))
        return [dict(zip(self.clf.classes, map(float, row), strict=True)) for row in probs]

    def try_label(self, label: str, cluster: Cluster) -> tuple[Fit, float, np.ndarray]:
        """Fit ``label`` to one cluster: the fit, its score, and which points it explains.

        The score is the depth's consistency with the fitted model times the larger of the share
        of the cluster it explains and the share of the model's view the depth confirms: an
        object touching another explains half its cluster but shows all of itself; an object
        behind another shows a little of itself but explains all its cluster; a model fitted
        into part of a larger unknown thing does neither.
        """
        fit = fit_pose(label, _observed([cluster], len(self.cameras)), self.cameras,
                       self.table_z, self.depths)
        near = _on_model(label, fit, cluster.points)
        s = verify(label, fit.position, fit.rotation, self.depths, self.cameras)
        return fit, float(s.consistency * max(np.mean(near), s.visibility)), near

    def decide(self, cluster: Cluster, probs: dict[str, float]):
        """A Candidate with the points it leaves unexplained, or ``unknown`` / ``background``."""
        ranked = sorted(self.known, key=lambda k: -probs[k])[:CANDIDATES]
        best = None
        tried = {}
        for label in ranked:
            p = probs[label]
            if p < MIN_PROB_FIT:
                break
            fit, score, near = self.try_label(label, cluster)
            tried[label] = round(score, 3)
            accept = score >= required_fit(p, probs[UNKNOWN])
            if accept and (best is None or np.sqrt(p) * score > np.sqrt(best[1]) * best[2]):
                best = (label, p, score, fit, near)
            if accept and p >= 0.8 and score >= 0.75:
                break  # the image and the geometry agree: no need to try the others
        if self.trace is not None:
            top = sorted(probs.items(), key=lambda kv: -kv[1])[:3]
            self.trace.append({"camera": cluster.camera, "pixels": len(cluster.pixels),
                               "centre": np.round(cluster.points.mean(axis=0), 3).tolist(),
                               "probabilities": {k: round(v, 3) for k, v in top},
                               "fits": tried, "label": best[0] if best else None,
                               "cluster": cluster})
        if best is None:
            strongest = max(probs[k] for k in self.known) if self.known else 0.0
            unknown = probs[UNKNOWN] >= max(probs[BACKGROUND], min(strongest, MIN_UNKNOWN))
            # a catalogue object seen too little to fit is neither reported nor called unknown
            return UNKNOWN if unknown else BACKGROUND, None
        label, p, score, fit, near = best
        mine = Cluster(cluster.camera, cluster.pixels[near], cluster.points[near])
        rest = Cluster(cluster.camera, cluster.pixels[~near], cluster.points[~near])
        return Candidate(label, [mine], fit, p, refit=bool(np.mean(near) < 0.95),
                         score=score), rest

    def leftovers(self, rest: Cluster) -> list[Cluster]:
        """What a model did not explain, segmented again."""
        if rest is None or len(rest.pixels) < MIN_PIXELS:
            return []
        frame = self.frames[rest.camera]
        return region_clusters(frame, rest.mask(frame.above.shape))

    def owner(self, cands: list[Candidate], cluster: Cluster,
              share: float = 0.6) -> Candidate | None:
        """The accepted object whose fitted model explains most of a cluster, if any."""
        pts = cluster.points[::3]
        for c in cands:
            if np.mean(_on_model(c.label, c.fit, pts)) > share:
                return c
        return None

    def run(self, clusters: list[Cluster]) -> tuple[list[Candidate], list[_Unknown]]:
        """Decide every cluster, camera by camera: a cluster of a later camera that an object
        found in an earlier one explains joins it without a fit of its own."""
        cands: list[Candidate] = []
        unknown: list[tuple[Cluster, float]] = []
        for cam in sorted({c.camera for c in clusters}):
            todo = []
            for cl in (c for c in clusters if c.camera == cam):
                owner = self.owner(cands, cl, 0.8) if cam > 0 else None
                if owner is not None:
                    owner.clusters.append(cl)
                    owner.refit = True
                else:
                    todo.append(cl)
            self.decide_all(todo, cands, unknown)
        return self.absorb(cands, unknown)

    def decide_all(self, clusters: list[Cluster], cands: list[Candidate],
                   unknown: list[tuple[Cluster, float]]) -> None:
        """Largest clusters first; before a cluster is decided, an object accepted earlier that
        explains it takes it (the outer wall of a can whose inside was seen apart)."""
        probs = self.probabilities(clusters)
        queue = sorted(zip(clusters, probs, [0] * len(clusters), strict=True),
                       key=lambda item: -len(item[0].pixels))
        while queue:
            cl, pr, level = queue.pop(0)
            owner = self.owner(cands, cl)
            if owner is not None:
                owner.clusters.append(cl)
                owner.refit = True
                continue
            out, rest = self.decide(cl, pr)
            if isinstance(out, Candidate):
                cands.append(out)
                if level < MAX_DEPTH:
                    more = self.leftovers(rest)
                    queue += list(zip(more, self.probabilities(more), [level + 1] * len(more),
                                      strict=True))
                    queue.sort(key=lambda item: -len(item[0].pixels))
            elif out == UNKNOWN:
                unknown.append((cl, pr[UNKNOWN] / max(1e-9, pr[UNKNOWN] + pr[BACKGROUND])))

    def absorb(self, cands: list[Candidate], unknown: list[tuple[Cluster, float]]):
        """Unknown clusters that an accepted object's model explains join that object."""
        left: list[_Unknown] = []
        for cl, p in unknown:
            owner = self.owner(cands, cl)
            if owner is not None:
                owner.clusters.append(cl)
                owner.refit = True
            else:
                left.append(_Unknown([cl], p))
        return cands, left


def _merge_unknown(items: list[_Unknown], gap: float = 0.01,
                   fragment_gap: float = 0.03) -> list[_Unknown]:
    """Unknown clusters (of any camera) that are one object: their points come within ``gap``,
    or within ``fragment_gap`` when one is a small fragment (the neck of a bottle lying down,
    split from its body by the hidden shoulder). Largest first."""
    out: list[_Unknown] = []
    for it in sorted(items, key=lambda u: -sum(len(c.pixels) for c in u.clusters)):
        pts = np.vstack([c.points for c in it.clusters])
        small = sum(len(c.pixels) for c in it.clusters) < SMALL_FRAGMENT
        for o in out:
            other = np.vstack([c.points for c in o.clusters])
            d, _ = cKDTree(other).query(pts[::5], distance_upper_bound=fragment_gap)
            reach = fragment_gap if small else gap
            if np.isfinite(d).any() and float(np.min(d)) < reach:
                o.clusters += it.clusters
                o.probability = max(o.probability, it.probability)
                break
        else:
            out.append(_Unknown(list(it.clusters), it.probability))
    return out


def _unknown_object(item: _Unknown, table_z: float) -> DetectedObject | None:
    """An ``unknown`` detection: the box around the points standing on the table."""
    pts = np.vstack([c.points for c in item.clusters])
    (cx, cy), (a, b), angle = cv2.minAreaRect((pts[:, :2] * 1000.0).astype(np.float32))
    top = float(np.percentile(pts[:, 2], 98))
    low = float(np.percentile(pts[:, 2], 2))
    bottom = table_z if low - table_z < 0.02 else low
    height = top - bottom
    if max(a, b) / 1000.0 < UNKNOWN_MIN_SIZE or height < UNKNOWN_MIN_SIZE * 0.6:
        return None
    pos = np.array([cx / 1000.0, cy / 1000.0, (top + bottom) / 2])
    return DetectedObject(UNKNOWN, pos, yaw_quaternion(np.radians(angle)),
                          np.array([a / 1000.0, b / 1000.0, height]), item.probability,
                          "vision")


def detect(
    images: list[RGBDImage],
    threshold: float = CONFIDENCE_THRESHOLD,
    table_prior: float = 0.0,
    keep_all: bool = False,
    arm=None,
    classifier: Classifier | None = None,
    unknown: bool = True,
    trace: list | None = None,
) -> list[DetectedObject]:
    """Detect, label and localise objects in calibrated RGB-D frames.

    Parameters
    ----------
    images : list of RGBDImage
        One frame per camera (their ``camera`` carries the calibration).
    threshold : float
        Detections with a lower confidence are dropped.
    table_prior : float
        Known table height (m).
    keep_all : bool
        Keep low-confidence detections too (for diagnostics).
    arm : ArmModel, optional
        The arm at its measured joint angles (:func:`~core.perception.selffilter.arm_model`).
    classifier : Classifier, optional
        Default: the shipped weights.
    unknown : bool
        Report objects the catalogue does not know as ``unknown``.
    trace : list, optional
        Diagnostics: one dict per decided cluster is appended (its probabilities, the fit score
        of each label tried, the label taken).

    Returns
    -------
    list of DetectedObject
        ``source="vision"``; instance-suffixed labels; canonical orientations for symmetric
        objects; the catalogue size of the fitted model (the measured box for ``unknown``).
    """
    frames, clusters = segment(images, table_prior, arm)
    det = _Detector(frames, classifier or default_classifier(), table_prior, trace)
    cands, unknowns = det.run(clusters)
    cands = _merge(cands, det.cameras, table_prior, det.depths)
    cands, unknowns = _suppress(cands, unknowns, det.cameras, table_prior, det.depths)
    found: list[DetectedObject] = []
    for c in cands:
        c.support = verify(c.label, c.fit.position, c.fit.rotation, det.depths, det.cameras)
        conf = confidence(c.support, c.fit)
        if conf < threshold and not keep_all:
            continue
        m = model_for(c.label)
        q = canonical_quaternion(c.fit.quaternion, m.symmetry)
        found.append(DetectedObject(c.label, c.fit.position, q, m.size, confidence=conf,
                                    source="vision"))
    if unknown:
        for item in _merge_unknown(unknowns):
            obj = _unknown_object(item, table_prior)
            if obj is not None and (obj.confidence >= threshold or keep_all):
                found.append(obj)
    return name_instances(found)
