"""Cluttered scenes: many catalogue objects, objects lying down, distractors, the arm in view.

Distractors are everyday things the catalogue does not know (:data:`DISTRACTORS`: a mug, a
bottle, a banana, a toy block, a book, a cone, a ball, a cereal box, a roll of tape, a cup); their
sizes are drawn within 10 % of the nominal ones, which keeps them at least 15 % away from every
catalogue object of the same kind of shape. A perception that is shown one must report it as
``unknown``.

:func:`make_clutter` places ``n`` objects on the table in the cameras' view without their
footprints (oriented rectangles or discs, grown by a 1 cm margin) overlapping, so objects stand
behind each other from a camera's viewpoint; with ``lying`` the objects that can lie down do (a
box on a face, a can on its side), and ``arm`` bends the arm over the table into the view.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pybullet as p
from scipy.spatial import ConvexHull

from core.objects import OBJECTS, model_for
from core.objects.appearance import Look
from core.objects.poses import resting_poses
from core.robot.arm import HOME
from core.robot.scenes import ObjectPlacement, SceneSpec
from core.robot.visuals import (
    Mesh,
    annulus,
    box_sides,
    flat,
    frustum,
    join,
    load_texture,
    sphere,
    tube,
    visual_shape,
)

__all__ = ["DISTRACTORS", "ClutterSpec", "Distractor", "make_clutter"]

REGION = (0.27, 0.78, -0.30, 0.36)
"""Where clutter is placed (x_min, x_max, y_min, y_max), m: in both default cameras' view."""
MARGIN = 0.01
"""Gap kept between two footprints (m)."""

# name -> (kind, nominal size (w, d, h) m, rgba, texture)
DISTRACTORS: dict[str, tuple[str, tuple[float, float, float], tuple, str]] = {
    "mug": ("mug", (0.080, 0.080, 0.095), (0.85, 0.85, 0.80, 1), "glaze"),
    "bottle": ("bottle", (0.066, 0.066, 0.240), (0.20, 0.55, 0.25, 1), "print"),
    "banana": ("banana", (0.190, 0.060, 0.036), (0.95, 0.85, 0.20, 1), "mottled"),
    "toy_block": ("box", (0.040, 0.040, 0.040), (0.90, 0.20, 0.60, 1), "painted"),
    "book": ("box", (0.150, 0.220, 0.030), (0.40, 0.10, 0.10, 1), "print"),
    "cone": ("cone", (0.090, 0.090, 0.080), (1.00, 0.45, 0.05, 1), "painted"),
    "ball": ("sphere", (0.105, 0.105, 0.105), (0.20, 0.60, 0.95, 1), "painted"),
    "cereal_box": ("box", (0.075, 0.200, 0.290), (0.85, 0.30, 0.15, 1), "print"),
    "tape_roll": ("ring", (0.100, 0.100, 0.050), (0.80, 0.75, 0.60, 1), "plain"),
    "cup": ("cup", (0.064, 0.064, 0.085), (0.95, 0.95, 0.95, 1), "glaze"),
}


def _swept(xs: np.ndarray, ys: np.ndarray, radii: np.ndarray, z: float, n: int = 16) -> Mesh:
    """A tube through the centres (xs, ys, z) with the given radii, capped by its end rings."""
    centres = np.column_stack([xs, ys, np.full(len(xs), z)])
    tangent = np.gradient(centres, axis=0)
    tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
    up = np.array([0.0, 0.0, 1.0])
    side = np.cross(tangent, up)
    a = np.linspace(0, 2 * np.pi, n + 1)
    verts, norms, uvs = [], [], []
    for i, (c, sd, r) in enumerate(zip(centres, side, radii, strict=True)):
        for k, ang in enumerate(a):
            nrm = np.cos(ang) * sd + np.sin(ang) * up
            verts.append(c + r * nrm)
            norms.append(nrm)
            uvs.append((k / n, 0.7 * i / (len(xs) - 1)))
    tri = []
    for i in range(len(xs) - 1):
        for k in range(n):
            p0, p1 = i * (n + 1) + k, i * (n + 1) + k + 1
            q0, q1 = p0 + n + 1, p1 + n + 1
            tri += [p0, q0, q1, p0, q1, p1]
    return np.asarray(verts), np.asarray(norms), np.asarray(uvs), np.asarray(tri)


