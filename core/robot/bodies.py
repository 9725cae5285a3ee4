"""PyBullet bodies built from the object catalogue (:mod:`core.objects`).

Every object is made of primitive shapes (spheres, cylinders, boxes) or small generated convex
meshes: containers are compound shapes with a bottom and walls and an open top, the bearing ring is
a ring of box segments (a 16-gon hole of inradius ``inner_radius``), the measurement station is a
base block with a vertical shaft (its own low-friction link) whose top is a chamfered cone. The body
origin is the bounding-box centre (the catalogue's convention), so a resting object has its origin
at ``size[2] / 2`` above the table. Single-link objects and particles use PyBullet's maximal
coordinates (much cheaper to simulate than multibodies).
"""

from __future__ import annotations

import numpy as np
import pybullet as p

from core.objects import ObjectModel, model_for
from core.objects.appearance import Look
from core.robot.visuals import load_texture, object_mesh, shaft_meshes, visual_shape

__all__ = ["FRICTION", "PARTICLE_MASS", "PARTICLE_RADIUS", "paint", "spawn_object",
           "spawn_particles"]

FRICTION = 1.0
"""Lateral friction coefficient of every object (the fingers use a higher one)."""
SHAFT_FRICTION = 0.3
"""The measurement station's polished shaft, so the ring slides down it."""
PARTICLE_RADIUS = 0.005
PARTICLE_MASS = 0.002
_SEGMENTS = 16
"""Wall segments of a ring or an open cylinder (an open cylinder with its bottom disc gets one
fewer, see :data:`MAX_PARTS`)."""
MAX_PARTS = 16
"""PyBullet keeps at most 16 children of a compound shape and silently drops the rest (an open
cylinder of 16 wall segments on a bottom disc lost its last segment: a 22 deg hole in the master
chef can's wall that particles poured out of)."""
_MAX_COLOURED = 16


def _shapes(model: ObjectModel) -> list[dict]:
    """Primitive parts of one object: dicts with type, dims and a position offset (body frame)."""
    w, d, h = model.size
    prm = model.params
    s = model.shape
    if s == "sphere":
        return [{"type": p.GEOM_SPHERE, "radius": w / 2}]
    if s == "cylinder":
        return [{"type": p.GEOM_CYLINDER, "radius": w / 2, "length": h}]
    if s == "box":
        return [{"type": p.GEOM_BOX, "half": (w / 2, d / 2, h / 2)}]
    if s == "open_box":
        t = prm.get("wall", 0.004)
        # walls stand on the bottom slab, so only the slab touches the table (fewer contacts)
        hw, zw = (h - t) / 2 - 1e-4, t / 2
        return [
            {"type": p.GEOM_BOX, "half": (w / 2, d / 2, t / 2), "pos": (0, 0, -h / 2 + t / 2)},
            {"type": p.GEOM_BOX, "half": (t / 2, d / 2, hw), "pos": (w / 2 - t / 2, 0, zw)},
            {"type": p.GEOM_BOX, "half": (t / 2, d / 2, hw), "pos": (-w / 2 + t / 2, 0, zw)},
            {"type": p.GEOM_BOX, "half": (w / 2 - t, t / 2, hw), "pos": (0, d / 2 - t / 2, zw)},
            {"type": p.GEOM_BOX, "half": (w / 2 - t, t / 2, hw), "pos": (0, -d / 2 + t / 2, zw)},
        ]
    if s in ("open_cylinder", "ring"):
        r_out = w / 2
        t = prm.get("wall", 0.004) if s == "open_cylinder" else r_out - prm["inner_radius"]
        r_out = prm.get("outer_radius", r_out)
        parts = []
        z0, hz = 0.0, h
        if s == "open_cylinder":  # walls on the bottom disc: only the disc touches the table
            z0, hz = t / 2, h - t - 2e-4
            parts.append({"type": p.GEOM_CYLINDER, "radius": r_out, "length": t,
                          "pos": (0, 0, -h / 2 + t / 2)})
        n = min(_SEGMENTS, MAX_PARTS - len(parts))
        half_len = r_out * np.tan(np.pi / n)
        for k in range(n):
            a = 2 * np.pi * k / n
            rm = r_out - t / 2
            parts.append({"type": p.GEOM_BOX, "half": (t / 2, half_len, hz / 2),
                          "pos": (rm * np.cos(a), rm * np.sin(a), z0),
                          "orn": p.getQuaternionFromEuler((0, 0, a))})
        return parts
    if s == "station":  # the base block; the shaft and its chamfer are links (see spawn_object)
        hb = prm["base_height"]
        return [{"type": p.GEOM_BOX, "half": (w / 2, d / 2, hb / 2),
                 "pos": (0, 0, -h / 2 + hb / 2)}]
    raise ValueError(f"object {model.label!r}: unknown shape {s!r}")


