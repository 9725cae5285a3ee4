"""What the classifier sees of a cluster: an image crop and a few size and shape numbers.

The crop is a square window around the cluster's pixels, resized to :data:`CROP` x :data:`CROP`,
with :data:`CHANNELS` channels, zero outside the cluster:

0-2  colour, divided by the cluster's mean brightness (so a brighter light or a lighter shade
     does not change it; hue and pattern remain);
3    the cluster's mask;
4    height above the cluster's own bottom (m) / 0.25 (an apple on the plate looks like an
     apple on the table);
5    ``|n_z|`` of the surface normal (1 on a horizontal face, 0 on a vertical wall).

The :data:`FEATURES` are metric: heights above the cluster's bottom, the bottom's height above the
table (``elevation``: something resting on something else), the footprint's extents, the
principal extents of the points, the projected area, how much of the outline borders something
nearer to the camera (an occluded cluster) or the image border, and the share of horizontal
surface.
"""

from __future__ import annotations

import cv2
import numpy as np

from core.perception.segmentation import Cluster, Frame

__all__ = ["CHANNELS", "CROP", "FEATURES", "cluster_features", "crop", "features"]

CROP = 32
CHANNELS = 6
FEATURES = ("top", "median_height", "elevation", "footprint_long", "footprint_short", "extent_1",
            "extent_2", "extent_3", "log_area", "occluded_outline", "at_border", "flat_share",
            "top_share", "depth")


def _window(pixels: np.ndarray, shape: tuple[int, int]) -> tuple[int, int, int]:
    """Top-left corner and side of a square window around the pixels (clipped later)."""
    v0, u0 = pixels.min(axis=0)
    v1, u1 = pixels.max(axis=0) + 1
    side = int(max(v1 - v0, u1 - u0) * 1.15) + 4
    cv, cu = (v0 + v1) // 2, (u0 + u1) // 2
    return cv - side // 2, cu - side // 2, side


