"""The ``clasp`` command line: the TUI by default, and headless sub-commands.

Imports are deferred to the sub-command that needs them, so ``clasp --version`` and ``clasp library
list`` start fast and a missing optional part never breaks the others.
"""

from __future__ import annotations

import argparse
import sys

from core import __version__

SUBCOMMANDS = {
    "run": "run a scripted command file headless (events as text or JSON lines)",
    "decide": "print one decision for a command in a scene, without executing",
    "library": "manage a skill library: init | list | show | export | import",
    "eval": "evaluation suites reproducing the paper's experiments in simulation",
}


def _common(p: argparse.ArgumentParser) -> None:
    p.add_argument("--library", metavar="DIR", help="skill library directory")


def _reasoner_config(p: argparse.ArgumentParser, default: str | None = None) -> None:
    p.add_argument("--reasoner-config", metavar="FILE", default=default,
                   help="reasoner settings (YAML: reasoner, base_url, model, model_path, ...); "
                        "or CLASP_OPENAI_BASE_URL / CLASP_OPENAI_MODEL / CLASP_OPENAI_API_KEY / "
                        "CLASP_MODEL_PATH")


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="clasp",
        description="CLASP: teach a robot skills from demonstrations and command it in plain "
        "language. Without a sub-command, opens the terminal app.",
    )
    p.add_argument("--version", action="version", version=f"clasp {__version__}")
    _common(p)
    p.add_argument("--scene", default="tabletop", help="workcell scene (default: tabletop)")
    p.add_argument("--seed", type=int, default=None, help="randomise the scene with this seed")
    p.add_argument("--reasoner", default=None, choices=["embedded", "transformers", "openai"],
                   help="reasoner backend (default: embedded, or the config file's)")
    p.add_argument("--perception", default="truth", choices=["vision", "manual", "truth"],
                   help="where object poses come from (default: truth)")
    _reasoner_config(p)
    sub = p.add_subparsers(dest="command", metavar="COMMAND")

    r = sub.add_parser("run", help=SUBCOMMANDS["run"])
    r.add_argument("file")
    _common(r)
    r.add_argument("--json", action="store_true", help="one JSON event per line")
    r.add_argument("--reasoner", default=None, choices=["embedded", "transformers", "openai"])
    _reasoner_config(r, argparse.SUPPRESS)
    r.add_argument("--yes", action="store_true",
                   help="run decisions without asking 'Shall I ...?' when unsure")

    d = sub.add_parser("decide", help=SUBCOMMANDS["decide"])
    d.add_argument("cmd", metavar="CMD")
    d.add_argument("--scene", required=True, help="scene YAML file (objects: [...])")
    _common(d)
    d.add_argument("--json", action="store_true")
    d.add_argument("--reasoner", default=None, choices=["embedded", "transformers", "openai"])
    _reasoner_config(d, argparse.SUPPRESS)

    lib = sub.add_parser("library", help=SUBCOMMANDS["library"], add_help=False)
    lib.add_argument("rest", nargs=argparse.REMAINDER)
    ev = sub.add_parser("eval", help=SUBCOMMANDS["eval"], add_help=False)
    ev.add_argument("rest", nargs=argparse.REMAINDER)
    return p


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        if args.command == "library":
            from skill_library.cli import library_main

            extra = ["--library", args.library] if args.library else []
            return library_main(args.rest + extra)
        if args.command == "eval":
            from core.evaluation.cli import eval_main

            return eval_main(args.rest)
        if args.command == "run":
            from core.assistant.runner import run_file

            return run_file(args.file, library=args.library, as_json=args.json,
                            reasoner=args.reasoner, reasoner_config=args.reasoner_config,
                            yes=args.yes)
        if args.command == "decide":
            import os

            os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # small products: 1 thread
            from core.assistant.runner import decide_main

            return decide_main(args.cmd, scene=args.scene, library=args.library,
                               as_json=args.json, reasoner=args.reasoner,
                               reasoner_config=args.reasoner_config)
        from clasp_tui.app import run_app

        return run_app(library=args.library, scene=args.scene, seed=args.seed,
                       reasoner=args.reasoner, perception=args.perception,
                       reasoner_config=args.reasoner_config)
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    raise SystemExit(main())
