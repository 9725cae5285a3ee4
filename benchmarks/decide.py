"""Decision accuracy and speed of the decision tree on benchmarks/decide_cases.yaml (prints JSON).

Each case's command is decided (no execution) by ``core.assistant.decision.decide`` against the
seed library in the case's scene; a case is correct when the decision kind matches and, for
``match`` and ``compose``, the skill (or the composition's objects) and every binding match; a
``plan`` case lists one such expectation per step. Accuracy is reported for the tuned cases, for
all held-out cases and per held-out batch.

Speed: ``load_seconds`` (the reasoner's model, once), ``decision_ms`` (median, 95th percentile and
maximum over the cases, the model loaded) and ``clasp_decide_seconds`` (the wall time of
``clasp decide CMD --scene S --json`` in a fresh process, median of ``--runs``, library present).

    python benchmarks/decide.py [--cases FILE] [--library DIR] [--reasoner-config FILE]
                                [--runs N] [--no-cli] [--tuned-only]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from core.assistant.decision import decide  # noqa: E402
from core.perception.manual import objects_from_dicts  # noqa: E402
from core.perception.types import Observation  # noqa: E402
from core.vlm.reasoner import make_reasoner  # noqa: E402
from skill_library.library import SkillLibrary  # noqa: E402


def check(case: dict, d) -> tuple[bool, str]:
    """(correct, why) for one decision against its expected outcome."""
    if d.decision != case["expect"]:
        return False, f"expected {case['expect']}, got {d.decision}: {d.reason or d.message}"
    if d.decision == "plan":
        steps = case.get("steps", [])
        if len(d.steps) != len(steps):
            return False, f"expected {len(steps)} steps, got {len(d.steps)}: {d.message}"
        for k, (sc, st) in enumerate(zip(steps, d.steps, strict=True)):
            ok, why = check(sc, st)
            if not ok:
                return False, f"step {k + 1} ({st.command}): {why}"
    if d.decision == "match":
        if case.get("skill") and d.skill != case["skill"]:
            return False, f"expected skill {case['skill']}, got {d.skill}"
        if case.get("bindings") and d.bindings != case["bindings"]:
            return False, f"expected bindings {case['bindings']}, got {d.bindings}"
    if d.decision == "compose" and case.get("bindings"):
        got = sorted(d.bindings.values())
        if got != sorted(case["bindings"].values()):
            return False, f"expected objects {sorted(case['bindings'].values())}, got {got}"
    if d.decision == "request_demo" and case.get("missing") and d.missing != case["missing"]:
        return True, f"missing named {d.missing!r} (expected {case['missing']!r})"
    return True, ""


def _group(case: dict) -> str:
    if not case.get("heldout"):
        return "tuned"
    return f"heldout_{case.get('batch', 1)}"


def run(cases_file: Path, library: SkillLibrary, reasoner, tuned_only: bool = False) -> dict:
    """Accuracy per group, the failures, and the per-decision latency."""
    spec = yaml.safe_load(cases_file.read_text())
    scenes = {name: Observation(objects_from_dicts(objs)) for name, objs in spec["scenes"].items()}
    cases = list(spec.get("cases", [])) + ([] if tuned_only else list(spec.get("heldout", [])))
    decide("put the apple on the plate", scenes[cases[0]["scene"]], library, reasoner)  # warm
    tally: dict[str, list[int]] = {}
    failures, times, misnamed = [], [], []
    slow = (0.0, "")
    for case in cases:
        t0 = time.perf_counter()
        d = decide(case["command"], scenes[case["scene"]], library, reasoner)
        times.append(time.perf_counter() - t0)
        slow = max(slow, (times[-1], case["command"]))
        ok, why = check(case, d)
        g = _group(case)
        tally.setdefault(g, [0, 0])
        tally[g][0] += ok
        tally[g][1] += 1
        if not ok:
            failures.append({"command": case["command"], "scene": case["scene"], "group": g,
                             "why": why})
        elif why:
            misnamed.append({"command": case["command"], "why": why})
    out: dict = {}
    for g in sorted(tally):
        k, n = tally[g]
        out[g] = {"accuracy": round(k / n, 4), "correct": k, "cases": n}
    held = [tally[g] for g in tally if g.startswith("heldout")]
    k, n = sum(h[0] for h in held), sum(h[1] for h in held)
    out["heldout"] = {"accuracy": round(k / max(n, 1), 4), "correct": k, "cases": n}
    right, total = sum(v[0] for v in tally.values()), sum(v[1] for v in tally.values())
    ms = np.asarray(times) * 1e3
    return {"accuracy": round(right / max(total, 1), 4), "cases": total, **out,
            "decision_ms": {"median": round(float(np.median(ms)), 1),
                            "p95": round(float(np.percentile(ms, 95)), 1),
                            "max": round(float(ms.max()), 1), "slowest": slow[1]},
            "failures": failures, "missing_named_differently": misnamed}


def cli_seconds(library: Path, runs: int, config: str | None) -> dict:
    """Wall time of ``clasp decide`` in a fresh process (median and each run)."""
    with tempfile.TemporaryDirectory() as tmp:
        scene = Path(tmp) / "scene.yaml"
        scene.write_text(yaml.safe_dump({"objects": [
            {"label": "apple", "position": [0.50, -0.20, 0.0375]},
            {"label": "plate", "position": [0.55, 0.15, 0.012]},
            {"label": "potted_meat_can", "position": [0.45, 0.00, 0.041]},
            {"label": "cracker_box", "position": [0.65, -0.05, 0.105]}]}))
        argv = [sys.executable, "-m", "clasp_tui.cli", "decide", "put the apple on the plate",
                "--scene", str(scene), "--library", str(library), "--json"]
        if config:
            argv += ["--reasoner-config", config]
        walls = []
        for _ in range(runs):
            t0 = time.perf_counter()
            proc = subprocess.run(argv, capture_output=True, text=True, cwd=ROOT, check=False)
            walls.append(time.perf_counter() - t0)
            if proc.returncode != 0:
                return {"error": proc.stderr.strip()[-300:]}
    return {"median": round(float(np.median(walls)), 2), "runs": [round(w, 2) for w in walls]}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", default=str(ROOT / "benchmarks" / "decide_cases.yaml"))
    ap.add_argument("--library", default=None, help="library (default: a fresh seed library)")
    ap.add_argument("--reasoner-config", default=None, help="reasoner YAML (default: embedded)")
    ap.add_argument("--runs", type=int, default=3, help="clasp decide runs to time")
    ap.add_argument("--no-cli", action="store_true", help="skip timing clasp decide")
    ap.add_argument("--tuned-only", action="store_true",
                    help="only the tuned cases (what to develop against; keep held-out unseen)")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        lib_dir = Path(args.library) if args.library else Path(tmp) / "lib"
        lib = SkillLibrary(lib_dir) if args.library else SkillLibrary.init(lib_dir)
        t0 = time.perf_counter()
        reasoner = make_reasoner(None if args.reasoner_config else "embedded",
                                 config_file=args.reasoner_config)
        if hasattr(reasoner, "load"):
            reasoner.load()
        load = time.perf_counter() - t0
        out = {"reasoner": reasoner.name, "load_seconds": round(load, 2),
               **run(Path(args.cases), lib, reasoner, args.tuned_only)}
        if not args.no_cli:
            out["clasp_decide_seconds"] = cli_seconds(lib_dir, args.runs, args.reasoner_config)
    print(json.dumps(out, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
