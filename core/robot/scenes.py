"""Workcell scenes declared as data, with a seeded randomiser for object poses.

Frames and ranges
-----------------
The world frame is the robot base frame: the Panda's base sits on the table top at the origin, the
table surface is the plane z = 0, x points away from the robot and z up. An object's ``position`` is
its bounding-box centre, so an object resting upright on the table has z = ``size[2] / 2``; its
orientation is a yaw about z (objects start upright).

``seed=None`` gives the nominal layout below; an integer seed draws every object's (x, y) uniformly
from its documented region and its yaw uniformly from its yaw range, rejecting layouts where two
footprints (circles of the half bounding-box diagonal plus 2 cm) overlap. All regions lie within the
arm's comfortable top-grasp workspace (0.33 m <= x <= 0.68 m, |y| <= 0.32 m).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from core.objects import model_for

__all__ = ["SCENES", "ObjectPlacement", "SceneSpec", "UnknownSceneError", "check_scene_name",
           "make_scene", "scene_from_objects", "scene_names", "scenes_with", "scenes_help"]

_MARGIN = 0.02


@dataclass
class ObjectPlacement:
    """One object in a scene.

    Attributes
    ----------
    label : str
        Catalogue label (instance-suffixed if repeated).
    position : ndarray, shape (3,)
        Bounding-box centre (m); z defaults to resting on the table.
    yaw : float
        Rotation about the world z axis (rad).
    particles : int
        Number of pour particles spawned inside (containers only).
    orientation : ndarray, shape (4,), optional
        A full orientation ``[x, y, z, w]`` (an object lying on its side); it replaces ``yaw``,
        and a 2-D position rests the rotated bounding box on the table.
    """

    label: str
    position: np.ndarray
    yaw: float = 0.0
    particles: int = 0
    orientation: np.ndarray | None = None

    def __post_init__(self) -> None:
        pos = np.asarray(self.position, dtype=float).reshape(-1)
        if self.orientation is not None:
            q = np.asarray(self.orientation, dtype=float).reshape(4)
            self.orientation = q / np.linalg.norm(q)
        if pos.shape[0] == 2:
            size = np.asarray(model_for(self.label).size, dtype=float)
            x, y, z, w = self.quaternion
            row = np.array([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)])
            pos = np.append(pos, float(np.abs(row) @ size) / 2)  # half the extent along z
        self.position = pos.reshape(3)
        self.yaw = float(self.yaw)

    @property
    def quaternion(self) -> np.ndarray:
        """Orientation ``[x, y, z, w]``, shape (4,)."""
        if self.orientation is not None:
            return np.array(self.orientation, dtype=float)
        return np.array([0.0, 0.0, np.sin(self.yaw / 2), np.cos(self.yaw / 2)])


@dataclass
class SceneSpec:
    """A named set of object placements; ``seed`` is None for the nominal layout."""

    name: str
    objects: list[ObjectPlacement] = field(default_factory=list)
    seed: int | None = None

    def labels(self) -> list[str]:
        return [o.label for o in self.objects]

    def get(self, label: str) -> ObjectPlacement:
        for o in self.objects:
            if o.label == label:
                return o
        raise KeyError(f"scene {self.name!r} has no object {label!r}")


# region: (x_min, x_max, y_min, y_max), yaw range (rad), nominal (x, y, yaw)
_Region = tuple[tuple[float, float, float, float], tuple[float, float], tuple[float, float, float]]

_PICK: _Region = ((0.40, 0.55, -0.26, -0.10), (-0.5, 0.5), (0.46, -0.16, 0.0))
_PLACE: _Region = ((0.44, 0.58, 0.10, 0.24), (-0.5, 0.5), (0.50, 0.16, 0.0))
# pour containers: long (y) axis about 45 degrees left of x (the side-grasp approach)
_SOURCE: _Region = ((0.42, 0.52, -0.22, -0.10), (-1.05, -0.55), (0.46, -0.16, -0.785))
_TARGET: _Region = ((0.45, 0.56, 0.10, 0.22), (-1.05, -0.55), (0.50, 0.16, -0.785))

_LAYOUTS: dict[str, dict] = {
    "tabletop": {
        "doc": "apple, plate, potted meat can, cracker box and master chef can on the table",
        "sources": ("potted_meat_can",),  # holds pour particles
        "objects": {
            "apple": ((0.38, 0.55, -0.30, -0.05), (-np.pi, np.pi), (0.45, -0.12, 0.0)),
            "plate": ((0.45, 0.62, 0.05, 0.28), (-np.pi, np.pi), (0.55, 0.15, 0.0)),
            # the pour pair keeps the orientations the pour skill is shown in (see _SOURCE)
            "potted_meat_can": ((0.33, 0.50, -0.10, 0.15), (-1.05, -0.55), (0.36, -0.01, -0.785)),
            "cracker_box": ((0.52, 0.68, -0.30, 0.00), (-1.05, -0.55), (0.62, -0.12, -0.785)),
            "master_chef_can": ((0.30, 0.40, 0.20, 0.32), (-np.pi, np.pi), (0.31, 0.31, 0.0)),
        },
    },
    "ring_station": {
        "doc": "bearing ring beside its box and the measurement station",
        "objects": {
            "bearing_ring": ((0.40, 0.52, -0.14, -0.06), (-np.pi, np.pi), (0.46, -0.08, 0.0)),
            "ring_box": ((0.38, 0.52, -0.30, -0.22), (-0.5, 0.5), (0.45, -0.25, 0.0)),
            "measurement_station": ((0.45, 0.58, 0.08, 0.24), (-np.pi, np.pi), (0.50, 0.16, 0.0)),
        },
    },
}

_TASKS: dict[str, dict] = {
    "pick_place": {"doc": "pick an object and place it on another (pick=, place=)",
                   "roles": {"pick": ("apple", _PICK), "place": ("plate", _PLACE)}},
    "pick_pour": {"doc": "pick a container holding particles and pour into another "
                         "(source=, target=)",
                  "roles": {"source": ("potted_meat_can", _SOURCE),
                            "target": ("cracker_box", _TARGET)}},
    "insert": {"doc": "pick the bearing ring and slide it onto the station shaft (ring=, station=)",
               "roles": {"ring": ("bearing_ring", _PICK),
                         "station": ("measurement_station", _PLACE)}},
    "pick": {"doc": "pick one object and lift it (pick=)", "roles": {"pick": ("apple", _PICK)}},
}

SCENES: dict[str, str] = {name: v["doc"] for name, v in {**_LAYOUTS, **_TASKS}.items()}
"""Scene name -> one-line description (for the CLI and the TUI)."""

DEFAULT_PARTICLES = 10


class UnknownSceneError(KeyError, ValueError):
    """A scene name that is not one of :data:`SCENES`; ``str()`` lists the known ones."""

    def __str__(self) -> str:  # KeyError would quote the message
        return str(self.args[0]) if self.args else ""


def scene_names() -> list[str]:
    """The scene names, workcell layouts first (``tabletop``, ``ring_station``), then tasks."""
    return list(SCENES)


def scenes_help() -> str:
    """One line per scene: ``name  description`` (for ``--help`` and error messages)."""
    width = max(len(n) for n in SCENES)
    return "\n".join(f"{n.ljust(width)}  {doc}" for n, doc in SCENES.items())


def check_scene_name(name: str) -> str:
    """``name`` if it names a scene, else :class:`UnknownSceneError` listing the known ones."""
    if name not in SCENES:
        raise UnknownSceneError(f"unknown scene {name!r}; known scenes: {', '.join(SCENES)} "
                                "(or a scene YAML file)")
    return name


def scenes_with(labels) -> list[str]:
    """The scenes whose nominal layout holds every label of ``labels`` (base labels match
    instance-suffixed ones), workcell layouts first."""
    from core.objects import base_label

    want = {base_label(str(x)) for x in labels}
    out = []
    for name in SCENES:
        have = {base_label(label) for label in make_scene(name).labels()}
        if want <= have:
            out.append(name)
    return out


def _footprint(label: str) -> float:
    w, d, _ = model_for(label).size
    return 0.5 * float(np.hypot(w, d)) + _MARGIN


def _draw(regions: dict[str, _Region], rng: np.random.Generator | None) -> dict[str, tuple]:
    """Sample (x, y, yaw) per label, rejecting overlapping footprints; nominal when rng is None."""
    if rng is None:
        return {k: v[2] for k, v in regions.items()}
    for _ in range(2000):
        out: dict[str, tuple] = {}
        for label, (box, yaw_range, _nominal) in regions.items():
            x = rng.uniform(box[0], box[1])
            y = rng.uniform(box[2], box[3])
            yaw = rng.uniform(*yaw_range)
            clear = all(np.hypot(x - o[0], y - o[1]) > _footprint(label) + _footprint(k)
                        for k, o in out.items())
            if not clear:
                break
            out[label] = (x, y, yaw)
        if len(out) == len(regions):
            return out
    placed = _draw_sequential(regions, rng)
    if placed is not None:
        return placed
    raise RuntimeError("could not place the objects without overlap; widen the regions")


def _draw_sequential(regions: dict[str, _Region], rng: np.random.Generator,
                     tries: int = 400, restarts: int = 200) -> dict[str, tuple] | None:
    """The fallback of :func:`_draw` for tight regions (2.6 % of ``tabletop`` seeds needed it):
    the largest objects first, each sampled until it is clear of those placed (``tries``
    times), starting over when one cannot be; None when every restart failed."""
    order = sorted(regions, key=_footprint, reverse=True)
    for _ in range(restarts):
        out: dict[str, tuple] = {}
        for label in order:
            box, yaw_range, _nominal = regions[label]
            for _ in range(tries):
                x, y = rng.uniform(box[0], box[1]), rng.uniform(box[2], box[3])
                if all(np.hypot(x - o[0], y - o[1]) > _footprint(label) + _footprint(k)
                       for k, o in out.items()):
                    out[label] = (x, y, rng.uniform(*yaw_range))
                    break
            else:
                break
        if len(out) == len(regions):
            return {label: out[label] for label in regions}
    return None


def make_scene(name: str, seed: int | None = None, **overrides) -> SceneSpec:
    """Build a scene by name.

    Parameters
    ----------
    name : str
        A key of :data:`SCENES`: ``tabletop``, ``ring_station`` or a task scene ``pick_place``,
        ``pick_pour``, ``insert``, ``pick`` (just the task's objects, by role).
    seed : int or None
        None for the nominal layout; an int for a seeded random layout within the documented ranges.
    **overrides
        For task scenes, the object of a role (``pick="potted_meat_can"``, ``place="plate"``,
        ``source=``, ``target=``, ``ring=``, ``station=``); ``particles=`` the number of pour
        particles in a pour source (default 10); for any scene ``label=(x, y, yaw)`` pins an object.

    Returns
    -------
    SceneSpec
    """
    rng = None if seed is None else np.random.default_rng(seed)
    particles = int(overrides.pop("particles", DEFAULT_PARTICLES))
    if name in _LAYOUTS:
        regions = dict(_LAYOUTS[name]["objects"])
        sources: set[str] = set(_LAYOUTS[name].get("sources", ()))
    elif name in _TASKS:
        regions = {}
        sources = set()
        for role, (default, region) in _TASKS[name]["roles"].items():
            label = overrides.pop(role, default)
            regions[label] = region
            if role == "source":
                sources.add(label)
    else:
        check_scene_name(name)
    pinned = {k: overrides.pop(k) for k in list(overrides) if k in regions}
    if overrides:
        raise TypeError(f"scene {name!r}: unexpected arguments {sorted(overrides)}")
    poses = _draw(regions, rng)
    poses.update({k: tuple(v) for k, v in pinned.items()})
    objects = [ObjectPlacement(label, np.array(poses[label][:2]), poses[label][2],
                               particles if label in sources else 0)
               for label in regions]
    return SceneSpec(name=name, objects=objects, seed=seed)


def scene_from_objects(objs: list[dict], name: str = "custom") -> SceneSpec:
    """A scene from a YAML scene file's ``objects`` list (``label``, ``position``, ``quaternion``).

    Objects are assumed upright: the yaw is taken from the quaternion's rotation about z (the
    quaternion is scaled to unit norm first; validate files with
    :func:`core.perception.manual.load_scene_file`, which refuses a norm that is not a rounding).
    """
    out = []
    for o in objs:
        q = np.asarray(o.get("quaternion", (0, 0, 0, 1)), dtype=float).reshape(4)
        norm = float(np.linalg.norm(q))
        if not np.isfinite(norm) or norm < 1e-9:
            raise ValueError(f"object {o.get('label')!r}: quaternion {q.tolist()} has no "
                             "direction")
        x, y, z, w = q / norm
        yaw = float(np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z)))
        out.append(ObjectPlacement(str(o["label"]), np.asarray(o["position"], float), yaw,
                                   int(o.get("particles", 0))))
    return SceneSpec(name=name, objects=out, seed=None)
