"""Colour and depth segmentation of RGB-D frames into candidate object clusters.

Works only from the images and the calibration: pixels are lifted to the world with the camera's
intrinsics and extrinsics, the table plane is found in the depth, and the points above it are
labelled by colour against the catalogue's known appearance and split into 3-D connected clusters.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from core.objects import OBJECTS
from core.perception.cameras import RGBDImage, back_project

__all__ = [
    "NEUTRAL",
    "Cluster",
    "colour_classes",
    "neutral_tints",
    "segment",
    "split_neutral",
    "table_height",
]

NEUTRAL = "neutral"
"""Colour class of white and grey pixels that belong to no catalogue object (robot links,
station shaft); the white plate and the grey bearing ring are told apart from them by tint."""

MIN_HEIGHT = 0.004
"""Points less than this above the table plane are table (m); raised to 4 standard deviations
of the measured table heights when the depth is noisy."""
STRIDE = 2
"""Pixel subsampling for clustering."""
LINK_RADIUS = 0.012
"""Two points closer than this belong to the same cluster (m)."""
MIN_POINTS = 25
"""Smallest cluster kept (subsampled points)."""
MAX_ANGLE_DEG = 9.0
"""Largest angle between a pixel's RGB vector and a reference colour to take its class."""
NEUTRAL_SATURATION = 0.16
MIN_BRIGHTNESS = 40
DISTRACTORS = {"pour_particle": (0.95, 0.55, 0.1)}
"""Known colours in the workcell that are not catalogue objects (their pixels are ignored)."""
GREY_TINTS = {"robot": 1.0, "station_shaft": 0.78 / 0.75}
"""Blue-to-red ratios of the workcell's grey parts that are not catalogue objects (ignored)."""
TINT_BLUR = 9
"""Box filter (pixels) over the white/grey pixels before their tint is measured."""


@dataclass
class Cluster:
    """Points of one colour class that hang together in 3-D, seen by one camera.

    Attributes
    ----------
    colour : str
        A catalogue label whose colour matched, or :data:`NEUTRAL`.
    points : ndarray, shape (N, 3)
        World points (m), every pixel of the cluster.
    camera : int
        Index of the camera (in the list given to :func:`segment`).
    """

    colour: str
    points: np.ndarray
    camera: int


def colour_classes() -> tuple[list[str], np.ndarray]:
    """Chromatic reference colours: labels and unit RGB vectors, shape (K, 3).

    Catalogue colours first, then the :data:`DISTRACTORS`. Low-saturation catalogue colours
    (white plate, grey ring) are left to :data:`NEUTRAL`.
    """
    labels, refs = [], []
    colours = [(m.label, m.rgba[:3]) for m in OBJECTS.values()] + list(DISTRACTORS.items())
    for label, colour in colours:
        rgb = np.asarray(colour, dtype=float)
        if (rgb.max() - rgb.min()) / rgb.max() < NEUTRAL_SATURATION:
            continue
        labels.append(label)
        refs.append(rgb / np.linalg.norm(rgb))
    return labels, np.array(refs)


def classify_pixels(rgb: np.ndarray) -> np.ndarray:
    """Colour class index per pixel: k for ``colour_classes()[0][k]``, K for neutral, -1 none.

    Parameters
    ----------
    rgb : ndarray, shape (H, W, 3), uint8

    Returns
    -------
    ndarray of int, shape (H, W)
    """
    labels, refs = colour_classes()
    c = rgb.astype(np.float32)
    mx, mn = c.max(axis=2), c.min(axis=2)
    sat = (mx - mn) / np.maximum(mx, 1.0)
    unit = c / np.maximum(np.linalg.norm(c, axis=2, keepdims=True), 1e-6)
    cos = unit @ refs.T.astype(np.float32)
    best = np.argmax(cos, axis=2)
    ok = np.take_along_axis(cos, best[..., None], axis=2)[..., 0] > np.cos(
        np.radians(MAX_ANGLE_DEG)
    )
    out = np.where(ok, best, -1)
    out[sat < NEUTRAL_SATURATION] = len(labels)
    out[mx < MIN_BRIGHTNESS] = -1
    return out


def neutral_tints() -> tuple[list[str], np.ndarray]:
    """Labels and blue-to-red ratios of the low-saturation colours, catalogue objects first.

    The names that are not catalogue labels (:data:`GREY_TINTS`) map to :data:`NEUTRAL`.
    """
    labels, tints = [], []
    for m in OBJECTS.values():
        r, _, b = m.rgba[:3]
        if (max(m.rgba[:3]) - min(m.rgba[:3])) / max(m.rgba[:3]) < NEUTRAL_SATURATION:
            labels.append(m.label)
            tints.append(b / r)
    return labels + list(GREY_TINTS), np.array(tints + list(GREY_TINTS.values()))


