"""The on-disk skill library: a directory of skills with atomic writes and a trash folder.

Layout::

    LIB/library.yaml                         {format: clasp-library, version: 1}
    LIB/skills/<name>/skill.yaml             {format: clasp-skill, version: 1, name, schema,
                                              model, provenance, demos: [relative npz paths]}
    LIB/skills/<name>/demos/demo_000.npz     raw recordings, written before skill.yaml
    LIB/trash/<name>-<utc stamp>[-tag]/      deleted or replaced skills, whole

Every write is atomic. A new skill is built in ``LIB/skills/.tmp-*`` and renamed into place; an
existing skill directory (a previous version, or raw recordings saved by
:meth:`SkillLibrary.save_recordings`) is updated by writing any new recordings under fresh names
and then replacing ``skill.yaml`` in one ``os.replace``, the commit point. A crash at any moment
leaves either the previous ``skill.yaml`` (with every recording it names) or the new one; raw
recordings are never deleted, only moved to the trash once no version refers to them. The library
assumes one writer at a time.
"""

from __future__ import annotations

import json
import os
import re
import secrets
import shutil
import warnings
from datetime import UTC, datetime
from pathlib import Path

import numpy as np
import platformdirs

from core.atomic import atomic_write_text
from core.robot.recording import Recording, RecordingError
from core.vlm.schema import SkillSchema
from skill_library.codec import (
    LIBRARY_FORMAT,
    VERSION,
    build_skill,
    check_format,
    export_document,
    read_skill_document,
    skill_document,
    skill_from_export,
)
from skill_library.errors import LibraryError
from skill_library.skill import NAME_PATTERN, Skill, validate_name
from skill_library.yaml_io import dump_yaml, load_yaml

__all__ = ["SEEDS_DIR", "SkillLibrary", "load_skill_dir", "renamed"]

SEEDS_DIR = Path(__file__).resolve().parent / "seeds"
"""Seed skills shipped with the package (skill directories or exported YAML files)."""

SKILL_FILE = "skill.yaml"
_DEMO = re.compile(r"demo_(\d+)\.npz")


def load_skill_dir(directory: str | os.PathLike, expected_name: str | None = None) -> Skill:
    """Load and validate one skill directory (``skill.yaml`` plus its recordings).

    Raises
    ------
    LibraryError
        Naming ``skill.yaml`` and the field at fault (``demos[i]`` for a bad recording, with the
        recording's own file and field in the detail).
    """
    directory = Path(directory)
    file = directory / SKILL_FILE
    name, model, schema, provenance, demos = read_skill_document(load_yaml(file), file)
    if expected_name is not None and name != expected_name:
        raise LibraryError(file, "name", f"is {name!r} but the directory is {expected_name!r}")
    recordings = []
    for i, rel in enumerate(demos):
        try:
            recordings.append(Recording.load(directory / rel))
        except RecordingError as exc:
            raise LibraryError(file, f"demos[{i}]", str(exc)) from exc
    return build_skill(name, model, schema, recordings, provenance, file)


def renamed(skill: Skill, name: str) -> Skill:
    """A copy of ``skill`` called ``name``, its schema's ``skill_name`` updated too."""
    schema = SkillSchema.from_dict({**skill.schema.to_dict(), "skill_name": validate_name(name)})
    return Skill(name, skill.model, schema, skill.recordings, dict(skill.provenance))


