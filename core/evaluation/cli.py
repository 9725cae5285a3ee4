"""``clasp eval NAME [--trials N] [--seed S] [--out DIR] [--workers K]``."""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

__all__ = ["eval_main"]

NAMES = ["object", "pose", "composition", "gap", "insert", "paper"]


def _parser() -> argparse.ArgumentParser:
    import platformdirs

    ap = argparse.ArgumentParser(
        prog="clasp eval", description="Run an evaluation suite (the paper's experiments in "
        "simulation, judged by physics) and write JSON, Markdown and PNG figures.")
    ap.add_argument("name", choices=NAMES, help="suite; `paper` runs them all")
    ap.add_argument("--trials", type=int, default=None,
                    help="suite size (object: trials over the 25 cells, default 50; pose and "
                         "insert: configurations, 30 and 15; composition: pairs, 16; gap: "
                         "requests, 40); with `paper` it applies to every suite")
    ap.add_argument("--seed", type=int, default=0, help="base seed (default 0)")
    ap.add_argument("--out", default="docs/results", help="report directory (docs/results)")
    ap.add_argument("--workers", type=int, default=1, help="parallel processes (default 1)")
    ap.add_argument("--demos", type=int, default=4,
                    help="scripted demonstrations per skill (default 4, as the paper)")
    ap.add_argument("--work", default=str(Path(platformdirs.user_cache_dir("clasp")) / "eval"),
                    help="working directory for the trained skills (reused across runs)")
    ap.add_argument("--pour", nargs=2, metavar=("SOURCE", "TARGET"),
                    default=["cracker_box", "master_chef_can"],
                    help="the pose suite's pour pair (default: the paper's cracker_box "
                         "master_chef_can)")
    ap.add_argument("--resume", action="store_true",
                    help="reuse the finished trials of an interrupted run with the same seed")
    ap.add_argument("--no-run", action="store_true",
                    help="with --resume: report the finished trials only, run nothing new")
    ap.add_argument("--partial", default="",
                    help="mark the report as partial, with this explanation")
    return ap


def eval_main(argv: list[str] | None = None) -> int:
    """Entry point of ``clasp eval``; returns the exit status (0 when the report was written)."""
    from core.evaluation.report import write_report
    from core.evaluation.suites import SUITES, Context, run_suite

    args = _parser().parse_args(argv)
    names = list(SUITES) if args.name == "paper" else [args.name]
    work = Path(args.work).expanduser() / f"seed{args.seed}_demos{args.demos}"
    work.mkdir(parents=True, exist_ok=True)
    ctx = Context(work=work, seed=args.seed, demos=args.demos,
                  pour={"source": args.pour[0], "target": args.pour[1]})
    checkpoint = work / f"{args.name}_records.jsonl"
    done = []
    if args.resume and checkpoint.exists():
        done = [json.loads(line) for line in checkpoint.read_text().splitlines() if line]
    elif checkpoint.exists():
        checkpoint.unlink()
    run_file = work / f"{args.name}_run.json"
    if not (args.resume and run_file.exists()):
        from core.evaluation.report import machine_info

        run_file.write_text(json.dumps(machine_info()) + "\n", encoding="utf-8")
    run = json.loads(run_file.read_text(encoding="utf-8"))
    trials = None if args.trials is None else dict.fromkeys(names, args.trials)
    t0 = time.perf_counter()
    with checkpoint.open("a", encoding="utf-8") as ck:
        def keep(rec: dict) -> None:
            ck.write(json.dumps(rec) + "\n")
            ck.flush()

        result = run_suite(names, ctx, trials, workers=args.workers, done=done,
                           on_record=keep, execute=not args.no_run)
    doc = write_report(result, args.name, args.out, ctx, partial=args.partial, run=run)
    rows = {k: {f: v[f] for f in ("successes", "trials", "rate", "false_alarms",
                                  "served_requests") if f in v} for k, v in doc.items()}
    print(json.dumps({"suite": args.name, "seconds": round(time.perf_counter() - t0, 1),
                      "out": str(Path(args.out) / f"{args.name}.md"), "summary": rows}))
    return 0


if __name__ == "__main__":
    sys.exit(eval_main())