def _frustum(r0: float, r1: float, height: float, n: int = 24) -> list[list[float]]:
    """Vertices (2n, 3) of a cone frustum: radius ``r0`` at z = 0, ``r1`` at z = ``height``."""
    a = np.linspace(0, 2 * np.pi, n, endpoint=False)
    bottom = np.stack([r0 * np.cos(a), r0 * np.sin(a), np.zeros(n)], 1)
    top = np.stack([r1 * np.cos(a), r1 * np.sin(a), np.full(n, height)], 1)
    return np.vstack([bottom, top]).tolist()


def paint(client: int, body: int, link: int, image: np.ndarray) -> None:
    """Texture one link of a body with an RGB image, shape (H, W, 3) uint8."""
    p.changeVisualShape(body, link, textureUniqueId=load_texture(client, image),
                        rgbaColor=(1, 1, 1, 1), physicsClientId=client)


def _arrays(parts: list[dict], rgba, client: int, visual: bool = True) -> tuple[int, int]:
    if len(parts) > MAX_PARTS:
        raise ValueError(f"{len(parts)} parts in one compound shape; PyBullet keeps {MAX_PARTS}")
    kinds = [q["type"] for q in parts]
    radii = [q.get("radius", 0.0) for q in parts]
    halves = [q.get("half", (0, 0, 0)) for q in parts]
    lengths = [q.get("length", 0.0) for q in parts]
    pos = [q.get("pos", (0, 0, 0)) for q in parts]
    orn = [q.get("orn", (0, 0, 0, 1)) for q in parts]
    col = p.createCollisionShapeArray(kinds, radii=radii, halfExtents=halves, lengths=lengths,
                                      collisionFramePositions=pos,
                                      collisionFrameOrientations=orn, physicsClientId=client)
    if not visual:
        return col, -1
    extra = {}
    if len(parts) <= _MAX_COLOURED:  # PyBullet 3.2.7 crashes on longer rgbaColors lists
        extra["rgbaColors"] = [q.get("rgba") or rgba for q in parts]
    vis = p.createVisualShapeArray(kinds, radii=radii, halfExtents=halves, lengths=lengths,
                                   visualFramePositions=pos, visualFrameOrientations=orn,
                                   physicsClientId=client, **extra)
    return col, vis


def spawn_object(client: int, label: str, position, quaternion, look: Look | None = None) -> int:
    """Create one catalogue object as a dynamic PyBullet body.

    Parameters
    ----------
    client : int
        PyBullet physics client id.
    label : str
        Catalogue label, optionally instance-suffixed (``apple_2``).
    position : array_like, shape (3,)
        Bounding-box centre in the world frame (m).
    quaternion : array_like, shape (4,)
        Orientation ``[x, y, z, w]``.
    look : Look, optional
        Shade and texture (:func:`core.objects.appearance.draw_look`); None renders the flat
        catalogue colour.

    Returns
    -------
    int
        The body id.
    """
    model = model_for(label)
    parts = _shapes(model)
    col, _ = _arrays(parts, model.rgba, client, visual=False)
    vis = visual_shape(client, object_mesh(model), (1, 1, 1, 1) if look else model.rgba)
    kw = dict(baseMass=model.mass, baseCollisionShapeIndex=col, baseVisualShapeIndex=vis,
              basePosition=list(map(float, position)),
              baseOrientation=list(map(float, quaternion)), physicsClientId=client)
    if model.shape == "station":
        kw.update(_station_links(client, model, textured=look is not None))
    # single rigid bodies in maximal coordinates are several times cheaper to simulate
    body = p.createMultiBody(useMaximalCoordinates=model.shape != "station", **kw)
    if look is not None:
        paint(client, body, -1, look.texture)
        if "shaft" in look.parts:
            for link in range(p.getNumJoints(body, physicsClientId=client)):
                paint(client, body, link, look.parts["shaft"])
    for link in range(-1, p.getNumJoints(body, physicsClientId=client)):
        mu = FRICTION if link < 0 else SHAFT_FRICTION
        p.changeDynamics(body, link, lateralFriction=mu, spinningFriction=0.002,
                         rollingFriction=0.0005 if model.shape == "sphere" else 0.0,
                         restitution=0.0, physicsClientId=client)
    return body