@dataclass
class Distractor:
    """A body that is not a catalogue object.

    Attributes
    ----------
    name : str
        Unique in the scene (``mug``, ``mug_2``).
    kind : str
        ``mug``, ``bottle``, ``banana``, ``box``, ``cone``, ``sphere``, ``ring``, ``cup``.
    size : tuple of float, shape (3,)
        Bounding box (m).
    position : ndarray, shape (3,)
    quaternion : ndarray, shape (4,)
    rgba : tuple of float
    texture : str
    """

    name: str
    kind: str
    size: tuple[float, float, float]
    position: np.ndarray
    quaternion: np.ndarray
    rgba: tuple = (0.5, 0.5, 0.5, 1)
    texture: str = "plain"
    params: dict = field(default_factory=dict)

    @property
    def label(self) -> str:
        return self.name

    def _parts(self) -> tuple[list[dict], Mesh]:
        """Collision primitives (body frame) and the visual mesh."""
        w, d, h = self.size
        z0, z1 = -h / 2, h / 2
        k = self.kind
        box = p.GEOM_BOX
        if k == "box":
            return ([{"type": box, "half": (w / 2, d / 2, h / 2)}],
                    join([*box_sides(w, d, z0, z1), flat(w, d, z1), flat(w, d, z0, False)]))
        if k == "sphere":
            return [{"type": p.GEOM_SPHERE, "radius": w / 2}], sphere(w / 2)
        if k in ("mug", "cup"):
            r = (w if k == "cup" else w * 0.8) / 2
            t = 0.004
            parts = [{"type": p.GEOM_CYLINDER, "radius": r, "length": h,
                      "pos": (0, 0, 0) if k == "cup" else (-(w / 2 - r), 0, 0)}]
            cx = 0.0 if k == "cup" else -(w / 2 - r)
            mesh = [tube(r, z0, z1), annulus(0, r, z0, False),
                    tube(r - t, z0 + t, z1, inward=True), annulus(0, r - t, z0 + t),
                    annulus(r - t, r, z1)]
            mesh = [(v + np.array([cx, 0, 0]), n, uv, i) for v, n, uv, i in mesh]
            if k == "mug":  # a handle: a block on the +x side
                hx, hz = (w / 2 - (cx + r)), 0.6 * h
                parts.append({"type": box, "half": (hx / 2, 0.006, hz / 2),
                              "pos": (cx + r + hx / 2, 0, 0)})
                c = np.array([cx + r + hx / 2, 0, 0])
                hb = join([*box_sides(hx, 0.012, -hz / 2, hz / 2), flat(hx, 0.012, hz / 2),
                            flat(hx, 0.012, -hz / 2, False)])
                mesh.append((hb[0] + c, hb[1], hb[2], hb[3]))
            return parts, join(mesh)
        if k == "bottle":
            r, neck = w / 2, 0.013
            hb = 0.78 * h
            parts = [{"type": p.GEOM_CYLINDER, "radius": r, "length": hb,
                      "pos": (0, 0, z0 + hb / 2)},
                     {"type": p.GEOM_CYLINDER, "radius": neck, "length": h - hb,
                      "pos": (0, 0, z0 + hb + (h - hb) / 2)}]
            mesh = join([tube(r, z0, z0 + hb), annulus(neck, r, z0 + hb),
                          annulus(0, r, z0, False), tube(neck, z0 + hb, z1),
                          annulus(0, neck, z1)])
            return parts, mesh
        if k == "banana":  # a tapered tube bent along an arc in the x-y plane
            n = 9
            s_ = np.linspace(-1, 1, n)
            rad = (h / 2) * (0.45 + 0.55 * np.sqrt(1 - s_**2))
            bend = max(d / 2 - rad.max(), 0.0)
            xs, ys = s_ * (w / 2 - rad), -bend * s_**2 + bend / 2
            parts = [{"type": p.GEOM_SPHERE, "radius": float(r), "pos": (x, y, z0 + rad.max())}
                     for x, y, r in zip(xs, ys, rad, strict=True)]
            mesh = join([_swept(xs, ys, rad, z0 + rad.max())])
            return parts, mesh
        if k == "cone":
            r = w / 2
            a = np.linspace(0, 2 * np.pi, 25)
            verts = [[0, 0, z1]] + [[r * np.cos(t), r * np.sin(t), z0] for t in a[:-1]]
            parts = [{"type": p.GEOM_MESH, "vertices": verts}]
            return parts, join([frustum(r, 0.002, z0, z1), annulus(0, r, z0, False)])
        if k == "ring":
            ro, ri = w / 2, self.params.get("inner", 0.35 * w / 2 * 2)
            return ([{"type": p.GEOM_CYLINDER, "radius": ro, "length": h}],
                    join([tube(ro, z0, z1), tube(ri, z0, z1, inward=True),
                           annulus(ri, ro, z1), annulus(ri, ro, z0, False)]))
        raise ValueError(f"distractor {self.name!r}: unknown kind {k!r}")

    def spawn(self, client: int, look: Look | None = None) -> int:
        """Create the body (0.15 kg) with its look (or its flat colour); returns the body id."""
        parts, mesh = self._parts()
        cols = []
        for q in parts:
            kw = {"physicsClientId": client}
            if q["type"] == p.GEOM_MESH:
                col = p.createCollisionShape(p.GEOM_MESH, vertices=q["vertices"], **kw)
            elif q["type"] == p.GEOM_BOX:
                col = p.createCollisionShape(p.GEOM_BOX, halfExtents=q["half"], **kw)
            elif q["type"] == p.GEOM_SPHERE:
                col = p.createCollisionShape(p.GEOM_SPHERE, radius=q["radius"], **kw)
            else:
                col = p.createCollisionShape(p.GEOM_CYLINDER, radius=q["radius"],
                                             height=q["length"], **kw)
            cols.append((col, q.get("pos", (0, 0, 0))))
        vis = visual_shape(client, mesh, (1, 1, 1, 1) if look else self.rgba)
        if len(cols) == 1 and cols[0][1] == (0, 0, 0):
            body = p.createMultiBody(0.15, cols[0][0], vis, list(map(float, self.position)),
                                     list(map(float, self.quaternion)), physicsClientId=client)
        else:  # a compound: the parts as fixed links of a massless base
            n = len(cols)
            body = p.createMultiBody(
                0.01, -1, vis, list(map(float, self.position)),
                list(map(float, self.quaternion)),
                linkMasses=[0.15 / n] * n, linkCollisionShapeIndices=[c for c, _ in cols],
                linkVisualShapeIndices=[-1] * n, linkPositions=[c[1] for c in cols],
                linkOrientations=[(0, 0, 0, 1)] * n,
                linkInertialFramePositions=[(0, 0, 0)] * n,
                linkInertialFrameOrientations=[(0, 0, 0, 1)] * n, linkParentIndices=[0] * n,
                linkJointTypes=[p.JOINT_FIXED] * n, linkJointAxis=[(0, 0, 1)] * n,
                physicsClientId=client)
        for link in range(-1, p.getNumJoints(body, physicsClientId=client)):
            p.changeDynamics(body, link, lateralFriction=1.0, rollingFriction=0.001,
                             spinningFriction=0.002, physicsClientId=client)
        if look is not None:
            p.changeVisualShape(body, -1, textureUniqueId=load_texture(client, look.texture),
                                rgbaColor=(1, 1, 1, 1), physicsClientId=client)
        return body


