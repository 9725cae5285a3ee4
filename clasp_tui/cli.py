"""The ``clasp`` command line: the TUI by default, and headless sub-commands.

Conventions: ``--help`` on every sub-command; options are accepted before or after the
sub-command (``clasp --library DIR run FILE`` = ``clasp run FILE --library DIR``); ``--version``;
text output for a terminal, JSON only with ``--json``; stderr stays quiet (no native banners, no
model-loading bars) unless ``--verbose``. Imports are deferred to the sub-command that needs
them, so ``clasp --version`` and ``clasp library list`` start fast.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import sys
import warnings

from core import __version__

__all__ = ["LIBRARY_ENV", "build_parser", "main", "quiet_native_stderr"]

LIBRARY_ENV = "CLASP_LIBRARY"
"""Environment variable naming the skill library directory (``--library`` wins over it)."""

SUBCOMMANDS = {
    "run": "run a scripted command file headless (events as text or JSON lines)",
    "decide": "print one decision for a command in a scene, without executing",
    "library": "manage a skill library: init | list | show | export | import | check | ...",
    "eval": "evaluation suites reproducing the paper's experiments in simulation",
}
FORWARDED = ("library", "eval")
"""Sub-commands with their own parser (everything after the word goes to it)."""
REASONERS = ["embedded", "transformers", "openai"]
PERCEPTION = ["vision", "manual", "truth"]


def _scene_lines() -> str:
    from core.robot.scenes import scenes_help

    return "\n".join("  " + line for line in scenes_help().splitlines())


def _options(p: argparse.ArgumentParser, *, top: bool, scene: bool = True, world: bool = True,
             json_out: bool = False) -> None:
    """Options shared by the app and the sub-commands. Below the top level their default is
    SUPPRESS, so a value given before the sub-command is not overwritten by the default."""
    d = (lambda v: v) if top else (lambda v: argparse.SUPPRESS)
    p.add_argument("--library", metavar="DIR", default=d(None),
                   help=f"skill library directory (default: ${LIBRARY_ENV}, else the per-user "
                   "library, created with the seed skills)")
    if scene:
        p.add_argument("--scene", metavar="SCENE", default=d(None),
                       help="a scene name (see below) or a YAML scene file "
                       "(default: tabletop)")
    if world:
        p.add_argument("--seed", type=int, default=d(None),
                       help="randomise the scene's layout with this seed")
        p.add_argument("--perception", default=d(None), choices=PERCEPTION,
                       help="where object poses come from (default: vision, the rendered camera)")
        p.add_argument("--clean", action="store_true", default=d(False),
                       help="render flat catalogue colours, fixed light, exact cameras and no "
                       "sensor noise (default: randomized appearance, as a real workcell)")
    p.add_argument("--reasoner", default=d(None), choices=REASONERS,
                   help="reasoner backend (default: embedded, or the config file's)")
    p.add_argument("--reasoner-config", metavar="FILE", default=d(None),
                   help="reasoner settings, YAML (reasoner, base_url, model, model_path, ...); "
                   "else CLASP_OPENAI_BASE_URL, CLASP_OPENAI_MODEL, CLASP_OPENAI_API_KEY, "
                   "CLASP_MODEL_PATH")
    if json_out:
        p.add_argument("--json", action="store_true", default=d(False),
                       help="machine-readable JSON instead of text")
    p.add_argument("-v", "--verbose", action="store_true", default=d(False),
                   help="let native libraries and model loaders write to stderr")


class _Formatter(argparse.RawDescriptionHelpFormatter):
    """Keeps the epilog's scene table as written; descriptions are wrapped by :func:`_wrap`."""


def _wrap(text: str) -> str:
    import textwrap

    return "\n".join(textwrap.fill(par, 79) for par in text.split("\n"))


def build_parser() -> argparse.ArgumentParser:
    scenes = "scenes (--scene NAME):\n" + _scene_lines() + \
        "\n  or a YAML scene file, e.g. examples/scenes/tabletop.yaml"
    p = argparse.ArgumentParser(
        prog="clasp", formatter_class=_Formatter,
        description=_wrap("CLASP: teach a robot skills from demonstrations and command it in "
                          "plain language. Without a sub-command, opens the terminal app."),
        epilog=scenes + "\n\n" + _wrap(f"The skill library: --library DIR, else ${LIBRARY_ENV}, "
                                        "else the per-user data directory (on Linux "
                                        "~/.local/share/clasp/library; the app's status bar "
                                        "shows it). Each sub-command has its own --help."))
    p.add_argument("--version", action="version", version=f"clasp {__version__}")
    _options(p, top=True)
    sub = p.add_subparsers(dest="command", metavar="COMMAND")

    r = sub.add_parser("run", help=SUBCOMMANDS["run"], description=_wrap(
                       SUBCOMMANDS["run"] + ". Exit status 0 only when every command ended "
                       "without an error or a failed outcome (a command refused by a "
                       "precondition counts as failed), else 1; a summary line ends the "
                       "output."),
                       formatter_class=_Formatter, epilog=scenes)
    r.add_argument("file", metavar="FILE", help="one chat line per line; # comments")
    _options(r, top=False, json_out=True)
    r.add_argument("--yes", action="store_true", default=argparse.SUPPRESS,
                   help="run decisions without asking 'Shall I ...?' when unsure")

    d = sub.add_parser("decide", help=SUBCOMMANDS["decide"], description=_wrap(
                       SUBCOMMANDS["decide"] + ", with the scene's objects as if detected; "
                       "text for a terminal, or --json."), formatter_class=_Formatter,
                       epilog=scenes)
    d.add_argument("cmd", metavar="CMD", help="the command, quoted")
    _options(d, top=False, world=False, json_out=True)
    d.add_argument("--seed", type=int, default=argparse.SUPPRESS,
                   help="the named scene's layout with this seed")

    for name in FORWARDED:  # listed in the help; parsed by their own parser (see main)
        sub.add_parser(name, help=SUBCOMMANDS[name], add_help=False)
    return p


