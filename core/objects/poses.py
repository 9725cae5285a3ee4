"""Resting poses: the orientations in which a catalogue object lies still on a flat table.

A resting pose is given by the object axis that points up (``up``, in the object frame) and a
rotation ``quaternion`` (object frame -> world, zero yaw) that turns that axis to world +z; any
rotation about the world z axis on top of it rests as well. Poses that the object's symmetry
makes look alike are listed once: the z2 box lying on its +x face looks as on its -x face.

Per shape (from the geometry, not tuned): a sphere rests one way; a box or an open box on any of
its faces; a can (open cylinder) upright, upside down or on its side; the plate, the bearing ring
(both flip-symmetric) and the measurement station (a heavy base under a shaft) upright only.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from core.objects.catalogue import model_for

__all__ = ["RestingPose", "resting_poses"]


@dataclass(frozen=True)
class RestingPose:
    """One way of lying on the table.

    Attributes
    ----------
    name : str
        ``upright``, ``upside_down``, ``on_x`` (the object's x axis up), ``on_y``, ``on_side``.
    up : tuple of float, shape (3,)
        The object-frame axis that points up.
    quaternion : tuple of float, shape (4,)
        ``[x, y, z, w]``, object -> world, turning ``up`` to +z (zero yaw).
    height : float
        Extent of the object along the world z axis when resting (m).
    """

    name: str
    up: tuple[float, float, float]
    quaternion: tuple[float, float, float, float]
    height: float


_S = float(np.sqrt(0.5))
# (name, up axis in the object frame, quaternion turning it to +z)
_UPRIGHT = ("upright", (0.0, 0.0, 1.0), (0.0, 0.0, 0.0, 1.0))
_DOWN = ("upside_down", (0.0, 0.0, -1.0), (1.0, 0.0, 0.0, 0.0))
_ON_X = ("on_x", (1.0, 0.0, 0.0), (0.0, -_S, 0.0, _S))  # -90 deg about y: +x -> +z
_ON_Y = ("on_y", (0.0, 1.0, 0.0), (_S, 0.0, 0.0, _S))  # +90 deg about x: +y -> +z
_ON_SIDE = ("on_side", (1.0, 0.0, 0.0), (0.0, -_S, 0.0, _S))


def resting_poses(label: str) -> list[RestingPose]:
    """The distinct resting poses of a (possibly suffixed) catalogue label, upright first."""
    m = model_for(label)
    size = np.asarray(m.size, dtype=float)
    if m.shape in ("box", "open_box"):
        kinds = [_UPRIGHT, _DOWN, _ON_X] + ([] if m.symmetry == "z4" else [_ON_Y])
        if m.symmetry == "none":
            kinds += [("on_minus_x", (-1.0, 0.0, 0.0), (0.0, _S, 0.0, _S)),
                      ("on_minus_y", (0.0, -1.0, 0.0), (-_S, 0.0, 0.0, _S))]
    elif m.shape == "open_cylinder":
        kinds = [_UPRIGHT, _DOWN, _ON_SIDE]
    else:
        kinds = [_UPRIGHT]
    return [RestingPose(name, up, q, float(np.abs(np.asarray(up)) @ size))
            for name, up, q in kinds]