@dataclass
class ClutterSpec(SceneSpec):
    """A scene with distractors and, optionally, the arm posed into the view.

    Attributes
    ----------
    distractors : list of Distractor
    arm_q : ndarray, shape (7,), optional
        Arm joint angles set when the scene loads.
    """

    distractors: list[Distractor] = field(default_factory=list)
    arm_q: np.ndarray | None = None


# ------------------------------------------------------------------ footprints
def _footprint(size, quaternion, xy, circle: bool) -> np.ndarray:
    """Convex footprint polygon (K, 2) of a body on the table: its rotated box, or a disc."""
    x, y, z, w = quaternion
    R = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                  [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)]])
    if circle:
        r = size[0] / 2
        a = np.linspace(0, 2 * np.pi, 16, endpoint=False)
        return np.column_stack([r * np.cos(a), r * np.sin(a)]) + xy
    corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    pts = (corners * np.asarray(size) / 2) @ R.T
    hull = ConvexHull(pts)
    return pts[hull.vertices] + xy


def _overlap(a: np.ndarray, b: np.ndarray, margin: float) -> bool:
    """Separating-axis test of two convex polygons grown by ``margin``."""
    for poly in (a, b):
        edges = np.roll(poly, -1, axis=0) - poly
        normals = np.column_stack([edges[:, 1], -edges[:, 0]])
        normals /= np.linalg.norm(normals, axis=1, keepdims=True)
        pa, pb = a @ normals.T, b @ normals.T
        if np.any((pa.max(axis=0) + margin < pb.min(axis=0))
                  | (pb.max(axis=0) + margin < pa.min(axis=0))):
            return False
    return True


