"""From perceived objects to TP-KMP frames.

Where a frame's origin sits on its object decides what the TP-KMP can transfer between objects
of different sizes. Skills learned now use the ``anchored`` convention:

- an object's frame sits where a top grasp holds it (:func:`core.objects.grasp_anchor`):
  at its box centre for spheres and for objects up to ``2 * GRASP_REACH`` tall, else
  ``GRASP_REACH`` below its top (the fingers reach that far below the palm), on the rim's wall
  for a can wider than the gripper; a grasp shown on a 75 mm apple then lands at the right
  depth on a 210 mm box;
- the frame of a place target (a ``place`` phase after a ``grasp``) sits where the held object's
  own frame will be when it rests upright on the target's top, so a place learned with a 16 mm
  ring releases a 210 mm box at the box's height, not the ring's.

Skills saved before this convention (no ``frames`` entry in their provenance) keep the
``centre`` convention (every origin at the box centre) they were trained with.
"""

from __future__ import annotations

import numpy as np

from core.objects import GRASP_OPENING, GRASP_REACH, ObjectModel, grasp_anchor, model_for
from core.perception.types import DetectedObject, Observation
from core.tpkmp import Frame
from core.tpkmp.poses import quat_multiply, quat_to_matrix

__all__ = ["ANCHORED", "CENTRE", "GRASP_REACH", "ROUND_YAW", "anchor_offset", "frame_of",
           "frames_for", "placements", "recording_frames", "skill_convention", "skill_frames",
           "skill_recording_frames", "symmetry_yaws"]

ANCHORED = "anchored"
CENTRE = "centre"
CONVENTIONS = (ANCHORED, CENTRE)
ROUND_YAW = -np.pi / 2
"""Yaw (rad) of the anchored frame of an object symmetric about z: its x axis along the world -y
axis, across the fingers at the home pose. A box's grasp closes across its x axis with the hand
turned +90 degrees from the box frame, so a grasp learned on a box and one learned on a can or
an apple mean the same thing in their frames (and neither turns the wrist half a turn when
transferred to the other)."""


def _model(label: str) -> ObjectModel | None:
    """The catalogue entry of ``label``, or None for an object the catalogue does not know."""
    try:
        return model_for(label)
    except KeyError:
        return None


def _height(label: str) -> float | None:
    m = _model(label)
    return None if m is None else float(m.size[2])


def anchor_offset(label: str) -> np.ndarray:
    """An object's anchored frame origin relative to its box centre, in its own axes (3,) m:
    its grasp anchor (:func:`core.objects.grasp_anchor`); zero if unknown."""
    m = _model(label)
    return np.zeros(3) if m is None else np.array(grasp_anchor(m, GRASP_OPENING))


def placements(schema) -> dict[str, str]:
    """Place role -> the role grasped before it, from a schema's primitives in phase order."""
    out, held = {}, None
    for p in sorted(schema.primitive_skills, key=lambda p: p.phase):
        if p.name == "grasp":
            held = p.frame_role
        elif p.name == "place" and held is not None and held != p.frame_role:
            out[p.frame_role] = held
    return out


def skill_convention(skill) -> str:
    """The frame convention a skill was trained with (see the module docstring)."""
    return str(skill.provenance.get("frames", CENTRE))


def symmetry_yaws(label: str) -> list[float]:
    """The yaw offsets (rad) that map the object onto itself, for its catalogue symmetry."""
    m = _model(label)
    sym = "none" if m is None else m.symmetry
    return {"z2": [0.0, np.pi], "z4": [0.0, np.pi / 2, np.pi, 3 * np.pi / 2]}.get(sym, [0.0])


def _yaw_quat(yaw: float) -> np.ndarray:
    return np.array([0.0, 0.0, np.sin(yaw / 2), np.cos(yaw / 2)])


def _symmetric_about_z(label: str) -> bool:
    m = _model(label)
    return m is not None and m.symmetry in ("z", "full")


def _canonical(label: str, quaternion: np.ndarray) -> np.ndarray:
    """Canonical orientation of a (possibly symmetric) upright object."""
    if _symmetric_about_z(label):
        return np.array([0.0, 0.0, 0.0, 1.0])
    return np.asarray(quaternion, float)


