"""Surface point models of the catalogue objects, sampled from their geometry.

Each model is a set of points with outward normals in the object frame (origin at the bounding-box
centre, z up), as a trained pose estimator would hold for every known object. Open containers
include their inner walls and inner floor; every outer face is sampled, the bottom too (an object
lying on its side shows it; upright, it faces away from every camera and is never matched).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import numpy as np

from core.objects import ObjectModel, model_for

__all__ = ["PointModel", "point_model"]

SPACING = 0.004
"""Target distance between neighbouring model points (m)."""


@dataclass(frozen=True)
class PointModel:
    """Sampled surface of one object type.

    Attributes
    ----------
    label : str
    points : ndarray, shape (N, 3)
        Surface points in the object frame (m).
    normals : ndarray, shape (N, 3)
        Unit outward normals.
    """

    label: str
    points: np.ndarray
    normals: np.ndarray


def _grid(a: float, b: float, spacing: float) -> tuple[np.ndarray, np.ndarray]:
    """Cell-centred grid on ``[-a/2, a/2] x [-b/2, b/2]``, two arrays of shape (M,)."""
    na, nb = max(1, round(a / spacing)), max(1, round(b / spacing))
    u = (np.arange(na) + 0.5) / na * a - a / 2
    v = (np.arange(nb) + 0.5) / nb * b - b / 2
    uu, vv = np.meshgrid(u, v, indexing="ij")
    return uu.ravel(), vv.ravel()


def _rect(centre, axis_u, axis_v, a, b, normal, spacing):
    """A rectangle ``a x b`` spanned by unit axes u, v around ``centre``; points and normals."""
    uu, vv = _grid(a, b, spacing)
    pts = np.asarray(centre) + np.outer(uu, axis_u) + np.outer(vv, axis_v)
    return pts, np.tile(np.asarray(normal, dtype=float), (len(pts), 1))


def _box_faces(w, d, h, zc, spacing, outward=True, top=True, bottom=False):
    """The four side faces (optionally the top and the bottom) of a box centred at (0, 0, zc)."""
    s = 1.0 if outward else -1.0
    ex, ey, ez = np.eye(3)
    parts = [
        _rect((w / 2, 0, zc), ey, ez, d, h, s * ex, spacing),
        _rect((-w / 2, 0, zc), ey, ez, d, h, -s * ex, spacing),
        _rect((0, d / 2, zc), ex, ez, w, h, s * ey, spacing),
        _rect((0, -d / 2, zc), ex, ez, w, h, -s * ey, spacing),
    ]
    if top:
        parts.append(_rect((0, 0, zc + h / 2), ex, ey, w, d, s * ez, spacing))
    if bottom:
        parts.append(_rect((0, 0, zc - h / 2), ex, ey, w, d, -s * ez, spacing))
    return parts


def _disc(r_in, r_out, z, normal_z, spacing):
    """An annulus (a disc when ``r_in = 0``) at height z, normal +-z."""
    uu, vv = _grid(2 * r_out, 2 * r_out, spacing)
    rr = np.hypot(uu, vv)
    keep = (rr <= r_out) & (rr >= r_in)
    pts = np.column_stack([uu[keep], vv[keep], np.full(keep.sum(), z)])
    return pts, np.tile([0.0, 0.0, normal_z], (len(pts), 1))


def _tube(r, z0, z1, outward, spacing):
    """Side of a vertical cylinder of radius r between heights z0 and z1."""
    n_a = max(8, round(2 * np.pi * r / spacing))
    n_z = max(1, round((z1 - z0) / spacing))
    a = (np.arange(n_a) + 0.5) / n_a * 2 * np.pi
    z = z0 + (np.arange(n_z) + 0.5) / n_z * (z1 - z0)
    aa, zz = np.meshgrid(a, z, indexing="ij")
    aa, zz = aa.ravel(), zz.ravel()
    n = np.column_stack([np.cos(aa), np.sin(aa), np.zeros_like(aa)])
    pts = np.column_stack([r * n[:, 0], r * n[:, 1], zz])
    return pts, n if outward else -n


def _sphere(r, spacing):
    """A sphere's surface (Fibonacci lattice)."""
    n = max(50, round(4 * np.pi * r * r / spacing**2))
    i = np.arange(n) + 0.5
    z = 1 - 2 * i / n
    phi = np.pi * (1 + 5**0.5) * i
    rho = np.sqrt(1 - z * z)
    nrm = np.column_stack([rho * np.cos(phi), rho * np.sin(phi), z])
    return r * nrm, nrm