def _split(parser: argparse.ArgumentParser, argv: list[str]) -> tuple[list[str], str | None]:
    """Where the sub-command word is: ``(options before it, the word)``, or ``(argv, None)``."""
    takes_value = {s for a in parser._actions if a.option_strings and a.nargs != 0
                   for s in a.option_strings}
    i = 0
    while i < len(argv):
        tok = argv[i]
        if tok == "--":
            return argv, None
        if tok.startswith("-"):
            i += 2 if tok in takes_value else 1
            continue
        return argv[:i], tok
    return argv, None


@contextlib.contextmanager
def quiet_native_stderr(enabled: bool = True):
    """Send file descriptor 2 to /dev/null while the block runs (C libraries such as PyBullet
    print banners there, out of Python's reach); Python's ``sys.stderr`` is flushed first."""
    if not enabled:
        yield
        return
    sys.stderr.flush()
    saved = os.dup(2)
    try:
        with open(os.devnull, "w") as null:
            os.dup2(null.fileno(), 2)
            yield
    finally:
        sys.stderr.flush()
        os.dup2(saved, 2)
        os.close(saved)


def _quiet(verbose: bool) -> None:
    """Silence what would otherwise land on stderr: PyBullet's build banner (printed by the C
    library when the module loads), the transformers / hub loading bars and info logs."""
    if verbose:
        return
    os.environ.setdefault("HF_HUB_DISABLE_PROGRESS_BARS", "1")
    os.environ.setdefault("TRANSFORMERS_VERBOSITY", "error")
    os.environ.setdefault("TOKENIZERS_PARALLELISM", "false")
    with quiet_native_stderr(), contextlib.suppress(ImportError):
        import pybullet  # noqa: F401  (loaded once, its banner swallowed)


def _warning_line(message, category, filename, lineno, file=None, line=None) -> None:
    print(f"clasp: warning: {message}", file=sys.stderr if file is None else file)


DEFAULTS = {"library": None, "scene": None, "seed": None, "perception": None, "reasoner": None,
            "json": False, "verbose": False, "reasoner_config": None, "yes": False,
            "clean": False}
"""Values of options not given anywhere (sub-parsers leave them out, see :func:`_options`)."""


class _SceneArgError(Exception):
    """``--scene`` names no scene and no readable scene file (already reported)."""


def _resolve_scene(command: str | None, value: str | None):
    """The resolved ``--scene``; a bad one is reported on stderr (the scene list for an unknown
    name, the file, entry and field for a malformed file) and raises :class:`_SceneArgError`."""
    from core.assistant.scene_source import resolve_scene
    from core.robot.scenes import UnknownSceneError

    where = f"clasp{' ' + command if command else ''}"
    try:
        return resolve_scene(value or "tabletop")
    except UnknownSceneError as exc:
        print(f"{where}: error: --scene: {exc}\nscenes:\n" + _scene_lines(), file=sys.stderr)
    except (OSError, ValueError) as exc:
        print(f"{where}: error: --scene: {exc}", file=sys.stderr)
    raise _SceneArgError


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser()
    before, word = _split(parser, argv)
    if word in FORWARDED:
        top = parser.parse_args(before)  # options given before the word (e.g. --library)
        rest = argv[len(before) + 1:]
        _quiet(top.verbose)
        if word == "library":
            from skill_library.cli import library_main

            lib = top.library
            return library_main((["--library", lib] if lib else []) + rest)
        from core.evaluation.cli import eval_main

        return eval_main(rest)
    args = parser.parse_args(argv)
    for key, value in DEFAULTS.items():
        if not hasattr(args, key):
            setattr(args, key, value)
    _quiet(args.verbose)
    if args.clean:  # read by every new world, worker processes included
        from core.robot.appearance import ENVIRONMENT

        os.environ[ENVIRONMENT] = "clean"
    warnings.showwarning = _warning_line
    library = args.library or os.environ.get(LIBRARY_ENV) or None
    try:
        if args.command == "run":
            from clasp_tui.headless import run_file

            src = _resolve_scene(args.command, args.scene)
            return run_file(args.file, library=library, as_json=args.json,
                            reasoner=args.reasoner, scene=src.arg, seed=args.seed,
                            perception=args.perception, reasoner_config=args.reasoner_config,
                            yes=args.yes)
        if args.command == "decide":
            os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # small products: 1 thread
            from clasp_tui.headless import decide_main

            src = _resolve_scene(args.command, args.scene)
            return decide_main(args.cmd, scene=src.arg, library=library, as_json=args.json,
                               reasoner=args.reasoner, seed=args.seed,
                               reasoner_config=args.reasoner_config)
        src = _resolve_scene(args.command, args.scene)
        from clasp_tui.app import run_app

        return run_app(library=library, scene=src.arg, seed=args.seed,
                       reasoner=args.reasoner, perception=args.perception or "vision",
                       reasoner_config=args.reasoner_config)
    except _SceneArgError:
        return 2
    except KeyboardInterrupt:
        return 130
    except ValueError as exc:  # a LibraryError (broken library.yaml or layout): one line
        from skill_library.errors import LibraryError

        if not isinstance(exc, LibraryError):
            raise
        print(f"clasp: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    raise SystemExit(main())
