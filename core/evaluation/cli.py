"""``clasp eval NAME [--split dev|test] [--seeds S,...] [--trials N] [--workers K] [--out DIR]``."""

from __future__ import annotations

import argparse
import json
import os
import shutil
import sys
import time
from pathlib import Path

__all__ = ["eval_main"]

NAMES = ["object", "pose", "composition", "gap", "insert", "user", "demos", "paper"]


def _seeds(text: str) -> list[int]:
    try:
        out = [int(s) for s in text.split(",") if s.strip()]
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"--seeds takes integers separated by commas, "
                                         f"not {text[:60]!r}") from exc
    if not out:
        raise argparse.ArgumentTypeError("--seeds needs at least one seed")
    return out


def _trials(text: str) -> int | dict[str, int]:
    """``N`` (every suite) or ``name=N,name=N`` (those suites; the others keep their default)."""
    try:
        if "=" not in text:
            return int(text)
        out = {}
        for part in text.split(","):
            name, _, n = part.partition("=")
            if name.strip() not in NAMES[:-1]:
                raise ValueError(name)
            out[name.strip()] = int(n)
        return out
    except ValueError as exc:
        raise argparse.ArgumentTypeError(
            f"--trials takes N or name=N,... with names among {', '.join(NAMES[:-1])}; "
            f"not {text[:60]!r}") from exc


def _parser() -> argparse.ArgumentParser:
    import platformdirs

    ap = argparse.ArgumentParser(
        prog="clasp eval", description="Run an evaluation suite (the paper's experiments in "
        "simulation, judged by physics) and write JSON, Markdown and PNG figures. Tune on the "
        "dev split; the committed report is the test split (its seeds are never tuned on).")
    ap.add_argument("name", choices=NAMES, help="suite; `paper` runs them all")
    ap.add_argument("--split", choices=("dev", "test"), default="dev",
                    help="dev (default: for tuning) or test (held out: for the report)")
    ap.add_argument("--seeds", type=_seeds, default=None,
                    help="base seeds, e.g. 0,1,2 (default: 0 for dev, 0,1,2 for test)")
    ap.add_argument("--seed", type=int, default=None, help="one base seed (same as --seeds S)")
    ap.add_argument("--trials", type=_trials, default=None,
                    help="suite size per base seed (object: trials over the 25 cells, default "
                         "25; pose and insert: configurations, 20 and 10; composition: cells, "
                         "16; gap: requests, 40; user: scene seeds per skill and scene, 10; "
                         "demos: configurations per demonstration count, 10); "
                         "with `paper` it applies to every suite; name=N,... sets "
                         "single suites, e.g. pose=10,user=5")
    ap.add_argument("--out", default=None,
                    help="report directory (default docs/results for test, out/results-dev "
                         "for dev)")
    ap.add_argument("--workers", type=int, default=1, help="parallel processes (default 1)")
    ap.add_argument("--demos", type=int, default=4,
                    help="demonstrations per skill (default 4, as the paper)")
    ap.add_argument("--style", choices=("human", "scripted"), default="human",
                    help="how the demonstrator shows each skill: human (a person's variation, "
                         "the default) or scripted (near-copies)")
    ap.add_argument("--work", default=str(Path(platformdirs.user_cache_dir("clasp")) / "eval"),
                    help="working directory for the trained skills (a cache keyed by the "
                         "demonstrations' seeds, the code and the settings)")
    ap.add_argument("--fresh", action="store_true",
                    help="train every skill from scratch (empties this run's work directory)")
    ap.add_argument("--pour", nargs=2, metavar=("SOURCE", "TARGET"),
                    default=["cracker_box", "master_chef_can"],
                    help="the pose suite's pour pair (default: the paper's cracker_box "
                         "master_chef_can)")
    ap.add_argument("--clean", action="store_true",
                    help="flat catalogue colours, fixed light, exact cameras, no sensor noise "
                         "(default: randomized appearance per scene seed)")
    ap.add_argument("--no-ablation", action="store_true",
                    help="skip the truth-perception ablation rows")
    ap.add_argument("--resume", action="store_true",
                    help="reuse the finished trials of an interrupted run with the same seeds")
    ap.add_argument("--no-run", action="store_true",
                    help="with --resume: report the finished trials only, run nothing new")
    ap.add_argument("--partial", default="",
                    help="mark the report as partial, with this explanation")
    return ap


def eval_main(argv: list[str] | None = None) -> int:
    """Entry point of ``clasp eval``; returns the exit status (0 when the report was written)."""
    from core.evaluation.report import machine_info, pool, write_report
    from core.evaluation.splits import DEFAULT_BASES
    from core.evaluation.suites import SUITES, Context, run_suite

    args = _parser().parse_args(argv)
    if args.clean:  # every world of this run and of its worker processes
        from core.robot.appearance import ENVIRONMENT

        os.environ[ENVIRONMENT] = "clean"
    names = list(SUITES) if args.name == "paper" else [args.name]
    seeds = args.seeds or ([args.seed] if args.seed is not None else
                           list(DEFAULT_BASES[args.split]))
    out = args.out or ("docs/results" if args.split == "test" else "out/results-dev")
    trials = (args.trials if isinstance(args.trials, dict) or args.trials is None
              else dict.fromkeys(names, args.trials))
    t0 = time.perf_counter()
    runs, started = [], None
    for base in seeds:
        work = (Path(args.work).expanduser()
                / f"{args.split}_seed{base}_demos{args.demos}_{args.style}")
        if args.fresh:
            shutil.rmtree(work, ignore_errors=True)
        work.mkdir(parents=True, exist_ok=True)
        ctx = Context(work=work, split=args.split, seed=base, demos=args.demos, style=args.style,
                      pour={"source": args.pour[0], "target": args.pour[1]},
                      ablation=not args.no_ablation)
        checkpoint = work / f"{args.name}_records.jsonl"
        done = []
        if args.resume and checkpoint.exists():
            done = [json.loads(line) for line in checkpoint.read_text().splitlines() if line]
        elif checkpoint.exists():
            checkpoint.unlink()
        run_file = work / f"{args.name}_run.json"
        if not (args.resume and run_file.exists()):
            run_file.write_text(json.dumps(machine_info()) + "\n", encoding="utf-8")
        started = started or json.loads(run_file.read_text(encoding="utf-8"))
        with checkpoint.open("a", encoding="utf-8") as ck:
            def keep(rec: dict, ck=ck) -> None:
                ck.write(json.dumps(rec) + "\n")
                ck.flush()

            res = run_suite(names, ctx, trials, workers=args.workers, done=done,
                            on_record=keep, execute=not args.no_run)
        res["seed"] = base
        runs.append(res)
    result = pool(runs, names)
    from core.robot.appearance import ENVIRONMENT

    meta = {"split": args.split, "seeds": seeds, "demonstrations": args.demos,
            "appearance": os.environ.get(ENVIRONMENT) or "randomized",
            "demo_style": args.style, "pour_pair": {"source": args.pour[0],
                                                    "target": args.pour[1]}}
    doc = write_report(result, args.name, out, meta, partial=args.partial, run=started)
    rows = {k: {f: v[f] for f in ("successes", "trials", "rate", "ci95", "false_alarms",
                                  "served_requests") if f in v}
            for k, v in doc.items() if isinstance(v, dict) and "trials" in v}
    print(json.dumps({"suite": args.name, "split": args.split, "seeds": seeds,
                      "seconds": round(time.perf_counter() - t0, 1),
                      "out": str(Path(out) / f"{args.name}.md"), "summary": rows}))
    return 0


if __name__ == "__main__":
    sys.exit(eval_main())
