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

Skills learned now use the ``held-anchor`` refinement of it (:data:`HELD_ANCHOR`): the place
frame also takes the held object's horizontal anchor offset (a can held by its rim is placed
with its centre, not its rim, over the target; a place learned with it then releases an apple
centred). Skills saved before keep ``anchored``; those with no ``frames`` entry in their
provenance keep the ``centre`` convention (every origin at the box centre).
"""

from __future__ import annotations

import numpy as np

from core.objects import GRASP_OPENING, GRASP_REACH, ObjectModel, grasp_anchor, model_for
from core.perception.types import DetectedObject, Observation
from core.tpkmp import Frame
from core.tpkmp.poses import quat_multiply, quat_to_matrix

__all__ = ["ANCHORED", "CENTRE", "GRASP_REACH", "HELD_ANCHOR", "ROUND_YAW", "anchor_offset",
           "frame_of",
           "frames_for", "placements", "recording_frames", "skill_convention", "skill_frames",
           "skill_recording_frames", "symmetry_yaws", "demonstrated_bearings",
           "demonstrated_yaws", "skill_frame_choices"]

ANCHORED = "anchored"
HELD_ANCHOR = "held-anchor"
"""The ``anchored`` convention with the place frame at the held object's whole grasp anchor:
also its horizontal offset (a can held by its rim), turned as that object's own frame is."""
CENTRE = "centre"
CONVENTIONS = (HELD_ANCHOR, ANCHORED, CENTRE)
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
             anchored: bool = False, held: str | None = None, turn: float = 0.0,
             held_rotation: np.ndarray | None = None) -> Frame:
    """The frame of one object: its canonical orientation, origin at its box centre.

    Objects symmetric about z (cans, plate, apple, ring) get the identity orientation. For an
    object with a discrete symmetry about z (boxes, the station), ``reference_yaw`` (rad) picks the
    equivalent orientation whose yaw is nearest to it; the same rule at training and at execution
    means a station turned by 180 degrees is approached the way it was demonstrated. ``None``
    keeps the perceived orientation as it is (the paper's behaviour). ``anchored`` turns the
    frames of objects symmetric about z by :data:`ROUND_YAW` and moves the origin to the
    object's grasp anchor (:func:`anchor_offset`), or, with ``held`` (a label),
    above its top to the height of that object's anchor when it stands there. ``turn`` (rad)
    turns the frame of an object symmetric about z further about its axis (any turn is the
    same object: the execution may choose one the arm reaches). ``held_rotation`` (3, 3), the
    held object's own frame, adds its anchor's horizontal offset too (turned with it): the
    origin is then where that anchor is when the held object stands centred on this one.
    """
    if isinstance(obj, DetectedObject):
        label, pos, quat = obj.label, obj.position, obj.quaternion
    else:
        label, pos, quat = obj["label"], obj["position"], obj["quaternion"]
    q = _canonical(label, np.asarray(quat, float))
    if anchored and _symmetric_about_z(label):
        q = _yaw_quat(ROUND_YAW)
    if turn and _symmetric_about_z(label):
        q = quat_multiply(_yaw_quat(turn), q)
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
            a = anchor_offset(held)
            local = np.array([0.0, 0.0, dz + a[2]])
            if held_rotation is not None:  # the anchor's horizontal offset, in this frame
                side = np.asarray(held_rotation, float) @ np.array([a[0], a[1], 0.0])
                local[:2] += (quat_to_matrix(q).T @ side)[:2]
        origin = origin + quat_to_matrix(q) @ local
    return Frame(origin, q)


def _frames(lookup, bindings: dict[str, str], symmetric: bool, convention: str,
            placed: dict[str, str] | None, references: dict[str, float] | None = None,
            turns: dict[str, float] | None = None) -> dict[str, Frame]:
    if convention not in CONVENTIONS:
        raise ValueError(f"unknown frame convention {convention!r}; known: {CONVENTIONS}")
    anchored = convention in (ANCHORED, HELD_ANCHOR)
    placed = placed or {}
    out = {}
    # the held objects' frames first: a place frame may take its anchor's turn from them
    order = sorted(bindings, key=lambda r: r in placed)
    for role in order:
        label = bindings[role]
        held = bindings.get(placed[role]) if role in placed else None
        ref = float((references or {}).get(role, 0.0)) if symmetric else None
        held_rot = None
        if held is not None and convention == HELD_ANCHOR and placed[role] in out:
            held_rot = out[placed[role]].rotation
        out[role] = frame_of(lookup(role, label), ref, anchored=anchored, held=held,
                             turn=float((turns or {}).get(role, 0.0)) if symmetric else 0.0,
                             held_rotation=held_rot)
    return {role: out[role] for role in bindings}


