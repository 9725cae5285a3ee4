"""``clasp library ...``: init, list, show, export, import (plus check, delete, rename).

Every sub-command takes ``--library DIR`` (before or after the action; default ``$CLASP_LIBRARY``,
else :meth:`SkillLibrary.default_root`); a library directory that does not exist yet is created
holding the seed skills. ``--help`` works on ``clasp library`` and on every action. Errors print
one line to stderr and return 2.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from skill_library.errors import LibraryError
from skill_library.library import SkillLibrary
from skill_library.skill import Skill
from skill_library.yaml_io import dump_yaml

__all__ = ["LIBRARY_ENV", "build_parser", "library_main"]

LIBRARY_ENV = "CLASP_LIBRARY"
"""Environment variable naming the library directory when ``--library`` is not given."""


def build_parser() -> argparse.ArgumentParser:
    """The ``clasp library`` argument parser."""
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--library", metavar="DIR", default=argparse.SUPPRESS,
                        help=f"library directory (default: ${LIBRARY_ENV}, else "
                        f"{SkillLibrary.default_root()})")
    p = argparse.ArgumentParser(prog="clasp library", parents=[common],
                                description="Manage a CLASP skill library. Each action has "
                                "its own --help; --library DIR goes before or after it.")
    sub = p.add_subparsers(dest="action", metavar="ACTION", required=True)
    init = sub.add_parser("init", parents=[common], help="create a library (with seed skills)")
    init.add_argument("dir", nargs="?", metavar="DIR", help="library directory to create")
    init.add_argument("--empty", action="store_true", help="no seed skills")
    sub.add_parser("list", parents=[common], help="one skill a line: name, frames, demos, text")
    show = sub.add_parser("show", parents=[common], help="everything about one skill")
    show.add_argument("name", metavar="NAME")
    exp = sub.add_parser("export", parents=[common], help="one self-contained YAML of a skill")
    exp.add_argument("name", metavar="NAME")
    exp.add_argument("-o", "--output", metavar="FILE", help="write here (default: stdout)")
    imp = sub.add_parser("import", parents=[common], help="add a skill from an exported YAML")
    imp.add_argument("file", metavar="FILE")
    imp.add_argument("--name", metavar="N", help="store under this name")
    imp.add_argument("--overwrite", action="store_true", help="replace a skill of that name")
    sub.add_parser("check", parents=[common], help="validate every file; list the problems")
    dele = sub.add_parser("delete", parents=[common], help="move a skill to the trash")
    dele.add_argument("name", metavar="NAME")
    ren = sub.add_parser("rename", parents=[common], help="rename a skill")
    ren.add_argument("old", metavar="OLD")
    ren.add_argument("new", metavar="NEW")
    return p


def library_main(argv: list[str]) -> int:
    """Run ``clasp library ARGV``; returns the exit code (0 ok, 1 problems found, 2 error)."""
    try:
        args = build_parser().parse_args(argv)
    except SystemExit as exc:  # argparse already printed usage or help
        return int(exc.code or 0)
    root = getattr(args, "library", None) or os.environ.get(LIBRARY_ENV) or None
    try:
        if args.action == "init":
            target = Path(args.dir or root or SkillLibrary.default_root())
            lib = SkillLibrary.init(target, empty=args.empty)
            print(f"library {lib.root}: {len(lib)} skills ({', '.join(lib.names()) or 'none'})")
            return 0
        lib = SkillLibrary.ensure(root)
        return _ACTIONS[args.action](lib, args)
    except (LibraryError, OSError) as exc:
        print(f"clasp library {args.action}: {exc}", file=sys.stderr)
        return 2


def _list(lib: SkillLibrary, args: argparse.Namespace) -> int:
    rows = []
    for name in lib.names():
        try:
            s = lib.load(name)
        except LibraryError as exc:
            print(f"warning: {exc}", file=sys.stderr)
            continue
        rows.append((name, ",".join(s.frame_names), f"{len(s.recordings)} demos", s.explanation))
    widths = [max((len(r[i]) for r in rows), default=0) for i in range(3)]
    for r in rows:
        print("  ".join(c.ljust(w) for c, w in zip(r[:3], widths, strict=True)) + "  " + r[3])
    return 0


def _summary(lib: SkillLibrary, s: Skill) -> dict:
    directory = lib.path(s.name)
    return {
        "name": s.name,
        "directory": str(directory),
        "frames": s.frame_names,
        "duration": round(s.duration, 3),
        "demos": [{"samples": len(r), "duration": round(r.duration, 3),
                   "demonstrator": r.meta.get("demonstrator", "")} for r in s.recordings],
        "provenance": s.provenance,
        "schema": s.schema.to_dict(),
    }


def _show(lib: SkillLibrary, args: argparse.Namespace) -> int:
    print(dump_yaml(_summary(lib, lib.load(args.name))), end="")
    return 0


def _export(lib: SkillLibrary, args: argparse.Namespace) -> int:
    if args.output:
        path = lib.export_yaml(args.name, args.output)
        print(f"exported {args.name} to {path}")
    else:
        sys.stdout.write(lib.export_yaml(args.name))
    return 0


def _import(lib: SkillLibrary, args: argparse.Namespace) -> int:
    s = lib.import_yaml(args.file, name=args.name, overwrite=args.overwrite)
    print(f"imported {s.name} (frames {', '.join(s.frame_names)}; {len(s.recordings)} demos) "
          f"into {lib.root}")
    return 0


def _check(lib: SkillLibrary, args: argparse.Namespace) -> int:
    problems = lib.check()
    for p in problems:
        print(p)
    print(f"{len(lib)} skills, {len(problems)} problems", file=sys.stderr)
    return 1 if problems else 0


def _delete(lib: SkillLibrary, args: argparse.Namespace) -> int:
    print(f"moved {args.name} to {lib.delete(args.name)}")
    return 0


def _rename(lib: SkillLibrary, args: argparse.Namespace) -> int:
    lib.rename(args.old, args.new)
    print(f"renamed {args.old} to {args.new}")
    return 0


_ACTIONS = {"list": _list, "show": _show, "export": _export, "import": _import,
            "check": _check, "delete": _delete, "rename": _rename}
