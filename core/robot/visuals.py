"""Textured visual meshes of the catalogue objects and the textures painted on them.

The collision shapes stay the primitives of :mod:`core.robot.bodies`; what the cameras see is a
triangle mesh of the same surfaces with texture coordinates laid out as
:mod:`core.objects.appearance` paints them: the sides take the lower :data:`SIDE_V` of the image
(``u`` along the perimeter, ``v`` up the height), the top and bottom faces the band above (``u``
the angle around the axis, ``v`` the radius, for round parts; the face itself, for flat ones).
PyBullet's own cylinder visual is drawn with domed caps by its CPU renderer; these meshes are
flat where the bodies are.

Textures reach PyBullet through image files (``loadTexture``): each is written to a temporary
file, loaded and deleted at once.
"""

from __future__ import annotations

import os
import tempfile

import cv2
import numpy as np
import pybullet as p

from core.objects import ObjectModel
from core.objects.appearance import SIDE_V

__all__ = ["Mesh", "annulus", "box_sides", "flat", "frame", "frustum", "join", "load_texture",
           "object_mesh", "quad", "shaft_meshes", "sphere", "tube", "visual_shape"]

SEGMENTS = 32
"""Facets around round parts."""

Mesh = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]
"""(vertices (N, 3), normals (N, 3), uvs (N, 2), indices (M,)) of a triangle mesh."""


def join(parts: list[Mesh]) -> Mesh:
    verts, norms, uvs, idx = [], [], [], []
    base = 0
    for v, n, t, i in parts:
        verts.append(v)
        norms.append(n)
        uvs.append(t)
        idx.append(i + base)
        base += len(v)
    return np.vstack(verts), np.vstack(norms), np.vstack(uvs), np.concatenate(idx)


def quad(corners, normal, uv) -> Mesh:
    """Four corners (counter-clockwise seen from the normal's side) and their uvs."""
    v = np.asarray(corners, dtype=float)
    n = np.tile(np.asarray(normal, dtype=float), (4, 1))
    return v, n, np.asarray(uv, dtype=float), np.array([0, 1, 2, 0, 2, 3])


def box_sides(w, d, z0, z1, inward=False, v_range=(0.0, SIDE_V)) -> list[Mesh]:
    """The four vertical faces of a w x d box between heights z0 and z1, wrapped in u."""
    per = 2 * (w + d)
    x, y = w / 2, d / 2
    # corners counter-clockwise from above: (+x,-y) -> (+x,+y) -> (-x,+y) -> (-x,-y)
    ring = [(x, -y), (x, y), (-x, y), (-x, -y), (x, -y)]
    lengths = [d, w, d, w]
    normals = [(1, 0, 0), (0, 1, 0), (-1, 0, 0), (0, -1, 0)]
    v0, v1 = v_range
    out, u = [], 0.0
    for k in range(4):
        (ax, ay), (bx, by) = ring[k], ring[k + 1]
        ua, ub = u / per, (u + lengths[k]) / per
        u += lengths[k]
        nrm = np.asarray(normals[k], float)
        if inward:
            corners = [(bx, by, z0), (ax, ay, z0), (ax, ay, z1), (bx, by, z1)]
            uv = [(ub, v0), (ua, v0), (ua, v1), (ub, v1)]
            nrm = -nrm
        else:
            corners = [(ax, ay, z0), (bx, by, z0), (bx, by, z1), (ax, ay, z1)]
            uv = [(ua, v0), (ub, v0), (ub, v1), (ua, v1)]
        out.append(quad(corners, nrm, uv))
    return out


def flat(w, d, z, up=True) -> Mesh:
    """A horizontal w x d rectangle at height z facing up (or down), in the top band."""
    x, y = w / 2, d / 2
    uv = [(0, SIDE_V), (1, SIDE_V), (1, 1), (0, 1)]
    if up:
        return quad([(-x, -y, z), (x, -y, z), (x, y, z), (-x, y, z)], (0, 0, 1), uv)
    return quad([(-x, y, z), (x, y, z), (x, -y, z), (-x, -y, z)], (0, 0, -1), uv)


