"""Segmentation of RGB-D frames from geometry: the table plane, the arm, 3-D clusters.

Works from the depth images, the calibration and the arm's own model only, never from colour:

1. every pixel is lifted to the world with the calibrated camera;
2. the table plane is fitted to the points near the known table height and the camera pose is
   corrected so that the measured plane is the table (this removes the calibration's tilt and
   height error: :func:`level_camera`), and the points are lifted again;
3. points above the table (by more than the measured spread of the table points) that do not lie
   inside the arm's collision hulls at its measured joint angles (:mod:`~.selffilter`) are kept;
4. they are split where neighbouring pixels are far apart in 3-D (a depth edge) and grouped into
   4-connected image regions; regions of one camera that touch in 3-D (the inside and the outer
   wall of an open box, split at its rim) are joined, each a :class:`Cluster` seen by one camera.

Objects that touch in 3-D can share a cluster; :mod:`~core.perception.vision` explains such a
cluster by one object's model and segments what is left over again.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import cv2
import numpy as np
from scipy.spatial import cKDTree

from core.perception.cameras import Camera, RGBDImage

__all__ = [
    "Cluster",
    "Frame",
    "level_camera",
    "lift",
    "merge_fragments",
    "prepare",
    "region_clusters",
    "segment",
]

MIN_HEIGHT = 0.005
"""Points less than this above the table plane are table (m); raised to 4 standard deviations
of the measured table heights when the depth is noisy."""
LINK = 0.012
"""Neighbouring pixels farther apart than this in 3-D (plus the noise allowance) are split (m)."""
MIN_PIXELS = 40
"""Smallest cluster kept (pixels)."""
FRAGMENT_GAP = 0.008
"""Clusters of one camera closer than this in 3-D are parts of one object (m)."""
TABLE_WINDOW = 0.03
"""The table plane is searched within this distance of the known table height (m)."""


@dataclass
class Frame:
    """One camera's frame lifted to the world.

    Attributes
    ----------
    image : RGBDImage
        The frame; its ``camera`` is the levelled calibration (:func:`level_camera`).
    index : int
        Camera index in the list given to :func:`segment`.
    points : ndarray, shape (H, W, 3), float32
        World point of every pixel (NaN where there is no depth).
    height : ndarray, shape (H, W), float32
        Height above the table plane (m; NaN where there is no depth).
    above : ndarray of bool, shape (H, W)
        Object pixels: above the table, not the arm.
    table_std : float
        Robust standard deviation of the table points about the plane (m).
    """

    image: RGBDImage
    index: int
    points: np.ndarray
    height: np.ndarray
    above: np.ndarray
    table_std: float

    @property
    def camera(self) -> Camera:
        return self.image.camera


@dataclass
class Cluster:
    """Pixels of one camera that hang together in 3-D.

    Attributes
    ----------
    camera : int
        Camera index.
    pixels : ndarray of int, shape (N, 2)
        ``(v, u)`` (row, column) of every pixel.
    points : ndarray, shape (N, 3)
        World points (m).
    """

    camera: int
    pixels: np.ndarray
    points: np.ndarray

    def mask(self, shape: tuple[int, int]) -> np.ndarray:
        """The cluster as a boolean image of ``shape``."""
        m = np.zeros(shape, dtype=bool)
        m[self.pixels[:, 0], self.pixels[:, 1]] = True
        return m


def lift(depth: np.ndarray, camera: Camera) -> np.ndarray:
    """World point of every pixel, shape (H, W, 3) float32; NaN where there is no depth."""
    h, w = depth.shape
    K = camera.intrinsics
    R, t = camera.pose
    valid = depth < 0.99 * camera.far
    z = np.where(valid, depth, np.nan)
    u = (np.arange(w) - K[0, 2]) / K[0, 0]
    v = (np.arange(h) - K[1, 2]) / K[1, 1]
    x = z * u[None, :]
    y = z * v[:, None]
    # world = R @ [x, y, z] + t, channel by channel (a 3x3 BLAS product is slow here)
    out = np.empty((h, w, 3), dtype=np.float32)
    for i in range(3):
        out[:, :, i] = R[i, 0] * x + R[i, 1] * y + R[i, 2] * z + t[i]
    return out


def _rotation_between(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The smallest rotation (3, 3) turning unit vector a onto unit vector b."""
    v = np.cross(a, b)
    s, c = np.linalg.norm(v), float(a @ b)
    if s < 1e-12:
        return np.eye(3)
    vx = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    return np.eye(3) + vx + vx @ vx * ((1 - c) / s**2)


