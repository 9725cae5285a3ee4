"""The one schema of a skill file, with its bounds; checked at load, import and write.

A skill file (``skill.yaml`` or an export) holds a name, a schema, a TP-KMP, provenance and
recordings. Each part is checked against stated bounds before anything is built from it, and
the built skill is checked as a whole:

- **name**: snake_case, at most 64 characters (:data:`~skill_library.skill.NAME_PATTERN`);
- **schema** (:data:`SCHEMA_LIMITS`): names (roles, objects, primitives, verbs, the action) are
  printable strings of at most 64 characters, descriptions (explanation, example usage,
  conditions, primitive and parameter descriptions) at most 4 KB; bounded list lengths;
- **model**: :data:`core.tpkmp.serial.MODEL_BOUNDS` and :data:`~core.tpkmp.serial.HYPER_BOUNDS`
  (finite arrays of the right shape, SPD covariances, unit quaternions, positive scales,
  duration in [0.5, 120] s, bounded sizes and iteration counts);
- **provenance** (:data:`PROVENANCE_LIMITS`): typed, bounded, and consistent with the
  recordings present: a learned skill has at least two recordings; a composed one (with
  ``parents``) has a model that was composed, one part per parent, with the parents' frames;
- **recordings**: :data:`core.robot.recording.RECORDING_BOUNDS`, at most :data:`MAX_RECORDINGS`;
- **prediction**: at its demonstrations' object poses (each turned about the vertical by 0, 90,
  180, 270 degrees) and at a nominal pose, the trajectory is finite and stays inside
  :data:`WORKSPACE`.

Every violation is a :class:`~skill_library.errors.LibraryError` naming the file, the field, the
value and the allowed range.
"""

from __future__ import annotations

import os
from typing import Any

import numpy as np

from core.tpkmp import Frame
from core.tpkmp.poses import quat_multiply, quat_normalize
from core.tpkmp.serial import (
    Bound,
    FieldError,
    check_plain,
    show,
    validate_hyper,
    validate_tpkmp_dict,
)
from skill_library.errors import LibraryError

__all__ = [
    "MAX_RECORDINGS",
    "PROVENANCE_LIMITS",
    "SCHEMA_LIMITS",
    "WORKSPACE",
    "check_prediction",
    "check_provenance",
    "check_schema_dict",
    "check_skill",
    "check_model_dict",
]

SCHEMA_LIMITS = {"name": 64, "text": 4096, "list": 32, "parameters": 8, "primitives": 16,
                 "phase": Bound(1, 1000, integer=True)}
"""Schema bounds: characters of a name and of a description, items of a list, parameters
(frame roles), primitives, and the primitive phase number."""

PROVENANCE_LIMITS = {"created": 64, "text": 256, "n_demos": Bound(0, 50, integer=True),
                     "parents": Bound(0, 8, integer=True)}
"""Provenance bounds: characters of ``created`` and of ``scene`` / ``demonstrator``, the
demonstration count, the number of parents; other entries are small plain data
(:data:`core.tpkmp.serial.PLAIN_LIMITS`)."""

FRAME_CONVENTIONS = ("held-anchor", "anchored", "centre")
"""How the skill's frames sit on their objects (:mod:`core.assistant.frames`)."""

MAX_RECORDINGS = 50
"""Recordings a skill may hold (a learned skill is trained on 2 to 5)."""

WORKSPACE = ((-1.5, 1.5), (-1.5, 1.5), (-0.5, 2.0))
"""Box (m, robot base frame) a predicted TCP must stay in: the Panda reaches 0.855 m from its
shoulder, 0.333 m above the base; the box leaves a wide margin around that."""

NOMINAL = (0.5, 0.0, 0.1)
"""A reachable point on the table where every frame is put for the nominal prediction check."""

YAWS = (0.0, 0.5 * np.pi, np.pi, 1.5 * np.pi)


def _fail(file: str | os.PathLike, prefix: str, exc: FieldError) -> LibraryError:
    return LibraryError(file, f"{prefix}{exc.field}", exc.detail)


def _text(value: Any, field: str, limit: int, lines: bool = False) -> str:
    if not isinstance(value, str):
        raise FieldError(field, f"is {show(value)} ({type(value).__name__}); allowed: a string "
                         f"of at most {limit} characters")
    if len(value) > limit:
        raise FieldError(field, f"is a string of {len(value)} characters; allowed: at most "
                         f"{limit}")
    plain = value.replace("\n", "").replace("\t", "") if lines else value
    if not plain.isprintable():
        bad = next(c for c in plain if not c.isprintable())
        raise FieldError(field, f"holds the control character U+{ord(bad):04X}; allowed: "
                         "printable text")
    return value


def _list(value: Any, field: str, limit: int) -> list:
    if not isinstance(value, list):
        raise FieldError(field, f"is {show(value)} ({type(value).__name__}); allowed: a list")
    if len(value) > limit:
        raise FieldError(field, f"has {len(value)} items; allowed: at most {limit}")
    return value