ROUND_TURNS = 12
"""Turns (evenly spaced) an object symmetric about z may take in :func:`skill_frame_choices`."""


def _bearing(position) -> float:
    return float(np.arctan2(position[1], position[0]))


def skill_frame_choices(skill, observation: Observation, bindings: dict[str, str]
                        ) -> list[dict[str, Frame]]:
    """Every equivalent set of frames of ``skill`` for the bound objects, best guess first.

    An object with a discrete symmetry about z (boxes, the station) offers each equivalent
    orientation, the one nearest the demonstrated first (as :func:`skill_frames` gives it); an
    object symmetric about z (cans, the plate, the apple, the ring) offers :data:`ROUND_TURNS`
    turns, first the one that keeps the demonstrated approach as seen from the robot (the frame
    turned by how far the object's bearing from the base differs from the demonstrations'
    mean, ``skill.provenance["frame_bearing"]``), then the others by how far they turn from it.
    The sets are ordered by the summed turn away from the first guesses.
    """
    import itertools

    refs = dict(skill.provenance.get("frame_yaw") or {})
    bearings = dict(skill.provenance.get("frame_bearing") or {})
    options = []
    for role, label in bindings.items():
        m = _model(label)
        if m is not None and m.symmetry in ("z", "full"):
            det = observation.get(label)
            pos = det.position if isinstance(det, DetectedObject) else det["position"]
            first = _bearing(pos) - bearings[role] if role in bearings else 0.0
            step = 2 * np.pi / ROUND_TURNS
            turns = [first + k * step for k in range(ROUND_TURNS)]
            options.append([(("turn", role, t), min(k, ROUND_TURNS - k) * step)
                            for k, t in enumerate(turns)])
        else:
            base = refs.get(role, 0.0)
            options.append([(("ref", role, base + off), abs(np.angle(np.exp(1j * off))))
                            for off in symmetry_yaws(label)])
    combos = sorted(itertools.product(*options), key=lambda c: sum(x[1] for x in c))
    out = []
    for combo in combos:
        ref = {role: v for (kind, role, v), _ in combo if kind == "ref"}
        turn = {role: v for (kind, role, v), _ in combo if kind == "turn"}
        out.append(_frames(lambda role, label: observation.get(label), bindings, True,
                           skill_convention(skill), placements(skill.schema),
                           references=ref, turns=turn))
    return out


def demonstrated_bearings(frames: list[dict[str, Frame]], labels: dict[str, str]
                          ) -> dict[str, float]:
    """Per role whose object is symmetric about z, the circular mean bearing (rad) of its frame
    origin from the robot base over the demonstrations."""
    out = {}
    for role, label in labels.items():
        m = _model(label)
        if m is None or m.symmetry not in ("z", "full") or not frames or role not in frames[0]:
            continue
        b = np.array([_bearing(f[role].position) for f in frames])
        out[role] = float(np.arctan2(np.sin(b).mean(), np.cos(b).mean()))
    return out


def demonstrated_yaws(frames: list[dict[str, Frame]], labels: dict[str, str]) -> dict[str, float]:
    """Per role, the mean yaw (rad) of its frame over the demonstrations, modulo the symmetry of
    its object (for roles whose object has a discrete symmetry about z): the reference by which
    a symmetric object's frame is chosen at execution (the equivalent orientation nearest the
    demonstrated one, so a box turned by 130 degrees is approached from the end the
    demonstrations used, not the other)."""
    out = {}
    for role, label in labels.items():
        period = {"z2": np.pi, "z4": np.pi / 2}.get(getattr(_model(label), "symmetry", ""), 0.0)
        if not period or not frames or role not in frames[0]:
            continue
        yaws = [2 * np.arctan2(f[role].quaternion[2], f[role].quaternion[3]) for f in frames]
        k = 2 * np.pi / period  # average on the circle of the symmetry
        mean = np.arctan2(np.mean(np.sin(k * np.array(yaws))), np.mean(np.cos(k * np.array(yaws))))
        out[role] = float(mean / k)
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
    """The frames of ``skill`` for the bound objects, in the convention it was trained with; a
    symmetric object's frame takes the equivalent orientation nearest its demonstrated mean yaw
    (``skill.provenance["frame_yaw"]``; 0 for skills saved without it)."""
    return _frames(lambda role, label: observation.get(label), bindings, symmetric,
                   skill_convention(skill), placements(skill.schema),
                   references=skill.provenance.get("frame_yaw"))