def _table_plane(points: np.ndarray, prior: float) -> tuple[np.ndarray, np.ndarray, float] | None:
    """Least-squares plane through the table points near ``prior``, refined twice.

    Returns the unit normal (3,) pointing up, a point on the plane (3,) and the robust spread of
    the inliers (m), or None when fewer than 500 points are near the prior height.
    """
    pts = points[np.abs(points[:, 2] - prior) < TABLE_WINDOW]
    if len(pts) < 500:
        return None
    hist, edges = np.histogram(pts[:, 2], bins=np.arange(prior - TABLE_WINDOW,
                                                         prior + TABLE_WINDOW + 1e-9, 0.002))
    level = 0.5 * (edges[np.argmax(hist)] + edges[np.argmax(hist) + 1])
    sel = pts[np.abs(pts[:, 2] - level) < 0.008]
    normal, centre, spread = np.array([0.0, 0.0, 1.0]), np.array([0.0, 0.0, level]), 0.0
    for _ in range(3):
        if len(sel) < 500:
            return None
        centre = sel.mean(axis=0)
        A = np.column_stack([sel[:, 0] - centre[0], sel[:, 1] - centre[1]])
        coef, *_ = np.linalg.lstsq(A, sel[:, 2] - centre[2], rcond=None)
        normal = np.array([-coef[0], -coef[1], 1.0])
        normal /= np.linalg.norm(normal)
        resid = (pts - centre) @ normal
        spread = float(1.4826 * np.median(np.abs((sel - centre) @ normal)))
        sel = pts[np.abs(resid) < max(0.002, 3.5 * spread)]
    return normal, centre, spread


def level_camera(image: RGBDImage, table_z: float = 0.0) -> tuple[RGBDImage, float]:
    """Correct a camera's calibration so that the table it sees is the plane ``z = table_z``.

    The plane is fitted to the lifted points near ``table_z``; the camera is turned about its
    own centre by the smallest rotation that levels the plane (a rotation error of the camera is
    a rotation about its centre), then moved along z onto the table. Tilt errors of the
    calibration and its height error vanish; an error of the rotation about the vertical and of
    the horizontal position remains (a flat table cannot show it).

    Returns
    -------
    image : RGBDImage
        The same pixels with the corrected camera.
    spread : float
        Robust standard deviation of the table points about the plane (m).
    """
    cam = image.camera
    pts = lift(image.depth[::4, ::4], _subsampled(cam, 4)).reshape(-1, 3)
    pts = pts[np.isfinite(pts[:, 0])]
    plane = _table_plane(pts, table_z)
    if plane is None:
        return image, 0.0
    normal, centre, spread = plane
    Rc = _rotation_between(normal, np.array([0.0, 0.0, 1.0]))
    eye = np.asarray(cam.eye, dtype=float)
    lift_z = table_z - float((Rc @ (centre - eye) + eye)[2])
    shift = np.array([0.0, 0.0, lift_z])

    def move(x) -> tuple[float, float, float]:
        return tuple(float(v) for v in Rc @ (np.asarray(x, dtype=float) - eye) + eye + shift)

    fixed = replace(cam, eye=move(cam.eye), target=move(cam.target),
                    up=tuple(float(v) for v in Rc @ np.asarray(cam.up, dtype=float)), _cache={})
    return RGBDImage(image.rgb, image.depth, fixed), spread


def _subsampled(cam: Camera, k: int) -> Camera:
    """The camera with its image subsampled by k (pixel (v, u) -> (k v, k u))."""

    class _Sub:
        far = cam.far
        pose = cam.pose
        intrinsics = np.array([[cam.intrinsics[0, 0] / k, 0, cam.intrinsics[0, 2] / k],
                               [0, cam.intrinsics[1, 1] / k, cam.intrinsics[1, 2] / k],
                               [0, 0, 1.0]])

    return _Sub()  # type: ignore[return-value]


def prepare(image: RGBDImage, index: int, table_z: float = 0.0, arm=None) -> Frame:
    """Level the camera on the table, check it against the arm, lift the frame, mark the
    object pixels.

    Parameters
    ----------
    image : RGBDImage
    index : int
        Camera index.
    table_z : float
        Known table height (m).
    arm : ArmModel, optional
        The arm at its measured joint angles (:func:`~core.perception.selffilter.arm_model`);
        its points are not object points, and they correct the camera's rotation about the
        vertical and its horizontal offset (:func:`~core.perception.calibration.refine_camera`).
    """
    image, spread = level_camera(image, table_z)
    points, above, on_arm = _objects(image, table_z, spread, arm)
    surface = getattr(arm, "surface", None)
    if surface is not None and on_arm is not None:
        from core.perception.calibration import refine_camera

        cam, report = refine_camera(image.camera, on_arm, surface)
        if report["used"]:
            image = RGBDImage(image.rgb, image.depth, cam)
            points, above, _ = _objects(image, table_z, spread, arm)
    height = points[:, :, 2] - np.float32(table_z)
    return Frame(image, index, points, height, above, spread)


def _objects(image: RGBDImage, table_z: float, spread: float, arm):
    """Lifted points (H, W, 3), object pixels (H, W) and the arm's points (N, 3) or None."""
    points = lift(image.depth, image.camera)
    height = points[:, :, 2] - np.float32(table_z)
    above = np.nan_to_num(height, nan=-1.0) > max(MIN_HEIGHT, 4.0 * spread)
    on_arm = None
    if arm is not None:
        v, u = np.nonzero(above)
        inside = arm.contains(points[v, u])
        above[v[inside], u[inside]] = False
        on_arm = points[v[inside], u[inside]].astype(np.float64)
    return points, above, on_arm