# ---------------------------------------------------------------------------- schema
def check_schema_dict(d: Any, file: str | os.PathLike) -> None:
    """Types and sizes of a schema mapping (its meaning is :class:`SkillSchema`'s to check)."""
    name, text, items = SCHEMA_LIMITS["name"], SCHEMA_LIMITS["text"], SCHEMA_LIMITS["list"]
    try:
        if not isinstance(d, dict):
            raise FieldError("", f"is {show(d)}; allowed: a mapping")
        for key in ("skill_name", "action"):
            if key in d:
                _text(d[key], f".{key}", name)
        for key in ("explanation", "example_usage"):
            if key in d:
                _text(d[key], f".{key}", text, lines=True)
        for key, limit in (("preconditions", text), ("postconditions", text), ("verbs", name),
                           ("object_order", name)):
            if key in d:
                for i, v in enumerate(_list(d[key], f".{key}", items)):
                    _text(v, f".{key}[{i}]", limit, lines=limit == text)
        if "primitive_skills" in d:
            prims = _list(d["primitive_skills"], ".primitive_skills",
                          SCHEMA_LIMITS["primitives"])
            for i, p in enumerate(prims):
                where = f".primitive_skills[{i}]"
                if not isinstance(p, dict):
                    raise FieldError(where, f"is {show(p)}; allowed: a mapping")
                for key in ("name", "frame_role"):
                    if key in p:
                        _text(p[key], f"{where}.{key}", name)
                if "description" in p:
                    _text(p["description"], f"{where}.description", text, lines=True)
                if "phase" in p:
                    SCHEMA_LIMITS["phase"].check(f"{where}.phase", p["phase"])
        if "parameters" in d:
            pars = d["parameters"]
            if not isinstance(pars, dict) or len(pars) > SCHEMA_LIMITS["parameters"]:
                raise FieldError(".parameters", f"is {show(pars)}; allowed: a mapping of at most "
                                 f"{SCHEMA_LIMITS['parameters']} roles")
            for role, par in pars.items():
                _text(role, ".parameters (role)", name)
                if not isinstance(par, dict):
                    raise FieldError(f".parameters.{role}", f"is {show(par)}; allowed: a "
                                     "mapping {description, object}")
                if "description" in par:
                    _text(par["description"], f".parameters.{role}.description", text, True)
                if "object" in par:
                    _text(par["object"], f".parameters.{role}.object", name)
    except FieldError as exc:
        raise _fail(file, "schema", exc) from exc


# ---------------------------------------------------------------------------- model
def check_model_dict(d: Any, file: str | os.PathLike) -> None:
    """The stored TP-KMP against :data:`core.tpkmp.serial.MODEL_BOUNDS`."""
    try:
        validate_tpkmp_dict(d, "model")
    except FieldError as exc:
        raise _fail(file, "", exc) from exc


# ---------------------------------------------------------------------------- provenance
_PROVENANCE_TYPES = {"created": str, "scene": str, "demonstrator": str, "n_demos": int,
                     "parents": list, "hyperparameters": dict, "frames": str}


def check_provenance(d: Any, file: str | os.PathLike) -> dict:
    """Types and bounds of a provenance mapping; returns it."""
    if not isinstance(d, dict):
        raise LibraryError(file, "provenance", f"must be a mapping, got {type(d).__name__}")
    for key, kind in _PROVENANCE_TYPES.items():
        if key in d and (not isinstance(d[key], kind) or isinstance(d[key], bool)):
            raise LibraryError(file, f"provenance.{key}",
                               f"must be {kind.__name__}, got {type(d[key]).__name__}")
    try:
        if "created" in d:
            _text(d["created"], ".created", PROVENANCE_LIMITS["created"])
        for key in ("scene", "demonstrator"):
            if key in d:
                _text(d[key], f".{key}", PROVENANCE_LIMITS["text"])
        if "frames" in d and d["frames"] not in FRAME_CONVENTIONS:
            raise FieldError(".frames", f"is {show(d['frames'])}; allowed: one of "
                             f"{', '.join(FRAME_CONVENTIONS)}")
        if "n_demos" in d:
            PROVENANCE_LIMITS["n_demos"].check(".n_demos", d["n_demos"])
        parents = d.get("parents", [])
        PROVENANCE_LIMITS["parents"].check(".parents (count)", len(parents))
        for i, p in enumerate(parents):
            if not isinstance(p, dict):
                raise FieldError(f".parents[{i}]", f"is {show(p)}; allowed: a mapping "
                                 "{skill, frame}")
            from skill_library.skill import NAME_PATTERN

            skill = p.get("skill")
            if not isinstance(skill, str) or NAME_PATTERN.fullmatch(skill) is None:
                raise FieldError(f".parents[{i}].skill", f"is {show(skill)}; allowed: a skill "
                                 "name (snake_case, at most 64 characters)")
            _text(p.get("frame"), f".parents[{i}].frame", SCHEMA_LIMITS["name"])
            check_plain({k: v for k, v in p.items() if k not in ("skill", "frame")},
                        f".parents[{i}]")
        if "hyperparameters" in d:
            validate_hyper(d["hyperparameters"], ".hyperparameters")
        check_plain({k: v for k, v in d.items() if k not in _PROVENANCE_TYPES}, "")
    except FieldError as exc:
        raise _fail(file, "provenance", exc) from exc
    return d


