"""The workcell's knowledge of its objects, read by every core package.

- :mod:`core.objects.catalogue` -- geometry, mass, appearance, symmetry and grasp anchors of
  each catalogue object (:data:`OBJECTS`, :func:`model_for`, :func:`grasp_anchor`);
- :mod:`core.objects.affordances` -- what an object offers a task: a container to pour into,
  a flat top to place on, a shaft to insert onto, a body to grasp.

This package imports nothing else of the project.
"""

from core.objects.affordances import AFFORDANCES, affordances, has_affordance
from core.objects.catalogue import (
    GRASP_OPENING,
    GRASP_REACH,
    GRIPPER_CLOSED,
    GRIPPER_MAX,
    OBJECTS,
    ObjectModel,
    base_label,
    grasp_anchor,
    model_for,
)

__all__ = ["AFFORDANCES", "GRASP_OPENING", "GRASP_REACH", "GRIPPER_CLOSED", "GRIPPER_MAX",
           "OBJECTS", "ObjectModel", "affordances", "base_label", "grasp_anchor", "has_affordance",
           "model_for"]