def region_clusters(frame: Frame, mask: np.ndarray) -> list[Cluster]:
    """Split the pixels of ``mask`` at depth edges into 4-connected clusters.

    A pixel is cut off from a neighbour when their points are farther apart than :data:`LINK`
    plus four times the noise of a difference; cut pixels are then given to the adjacent cluster
    whose point is nearest (if within the same distance), so thin parts are not lost.
    """
    P = frame.points
    gap = LINK + 4.0 * np.sqrt(2.0) * frame.table_std
    m = mask.copy()
    cut = np.zeros_like(m)
    dr = np.linalg.norm(P[:, 1:] - P[:, :-1], axis=2)
    dd = np.linalg.norm(P[1:] - P[:-1], axis=2)
    far_r = m[:, 1:] & m[:, :-1] & ~(dr < gap)
    far_d = m[1:] & m[:-1] & ~(dd < gap)
    cut[:, 1:] |= far_r
    cut[:, :-1] |= far_r
    cut[1:] |= far_d
    cut[:-1] |= far_d
    core = m & ~cut
    count, labels = cv2.connectedComponents(core.astype(np.uint8), connectivity=4)
    labels = labels.astype(np.int32)
    # hand the cut pixels to the nearest adjacent cluster (two sweeps reach 2-pixel bands)
    for _ in range(2):
        todo = m & (labels == 0)
        if not todo.any():
            break
        v, u = np.nonzero(todo)
        best = np.full(len(v), np.inf)
        owner = np.zeros(len(v), dtype=np.int32)
        for dv, du in ((0, 1), (0, -1), (1, 0), (-1, 0)):
            vv = np.clip(v + dv, 0, m.shape[0] - 1)
            uu = np.clip(u + du, 0, m.shape[1] - 1)
            lab = labels[vv, uu]
            d = np.linalg.norm(P[vv, uu] - P[v, u], axis=1)
            better = (lab > 0) & (d < gap) & (d < best)
            best[better] = d[better]
            owner[better] = lab[better]
        labels[v, u] = owner
    flat = labels.ravel()
    sizes = np.bincount(flat, minlength=count)
    order = np.argsort(flat, kind="stable")
    starts = np.concatenate([[0], np.cumsum(sizes)])
    out = []
    w = m.shape[1]
    for k in range(1, count):
        if sizes[k] < MIN_PIXELS:
            continue
        idx = order[starts[k]:starts[k + 1]]
        pix = np.column_stack([idx // w, idx % w])
        out.append(Cluster(frame.index, pix, P[pix[:, 0], pix[:, 1]].astype(np.float64)))
    return out


def merge_fragments(clusters: list[Cluster], gap: float = FRAGMENT_GAP) -> list[Cluster]:
    """Join clusters of one camera whose points come within ``gap`` of each other in 3-D.

    An open container seen over its rim splits at the rim's depth edge into its outer wall and
    its inside, which touch in 3-D; two objects a centimetre apart stay apart.
    """
    n = len(clusters)
    if n < 2:
        return clusters
    rng = np.random.default_rng(0)
    samples = [c.points[rng.choice(len(c.points), min(len(c.points), 400), replace=False)]
               for c in clusters]
    lo = np.array([s.min(axis=0) for s in samples])
    hi = np.array([s.max(axis=0) for s in samples])
    parent = list(range(n))

    def root(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    trees: dict[int, cKDTree] = {}
    for i in range(n):
        for j in range(i + 1, n):
            if clusters[i].camera != clusters[j].camera:
                continue
            if np.any(lo[i] > hi[j] + gap) or np.any(lo[j] > hi[i] + gap):
                continue
            a, b = (i, j) if len(clusters[i].points) >= len(clusters[j].points) else (j, i)
            tree = trees.setdefault(a, cKDTree(clusters[a].points))
            d, _ = tree.query(clusters[b].points, distance_upper_bound=gap)
            if np.isfinite(d).any():
                parent[root(i)] = root(j)
    groups: dict[int, list[int]] = {}
    for i in range(n):
        groups.setdefault(root(i), []).append(i)
    out = []
    for members in groups.values():
        if len(members) == 1:
            out.append(clusters[members[0]])
            continue
        out.append(Cluster(clusters[members[0]].camera,
                           np.vstack([clusters[k].pixels for k in members]),
                           np.vstack([clusters[k].points for k in members])))
    return out


def segment(images: list[RGBDImage], table_z: float = 0.0,
            arm=None) -> tuple[list[Frame], list[Cluster]]:
    """Lift every frame and split its object pixels into clusters.

    Parameters
    ----------
    images : list of RGBDImage
        One frame per calibrated camera.
    table_z : float
        Known table height (m).
    arm : ArmModel, optional
        The arm at its measured joint angles; its pixels are removed.

    Returns
    -------
    frames : list of Frame
        Per camera, with the levelled calibration.
    clusters : list of Cluster
    """
    frames = [prepare(im, k, table_z, arm) for k, im in enumerate(images)]
    clusters = merge_fragments([c for f in frames for c in region_clusters(f, f.above)])
    return frames, clusters