def _station_links(client: int, model: ObjectModel, textured: bool = False) -> dict:
    """The shaft (cylinder) and its chamfered top (convex frustum mesh) as fixed links."""
    prm = model.params
    h = model.size[2]
    hb, r = prm["base_height"], prm["shaft_radius"]
    hc = prm.get("chamfer_height", 0.010)
    top = prm.get("chamfer_top_radius", 0.009)
    hs = prm["shaft_height"] - hc
    rgba = prm.get("shaft_rgba", model.rgba)
    shaft_col = p.createCollisionShape(p.GEOM_CYLINDER, radius=r, height=hs,
                                       physicsClientId=client)
    cone_col = p.createCollisionShape(p.GEOM_MESH, vertices=_frustum(r, top, hc),
                                      physicsClientId=client)
    shaft_mesh, cone_mesh = shaft_meshes(model)
    colour = (1, 1, 1, 1) if textured else rgba
    shaft_vis = visual_shape(client, shaft_mesh, colour)
    cone_vis = visual_shape(client, cone_mesh, colour)
    z_shaft = -h / 2 + hb + hs / 2
    return dict(linkMasses=[0.05, 0.01], linkCollisionShapeIndices=[shaft_col, cone_col],
                linkVisualShapeIndices=[shaft_vis, cone_vis],
                linkPositions=[(0, 0, z_shaft), (0, 0, hs / 2)],
                linkOrientations=[(0, 0, 0, 1)] * 2,
                linkInertialFramePositions=[(0, 0, 0), (0, 0, hc / 2)],
                linkInertialFrameOrientations=[(0, 0, 0, 1)] * 2, linkParentIndices=[0, 1],
                linkJointTypes=[p.JOINT_FIXED] * 2, linkJointAxis=[(0, 0, 1)] * 2)


def spawn_particles(client: int, container_position, container_quaternion, label: str,
                    count: int) -> list[int]:
    """Small spheres stacked inside an open container (a pour source).

    Parameters
    ----------
    client : int
        PyBullet physics client id.
    container_position, container_quaternion : array_like, shapes (3,), (4,)
        The container's pose (bounding-box centre).
    label : str
        The container's catalogue label (its inner size bounds the stack).
    count : int
        Number of particles.

    Returns
    -------
    list of int
        Body ids of the particles.
    """
    model = model_for(label)
    if not model.container:
        raise ValueError(f"{label!r} is not a container and cannot hold particles")
    w, d, h = model.size
    t = model.params.get("wall", 0.004)
    gap = 2 * PARTICLE_RADIUS + 0.002
    nx = max(1, int((w - 2 * t) // gap))
    ny = max(1, int((d - 2 * t) // gap))
    if model.shape == "open_cylinder":
        nx = ny = max(1, int((w / np.sqrt(2) - 2 * t) // gap))
    col = p.createCollisionShape(p.GEOM_SPHERE, radius=PARTICLE_RADIUS, physicsClientId=client)
    vis = p.createVisualShape(p.GEOM_SPHERE, radius=PARTICLE_RADIUS,
                              rgbaColor=(0.95, 0.55, 0.1, 1), physicsClientId=client)
    R = np.array(p.getMatrixFromQuaternion(container_quaternion)).reshape(3, 3)
    c = np.asarray(container_position, float)
    ids = []
    for k in range(count):
        ix, iy, iz = k % nx, (k // nx) % ny, k // (nx * ny)
        local = np.array([(ix - (nx - 1) / 2) * gap, (iy - (ny - 1) / 2) * gap,
                          -h / 2 + t + PARTICLE_RADIUS + 0.001 + iz * gap])
        b = p.createMultiBody(PARTICLE_MASS, col, vis, (c + R @ local).tolist(),
                              useMaximalCoordinates=True, physicsClientId=client)
        p.changeDynamics(b, -1, lateralFriction=0.3, rollingFriction=0.0002,
                         spinningFriction=0.0002, restitution=0.0, physicsClientId=client)
        ids.append(b)
    return ids
