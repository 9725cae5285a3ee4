"""Skill documents: ``skill.yaml`` (demos by reference) and the self-contained export.

Both are plain-data mappings with a ``format`` and a ``version``; every reader validates them and
raises :class:`LibraryError` naming the file and the field at fault.
"""

from __future__ import annotations

import os
from pathlib import PurePosixPath
from typing import Any

from core.robot.recording import Recording
from core.tpkmp import TPKMP
from core.tpkmp.serial import FieldError, show
from core.vlm.schema import SkillSchema
from skill_library.errors import LibraryError
from skill_library.skill import Skill, validate_name
from skill_library.validation import (
    MAX_RECORDINGS,
    check_model_dict,
    check_provenance,
    check_schema_dict,
    check_skill,
)
from skill_library.yaml_io import recording_from_plain, recording_to_plain, require, to_plain

__all__ = [
    "EXPORT_FORMAT",
    "LIBRARY_FORMAT",
    "SKILL_FORMAT",
    "VERSION",
    "build_skill",
    "check_format",
    "export_document",
    "read_skill_document",
    "skill_document",
    "skill_from_export",
    "validate_skill",
]

LIBRARY_FORMAT = "clasp-library"
SKILL_FORMAT = "clasp-skill"
EXPORT_FORMAT = "clasp-skill-export"
VERSION = 1
"""The one version of every document this CLASP reads and writes."""


def check_format(doc: Any, fmt: str, file: str | os.PathLike) -> dict:
    """Check ``doc`` is a mapping with ``format == fmt`` and ``version == VERSION``."""
    got = require(doc, "format", str, file)
    if got != fmt:
        raise LibraryError(file, "format", f"is {show(got)}, expected {fmt!r}")
    version = require(doc, "version", int, file)
    if version != VERSION:
        newer = " (written by a newer CLASP)" if version > VERSION else ""
        raise LibraryError(file, "version",
                           f"is {show(version)}{newer}; this CLASP reads {VERSION}")
    return doc


# ------------------------------------------------------------------------ parts
def _model(data: Any, file: str | os.PathLike) -> TPKMP:
    if not isinstance(data, dict):
        raise LibraryError(file, "model", f"must be a mapping, got {type(data).__name__}")
    check_model_dict(data, file)
    try:
        return TPKMP.from_dict(data)
    except Exception as exc:  # untrusted data: any failure is a bad field
        raise LibraryError(file, "model", f"{type(exc).__name__}: {str(exc)[:300]}") from exc


def _schema(data: Any, file: str | os.PathLike) -> SkillSchema:
    check_schema_dict(data, file)
    try:
        return SkillSchema.from_dict(data)
    except Exception as exc:
        raise LibraryError(file, "schema", f"{type(exc).__name__}: {str(exc)[:300]}") from exc


def _provenance(data: Any, file: str | os.PathLike) -> dict:
    return check_provenance(data, file)


def _name(doc: dict, file: str | os.PathLike) -> str:
    name = require(doc, "name", str, file)
    try:
        return validate_name(name)
    except ValueError as exc:
        raise LibraryError(file, "name", str(exc)) from exc


def build_skill(name: str, model: TPKMP, schema: SkillSchema, recordings: list[Recording],
                provenance: dict, file: str | os.PathLike, demos_field: str = "demos") -> Skill:
    """Cross-check the parts and build the :class:`Skill`; LibraryError names the field
    (``demos_field`` for too few recordings). See :func:`~skill_library.validation.check_skill`.
    """
    if schema.skill_name != name:
        raise LibraryError(file, "schema.skill_name",
                           f"is {schema.skill_name!r} but the skill is named {name!r}")
    frames = list(model.frame_names)
    if len(schema.object_order) != len(frames):
        raise LibraryError(file, "schema.object_order",
                           f"lists {len(schema.object_order)} roles {schema.object_order} but the "
                           f"model has {len(frames)} frames {frames}")
    try:
        skill = Skill(name, model, schema, recordings, provenance)
    except ValueError as exc:
        raise LibraryError(file, demos_field, str(exc)) from exc
    check_skill(skill, file, demos_field)
    return skill