def split_neutral(rgb: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """Nearest grey tint per pixel of ``mask``: index into ``neutral_tints()``, -1 outside.

    The blue and red channels are averaged over a small window of masked pixels only (a
    normalised box filter), so colour noise averages out and neighbouring colours never mix in.

    Parameters
    ----------
    rgb : ndarray, shape (H, W, 3), uint8
    mask : ndarray of bool, shape (H, W)
    """
    _, tints = neutral_tints()
    m = mask.astype(np.float32)
    k = (TINT_BLUR, TINT_BLUR)
    weight = cv2.blur(m, k)
    red = cv2.blur(rgb[:, :, 0].astype(np.float32) * m, k) / np.maximum(weight, 1e-6)
    blue = cv2.blur(rgb[:, :, 2].astype(np.float32) * m, k) / np.maximum(weight, 1e-6)
    ratio = blue / np.maximum(red, 1.0)
    nearest = np.argmin(np.abs(ratio[..., None] - tints[None, None, :]), axis=2)
    return np.where(mask, nearest, -1)


def table_height(
    z: np.ndarray, prior: float = 0.0, window: float = 0.03
) -> tuple[float, float]:
    """Height of the table plane and the spread of its points, from world heights (N,).

    The mode of a 1 mm histogram within ``prior +- window``, refined by the median of the points
    within 5 mm of it; the spread is their robust standard deviation (1.4826 MAD).
    """
    near = z[np.abs(z - prior) < window]
    if near.size < 100:
        return prior, 0.0
    hist, edges = np.histogram(near, bins=np.arange(prior - window, prior + window + 1e-9, 0.001))
    peak = 0.5 * (edges[np.argmax(hist)] + edges[np.argmax(hist) + 1])
    close = near[np.abs(near - peak) < 0.005]
    level = float(np.median(close))
    return level, float(1.4826 * np.median(np.abs(close - level)))


def _clusters(points: np.ndarray) -> list[np.ndarray]:
    """Index arrays of the 3-D connected components of ``points``, shape (N, 3)."""
    if len(points) < MIN_POINTS:
        return []
    pairs = cKDTree(points).query_pairs(LINK_RADIUS, output_type="ndarray")
    n = len(points)
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
    count, lab = connected_components(graph, directed=False)
    sizes = np.bincount(lab, minlength=count)
    return [np.nonzero(lab == k)[0] for k in np.nonzero(sizes >= MIN_POINTS)[0]]


def segment(images: list[RGBDImage], table_prior: float = 0.0) -> tuple[list[Cluster], float]:
    """Split every frame into colour clusters above the table.

    Parameters
    ----------
    images : list of RGBDImage
        One frame per calibrated camera.
    table_prior : float
        Expected table height (m); the plane is measured within 3 cm of it.

    Returns
    -------
    clusters : list of Cluster
    table_z : float
        Measured table height (m), the median over cameras.
    """
    labels, _ = colour_classes()
    greys, _ = neutral_tints()
    names = labels + [g if g in OBJECTS else NEUTRAL for g in greys]
    lifted = []
    for im in images:
        pts, pix = back_project(im.depth, im.camera)
        lifted.append((pts, pix))
    planes = np.array([table_height(pts[:, 2], table_prior) for pts, _ in lifted])
    table_z = float(np.median(planes[:, 0]))
    min_height = max(MIN_HEIGHT, 4.0 * float(planes[:, 1].max()))
    out: list[Cluster] = []
    for ci, (im, (pts, pix)) in enumerate(zip(images, lifted, strict=True)):
        above = pts[:, 2] > table_z + min_height
        above_img = np.zeros(im.depth.shape, dtype=bool)
        above_img[pix[above, 0], pix[above, 1]] = True
        cls_img = classify_pixels(im.rgb)
        grey = split_neutral(im.rgb, above_img & (cls_img == len(labels)))
        cls_img = np.where(grey >= 0, len(labels) + grey, cls_img)
        cls = cls_img[pix[:, 0], pix[:, 1]]
        sub = (pix[:, 0] % STRIDE == 0) & (pix[:, 1] % STRIDE == 0)
        for k, name in enumerate(names):
            if name in DISTRACTORS or name == NEUTRAL:
                continue
            sel = above & (cls == k)
            if sel.sum() < MIN_POINTS:
                continue
            cand = pts[sel]
            coarse = sub[sel]
            idx_coarse = np.nonzero(coarse)[0]
            comps = _clusters(cand[idx_coarse])
            if not comps:
                continue
            # hand every full-resolution point to the cluster of its nearest subsampled point
            owner = np.full(len(idx_coarse), -1)
            for j, comp in enumerate(comps):
                owner[comp] = j
            keep = owner >= 0
            tree = cKDTree(cand[idx_coarse[keep]])
            dist, nn = tree.query(cand, distance_upper_bound=LINK_RADIUS)
            found = np.isfinite(dist)
            assign = np.full(len(cand), -1)
            assign[found] = owner[keep][nn[found]]
            for j in range(len(comps)):
                out.append(Cluster(name, cand[assign == j], ci))
    return out, table_z