def _normal_z(points: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """``|n_z|`` of the normals of a masked point image (h, w, 3), box-filtered over the mask."""
    m = mask.astype(np.float32)
    k = (5, 5)
    weight = cv2.blur(m, k)
    smooth = cv2.blur(np.where(mask[..., None], points, 0).astype(np.float32), k)
    smooth /= np.maximum(weight, 1e-6)[..., None]
    du = np.zeros_like(smooth)
    dv = np.zeros_like(smooth)
    du[:, 1:-1] = smooth[:, 2:] - smooth[:, :-2]
    dv[1:-1] = smooth[2:] - smooth[:-2]
    n = np.cross(du, dv)
    norm = np.sqrt(np.einsum("ijk,ijk->ij", n, n))
    return np.where(mask & (norm > 0), np.abs(n[:, :, 2]) / np.maximum(norm, 1e-12), 0.0)


def crop(frame: Frame, cluster: Cluster) -> np.ndarray:
    """The classifier's image of a cluster, shape (CHANNELS, CROP, CROP), float32."""
    H, W = frame.above.shape
    top, left, side = _window(cluster.pixels, (H, W))
    v0, u0 = max(top, 0), max(left, 0)
    v1, u1 = min(top + side, H), min(left + side, W)
    mask = np.zeros((side, side), dtype=bool)
    pv, pu = cluster.pixels[:, 0] - top, cluster.pixels[:, 1] - left
    mask[pv, pu] = True
    win = np.zeros((side, side, CHANNELS), dtype=np.float32)
    sv, su = slice(v0 - top, v1 - top), slice(u0 - left, u1 - left)
    rgb = frame.image.rgb[v0:v1, u0:u1].astype(np.float32) / 255.0
    inside = mask[sv, su]
    lum = float(rgb[inside].mean()) if inside.any() else 1.0
    win[sv, su, :3] = rgb / max(lum, 0.03) * 0.4
    win[:, :, 3] = mask
    base = _bottom(frame, cluster)
    win[sv, su, 4] = np.maximum(np.nan_to_num(frame.height[v0:v1, u0:u1]) - base, 0.0) / 0.25
    pts = np.zeros((side, side, 3), dtype=np.float32)
    pts[sv, su] = np.nan_to_num(frame.points[v0:v1, u0:u1])
    win[:, :, 5] = _normal_z(pts, mask)
    win[~mask] = 0.0
    win[:, :, 3] = mask
    how = cv2.INTER_AREA if side > CROP else cv2.INTER_LINEAR
    out = np.concatenate([cv2.resize(np.ascontiguousarray(win[:, :, k:k + 3]), (CROP, CROP),
                                     interpolation=how) for k in (0, 3)], axis=2)
    return np.ascontiguousarray(np.clip(out, 0.0, 3.0).transpose(2, 0, 1))


def _occluded_outline(frame: Frame, cluster: Cluster) -> tuple[float, float]:
    """Shares of the cluster's outline pixels next to something nearer, or at the image border."""
    H, W = frame.above.shape
    depth = frame.image.depth
    far = frame.camera.far
    v, u = cluster.pixels[:, 0], cluster.pixels[:, 1]
    mask = cluster.mask((H, W))
    own = depth[v, u]
    nearer = np.zeros(len(v), dtype=bool)
    outline = np.zeros(len(v), dtype=bool)
    border = (v == 0) | (u == 0) | (v == H - 1) | (u == W - 1)
    for dv, du in ((0, 2), (0, -2), (2, 0), (-2, 0)):
        vv, uu = np.clip(v + dv, 0, H - 1), np.clip(u + du, 0, W - 1)
        out = ~mask[vv, uu]
        outline |= out
        d = depth[vv, uu]
        nearer |= out & ((d < own - 0.01) | (d >= 0.99 * far))
    n = max(1, int(outline.sum()))
    return float((nearer & outline).sum()) / n, float((border & outline).sum() + border.sum()) / n


def _bottom(frame: Frame, cluster: Cluster) -> float:
    """Height of the cluster's bottom above the table (m): 0 for a thing standing on the table
    (its lowest points are cut off with the table), more for one resting on something."""
    h = np.nan_to_num(frame.height[cluster.pixels[:, 0], cluster.pixels[:, 1]])
    low = float(np.percentile(h, 2))
    return low if low > 0.015 else 0.0


def features(frame: Frame, cluster: Cluster, image: np.ndarray) -> np.ndarray:
    """The metric features of a cluster, shape (len(FEATURES),), float32 (see module doc);
    ``image`` is its :func:`crop` (the share of horizontal surface is read from it)."""
    pts = cluster.points
    v, u = cluster.pixels[:, 0], cluster.pixels[:, 1]
    base = _bottom(frame, cluster)
    h = np.nan_to_num(frame.height[v, u]) - base
    top = float(np.percentile(h, 98))
    (_, _), (a, b), _ = cv2.minAreaRect((pts[:, :2] * 1000.0).astype(np.float32))
    centred = pts - pts.mean(axis=0)
    ext = np.sqrt(np.maximum(np.linalg.eigvalsh(centred.T @ centred / len(pts))[::-1], 0.0))
    depth = frame.image.depth[v, u]
    f = frame.camera.intrinsics[0, 0]
    area = float(np.sum((depth / f) ** 2))
    occluded, border = _occluded_outline(frame, cluster)
    inside = image[3] > 0.5
    flat = float(np.mean(image[5][inside] > 0.9)) if inside.any() else 0.0
    return np.array([top, float(np.median(h)), base, max(a, b) / 1000.0,
                     min(a, b) / 1000.0, *ext, np.log10(max(area, 1e-6)), occluded,
                     min(border, 1.0), flat,
                     float(np.mean(h > top - 0.01)), float(np.median(depth))], dtype=np.float32)


def cluster_features(frame: Frame, cluster: Cluster) -> tuple[np.ndarray, np.ndarray]:
    """Crop (CHANNELS, CROP, CROP) and features (len(FEATURES),) of one cluster."""
    image = crop(frame, cluster)
    return image, features(frame, cluster, image)