def frame_of(obj: DetectedObject | dict, reference_yaw: float | None = 0.0, *,
             anchored: bool = False, held: str | None = None) -> Frame:
    """The frame of one object: its canonical orientation, origin at its box centre.

    Objects symmetric about z (cans, plate, apple, ring) get the identity orientation. For an
    object with a discrete symmetry about z (boxes, the station), ``reference_yaw`` (rad) picks the
    equivalent orientation whose yaw is nearest to it; the same rule at training and at execution
    means a station turned by 180 degrees is approached the way it was demonstrated. ``None``
    keeps the perceived orientation as it is (the paper's behaviour). ``anchored`` turns the
    frames of objects symmetric about z by :data:`ROUND_YAW` and moves the origin to the
    object's grasp anchor (:func:`anchor_offset`), or, with ``held`` (a label),
    above its top to the height of that object's anchor when it stands there.
    """
    if isinstance(obj, DetectedObject):
        label, pos, quat = obj.label, obj.position, obj.quaternion
    else:
        label, pos, quat = obj["label"], obj["position"], obj["quaternion"]
    q = _canonical(label, np.asarray(quat, float))
    if anchored and _symmetric_about_z(label):
        q = _yaw_quat(ROUND_YAW)
    if reference_yaw is not None:
        best, best_d = q, np.inf
        for off in symmetry_yaws(label):
            cand = quat_multiply(_yaw_quat(off), q)
            yaw = 2 * np.arctan2(cand[2], cand[3])
            d = abs(np.angle(np.exp(1j * (yaw - reference_yaw))))
            if d < best_d - 1e-9:
                best, best_d = cand, d
        q = best
    q = q / np.linalg.norm(q)
    origin = np.asarray(pos, float)
    if anchored:
        if held is None:
            local = anchor_offset(label)
        else:  # where the held object's anchor is when it stands on this object's top
            dz = ((_height(label) or 0.0) + (_height(held) or 0.0)) / 2
            local = np.array([0.0, 0.0, dz + anchor_offset(held)[2]])
        origin = origin + quat_to_matrix(q) @ local
    return Frame(origin, q)


def _frames(lookup, bindings: dict[str, str], symmetric: bool, convention: str,
            placed: dict[str, str] | None) -> dict[str, Frame]:
    if convention not in CONVENTIONS:
        raise ValueError(f"unknown frame convention {convention!r}; known: {CONVENTIONS}")
    anchored = convention == ANCHORED
    placed = placed or {}
    ref = 0.0 if symmetric else None
    out = {}
    for role, label in bindings.items():
        held = bindings.get(placed[role]) if role in placed else None
        out[role] = frame_of(lookup(role, label), ref, anchored=anchored, held=held)
    return out


def frames_for(observation: Observation, bindings: dict[str, str], symmetric: bool = True, *,
               convention: str = CENTRE,
               placements: dict[str, str] | None = None) -> dict[str, Frame]:
    """Frames by role for the bound objects of ``observation`` (see :func:`frame_of`).

    ``placements`` maps a place role to the role whose object is held when placing (see
    :func:`placements`); it matters only for the ``anchored`` convention.
    """
    return _frames(lambda role, label: observation.get(label), bindings, symmetric,
                   convention, placements)


def recording_frames(objects: list[dict], roles: dict[str, str], symmetric: bool = True, *,
                     convention: str = CENTRE,
                     placements: dict[str, str] | None = None) -> dict[str, Frame]:
    """Frames by role from a recording's start objects; ``roles`` maps role -> label."""
    by_label = {o["label"]: o for o in objects}

    def lookup(role: str, label: str) -> dict:
        if label not in by_label:
            raise KeyError(f"frame {role!r}: object {label!r} is not in the recording "
                           f"(objects: {', '.join(by_label)})")
        return by_label[label]

    return _frames(lookup, roles, symmetric, convention, placements)


def skill_recording_frames(skill, objects: list[dict], roles: dict[str, str],
                           symmetric: bool = True) -> dict[str, Frame]:
    """The frames of ``skill`` from a recording's start objects, in its training convention."""
    return recording_frames(objects, roles, symmetric, convention=skill_convention(skill),
                            placements=placements(skill.schema))


def skill_frames(skill, observation: Observation, bindings: dict[str, str],
                 symmetric: bool = True) -> dict[str, Frame]:
    """The frames of ``skill`` for the bound objects, in the convention it was trained with."""
    return frames_for(observation, bindings, symmetric, convention=skill_convention(skill),
                      placements=placements(skill.schema))