# ---------------------------------------------------------------------------- the whole
def check_skill(skill, file: str | os.PathLike, demos_field: str = "demos") -> None:
    """Cross-checks of a built skill: provenance against model and recordings, then
    :func:`check_prediction`."""
    prov = skill.provenance
    parents = prov.get("parents") or []
    composed = skill.model.hyper.get("composed_from")
    if len(skill.recordings) > MAX_RECORDINGS:
        raise LibraryError(file, demos_field, f"lists {len(skill.recordings)} recordings; "
                           f"allowed: at most {MAX_RECORDINGS}")
    if parents:
        frames = [p["frame"] for p in parents]
        if not isinstance(composed, list):
            raise LibraryError(file, "provenance.parents",
                               f"names {len(parents)} parent skills but the model was not "
                               "composed (model.hyper.composed_from is missing): a learned skill "
                               f"needs its recordings ({len(skill.recordings)} present, at least "
                               "2)")
        if [c.get("frame") for c in composed] != frames:
            raise LibraryError(file, "provenance.parents",
                               f"frames {show(frames)} differ from the composed model's parts "
                               f"{show([c.get('frame') for c in composed])} "
                               "(model.hyper.composed_from)")
    try:
        check_prediction(skill)
    except FieldError as exc:
        raise _fail(file, "", exc) from exc


def _frame_sets(skill) -> list[dict[str, Frame]]:
    """Frames of the model at its first two recordings' object poses (found by the schema's
    default objects) and at :data:`NOMINAL`; the first set also turned about the vertical by
    each of :data:`YAWS`."""
    names = list(skill.model.frame_names)
    labels = []
    for i, n in enumerate(names):
        role = skill.schema.object_order[i] if i < len(skill.schema.object_order) else n
        par = skill.schema.parameters.get(role)
        labels.append(par.object if par is not None else n)
    poses = []
    for rec in skill.recordings[:2]:
        by_label = {o["label"]: o for o in rec.objects}
        found = [by_label.get(lab) or by_label.get(n) for lab, n in zip(labels, names,
                                                                       strict=True)]
        if all(o is not None for o in found):
            poses.append([(o["position"], o["quaternion"]) for o in found])
    poses.append([(NOMINAL, (0.0, 0.0, 0.0, 1.0))] * len(names))
    out = []
    for k, pose in enumerate(poses):
        for yaw in YAWS if k == 0 else YAWS[:1]:
            turn = np.array([0.0, 0.0, np.sin(yaw / 2), np.cos(yaw / 2)])
            out.append({n: Frame(p, quat_normalize(quat_multiply(turn, np.asarray(q, float))))
                        for n, (p, q) in zip(names, pose, strict=True)})
    return out


def check_prediction(skill, samples: int = 50) -> None:
    """Predict at :func:`_frame_sets` and require finite values inside :data:`WORKSPACE`.

    Raises
    ------
    FieldError
        ``model`` with what went wrong and where (frames, phase).
    """
    phase = np.linspace(0.0, 1.0, samples)
    for frames in _frame_sets(skill):
        with np.errstate(all="ignore"):
            try:
                traj = skill.model.predict(frames, phase)
            except (ValueError, np.linalg.LinAlgError, FloatingPointError) as exc:
                raise FieldError("model", f"does not predict ({type(exc).__name__}: "
                                 f"{str(exc)[:200]})") from exc
        for key in ("position", "quaternion", "gripper", "covariance"):
            a = getattr(traj, key)
            if not np.all(np.isfinite(a)):
                i = int(np.argmax(~np.isfinite(a).reshape(len(phase), -1).all(axis=1)))
                raise FieldError("model", f"predicts a non-finite {key} at phase "
                                 f"{phase[i]:.2f}; allowed: finite trajectories")
        for k, (lo, hi) in enumerate(WORKSPACE):
            x = traj.position[:, k]
            if x.min() < lo or x.max() > hi:
                i = int(np.argmax((x < lo) | (x > hi)))
                where = ", ".join(f"{n} at {np.round(f.position, 3).tolist()}"
                                  for n, f in frames.items())
                raise FieldError("model", f"predicts the TCP at "
                                 f"{np.round(traj.position[i], 3).tolist()} m (phase "
                                 f"{phase[i]:.2f}) for frames {where}; allowed: inside the "
                                 f"workspace x, y, z in {list(WORKSPACE)} m")