def frame(w, d, t, z) -> list[Mesh]:
    """The rim of an open box: four strips of width t on top of its walls."""
    x, y = w / 2, d / 2
    xi, yi = x - t, y - t
    uv = [(0, SIDE_V), (1, SIDE_V), (1, 1), (0, 1)]
    up = (0, 0, 1)
    return [
        quad([(xi, -y, z), (x, -y, z), (x, y, z), (xi, y, z)], up, uv),
        quad([(-x, -y, z), (-xi, -y, z), (-xi, y, z), (-x, y, z)], up, uv),
        quad([(-xi, yi, z), (xi, yi, z), (xi, y, z), (-xi, y, z)], up, uv),
        quad([(-xi, -y, z), (xi, -y, z), (xi, -yi, z), (-xi, -yi, z)], up, uv),
    ]


def tube(r, z0, z1, inward=False, v_range=(0.0, SIDE_V), n=SEGMENTS) -> Mesh:
    """Side of a vertical cylinder (seam duplicated for the texture wrap)."""
    a = np.linspace(0, 2 * np.pi, n + 1)
    c, s = np.cos(a), np.sin(a)
    v = np.vstack([np.column_stack([r * c, r * s, np.full(n + 1, z0)]),
                   np.column_stack([r * c, r * s, np.full(n + 1, z1)])])
    nrm = np.vstack([np.column_stack([c, s, np.zeros(n + 1)])] * 2) * (-1 if inward else 1)
    u = a / (2 * np.pi)
    uv = np.vstack([np.column_stack([u, np.full(n + 1, v_range[0])]),
                    np.column_stack([u, np.full(n + 1, v_range[1])])])
    k = np.arange(n)
    lo, hi = k, k + n + 1
    tri = (np.column_stack([lo, lo + 1, hi + 1, lo, hi + 1, hi]) if not inward
           else np.column_stack([lo, hi + 1, lo + 1, lo, hi, hi + 1]))
    return v, nrm, uv, tri.ravel()


def annulus(r_in, r_out, z, up=True, n=SEGMENTS) -> Mesh:
    """A horizontal annulus (a disc when r_in = 0) at height z; uv: angle, radius."""
    a = np.linspace(0, 2 * np.pi, n + 1)
    c, s = np.cos(a), np.sin(a)
    r_in = max(r_in, 1e-4)
    v = np.vstack([np.column_stack([r_in * c, r_in * s, np.full(n + 1, z)]),
                   np.column_stack([r_out * c, r_out * s, np.full(n + 1, z)])])
    nrm = np.tile([0.0, 0.0, 1.0 if up else -1.0], (2 * n + 2, 1))
    u = a / (2 * np.pi)
    span = 1 - SIDE_V
    uv = np.vstack([np.column_stack([u, np.full(n + 1, SIDE_V + span * r_in / r_out)]),
                    np.column_stack([u, np.full(n + 1, 1.0)])])
    k = np.arange(n)
    lo, hi = k, k + n + 1
    tri = (np.column_stack([lo, hi + 1, lo + 1, lo, hi, hi + 1]) if up
           else np.column_stack([lo, lo + 1, hi + 1, lo, hi + 1, hi]))
    return v, nrm, uv, tri.ravel()


def sphere(r, n_lon=SEGMENTS, n_lat=16) -> Mesh:
    lon = np.linspace(0, 2 * np.pi, n_lon + 1)
    lat = np.linspace(-np.pi / 2, np.pi / 2, n_lat + 1)
    LA, LO = np.meshgrid(lat, lon, indexing="ij")
    nrm = np.column_stack([(np.cos(LA) * np.cos(LO)).ravel(), (np.cos(LA) * np.sin(LO)).ravel(),
                           np.sin(LA).ravel()])
    uv = np.column_stack([(LO / (2 * np.pi)).ravel(), ((LA + np.pi / 2) / np.pi).ravel()])
    tri = []
    w = n_lon + 1
    for i in range(n_lat):
        for j in range(n_lon):
            a, b = i * w + j, i * w + j + 1
            c, d = a + w, b + w
            tri += [a, b, d, a, d, c]
    return r * nrm, nrm, uv, np.array(tri)