def validate_skill(skill: Skill, file: str | os.PathLike) -> None:
    """Check an in-memory skill against the skill-file schema before it is written (the same
    rules as :func:`read_skill_document` and :func:`build_skill` at load)."""
    _schema(skill.schema.to_dict(), file)
    check_model_dict(to_plain(skill.model.to_dict()), file)
    check_provenance(to_plain(skill.provenance), file)
    for i, rec in enumerate(skill.recordings):
        try:
            rec.validate()
        except FieldError as exc:
            raise LibraryError(file, f"recordings[{i}].{exc.field}", exc.detail) from exc
    build_skill(skill.name, skill.model, skill.schema, skill.recordings, skill.provenance, file,
                "recordings")


# ------------------------------------------------------------------------ skill.yaml
def skill_document(skill: Skill, demos: list[str]) -> dict:
    """The ``skill.yaml`` mapping; ``demos`` are paths relative to the skill directory."""
    return {
        "format": SKILL_FORMAT,
        "version": VERSION,
        "name": skill.name,
        "schema": skill.schema.to_dict(),
        "provenance": to_plain(skill.provenance),
        "demos": list(demos),
        "model": to_plain(skill.model.to_dict()),
    }


def read_skill_document(doc: Any, file: str | os.PathLike
                        ) -> tuple[str, TPKMP, SkillSchema, dict, list[str]]:
    """Validate a ``skill.yaml`` mapping.

    Returns
    -------
    name, model, schema, provenance, demos
        ``demos`` are validated relative POSIX paths inside the skill directory.
    """
    check_format(doc, SKILL_FORMAT, file)
    name = _name(doc, file)
    schema = _schema(require(doc, "schema", dict, file), file)
    model = _model(require(doc, "model", dict, file), file)
    provenance = _provenance(doc.get("provenance", {}), file)
    demos = require(doc, "demos", list, file)
    if len(demos) > MAX_RECORDINGS:
        raise LibraryError(file, "demos", f"lists {len(demos)} recordings; allowed: at most "
                           f"{MAX_RECORDINGS}")
    for i, rel in enumerate(demos):
        p = PurePosixPath(rel) if isinstance(rel, str) and len(rel) <= 255 else None
        if p is None or p.is_absolute() or ".." in p.parts or p.suffix != ".npz" \
                or not rel.isprintable() or "\\" in rel:
            raise LibraryError(file, f"demos[{i}]",
                               f"{show(rel)} must be a relative .npz path inside the skill "
                               "directory")
        if rel in demos[:i]:
            raise LibraryError(file, f"demos[{i}]", f"{rel!r} repeats demos[{demos.index(rel)}]")
    return name, model, schema, provenance, list(demos)


# ------------------------------------------------------------------------ export
def export_document(skill: Skill) -> dict:
    """One self-contained mapping: schema, model, hyperparameters, frames, demonstrations."""
    model = to_plain(skill.model.to_dict())
    hyper = model.get("hyper") or skill.provenance.get("hyperparameters") or {}
    return {
        "format": EXPORT_FORMAT,
        "version": VERSION,
        "name": skill.name,
        "frames": skill.frame_names,
        "duration": skill.duration,
        "hyperparameters": to_plain(hyper),
        "schema": skill.schema.to_dict(),
        "provenance": to_plain(skill.provenance),
        "model": model,
        "demonstrations": [recording_to_plain(r) for r in skill.recordings],
    }


def skill_from_export(doc: Any, file: str | os.PathLike) -> Skill:
    """Validate an export mapping and rebuild the skill (the stored model, not a retrained one)."""
    check_format(doc, EXPORT_FORMAT, file)
    name = _name(doc, file)
    schema = _schema(require(doc, "schema", dict, file), file)
    model = _model(require(doc, "model", dict, file), file)
    frames = doc.get("frames", list(model.frame_names))
    if frames != list(model.frame_names):
        raise LibraryError(file, "frames", f"is {show(frames)}; allowed: the model's frames "
                           f"{list(model.frame_names)}")
    if "duration" in doc and doc["duration"] != model.duration:
        raise LibraryError(file, "duration", f"is {show(doc['duration'])}; allowed: the model's "
                           f"duration ({model.duration!r} s)")
    provenance = _provenance(doc.get("provenance", {}), file)
    demos = require(doc, "demonstrations", list, file)
    if len(demos) > MAX_RECORDINGS:
        raise LibraryError(file, "demonstrations", f"lists {len(demos)} recordings; allowed: at "
                           f"most {MAX_RECORDINGS}")
    recordings = [recording_from_plain(d, file, f"demonstrations[{i}]")
                  for i, d in enumerate(demos)]
    return build_skill(name, model, schema, recordings, provenance, file, "demonstrations")
