"""Model-based 6-DoF pose fitting over an object's resting poses, and projective verification.

An object on the table rests in one of its resting poses (:func:`core.objects.poses.
resting_poses`: upright, upside down, on a face, on its side), turned about the vertical:
``p_world = Rz(yaw) @ R_rest @ m + t``. For each resting pose whose height fits the observed
points, and each yaw the footprint suggests, a short ICP refines ``(yaw, t)``; the hypotheses are
ranked by how well the measured depth confirms them (:func:`verify`), and the best ones are
refined to convergence.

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
from core.objects.poses import RestingPose, resting_poses
from core.perception.cameras import Camera
from core.perception.models import point_model
from core.tpkmp.poses import rot_to_quat

__all__ = ["Fit", "Support", "canonical_quaternion", "canonical_yaw", "fit_pose", "quat_to_rot",
           "rot_z", "rotation_of", "verify"]

MAX_POINTS = 500
"""Observed points used by the final ICP per camera (random subsample)."""
COARSE_POINTS = 200
"""Observed points per camera for screening the hypotheses."""
DEPTH_TOL = 0.008
"""Depth agreement for a model point to count as supported (m, at 1 m; grows with depth)."""
HEIGHT_TOL = 0.015
"""A resting pose is tried when the points' vertical extent is at most its height plus this, and
their top at least its height minus 2x this above the table (m)."""


def rot_z(yaw: float) -> np.ndarray:
    """Rotation about z, shape (3, 3)."""
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def quat_to_rot(q) -> np.ndarray:
    """``[x, y, z, w]`` -> rotation matrix (3, 3)."""
    x, y, z, w = np.asarray(q, dtype=float) / np.linalg.norm(q)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def rotation_of(orientation) -> np.ndarray:
    """A rotation (3, 3) from a yaw (float), a quaternion (4,) or a rotation matrix (3, 3)."""
    a = np.asarray(orientation, dtype=float)
    if a.ndim == 0:
        return rot_z(float(a))
    if a.shape == (4,):
        return quat_to_rot(a)
    return a.reshape(3, 3)


def canonical_yaw(yaw: float, symmetry: str) -> float:
    """Representative yaw of a symmetry class: [0, pi) for z2, [0, pi/2) for z4, 0 for z/full."""
    period = {"z2": np.pi, "z4": np.pi / 2, "none": 2 * np.pi}.get(symmetry)
    if period is None:
        return 0.0
    return float(np.mod(yaw, period))


def canonical_quaternion(quaternion, symmetry: str) -> np.ndarray:
    """Reduce an orientation to its symmetry class's representative, shape (4,) -> (4,).

    The orientation is split into a swing (the smallest rotation taking the world z axis to the
    object's z axis) and a twist about the object's z axis; the twist angle is brought into
    [0, pi) for ``z2``, [0, pi/2) for ``z4`` and to 0 for ``z``, so tilts and lying poses are
    kept. Upright, this is the yaw reduced modulo the symmetry. ``full`` (a sphere) gives the
    identity.
    """
    q = np.asarray(quaternion, dtype=float)
    q = q / np.linalg.norm(q)
    if symmetry == "none":
        return q
    if symmetry == "full":
        return np.array([0.0, 0.0, 0.0, 1.0])
    R = quat_to_rot(q)
    axis = R[:, 2]
    ez = np.array([0.0, 0.0, 1.0])
    v = np.cross(ez, axis)
    s, c = float(np.linalg.norm(v)), float(axis @ ez)
    if s < 1e-9:
        swing = np.eye(3) if c > 0 else np.diag([1.0, -1.0, -1.0])
    else:
        vx = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
        swing = np.eye(3) + vx + vx @ vx * ((1 - c) / s**2)
    twist = swing.T @ R
    angle = float(np.arctan2(twist[1, 0], twist[0, 0]))
    return rot_to_quat(swing @ rot_z(canonical_yaw(angle, symmetry)))


@dataclass
class Fit:
    """A fitted pose.

    Attributes
    ----------
    position : ndarray, shape (3,)
    yaw : float
        Rotation about the world z axis on top of the resting pose (rad).
    cost : float
        Mean truncated squared distance of the observed points to the model (m^2).
    inliers : float
        Fraction of observed points within 1 cm of the model.
    rest : RestingPose or None
        The resting pose (None: upright).
    """

    position: np.ndarray
    yaw: float
    cost: float
    inliers: float
    rest: RestingPose | None = None

    @property
    def rotation(self) -> np.ndarray:
        """Object -> world rotation, shape (3, 3)."""
        base = np.eye(3) if self.rest is None else quat_to_rot(self.rest.quaternion)
        return rot_z(self.yaw) @ base

    @property
    def quaternion(self) -> np.ndarray:
        return rot_to_quat(self.rotation)


def _facing(label: str, position, R, eye) -> tuple[np.ndarray, np.ndarray]:
    """World points and normals of the model surface facing a camera at ``eye``, (M, 3) each."""
    pm = point_model(label)
    pts = pm.points @ R.T + position
    nrm = pm.normals @ R.T
    keep = np.einsum("ij,ij->i", np.asarray(eye) - pts, nrm) > 0
    return pts[keep], nrm[keep]


@cache
def _tree(label: str) -> cKDTree:
    """KD-tree of a label's model points in the object frame."""
    return cKDTree(point_model(label).points)


def _match(label, position, R, observed, cameras, k=4):
    """Nearest camera-facing model point for each observed point (among its k nearest).

    Returns the observed points that found one, and their model points and normals, in the
    world frame; three arrays of shape (M, 3).
    """
    pm = point_model(label)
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


def _icp(label, position, rest, yaw, observed, cameras, free_yaw, z_min, iterations=30,
         gate=0.04, z_fixed: float | None = None) -> Fit:
    """Gauss-Newton on point-to-plane residuals ``n . (q - (Rz(yaw) R_rest m + t))``.

    Unknowns are ``(yaw, t)`` or ``t`` alone for an upright z-symmetric object; ``t_z`` is held
    at ``z_fixed`` when given (an object standing on the table: its height is known, and what a
    container holds must not lift it), else kept at or above ``z_min``. Pairs farther apart than
    a shrinking gate (``gate`` down to 6 mm) are ignored; steps are clipped.
    """
    t = np.array(position, dtype=float)
    if z_fixed is not None:
        t[2] = z_fixed
    axes = 2 if z_fixed is not None else 3
    base = np.eye(3) if rest is None else quat_to_rot(rest.quaternion)
    for it in range(iterations):
        R = rot_z(yaw) @ base
        q, p, n = _match(label, t, R, observed, cameras)
        d = np.linalg.norm(q - p, axis=1)
        tau = max(gate * 0.85**it, 0.006)
        w = (d < tau).astype(float)
        if w.sum() < 10:
            break
        r = np.einsum("ij,ij->i", n, q - p)
        lever = np.cross(np.array([0.0, 0.0, 1.0]), p - t)
        cols = [np.einsum("ij,ij->i", n, lever)] if free_yaw else []
        J = np.column_stack([*cols, n[:, :axes]])
        A = J.T @ (J * w[:, None]) + 1e-6 * np.eye(J.shape[1])
        delta = np.linalg.solve(A, J.T @ (w * r))
        step = delta[1:] if free_yaw else delta
        if free_yaw:
            yaw += float(np.clip(delta[0], -0.3, 0.3))
        t[:axes] += np.clip(step, -0.02, 0.02)
        t[2] = max(t[2], z_min)  # nothing sinks into the table
        if np.linalg.norm(step) < 5e-5 and (not free_yaw or abs(delta[0]) < 5e-4):
            break
    R = rot_z(yaw) @ base
    q, p, _ = _match(label, t, R, observed, cameras)
    total = sum(len(o) for o in observed)
    d = np.concatenate([np.linalg.norm(q - p, axis=1), np.full(total - len(q), 0.01)])
    cost = float(np.mean(np.minimum(d, 0.01) ** 2))
    return Fit(t, float(yaw), cost, float(np.mean(d < 0.01)), rest)


def _footprint(points: np.ndarray) -> tuple[np.ndarray, float, float, float]:
    """The minimum-area rectangle around the points' footprint: centre (2,), direction of its
    long side (rad), long and short side (m).

    From an oblique view the visible points crowd the near side of an object, so the rectangle's
    centre is a better start than their centroid.
    """
    rect = cv2.minAreaRect((points[:, :2] * 1000.0).astype(np.float32))
    box = cv2.boxPoints(rect) / 1000.0
    e1, e2 = box[1] - box[0], box[2] - box[1]
    n1, n2 = float(np.linalg.norm(e1)), float(np.linalg.norm(e2))
    e = e1 if n1 >= n2 else e2
    return (np.asarray(rect[0]) / 1000.0, float(np.arctan2(e[1], e[0])), max(n1, n2),
            min(n1, n2))


def _yaws(model, rest: RestingPose, angle: float, long: float,
          short: float) -> tuple[list[float], bool]:
    """Yaw hypotheses for one resting pose, and whether the yaw is free at all.

    The object's footprint axes are laid along the rectangle's sides both ways round, keeping
    the ways whose footprint can hold the observed rectangle (a partial view is smaller than the
    object, never larger, up to 1.5 cm); the half turn is added unless the object's symmetry makes
    it look the same.
    """
    symmetry = model.symmetry
    vertical = rest.name in ("upright", "upside_down")
    if vertical and symmetry in ("z", "full"):
        return [0.0], False
    ex, ey = (np.abs(quat_to_rot(rest.quaternion)) @ np.asarray(model.size, dtype=float))[:2]
    if vertical and symmetry == "z4":
        return ([angle] if long - short < 0.02 else [angle, angle + np.pi / 4]), True
    # the object's x axis along the long side (yaw = angle) or across it (angle - pi/2)
    fits = [(angle, ex, ey), (angle - np.pi / 2, ey, ex)]
    yaws = [y for y, a, b in fits if long <= a + 0.015 and short <= b + 0.015]
    if not yaws:
        yaws = [y for y, _, _ in fits]
    if vertical and symmetry == "z2":
        return yaws, True
    return yaws + [y + np.pi for y in yaws], True


def _start(model, rest: RestingPose, yaw: float, points: np.ndarray, centre: np.ndarray,
           eye: np.ndarray | None, top: float, table_z: float) -> np.ndarray:
    """Initial centre of a hypothesis: seen from one camera at ``eye`` (x, y), the observed
    points are the object's near side, so its centre lies half the object's depth behind their
    nearest point (points seen from all round, ``eye`` None: the rectangle's centre); it rests
    on the table unless the points start higher (an apple on the plate)."""
    c = centre
    if eye is not None:
        view = centre - eye
        view /= max(np.linalg.norm(view), 1e-9)
        R = rot_z(yaw) @ quat_to_rot(rest.quaternion)
        extent = np.abs(R[:2]) @ np.asarray(model.size, dtype=float)  # world x, y extents
        depth = float(np.abs(view) @ extent)
        along = points[:, :2] @ view
        c = centre + view * (float(along.min()) + depth / 2 - float(centre @ view))
    h = rest.height
    standing = np.percentile(points[:, 2], 2) - table_z < 0.02  # not on top of something
    return np.array([c[0], c[1], table_z + h / 2 if standing else max(table_z + h / 2,
                                                                        top - h / 2)])


def _oversized(model, poses: list[RestingPose], points: np.ndarray, long: float) -> bool:
    """Whether the points spread wider than the object could: it touches something else."""
    reach = max(float(np.hypot(*(np.abs(quat_to_rot(r.quaternion)) @ np.asarray(model.size))[:2]))
                for r in poses)
    return long > reach + 0.02


def _halves(points: np.ndarray, iterations: int = 8) -> list[np.ndarray]:
    """The points split in two by 2-means on x-y (each part kept if it holds a fifth)."""
    xy = points[:, :2]
    centred = xy - xy.mean(axis=0)
    axis = np.linalg.svd(centred, full_matrices=False)[2][0]
    proj = centred @ axis
    centres = np.array([xy[np.argmin(proj)], xy[np.argmax(proj)]])
    for _ in range(iterations):
        side = np.linalg.norm(xy - centres[0], axis=1) > np.linalg.norm(xy - centres[1], axis=1)
        if side.all() or not side.any():
            return []
        centres = np.array([xy[~side].mean(axis=0), xy[side].mean(axis=0)])
    return [points[k] for k in (~side, side) if k.mean() >= 0.2]


def _plausible(label: str, heights: np.ndarray) -> list[RestingPose]:
    """The resting poses whose height fits the observed heights above the table (N,)."""
    poses = resting_poses(label)
    top, bottom = np.percentile(heights, 98), np.percentile(heights, 2)
    ok = [r for r in poses if top - bottom <= r.height + HEIGHT_TOL
          and top >= r.height - 2 * HEIGHT_TOL]
    return ok or poses


def _subsample(observed, n, rng):
    return [q[rng.choice(len(q), n, replace=False)] if len(q) > n else q for q in observed]


def fit_pose(
    label: str,
    observed: list[np.ndarray],
    cameras: list[Camera],
    table_z: float,
    depths: list[np.ndarray] | None = None,
    rng: np.random.Generator | None = None,
    poses: list[RestingPose] | None = None,
    init: Fit | None = None,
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
        The cameras' depth images; when given, hypotheses are ranked by how well the depth
        confirms them (:func:`verify`) before their ICP cost, which alone can prefer a wrong
        orientation that leaves the visible points explained.
    rng : numpy Generator, optional
        For the subsampling (default seeded 0: fits are deterministic).
    poses : list of RestingPose, optional
        Resting poses to try (default: those whose height fits the points).
    init : Fit, optional
        Refine this fit only (new points of an object already fitted), no search.

    Returns
    -------
    Fit
        The best hypothesis.
    """
    rng = rng or np.random.default_rng(0)
    m = model_for(label)
    allp = np.vstack([q for q in observed if len(q)])
    heights = allp[:, 2] - table_z
    poses = poses or _plausible(label, heights)
    top = float(np.percentile(allp[:, 2], 98))
    centre, angle, long, short = _footprint(allp)
    coarse = _subsample(observed, COARSE_POINTS, rng)
    fine = _subsample(observed, MAX_POINTS, rng)
    standing = float(np.percentile(heights, 2)) < 0.02  # on the table, not on something

    def heights_of(rest: RestingPose) -> tuple[float, float | None]:
        z_min = table_z + rest.height / 2 - 0.003
        return z_min, (table_z + rest.height / 2 if standing else None)

    if init is not None:
        rest = init.rest or resting_poses(label)[0]
        free = _yaws(m, rest, 0.0, 0.0, 0.0)[1]
        z_min, z_fixed = heights_of(rest)
        return _icp(label, init.position, rest, init.yaw, fine, cameras, free, z_min,
                    gate=0.015, z_fixed=z_fixed)
    names = {r.name for r in poses}
    flip = next((r for r in poses if r.name == "upside_down"), None)
    hyps: list[tuple[Fit, bool, float, float | None]] = []
    counts = np.array([len(q) for q in observed], dtype=float)
    main = int(np.argmax(counts))
    eye = (np.asarray(cameras[main].eye, dtype=float)[:2]
           if counts[main] >= 0.8 * counts.sum() else None)
    seeds = [allp] + (_halves(allp) if _oversized(m, poses, allp, long) else [])
    for part in seeds:
        c0, a0, l0, s0 = (centre, angle, long, short) if part is allp else _footprint(part)
        for rest in poses:
            if rest.name == "upside_down" and "upright" in names:
                continue  # the same outline as upright: tried at the upright fits below
            z_min, z_fixed = heights_of(rest)
            yaws, free = _yaws(m, rest, a0, l0, s0)
            for y in yaws:
                start = _start(m, rest, y, part, c0, eye, top, table_z)
                f = _icp(label, start, rest, y, coarse, cameras, free, z_min, iterations=12,
                         z_fixed=z_fixed)
                hyps.append((f, free, z_min, z_fixed))
                if rest.name == "upright" and flip is not None:
                    hyps.append((Fit(f.position, f.yaw, f.cost, f.inliers, flip), free, z_min,
                                 z_fixed))

    def score(f: Fit) -> float:
        if depths is None:
            return -f.cost
        s = verify(label, f.position, f.rotation, depths, cameras)
        return round(s.consistency * f.inliers, 2) - f.cost

    scores = [score(h[0]) for h in hyps]
    order = np.argsort(scores)[::-1]
    keep = [order[0]] + [i for i in order[1:2] if scores[i] > scores[order[0]] - 0.1]
    ranked = [hyps[i] for i in keep]
    fits = [_icp(label, f.position, f.rest, f.yaw, fine, cameras, free, z_min, gate=0.015,
                 z_fixed=z_fixed) for f, free, z_min, z_fixed in ranked]
    return max(fits, key=score)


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
    label: str, position: np.ndarray, orientation, depths: list[np.ndarray],
    cameras: list[Camera],
) -> Support:
    """Compare a fitted model with every camera's depth image.

    Model points facing a camera are projected; those hidden by the model itself (more than 1 cm
    behind the nearest model point in a 4x4-pixel cell) are ignored; the rest are supported,
    occluded or contradicted by the measured depth at their pixel. A pixel without depth (dropped
    by the sensor) counts for nothing.

    Parameters
    ----------
    label : str
    position : ndarray, shape (3,)
    orientation : float, ndarray (4,) or ndarray (3, 3)
        Yaw of an upright object, a quaternion ``[x, y, z, w]`` or a rotation matrix.
    depths : list of ndarray, each shape (H, W)
        Metric depth images.
    cameras : list of Camera

    Returns
    -------
    Support
    """
    R = rotation_of(orientation)
    s = Support()
    for depth, cam in zip(depths, cameras, strict=True):
        pts, _ = _facing(label, position, R, cam.eye)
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
        known = measured < 0.99 * cam.far
        tol = DEPTH_TOL * np.maximum(1.0, z * z)
        s.supported += int(np.sum(known & (np.abs(measured - z) < tol)))
        s.occluded += int(np.sum(known & (measured <= z - tol)))
        s.contradicted += int(np.sum(known & (measured >= z + tol)))
    return s
