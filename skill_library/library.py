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

Bad files never take the library down: a skill whose files are invalid is *broken* (listed with
its reason by :meth:`SkillLibrary.broken` and :meth:`SkillLibrary.check`, skipped by
:meth:`SkillLibrary.skills` and so by the reasoner); a broken ``library.yaml`` or layout is one
:class:`LibraryError` naming the repair command. Nothing is read or written through a symbolic
link below the library root. :meth:`SkillLibrary.check` reports every broken skill, unreferenced
file and temporary leftover; :meth:`SkillLibrary.repair` removes leftovers and moves
unreferenced files to the trash, never touching a file a skill refers to.
"""

from __future__ import annotations

import json
import os
import re
import secrets
import shutil
import warnings
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path, PurePosixPath

import numpy as np
import platformdirs

from core.atomic import atomic_write_text
from core.robot.recording import Recording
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
    validate_skill,
)
from skill_library.errors import LibraryError
from skill_library.skill import NAME_PATTERN, Skill, validate_name
from skill_library.yaml_io import dump_yaml, load_yaml

__all__ = ["SEEDS_DIR", "Problem", "SkillLibrary", "load_skill_dir", "renamed"]

SEEDS_DIR = Path(__file__).resolve().parent / "seeds"
"""Seed skills shipped with the package (skill directories or exported YAML files)."""

SKILL_FILE = "skill.yaml"
_DEMO = re.compile(r"demo_(\d+)\.npz")


def load_skill_dir(directory: str | os.PathLike, expected_name: str | None = None, *,
                   confine: bool = False) -> Skill:
    """Load and validate one skill directory (``skill.yaml`` plus its recordings).

    Parameters
    ----------
    directory : path
    expected_name : str, optional
        The name the skill must have (its directory's).
    confine : bool
        Refuse a ``skill.yaml``, a ``demos`` directory or a recording that is a symbolic link
        (a library reads nothing outside its directory).

    Raises
    ------
    LibraryError
        Naming ``skill.yaml`` and the field at fault (``demos[i]`` for a bad recording, with the
        recording's own file and field in the detail). Any failure, whatever its kind, is one.
    """
    directory = Path(directory)
    file = directory / SKILL_FILE
    try:
        if confine:
            _refuse_link(directory, file, "reads")
            if file.exists() and not file.is_file():  # a FIFO would block the read
                raise LibraryError(file, "(file)", "is not a regular file")
        name, model, schema, provenance, demos = read_skill_document(load_yaml(file), file)
        if expected_name is not None and name != expected_name:
            raise LibraryError(file, "name", f"is {name!r} but the directory is {expected_name!r}")
        recordings = []
        for i, rel in enumerate(demos):
            path = directory / rel
            try:
                if confine:
                    _refuse_link(directory, path, "reads")
                recordings.append(Recording.load(path))
            except LibraryError as exc:
                raise LibraryError(file, f"demos[{i}]", str(exc)) from exc
            except Exception as exc:  # RecordingError, or anything a bad file provokes
                raise LibraryError(file, f"demos[{i}]", str(exc)[:2000]) from exc
        return build_skill(name, model, schema, recordings, provenance, file)
    except LibraryError:
        raise
    except Exception as exc:  # contained: a bad file is a broken skill, never a crash
        raise LibraryError(file, "(file)", f"cannot be loaded ({type(exc).__name__}: "
                           f"{str(exc)[:300]})") from exc


def _refuse_link(base: Path, path: Path, action: str, include_base: bool = True) -> None:
    """LibraryError if any component of ``path`` below ``base`` (and ``base`` itself, with
    ``include_base``) is a symbolic link."""
    parts = Path(path).relative_to(base).parts
    below = (base.joinpath(*parts[: i + 1]) for i in range(len(parts)))
    for p in (base, *below) if include_base else below:
        if p.is_symlink():
            try:
                target = os.readlink(p)
            except OSError:
                target = "?"
            raise LibraryError(p, "(path)", f"is a symbolic link (to {target[:200]}); a library "
                               f"never {action} through links")


REPAIR = "clasp library check --repair --library {root}"
"""The repair command named by layout errors."""


@dataclass(frozen=True)
class Problem:
    """One finding of :meth:`SkillLibrary.problems`.

    Attributes
    ----------
    kind : str
        ``layout`` (``library.yaml``, ``skills/`` or ``trash/``), ``broken`` (a skill that does
        not load), ``unreferenced`` (a file of a healthy skill its ``skill.yaml`` does not name),
        ``leftover`` (a temporary file or directory of an interrupted write), ``pending`` (raw
        recordings without a ``skill.yaml``: learning did not finish) or ``stray`` (an entry of
        ``skills/`` that is not a skill).
    path : Path
        The file or directory at fault.
    field, detail : str
        As in :class:`LibraryError`.
    repairable : bool
        Whether :meth:`SkillLibrary.repair` acts on it.
    """

    kind: str
    path: Path
    field: str
    detail: str
    repairable: bool = False

    @classmethod
    def of(cls, kind: str, exc: LibraryError, repairable: bool = False) -> Problem:
        return cls(kind, exc.file, exc.field, exc.detail, repairable)

    @property
    def message(self) -> str:
        """``"{file}: field {field}: {detail}"``."""
        return str(LibraryError(self.path, self.field, self.detail))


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
    strict : bool
        False opens a library whose layout is broken (for :meth:`problems` and :meth:`repair`):
        the problems are reported instead of raised, and nothing else reads or writes it.

    Raises
    ------
    LibraryError
        If ``root`` is a file, a non-empty directory that is not a library, or its
        ``library.yaml`` or layout is broken (the message names the repair command).
    """

    def __init__(self, root: str | os.PathLike, *, strict: bool = True) -> None:
        self.root = Path(root).expanduser()
        self._cache: dict[str, tuple[tuple, Skill | LibraryError]] = {}
        self._layout: list[Problem] = []
        meta = self.root / "library.yaml"
        if self.root.exists() and not self.root.is_dir():
            raise LibraryError(self.root, "(directory)", "exists and is not a directory")
        try:
            if meta.exists() or meta.is_symlink():
                self._check_meta(meta)
            elif self.root.exists() and any(self.root.iterdir()):
                if not any((self.root / d).exists() or (self.root / d).is_symlink()
                           for d in ("skills", "trash")):
                    raise LibraryError(meta, "(file)", f"is missing: {self.root} is not empty "
                                       "and is not a CLASP library")
                self._layout.append(Problem("layout", meta, "(file)", "is missing", True))
            else:
                self.root.mkdir(parents=True, exist_ok=True)
                atomic_write_text(meta, dump_yaml({"format": LIBRARY_FORMAT, "version": VERSION}))
            for d in (self.skills_dir, self.trash_dir):
                if d.is_symlink() or (d.exists() and not d.is_dir()):
                    what = "a symbolic link" if d.is_symlink() else "a file, not a directory"
                    self._layout.append(Problem("layout", d, "(directory)", f"is {what}", True))
            if not self._layout:
                self.skills_dir.mkdir(exist_ok=True)
        except OSError as exc:
            raise LibraryError(self.root, "(directory)", f"cannot be opened ({exc})") from exc
        if strict and self._layout:
            raise self._layout_error()

    def _layout_error(self) -> LibraryError:
        first = self._layout[0]
        hint = f"; repair with: {REPAIR.format(root=self.root)}" if first.repairable else ""
        return LibraryError(first.path, first.field, first.detail + hint)

    def _check_meta(self, meta: Path) -> None:
        """A ``library.yaml`` that is unreadable or invalid is a layout problem (repairable,
        unless a newer CLASP wrote it)."""
        if meta.is_symlink() or not meta.is_file():
            what = "a symbolic link" if meta.is_symlink() else "not a regular file"
            self._layout.append(Problem("layout", meta, "(file)", f"is {what}", True))
            return
        try:
            check_format(load_yaml(meta, max_bytes=2**16), LIBRARY_FORMAT, meta)
        except LibraryError as exc:
            newer = exc.field == "version" and "newer" in exc.detail
            if newer:
                raise
            self._layout.append(Problem.of("layout", exc, True))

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
                        self._store(skill, False, validate=False)  # validated as it was read
                        installed.append(skill.name)
                elif entry.suffix in (".yaml", ".yml") and entry.is_file():
                    skill = skill_from_export(load_yaml(entry), entry)
                    if skill.name not in self:
                        self._store(skill, False, validate=False)  # validated as it was read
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

    def _writable(self, *paths: Path) -> None:
        """Refuse to write through a broken layout or a symbolic link below the root."""
        if self._layout:
            raise self._layout_error()
        for p in paths:  # the root itself may be a link (a library kept elsewhere)
            _refuse_link(self.root, p, "writes", include_base=False)

    # ------------------------------------------------------------------ reading
    def _entries(self) -> list[Path]:
        try:
            return sorted(self.skills_dir.iterdir()) if self.skills_dir.is_dir() and \
                not self.skills_dir.is_symlink() else []
        except OSError:
            return []

    def names(self) -> list[str]:
        """Names of the skills present (a directory with a ``skill.yaml``), sorted; broken ones
        included (see :meth:`broken`)."""
        return [d.name for d in self._entries()
                if NAME_PATTERN.fullmatch(d.name) and _present(d / SKILL_FILE)]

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
        if self._layout:
            raise self._layout_error()
        return self._load(name)

    def _load(self, name: str) -> Skill:
        directory = self.path(name)
        if not _present(directory / SKILL_FILE):
            raise LibraryError(directory / SKILL_FILE, "(file)", f"no skill named {name!r}")
        sig = _signature(directory)
        hit = self._cache.get(name)
        if hit is None or hit[0] != sig:
            try:
                hit = (sig, load_skill_dir(directory, name, confine=True))
            except LibraryError as exc:
                hit = (sig, exc)
            self._cache[name] = hit
        if isinstance(hit[1], LibraryError):
            raise hit[1]
        return hit[1]

    def skills(self) -> list[Skill]:
        """Every loadable skill, by name; broken ones are skipped (see :meth:`broken`)."""
        out = []
        for name in self.names():
            try:
                out.append(self.load(name))
            except LibraryError:
                continue
        return out

    def broken(self) -> dict[str, str]:
        """Skills that do not load: name -> the reason (file, field, value)."""
        out = {}
        for name in self.names():
            try:
                self.load(name)
            except LibraryError as exc:
                out[name] = str(exc)
        return out

    def schemas(self) -> list[SkillSchema]:
        """The schemas of :meth:`skills`."""
        return [s.schema for s in self.skills()]

    def pending(self) -> dict[str, list[Path]]:
        """Skill directories holding raw recordings but no ``skill.yaml`` (unfinished learning)."""
        out = {}
        for d in self._entries():
            if NAME_PATTERN.fullmatch(d.name) and d.is_dir() and not d.is_symlink() \
                    and not _present(d / SKILL_FILE):
                demos = sorted(p for p in (d / "demos").glob("*.npz") if not p.name.startswith("."))
                if demos:
                    out[d.name] = demos
        return out

    def check(self) -> list[str]:
        """Validate everything; one message per problem, each naming the file and field (see
        :meth:`problems`)."""
        return [p.message for p in self.problems()]

    def problems(self) -> list[Problem]:
        """Every broken skill, unreferenced file, temporary leftover, unfinished learning, stray
        entry and layout problem, in directory order."""
        out = list(self._layout)
        meta = self.root / "library.yaml"
        if not self._layout:  # (re)read: it may have changed since the library was opened
            if meta.is_symlink() or not meta.is_file():
                what = "a symbolic link" if meta.is_symlink() else \
                    "not a regular file" if meta.exists() else "missing"
                out.append(Problem("layout", meta, "(file)", f"is {what}", True))
            else:
                try:
                    check_format(load_yaml(meta, max_bytes=2**16), LIBRARY_FORMAT, meta)
                except LibraryError as exc:
                    out.append(Problem.of("layout", exc, "newer" not in exc.detail))
            if not self.skills_dir.exists() and not self.skills_dir.is_symlink():
                out.append(Problem("layout", self.skills_dir, "(directory)", "is missing", True))
        for f in _temp_files(self.root, recurse=False):
            out.append(_leftover_file(f))
        for d in self._entries():
            out.extend(self._problems_of(d))
        return out

    def _problems_of(self, d: Path) -> list[Problem]:
        n_demos = len(list(d.glob("demos/*.npz"))) if d.is_dir() and not d.is_symlink() else 0
        if d.name.startswith(".tmp-"):
            return [Problem("leftover", d, "(directory)", f"left over from an interrupted save "
                            f"({n_demos} recordings inside); the library ignores it", True)]
        if d.is_symlink() or not d.is_dir() or not NAME_PATTERN.fullmatch(d.name):
            what = ("is a symbolic link" if d.is_symlink() else "is a file, not a skill "
                    "directory" if not d.is_dir() else "directory name is not snake_case")
            return [Problem("stray", d, "name", f"{what}; it is not a skill", True)]
        if not _present(d / SKILL_FILE):
            if n_demos:
                return [Problem("pending", d / SKILL_FILE, "(file)", f"is missing; {n_demos} raw "
                                "recordings wait in demos/ (learning did not finish)")]
            return [Problem("stray", d, "(directory)", "holds no skill.yaml and no recordings",
                            True)]
        try:
            self._load(d.name)
        except LibraryError as exc:
            return [Problem.of("broken", exc)]
        out = [_leftover_file(f) for f in _temp_files(d)]
        used = {SKILL_FILE, *_referenced(d / SKILL_FILE)}
        temps = {f.relative_to(d).as_posix() for f in _temp_files(d)}
        for f in sorted(d.rglob("*")):
            rel = f.relative_to(d).as_posix()
            if rel in used or rel in temps or (f.is_dir() and not f.is_symlink()):
                continue
            out.append(Problem("unreferenced", f, "(file)", f"is not referenced by "
                               f"{d / SKILL_FILE}; repair moves it to the trash", True))
        return out

    def repair(self) -> list[str]:
        """Fix what :meth:`problems` marks repairable; one line per action.

        A broken or missing ``library.yaml`` is rewritten (the old one goes to the trash); a
        ``skills/`` or ``trash/`` that is a file or a link is moved aside (a link is removed,
        never what it points to); temporary leftovers are deleted; unreferenced files of healthy
        skills and stray entries of ``skills/`` are moved to the trash. Broken skills and
        unfinished learning are left as they are: their files may be needed to fix them.
        """
        actions = []
        stamp = datetime.now(UTC).strftime("%Y%m%dT%H%M%SZ")
        order = [self.trash_dir, self.skills_dir, self.root / "library.yaml"]
        layout = [p for p in self.problems() if p.kind == "layout" and p.repairable]
        for prob in sorted(layout, key=lambda p: order.index(p.path) if p.path in order else 3):
            actions.append(self._repair_layout(prob, stamp))
        self._layout = []
        self.skills_dir.mkdir(exist_ok=True)
        moved: dict[str, Path] = {}
        for prob in self.problems():
            if not prob.repairable:
                continue
            p = prob.path
            if prob.kind == "leftover":
                if p.is_dir() and not p.is_symlink():
                    shutil.rmtree(p)
                else:
                    p.unlink(missing_ok=True)
                actions.append(f"removed {p}")
            elif prob.kind == "unreferenced":
                skill = p.relative_to(self.skills_dir).parts[0]
                if skill not in moved:
                    moved[skill] = self._trash_path(skill, "unreferenced")
                dest = moved[skill] / p.relative_to(self.skills_dir / skill)
                dest.parent.mkdir(parents=True, exist_ok=True)
                os.replace(p, dest)
                actions.append(f"moved {p} to {dest}")
            elif prob.kind == "stray":
                dest = self._trash_path("stray") / p.name
                dest.parent.mkdir(parents=True, exist_ok=True)
                os.replace(p, dest)
                actions.append(f"moved {p} to {dest}")
        return actions

    def _repair_layout(self, prob: Problem, stamp: str) -> str:
        p = prob.path
        if p != self.trash_dir:
            self.trash_dir.mkdir(exist_ok=True)
        if p.is_symlink():
            p.unlink()
            done = f"removed the link {p}"
        elif p.exists():
            dest = (self.root if p == self.trash_dir else self.trash_dir) / f"{p.name}-{stamp}"
            k = 2
            while dest.exists():
                dest, k = dest.with_name(f"{p.name}-{stamp}-{k}"), k + 1
            os.replace(p, dest)
            done = f"moved {p} to {dest}"
        else:
            done = f"created {p}"
        if p.name == "library.yaml":
            atomic_write_text(p, dump_yaml({"format": LIBRARY_FORMAT, "version": VERSION}))
        else:
            p.mkdir(exist_ok=True)
        return done + (" and wrote a new one" if p.name == "library.yaml" and "created" not in done
                       else "")

    # ------------------------------------------------------------------ writing
    def save_recordings(self, name: str, recordings: list[Recording]) -> list[Path]:
        """Write raw recordings into ``skills/<name>/demos/`` (step 1 of learning).

        New files get fresh ``demo_NNN.npz`` names, so nothing already there is overwritten.
        Returns the paths written.
        """
        directory = self.path(name)
        demos = directory / "demos"
        self._writable(demos)
        demos.mkdir(parents=True, exist_ok=True)
        index = _next_index(demos)
        paths = []
        for i, rec in enumerate(recordings):
            paths.append(rec.save(demos / f"demo_{index + i:03d}.npz"))
        return paths

    def add(self, skill: Skill, overwrite: bool = False) -> Path:
        """Store ``skill`` atomically; returns its directory.

        The skill is checked first against the same rules as at load
        (:mod:`skill_library.validation`). Recordings identical to ones already in the skill
        directory (e.g. saved first with :meth:`save_recordings`) are reused, not duplicated.
        Replacing an existing skill (``overwrite=True``) first copies the previous version,
        whole, into the trash.

        Raises
        ------
        LibraryError
            If a skill of that name exists and ``overwrite`` is false, the skill breaks a rule
            (field named), or its directory is a symbolic link.
        """
        return self._store(skill, overwrite, validate=True)

    def _store(self, skill: Skill, overwrite: bool, validate: bool) -> Path:
        """:meth:`add`; ``validate=False`` for a skill just read from a validated file."""
        target = self.path(skill.name)
        self._writable(target / "demos", self.trash_dir)
        if _present(target / SKILL_FILE) and not overwrite:
            raise LibraryError(target / SKILL_FILE, "name",
                               f"a skill named {skill.name!r} exists (overwrite to replace it)")
        if validate:
            validate_skill(skill, target / SKILL_FILE)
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
            shutil.copytree(target, backup, symlinks=True, copy_function=_link_or_copy)
        existing = {}
        for p in sorted((target / "demos").glob("*.npz")):
            if p.is_symlink() or p.name.startswith("."):
                continue  # never read through a link, nor a temporary file
            try:
                existing[f"demos/{p.name}"] = Recording.load(p)
            except Exception:  # a broken file is never reused, and never deleted
                continue
        rels = _write_demos(target, skill.recordings, existing)
        atomic_write_text(target / SKILL_FILE, dump_yaml(skill_document(skill, rels)))
        # Committed. Files no version refers to any more leave the live directory.
        unused = [p for p in sorted((target / "demos").glob("*.npz"))
                  if f"demos/{p.name}" not in rels and not p.name.startswith(".")]
        if unused and backup is None:
            backup = self._trash_path(skill.name, "unused")
        for p in unused:
            kept = backup / "demos" / p.name
            if kept.exists() or kept.is_symlink():
                p.unlink()
            else:
                kept.parent.mkdir(parents=True, exist_ok=True)
                os.replace(p, kept)

    def delete(self, name: str) -> Path:
        """Move skill ``name`` (its whole directory) to the trash; returns where it went."""
        directory = self.path(name)
        self._writable(self.trash_dir)
        if not directory.is_dir():
            raise LibraryError(directory / SKILL_FILE, "(file)", f"no skill named {name!r}")
        dest = self._trash_path(name)
        os.replace(directory, dest)  # a link is moved as a link, its target untouched
        self._cache.pop(name, None)
        return dest

    def rename(self, old: str, new: str) -> Path:
        """Rename a skill (directory, ``name`` and ``schema.skill_name``); returns the new dir.

        The renamed copy (recordings hard-linked or copied) is committed by one rename before
        the old directory is removed, so a crash leaves at least one complete copy.
        """
        skill = self.load(old)
        target = self.path(new)
        self._writable(self.path(old), target)
        if target.exists() or target.is_symlink():
            raise LibraryError(target, "name", f"a skill (or recordings) named {new!r} exists")
        src = self.path(old)
        doc = load_yaml(src / SKILL_FILE)
        tmp = self.skills_dir / f".tmp-{new}-{secrets.token_hex(4)}"
        try:
            shutil.copytree(src, tmp, symlinks=True, copy_function=_link_or_copy)
            atomic_write_text(tmp / SKILL_FILE,
                              dump_yaml(skill_document(renamed(skill, new), doc["demos"])))
            os.replace(tmp, target)
        except BaseException:
            shutil.rmtree(tmp, ignore_errors=True)
            raise
        copy = load_skill_dir(target, new, confine=True)  # complete before the original goes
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
        self._writable(self.path(name), self.trash_dir)
        load_skill_dir(previous, name, confine=True)  # complete and valid, or nothing moves
        current = self.path(name)
        if current.exists():
            os.replace(current, self._trash_path(name, "undone"))
        os.replace(previous, current)
        self._cache.pop(name, None)
        return self.load(name)

    def _trash_path(self, name: str, tag: str = "") -> Path:
        self._writable(self.trash_dir)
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
        self._store(skill, overwrite, validate=False)  # validated as it was read
        return skill


# ---------------------------------------------------------------------- helpers
def _signature(directory: Path) -> tuple:
    """What changes whenever a skill's files change: (name, mode, mtime_ns, size, inode) of the
    directory, its ``demos`` directory and each file, not following links (a file replaced by a
    link changes it)."""
    files = [directory, directory / "demos", directory / SKILL_FILE,
             *sorted((directory / "demos").glob("*.npz"))]
    sig = []
    for f in files:
        try:
            st = f.lstat()
        except OSError:
            continue
        sig.append((f.name, st.st_mode, st.st_mtime_ns, st.st_size, st.st_ino))
    return tuple(sig)


def _present(path: Path) -> bool:
    """Whether something (a file, or anything else: it is then a broken skill) is there."""
    try:
        return path.exists() or path.is_symlink()
    except OSError:
        return False


def _temp_files(directory: Path, recurse: bool = True) -> list[Path]:
    """Temporary files of interrupted atomic writes (``.NAME.XXXX.tmp``) in ``directory``."""
    found = directory.rglob(".*.tmp") if recurse else directory.glob(".*.tmp")
    return sorted(p for p in found if p.is_file() or p.is_symlink())


def _leftover_file(f: Path) -> Problem:
    return Problem("leftover", f, "(file)", "temporary file left over from an interrupted write",
                   True)


def _referenced(file: Path) -> list[str]:
    """The recordings a (loadable) ``skill.yaml`` names, as relative POSIX paths."""
    demos = load_yaml(file).get("demos", [])
    return [PurePosixPath(d).as_posix() for d in demos]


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
