"""Catalogue of the workcell objects: geometry, mass, appearance and symmetry.

Pure data shared by the simulation (which builds bodies from it) and by perception (which knows each
object's appearance and model, as a trained detector would). Dimensions and masses follow the YCB
objects the paper uses; the bearing ring, its box and the measurement station are CLASP's own.

Conventions
-----------
``size`` is the bounding-box extent ``[w, h, d]`` along the object's own x, y and z axes, in metres;
z is the object's up axis and the body origin is the centre of its bounding box. ``symmetry`` is
``"none"``, ``"z2"`` (180 degrees about z), ``"z4"`` (90 degrees about z), ``"z"`` (any angle
about z) or ``"full"`` (a sphere).
"""

from __future__ import annotations

from dataclasses import dataclass, field

__all__ = ["GRASP_OPENING", "GRASP_REACH", "GRIPPER_CLOSED", "GRIPPER_MAX", "OBJECTS",
           "ObjectModel", "base_label", "grasp_anchor", "model_for"]

GRIPPER_MAX = 0.08
"""Largest finger opening of the Panda gripper (m)."""
GRIPPER_CLOSED = 0.04
"""Gripper commands (m) below this close the fingers with the force limit; from it up they open
to the width. Demonstrations, plans and checks read a gripper value below it as closed."""
GRASP_OPENING = GRIPPER_MAX - 0.004
"""Widest object (m) a top grasp takes between the fingers (4 mm to spare)."""
GRASP_REACH = 0.03
"""Depth (m) below its top at which a top grasp holds a tall object (the palm clears the top)."""


@dataclass(frozen=True)
class ObjectModel:
    """One object type of the workcell.

    Attributes
    ----------
    label : str
        snake_case semantic label.
    shape : str
        ``sphere``, ``cylinder``, ``box``, ``open_box`` (container, open top), ``open_cylinder``
        (container, open top), ``ring`` (annulus), ``station`` (base block with a vertical shaft).
    size : tuple of float, shape (3,)
        Bounding-box extents along the object's x, y, z (m).
    mass : float
        Mass in kg (empty, for containers).
    rgba : tuple of float, shape (4,)
        Main colour.
    symmetry : str
        See the module docstring.
    params : dict
        Shape-specific extra dimensions (wall thickness, inner radius, shaft radius, ...), metres.
    container : bool
        Open at the top; can hold particles (pour source or target).
    graspable : bool
        The two-finger gripper can take it.
    texture : str
        Kind of procedural surface the renderer paints and the perception classifier is trained
        on (``print``, ``mottled``, ``glaze``, ``brushed``, ``painted``, ``plain``; see
        :mod:`core.objects.appearance`).
    """

    label: str
    shape: str
    size: tuple[float, float, float]
    mass: float
    rgba: tuple[float, float, float, float]
    symmetry: str = "none"
    params: dict = field(default_factory=dict)
    container: bool = False
    graspable: bool = True
    texture: str = "plain"

    @property
    def height(self) -> float:
        return self.size[2]


OBJECTS: dict[str, ObjectModel] = {
    m.label: m
    for m in [
        ObjectModel("apple", "sphere", (0.075, 0.075, 0.075), 0.068, (0.80, 0.08, 0.08, 1),
                    symmetry="full", texture="mottled"),
        ObjectModel("plate", "cylinder", (0.258, 0.258, 0.024), 0.279, (0.92, 0.92, 0.88, 1),
                    symmetry="z", graspable=False, texture="glaze"),
        ObjectModel("potted_meat_can", "open_box", (0.050, 0.097, 0.082), 0.120,
                    (0.10, 0.30, 0.85, 1), symmetry="z2", params={"wall": 0.004},
                    container=True, texture="print"),
        ObjectModel("cracker_box", "open_box", (0.060, 0.158, 0.210), 0.180,
                    (0.95, 0.75, 0.10, 1), symmetry="z2", params={"wall": 0.004},
                    container=True, texture="print"),
        ObjectModel("master_chef_can", "open_cylinder", (0.102, 0.102, 0.139), 0.150,
                    (0.00, 0.60, 0.60, 1), symmetry="z", params={"wall": 0.004},
                    container=True, texture="print"),
        ObjectModel("bearing_ring", "ring", (0.056, 0.056, 0.016), 0.090,
                    (0.62, 0.62, 0.68, 1), symmetry="z",
                    params={"inner_radius": 0.0155, "outer_radius": 0.028}, texture="brushed"),
        ObjectModel("ring_box", "open_box", (0.090, 0.090, 0.030), 0.150,
                    (0.50, 0.20, 0.60, 1), symmetry="z4", params={"wall": 0.005},
                    container=True, graspable=False, texture="print"),
        ObjectModel("measurement_station", "station", (0.140, 0.140, 0.110), 2.0,
                    (0.15, 0.45, 0.20, 1), symmetry="z4",
                    params={"base_height": 0.040, "shaft_radius": 0.0145,
                            "shaft_height": 0.070, "shaft_rgba": (0.75, 0.75, 0.78, 1)},
                    graspable=False, texture="painted"),
    ]
}


def grasp_anchor(model: ObjectModel, opening: float) -> tuple[float, float, float]:
    """Where a two-finger top grasp (fingers closing along the object's x axis, opening at most
    ``opening`` m) holds an upright object, in the object's own frame (m).

    At the box centre for spheres and for objects up to ``2 * GRASP_REACH`` tall, else
    ``GRASP_REACH`` below the top; an open can wider than the opening is held by its wall on the
    +x side of its rim (in its frame), one finger inside, one outside.
    """
    w, _, h = model.size
    if model.shape == "sphere":  # held at its equator
        return (0.0, 0.0, 0.0)
    x = 0.0
    if model.shape == "open_cylinder" and w > opening:
        x = w / 2 - model.params.get("wall", 0.004) / 2
    return (x, 0.0, max(0.0, h / 2 - GRASP_REACH))


def base_label(label: str) -> str:
    """Strip an instance suffix: ``apple_2`` -> ``apple``; ``apple`` stays."""
    head, sep, tail = label.rpartition("_")
    if sep and tail.isdigit() and head in OBJECTS:
        return head
    return label


def model_for(label: str) -> ObjectModel:
    """The catalogue entry of a (possibly suffixed) label; KeyError names the label if unknown."""
    key = base_label(label)
    if key not in OBJECTS:
        raise KeyError(f"unknown object label {label!r}; known: {', '.join(sorted(OBJECTS))}")
    return OBJECTS[key]