class SkillLibrary:
    """A skill library directory.

    Parameters
    ----------
    root : path
        The library directory. Created (empty) if missing; an existing non-empty directory must
        hold a valid ``library.yaml``.

    Raises
    ------
    LibraryError
        If ``root`` is a file, a non-empty directory that is not a library, or its
        ``library.yaml`` is invalid.
    """

    def __init__(self, root: str | os.PathLike) -> None:
        self.root = Path(root).expanduser()
        self._cache: dict[str, tuple[tuple, Skill | LibraryError]] = {}
        meta = self.root / "library.yaml"
        if self.root.exists() and not self.root.is_dir():
            raise LibraryError(self.root, "(directory)", "exists and is not a directory")
        if meta.exists():
            check_format(load_yaml(meta), LIBRARY_FORMAT, meta)
        elif self.root.exists() and any(self.root.iterdir()):
            raise LibraryError(meta, "(file)", f"is missing: {self.root} is not empty and is "
                               "not a CLASP library")
        else:
            self.root.mkdir(parents=True, exist_ok=True)
            atomic_write_text(meta, dump_yaml({"format": LIBRARY_FORMAT, "version": VERSION}))
        self.skills_dir.mkdir(exist_ok=True)

    # ------------------------------------------------------------------ opening
    @staticmethod
    def default_root() -> Path:
        """The per-user library: ``platformdirs.user_data_dir("clasp") / "library"``."""
        return Path(platformdirs.user_data_dir("clasp")) / "library"

    @classmethod
    def init(cls, root: str | os.PathLike, empty: bool = False,
             seeds_dir: str | os.PathLike | None = None) -> SkillLibrary:
        """Create (or open) a library at ``root`` and copy the seed skills in unless ``empty``.

        Seeds already present are left alone, so calling this twice is harmless.
        """
        lib = cls(root)
        if not empty:
            lib.install_seeds(seeds_dir)
        return lib

    @classmethod
    def ensure(cls, root: str | os.PathLike | None = None,
               seeds_dir: str | os.PathLike | None = None) -> SkillLibrary:
        """Open ``root`` (default :meth:`default_root`); one that does not exist yet is created
        holding the seed skills."""
        root = Path(root).expanduser() if root is not None else cls.default_root()
        return cls(root) if root.exists() else cls.init(root, seeds_dir=seeds_dir)

    def install_seeds(self, seeds_dir: str | os.PathLike | None = None) -> list[str]:
        """Copy seed skills not yet in the library.

        ``seeds_dir`` (default :data:`SEEDS_DIR`) holds skill directories
        (``<name>/skill.yaml`` + ``<name>/demos/``), exported ``*.yaml`` files, or is itself a
        library (``skills/<name>/...``).

        A missing or empty seeds directory installs nothing; an invalid seed is skipped with a
        warning. Returns the names installed.
        """
        seeds = Path(seeds_dir) if seeds_dir is not None else SEEDS_DIR
        installed: list[str] = []
        if (seeds / "skills").is_dir():  # the seeds directory is itself a library
            seeds = seeds / "skills"
        if not seeds.is_dir():
            return installed
        for entry in sorted(seeds.iterdir()):
            if entry.name.startswith("."):  # staging or temporary entries
                continue
            try:
                if entry.is_dir() and (entry / SKILL_FILE).is_file():
                    skill = load_skill_dir(entry)
                    if skill.name not in self:
                        self.add(skill)
                        installed.append(skill.name)
                elif entry.suffix in (".yaml", ".yml") and entry.is_file():
                    skill = skill_from_export(load_yaml(entry), entry)
                    if skill.name not in self:
                        self.add(skill)
                        installed.append(skill.name)
            except LibraryError as exc:
                warnings.warn(f"seed skipped: {exc}", stacklevel=2)
        return installed

    # ------------------------------------------------------------------ paths
    @property
    def skills_dir(self) -> Path:
        return self.root / "skills"

    @property
    def trash_dir(self) -> Path:
        return self.root / "trash"

    def path(self, name: str) -> Path:
        """The directory of skill ``name`` (which may not exist)."""
        try:
            return self.skills_dir / validate_name(name)
        except ValueError as exc:
            raise LibraryError(self.skills_dir, "name", str(exc)) from exc

    # ------------------------------------------------------------------ reading
    def names(self) -> list[str]:
        """Names of the skills present (a directory with a ``skill.yaml``), sorted."""
        if not self.skills_dir.is_dir():
            return []
        return sorted(d.name for d in self.skills_dir.iterdir()
                      if NAME_PATTERN.fullmatch(d.name) and (d / SKILL_FILE).is_file())

    def __contains__(self, name: object) -> bool:
        return (isinstance(name, str) and NAME_PATTERN.fullmatch(name) is not None
                and (self.skills_dir / name / SKILL_FILE).is_file())

    def __len__(self) -> int:
        return len(self.names())

    def load(self, name: str) -> Skill:
        """Load (or return the cached, unchanged) skill ``name``.

        Raises
        ------
        LibraryError
            If it does not exist or any of its files is invalid (file and field named).
        """
        directory = self.path(name)
        if not (directory / SKILL_FILE).is_file():
            raise LibraryError(directory / SKILL_FILE, "(file)", f"no skill named {name!r}")
        sig = _signature(directory)
        hit = self._cache.get(name)
        if hit is None or hit[0] != sig:
            try:
                hit = (sig, load_skill_dir(directory, name))
            except LibraryError as exc:
                hit = (sig, exc)
            self._cache[name] = hit
        if isinstance(hit[1], LibraryError):
            raise hit[1]
        return hit[1]

    def skills(self) -> list[Skill]:
        """Every loadable skill, by name; broken ones are skipped (see :meth:`check`)."""
        out = []
        for name in self.names():
            try:
                out.append(self.load(name))
            except LibraryError:
                continue
        return out

    def schemas(self) -> list[SkillSchema]:
        """The schemas of :meth:`skills`."""
        return [s.schema for s in self.skills()]

    def pending(self) -> dict[str, list[Path]]:
        """Skill directories holding raw recordings but no ``skill.yaml`` (unfinished learning)."""
        out = {}
        if self.skills_dir.is_dir():
            for d in sorted(self.skills_dir.iterdir()):
                if NAME_PATTERN.fullmatch(d.name) and not (d / SKILL_FILE).exists():
                    demos = sorted((d / "demos").glob("*.npz"))
                    if demos:
                        out[d.name] = demos
        return out

    def check(self) -> list[str]:
        """Validate everything; one message per problem, each naming the file and field."""
        problems = []
        meta = self.root / "library.yaml"
        try:
            check_format(load_yaml(meta), LIBRARY_FORMAT, meta)
        except LibraryError as exc:
            problems.append(str(exc))
        if not self.skills_dir.is_dir():
            return [*problems, str(LibraryError(self.skills_dir, "(directory)", "is missing"))]
        for d in sorted(self.skills_dir.iterdir()):
            if not d.is_dir():
                continue
            n_demos = len(list(d.glob("demos/*.npz")))
            if d.name.startswith(".tmp-"):
                problems.append(str(LibraryError(
                    d, "(directory)", f"left over from an interrupted save ({n_demos} "
                    "recordings inside); the library ignores it")))
            elif not NAME_PATTERN.fullmatch(d.name):
                problems.append(str(LibraryError(d, "name", "directory name is not snake_case")))
            elif not (d / SKILL_FILE).exists():
                problems.append(str(LibraryError(
                    d / SKILL_FILE, "(file)", f"is missing; {n_demos} raw recordings wait in "
                    "demos/ (learning did not finish)")))
            else:
                try:
                    self.load(d.name)
                except LibraryError as exc:
                    problems.append(str(exc))
        return problems

    # ------------------------------------------------------------------ writing
    def save_recordings(self, name: str, recordings: list[Recording]) -> list[Path]:
        """Write raw recordings into ``skills/<name>/demos/`` (step 1 of learning).

        New files get fresh ``demo_NNN.npz`` names, so nothing already there is overwritten.
        Returns the paths written.
        """
        directory = self.path(name)
        demos = directory / "demos"
        demos.mkdir(parents=True, exist_ok=True)
        index = _next_index(demos)
        paths = []
        for i, rec in enumerate(recordings):
            paths.append(rec.save(demos / f"demo_{index + i:03d}.npz"))
        return paths

    def add(self, skill: Skill, overwrite: bool = False) -> Path:
        """Store ``skill`` atomically; returns its directory.

        Recordings identical to ones already in the skill directory (e.g. saved first with
        :meth:`save_recordings`) are reused, not duplicated. Replacing an existing skill
        (``overwrite=True``) first copies the previous version, whole, into the trash.

        Raises
        ------
        LibraryError
            If a skill of that name exists and ``overwrite`` is false.
        """
        target = self.path(skill.name)
        if (target / SKILL_FILE).exists() and not overwrite:
            raise LibraryError(target / SKILL_FILE, "name",
                               f"a skill named {skill.name!r} exists (overwrite to replace it)")
        if not target.exists():
            self._add_new(skill, target)
        else:
            self._add_in_place(skill, target)
        self._cache[skill.name] = (_signature(target), skill)  # what is on disk now
        return target

    def _add_new(self, skill: Skill, target: Path) -> None:
        tmp = self.skills_dir / f".tmp-{skill.name}-{secrets.token_hex(4)}"
        tmp.mkdir()
        try:
            rels = _write_demos(tmp, skill.recordings, {})
            atomic_write_text(tmp / SKILL_FILE, dump_yaml(skill_document(skill, rels)))
            os.replace(tmp, target)
        except BaseException:
            shutil.rmtree(tmp, ignore_errors=True)
            raise

    def _add_in_place(self, skill: Skill, target: Path) -> None:
        had_version = (target / SKILL_FILE).exists()
        backup = None
        if had_version:
            backup = self._trash_path(skill.name, "replaced")
            shutil.copytree(target, backup, copy_function=_link_or_copy)
        existing = {}
        for p in sorted((target / "demos").glob("*.npz")):
            try:
                existing[f"demos/{p.name}"] = Recording.load(p)
            except RecordingError:
                continue  # a broken file is never reused, and never deleted
        rels = _write_demos(target, skill.recordings, existing)
        atomic_write_text(target / SKILL_FILE, dump_yaml(skill_document(skill, rels)))
        # Committed. Files no version refers to any more leave the live directory.
        unused = [p for p in sorted((target / "demos").glob("*.npz"))
                  if f"demos/{p.name}" not in rels]
        if unused and backup is None:
            backup = self._trash_path(skill.name, "unused")
        for p in unused:
            kept = backup / "demos" / p.name
            if kept.exists():
                p.unlink()
            else:
                kept.parent.mkdir(parents=True, exist_ok=True)
                os.replace(p, kept)

    def delete(self, name: str) -> Path:
        """Move skill ``name`` (its whole directory) to the trash; returns where it went."""
        directory = self.path(name)
        if not directory.is_dir():
            raise LibraryError(directory / SKILL_FILE, "(file)", f"no skill named {name!r}")
        dest = self._trash_path(name)
        os.replace(directory, dest)
        self._cache.pop(name, None)
        return dest

    def rename(self, old: str, new: str) -> Path:
        """Rename a skill (directory, ``name`` and ``schema.skill_name``); returns the new dir.

        The renamed copy (recordings hard-linked or copied) is committed by one rename before
        the old directory is removed, so a crash leaves at least one complete copy.
        """
        skill = self.load(old)
        target = self.path(new)
        if target.exists():
            raise LibraryError(target, "name", f"a skill (or recordings) named {new!r} exists")
        src = self.path(old)
        doc = load_yaml(src / SKILL_FILE)
        tmp = self.skills_dir / f".tmp-{new}-{secrets.token_hex(4)}"
        try:
            shutil.copytree(src, tmp, copy_function=_link_or_copy)
            atomic_write_text(tmp / SKILL_FILE,
                              dump_yaml(skill_document(renamed(skill, new), doc["demos"])))
            os.replace(tmp, target)
        except BaseException:
            shutil.rmtree(tmp, ignore_errors=True)
            raise
        copy = load_skill_dir(target, new)  # the copy is complete before the original goes
        self._cache[new] = (_signature(target), copy)
        shutil.rmtree(src)
        self._cache.pop(old, None)
        return target

    def versions(self, name: str) -> list[Path]:
        """The earlier versions of skill ``name`` kept in the trash (each replaced by a newer
        one), oldest first."""
        pattern = re.compile(rf"{re.escape(name)}-(\d{{8}}T\d{{6}}Z)-replaced(?:-(\d+))?")
        found = []
        if self.trash_dir.is_dir():
            for p in self.trash_dir.iterdir():
                m = pattern.fullmatch(p.name)
                if m and p.is_dir() and not p.is_symlink():
                    found.append(((m.group(1), int(m.group(2) or 1)), p))
        return [p for _, p in sorted(found)]

    def restore(self, name: str) -> Skill:
        """Undo the last change of skill ``name``: its previous version (the newest in
        :meth:`versions`) comes back, the current one goes to the trash (tagged ``undone``).
        Each move is one rename; the previous version is validated before anything moves."""
        earlier = self.versions(name)
        if not earlier:
            raise LibraryError(self.path(name) / SKILL_FILE, "(version)",
                               f"no earlier version of {name!r} to go back to")
        previous = earlier[-1]
        load_skill_dir(previous, name)  # complete and valid, or nothing moves
        current = self.path(name)
        if current.exists():
            os.replace(current, self._trash_path(name, "undone"))
        os.replace(previous, current)
        self._cache.pop(name, None)
        return self.load(name)

    def _trash_path(self, name: str, tag: str = "") -> Path:
        self.trash_dir.mkdir(exist_ok=True)
        stamp = datetime.now(UTC).strftime("%Y%m%dT%H%M%SZ")
        base = f"{name}-{stamp}" + (f"-{tag}" if tag else "")
        dest, k = self.trash_dir / base, 2
        while dest.exists():
            dest, k = self.trash_dir / f"{base}-{k}", k + 1
        return dest

    # ------------------------------------------------------------------ YAML exchange
    def export_yaml(self, name: str, path: str | os.PathLike | None = None) -> str | Path:
        """One self-contained YAML of skill ``name``; returns the text, or the path written."""
        skill = self.load(name)
        text = (f"# CLASP skill {name!r}: schema, TP-KMP model, hyperparameters, frames and raw "
                "demonstrations.\n# Import with: clasp library import FILE\n"
                + dump_yaml(export_document(skill)))
        if path is None:
            return text
        return atomic_write_text(path, text)

    def import_yaml(self, path: str | os.PathLike, name: str | None = None,
                    overwrite: bool = False) -> Skill:
        """Add the skill in an exported YAML file (optionally under another ``name``).

        Raises
        ------
        LibraryError
            Naming the file and field for a malformed export, or if the name is taken.
        """
        path = Path(path)
        skill = skill_from_export(load_yaml(path), path)
        if name is not None and name != skill.name:
            try:
                skill = renamed(skill, name)
            except ValueError as exc:
                raise LibraryError(path, "name", str(exc)) from exc
        self.add(skill, overwrite=overwrite)
        return skill