def _yaw_q(yaw: float) -> np.ndarray:
    return np.array([0.0, 0.0, np.sin(yaw / 2), np.cos(yaw / 2)])


def _qmul(a, b) -> np.ndarray:
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return np.array([aw * bx + ax * bw + ay * bz - az * by, aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw, aw * bw - ax * bx - ay * by - az * bz])


def _arm_pose(rng: np.random.Generator) -> np.ndarray:
    """Arm joint angles bending over the table, the hand at least 0.3 m above it."""
    from core.robot.model import PandaModel

    model = PandaModel()
    for _ in range(200):
        q = HOME + rng.uniform([-0.7, -0.1, -0.4, -0.3, -0.6, -0.4, -0.8],
                               [0.7, 0.5, 0.4, 0.4, 0.6, 0.3, 0.8])
        q = np.clip(q, model.lower, model.upper)
        pos, _ = model.fk(np.concatenate([q, [0.04, 0.04]]))
        if pos[2] > 0.30 and 0.25 < pos[0] < 0.75:
            return q
    return HOME.copy()


def make_clutter(seed: int, n: int = 8, distractors: int | None = None, lying: bool = False,
                 arm: bool = False, catalogue: list[str] | None = None,
                 lying_fraction: float = 1.0, region=REGION,
                 distractor_pool: list[str] | None = None) -> ClutterSpec:
    """A seeded cluttered scene.

    Parameters
    ----------
    seed : int
    n : int
        Objects in all, catalogue objects and distractors.
    distractors : int, optional
        How many of them are distractors (default ``n // 4``, at least 1 when n >= 4).
    lying : bool
        Objects that can lie down (boxes, cans) take one of their lying resting poses with
        probability ``lying_fraction``.
    arm : bool
        Pose the arm over the table, into the cameras' view.
    catalogue : list of str, optional
        Catalogue labels to draw from (default all); each is used at most once.
    region : tuple
        ``(x_min, x_max, y_min, y_max)`` (m).
    distractor_pool : list of str, optional
        Names of :data:`DISTRACTORS` to draw from, with replacement (default all; a name given
        twice is drawn twice as often).

    Returns
    -------
    ClutterSpec
        ``objects`` (catalogue placements, possibly with full orientations), ``distractors``.
    """
    rng = np.random.default_rng([seed, 0xC1])
    k_dis = (max(1, n // 4) if n >= 4 else 0) if distractors is None else int(distractors)
    k_dis = min(k_dis, n)
    pool = list(catalogue or OBJECTS)
    k_cat = min(n - k_dis, len(pool))
    labels = [str(x) for x in rng.choice(pool, size=k_cat, replace=False)]
    names = [str(x) for x in rng.choice(distractor_pool or list(DISTRACTORS), size=k_dis,
                                         replace=True)]
    # big footprints first, so that the small ones fill the gaps
    items: list[tuple[str, bool]] = [(lb, True) for lb in labels] + [(nm, False) for nm in names]
    sizes = {}
    for name, is_cat in items:
        if is_cat:
            sizes[name] = np.asarray(model_for(name).size)
        else:
            sizes[name] = np.asarray(DISTRACTORS[name][1]) * rng.uniform(0.9, 1.1)
    items.sort(key=lambda it: -float(np.prod(sizes[it[0]][:2])))
    x0, x1, y0, y1 = region
    for _attempt in range(50):
        placed: list[np.ndarray] = []
        objects: list[ObjectPlacement] = []
        extras: list[Distractor] = []
        counts: dict[str, int] = {}
        ok = True
        for name, is_cat in items:
            size = sizes[name]
            base = np.array([0.0, 0.0, 0.0, 1.0])
            circle = False
            if is_cat:
                m = model_for(name)
                poses = resting_poses(name)
                if lying and len(poses) > 1 and rng.uniform() < lying_fraction:
                    lie = [r for r in poses if r.name not in ("upright", "upside_down")]
                    base = np.asarray(lie[rng.integers(len(lie))].quaternion)
                circle = m.shape in ("sphere", "cylinder", "ring", "open_cylinder") and (
                    base[3] == 1.0)
            else:
                kind = DISTRACTORS[name][0]
                circle = kind in ("sphere", "ring", "cone", "cup", "bottle")
                if kind in ("box", "bottle", "cup") and lying and rng.uniform() < 0.5:
                    base = np.array([np.sqrt(0.5), 0.0, 0.0, np.sqrt(0.5)])
                    circle = False
            for _ in range(300):
                xy = np.array([rng.uniform(x0, x1), rng.uniform(y0, y1)])
                q = _qmul(_yaw_q(rng.uniform(-np.pi, np.pi)), base)
                poly = _footprint(size, q, xy, circle)
                inside = (poly[:, 0].min() > x0 - 0.03 and poly[:, 0].max() < x1 + 0.03
                          and poly[:, 1].min() > y0 - 0.03 and poly[:, 1].max() < y1 + 0.03)
                if inside and not any(_overlap(poly, o, MARGIN) for o in placed):
                    break
            else:
                ok = False
                break
            placed.append(poly)
            if is_cat:
                objects.append(ObjectPlacement(name, xy, 0.0, orientation=q))
            else:
                counts[name] = counts.get(name, 0) + 1
                nm = name if counts[name] == 1 else f"{name}_{counts[name]}"
                kind, _, rgba, tex = DISTRACTORS[name]
                x, y, z, w = q
                row = np.array([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)])
                zc = float(np.abs(row) @ size) / 2
                extras.append(Distractor(nm, kind, tuple(size), np.array([*xy, zc]), q, rgba,
                                         tex, {"inner": 0.35 * size[0]}))
        if ok:
            q_arm = _arm_pose(rng) if arm else None
            return ClutterSpec(name=f"clutter{n}", objects=objects, seed=seed,
                               distractors=extras, arm_q=q_arm)
        if len(items) > 1:  # too crowded: drop the smallest distractor, or the last object
            drop = next((it for it in reversed(items) if not it[1]), items[-1])
            items.remove(drop)
    raise RuntimeError(f"clutter seed {seed}: could not place {n} objects")
