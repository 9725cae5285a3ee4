"""Affordances: what a catalogue object offers a task, derived from its geometry.

``container``  an open top that holds what is poured into it (pour target, pour source);
``flat_top``   a top surface something can rest on (place target): the plate, a closed box, a
               can's rim wide enough to carry an object, the station's base around its shaft;
``shaft``      a vertical shaft a ring slides onto (insert target);
``graspable``  a body the two-finger gripper can take (pick, pour source, the held part).
``ring``       a bore that fits over a shaft (the part of an insertion).

An object the catalogue does not know has no affordances (nothing is assumed of it).
"""

from __future__ import annotations

from core.objects.catalogue import OBJECTS, ObjectModel, model_for

__all__ = ["AFFORDANCES", "affordances", "has_affordance"]

AFFORDANCES = ("container", "flat_top", "shaft", "graspable", "ring")


def _of(model: ObjectModel) -> frozenset[str]:
    out = set()
    if model.container:
        out.add("container")
    if model.shape in ("cylinder", "box", "open_box", "open_cylinder", "station"):
        out.add("flat_top")
    if model.shape == "station":
        out.add("shaft")
    if model.shape == "ring":
        out.add("ring")
    if model.graspable:
        out.add("graspable")
    return frozenset(out)


_TABLE = {label: _of(m) for label, m in OBJECTS.items()}


def affordances(label: str) -> frozenset[str]:
    """The affordances of a (possibly instance-suffixed) label; empty if it is not catalogued."""
    try:
        return _TABLE.get(model_for(label).label, frozenset())
    except KeyError:
        return frozenset()


def has_affordance(label: str, name: str) -> bool:
    """Whether ``label`` offers ``name`` (one of :data:`AFFORDANCES`)."""
    if name not in AFFORDANCES:
        raise ValueError(f"unknown affordance {name!r}; known: {', '.join(AFFORDANCES)}")
    return name in affordances(label)