# ---------------------------------------------------------------------- helpers
def _signature(directory: Path) -> tuple:
    """What changes whenever a skill's files change: (name, mtime_ns, size, inode) of each."""
    files = [directory / SKILL_FILE, *sorted((directory / "demos").glob("*.npz"))]
    sig = []
    for f in files:
        try:
            st = f.stat()
        except FileNotFoundError:
            continue
        sig.append((f.name, st.st_mtime_ns, st.st_size, st.st_ino))
    return tuple(sig)


def _next_index(demos: Path) -> int:
    used = [int(m.group(1)) for p in demos.glob("*.npz") if (m := _DEMO.fullmatch(p.name))]
    return max(used, default=-1) + 1


def _same_recording(a: Recording, b: Recording) -> bool:
    """Equal samples and equal header, compared as the file stores it (JSON)."""
    def header(r: Recording) -> str:
        return json.dumps([r.rate, r.objects, r.objects_end, r.meta], sort_keys=True,
                          default=repr)

    return (len(a) == len(b)
            and all(np.array_equal(getattr(a, k), getattr(b, k))
                    for k in ("time", "position", "quaternion", "gripper"))
            and header(a) == header(b))


def _write_demos(directory: Path, recordings: list[Recording],
                 existing: dict[str, Recording]) -> list[str]:
    """Save recordings under ``directory/demos`` (reusing identical existing files).

    Returns their paths relative to ``directory``.
    """
    demos = directory / "demos"
    demos.mkdir(exist_ok=True)
    index = _next_index(demos)
    rels: list[str] = []
    for rec in recordings:
        rel = next((r for r, old in existing.items()
                    if r not in rels and _same_recording(old, rec)), None)
        if rel is None:
            rel = f"demos/demo_{index:03d}.npz"
            index += 1
            rec.save(directory / rel)
        rels.append(rel)
    return rels


def _link_or_copy(src: str, dst: str) -> None:
    try:
        os.link(src, dst)
    except OSError:
        shutil.copy2(src, dst)
