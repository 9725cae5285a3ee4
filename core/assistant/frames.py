"""From perceived objects to TP-KMP frames."""

from __future__ import annotations

import numpy as np

from core.perception.types import DetectedObject, Observation
from core.robot.objects import model_for
from core.tpkmp import Frame
from core.tpkmp.poses import quat_multiply

__all__ = ["frame_of", "frames_for", "recording_frames", "symmetry_yaws"]


def symmetry_yaws(label: str) -> list[float]:
    """The yaw offsets (rad) that map the object onto itself, for its catalogue symmetry."""
    try:
        sym = model_for(label).symmetry
    except KeyError:
        return [0.0]
    return {"z2": [0.0, np.pi], "z4": [0.0, np.pi / 2, np.pi, 3 * np.pi / 2]}.get(sym, [0.0])


def _yaw_quat(yaw: float) -> np.ndarray:
    return np.array([0.0, 0.0, np.sin(yaw / 2), np.cos(yaw / 2)])


def _canonical(label: str, quaternion: np.ndarray) -> np.ndarray:
    """Canonical orientation of a (possibly symmetric) upright object."""
    try:
        sym = model_for(label).symmetry
    except KeyError:
        return np.asarray(quaternion, float)
    if sym in ("z", "full"):
        return np.array([0.0, 0.0, 0.0, 1.0])
    return np.asarray(quaternion, float)


def frame_of(obj: DetectedObject | dict, reference_yaw: float | None = 0.0) -> Frame:
    """The frame of one object: origin at its box centre, its canonical orientation.

    Objects symmetric about z (cans, plate, apple, ring) get the identity orientation. For an
    object with a discrete symmetry about z (boxes, the station), ``reference_yaw`` (rad) picks the
    equivalent orientation whose yaw is nearest to it; the same rule at training and at execution
    means a station turned by 180 degrees is approached the way it was demonstrated. ``None``
    keeps the perceived orientation as it is (the paper's behaviour).
    """
    if isinstance(obj, DetectedObject):
        label, pos, quat = obj.label, obj.position, obj.quaternion
    else:
        label, pos, quat = obj["label"], obj["position"], obj["quaternion"]
    q = _canonical(label, np.asarray(quat, float))
    if reference_yaw is not None:
        best, best_d = q, np.inf
        for off in symmetry_yaws(label):
            cand = quat_multiply(_yaw_quat(off), q)
            yaw = 2 * np.arctan2(cand[2], cand[3])
            d = abs(np.angle(np.exp(1j * (yaw - reference_yaw))))
            if d < best_d - 1e-9:
                best, best_d = cand, d
        q = best
    return Frame(np.asarray(pos, float), q / np.linalg.norm(q))


def frames_for(observation: Observation, bindings: dict[str, str],
               symmetric: bool = True) -> dict[str, Frame]:
    """Frames by role for the bound objects of ``observation`` (see :func:`frame_of`)."""
    ref = 0.0 if symmetric else None
    return {role: frame_of(observation.get(label), ref) for role, label in bindings.items()}


def recording_frames(objects: list[dict], roles: dict[str, str],
                     symmetric: bool = True) -> dict[str, Frame]:
    """Frames by role from a recording's start objects; ``roles`` maps role -> label."""
    by_label = {o["label"]: o for o in objects}
    out = {}
    for role, label in roles.items():
        if label not in by_label:
            raise KeyError(f"frame {role!r}: object {label!r} is not in the recording "
                           f"(objects: {', '.join(by_label)})")
        out[role] = frame_of(by_label[label], 0.0 if symmetric else None)
    return out