def _sample(m: ObjectModel, spacing: float) -> list[tuple[np.ndarray, np.ndarray]]:
    w, d, h = m.size
    if m.shape == "sphere":
        return [_sphere(w / 2, spacing)]
    if m.shape == "cylinder":
        return [_tube(w / 2, -h / 2, h / 2, True, spacing), _disc(0, w / 2, h / 2, 1, spacing),
                _disc(0, w / 2, -h / 2, -1, spacing)]
    if m.shape == "box":
        return _box_faces(w, d, h, 0.0, spacing, top=True, bottom=True)
    if m.shape == "open_box":
        t = m.params["wall"]
        inner_h = h - t
        return [
            *_box_faces(w, d, h, 0.0, spacing, top=False, bottom=True),
            *_box_faces(w - 2 * t, d - 2 * t, inner_h, t / 2, spacing, outward=False, top=False),
            _rect((0, 0, -h / 2 + t), np.eye(3)[0], np.eye(3)[1], w - 2 * t, d - 2 * t,
                  (0, 0, 1), spacing),
            _frame_rim(w, d, t, h / 2, spacing),
        ]
    if m.shape == "open_cylinder":
        t = m.params["wall"]
        r = w / 2
        return [
            _tube(r, -h / 2, h / 2, True, spacing),
            _tube(r - t, -h / 2 + t, h / 2, False, spacing),
            _disc(0, r - t, -h / 2 + t, 1, spacing),
            _disc(r - t, r, h / 2, 1, spacing / 2),
            _disc(0, r, -h / 2, -1, spacing),
        ]
    if m.shape == "ring":
        ri, ro = m.params["inner_radius"], m.params["outer_radius"]
        return [
            _tube(ro, -h / 2, h / 2, True, spacing),
            _tube(ri, -h / 2, h / 2, False, spacing),
            _disc(ri, ro, h / 2, 1, spacing / 2),
            _disc(ri, ro, -h / 2, -1, spacing / 2),
        ]
    if m.shape == "station":
        hb, rs = m.params["base_height"], m.params["shaft_radius"]
        zb = -h / 2 + hb
        return [
            *_box_faces(w, d, hb, -h / 2 + hb / 2, spacing, top=False),
            _disc(rs, np.hypot(w, d) / 2, zb, 1, spacing),
            _tube(rs, zb, h / 2, True, spacing),
            _disc(0, rs, h / 2, 1, spacing / 2),
        ]
    raise ValueError(f"object {m.label!r}: no point model for shape {m.shape!r}")


def _frame_rim(w, d, t, z, spacing):
    """Top rim of an open box: the band of width t along the walls."""
    uu, vv = _grid(w, d, spacing / 2)
    keep = (np.abs(uu) >= w / 2 - t) | (np.abs(vv) >= d / 2 - t)
    pts = np.column_stack([uu[keep], vv[keep], np.full(keep.sum(), z)])
    return pts, np.tile([0.0, 0.0, 1.0], (len(pts), 1))


@cache
def point_model(label: str, spacing: float = SPACING) -> PointModel:
    """The point model of a (possibly suffixed) catalogue label, cached.

    The station's base top is sampled as a disc clipped to the square footprint.
    """
    m = model_for(label)
    parts = _sample(m, spacing)
    pts = np.vstack([a for a, _ in parts])
    nrm = np.vstack([b for _, b in parts])
    if m.shape == "station":
        w, d, _ = m.size
        keep = (np.abs(pts[:, 0]) <= w / 2 + 1e-9) & (np.abs(pts[:, 1]) <= d / 2 + 1e-9)
        pts, nrm = pts[keep], nrm[keep]
    pts.setflags(write=False)
    nrm.setflags(write=False)
    return PointModel(m.label, pts, nrm)