def frustum(r0, r1, z0, z1, n=SEGMENTS) -> Mesh:
    """Cone frustum side (radius r0 at z0, r1 at z1) plus its top disc."""
    a = np.linspace(0, 2 * np.pi, n + 1)
    c, s = np.cos(a), np.sin(a)
    v = np.vstack([np.column_stack([r0 * c, r0 * s, np.full(n + 1, z0)]),
                   np.column_stack([r1 * c, r1 * s, np.full(n + 1, z1)])])
    slope = (r0 - r1) / (z1 - z0)
    nz = slope / np.hypot(1, slope)
    nr = 1 / np.hypot(1, slope)
    nrm = np.vstack([np.column_stack([nr * c, nr * s, np.full(n + 1, nz)])] * 2)
    u = a / (2 * np.pi)
    uv = np.vstack([np.column_stack([u, np.zeros(n + 1)]),
                    np.column_stack([u, np.full(n + 1, SIDE_V)])])
    k = np.arange(n)
    tri = np.column_stack([k, k + 1, k + n + 2, k, k + n + 2, k + n + 1]).ravel()
    return join([(v, nrm, uv, tri), annulus(0, r1, z1)])


def object_mesh(model: ObjectModel) -> Mesh:
    """The visible surface of one catalogue object in its body frame (origin at the box centre).

    The measurement station's shaft is a link of its own (:func:`shaft_meshes`).
    """
    w, d, h = model.size
    prm = model.params
    z0, z1 = -h / 2, h / 2
    s = model.shape
    if s == "sphere":
        return sphere(w / 2)
    if s == "cylinder":
        return join([tube(w / 2, z0, z1), annulus(0, w / 2, z1), annulus(0, w / 2, z0,
                                                                               up=False)])
    if s == "box":
        return join([*box_sides(w, d, z0, z1), flat(w, d, z1), flat(w, d, z0, up=False)])
    if s == "open_box":
        t = prm.get("wall", 0.004)
        inner = (SIDE_V, 1.0)
        return join([*box_sides(w, d, z0, z1), flat(w, d, z0, up=False),
                      *box_sides(w - 2 * t, d - 2 * t, z0 + t, z1, inward=True, v_range=inner),
                      flat(w - 2 * t, d - 2 * t, z0 + t), *frame(w, d, t, z1)])
    if s == "open_cylinder":
        t = prm.get("wall", 0.004)
        r = w / 2
        return join([tube(r, z0, z1), annulus(0, r, z0, up=False),
                      tube(r - t, z0 + t, z1, inward=True, v_range=(SIDE_V, 1.0)),
                      annulus(0, r - t, z0 + t), annulus(r - t, r, z1)])
    if s == "ring":
        ri, ro = prm["inner_radius"], prm["outer_radius"]
        return join([tube(ro, z0, z1), tube(ri, z0, z1, inward=True),
                      annulus(ri, ro, z1), annulus(ri, ro, z0, up=False)])
    if s == "station":
        hb = prm["base_height"]
        return join([*box_sides(w, d, z0, z0 + hb), flat(w, d, z0 + hb),
                      flat(w, d, z0, up=False)])
    raise ValueError(f"object {model.label!r}: no visual mesh for shape {s!r}")


def shaft_meshes(model: ObjectModel) -> tuple[Mesh, Mesh]:
    """The station's shaft (in its link frame, centred) and its chamfered top (from its base)."""
    prm = model.params
    r = prm["shaft_radius"]
    hc = prm.get("chamfer_height", 0.010)
    top = prm.get("chamfer_top_radius", 0.009)
    hs = prm["shaft_height"] - hc
    return tube(r, -hs / 2, hs / 2), frustum(r, top, 0.0, hc)


def visual_shape(client: int, mesh: Mesh, rgba=(1.0, 1.0, 1.0, 1.0)) -> int:
    """A PyBullet visual shape from a mesh."""
    v, n, uv, idx = mesh
    return p.createVisualShape(p.GEOM_MESH, vertices=v.tolist(), normals=n.tolist(),
                               uvs=uv.tolist(), indices=[int(i) for i in idx],
                               rgbaColor=list(rgba), physicsClientId=client)


def load_texture(client: int, image: np.ndarray) -> int:
    """Hand an RGB image, shape (H, W, 3) uint8 (row 0 at the top), to PyBullet; its texture id.

    PyBullet reads textures from files only: the image goes through a temporary PNG that is
    removed as soon as it is loaded (no directory is kept, so a worker process that exits
    without running ``atexit`` handlers, as multiprocessing's do, leaves nothing behind).
    """
    fd, path = tempfile.mkstemp(prefix="clasp-texture-", suffix=".png")
    os.close(fd)
    try:
        if not cv2.imwrite(path, np.ascontiguousarray(image[:, :, ::-1])):
            raise OSError(f"could not write the texture image {path}")
        return p.loadTexture(path, physicsClientId=client)
    finally:
        os.remove(path)
