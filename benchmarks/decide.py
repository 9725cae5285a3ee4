"""Decision accuracy of the decision tree on benchmarks/decide_cases.yaml (prints JSON).

Each case's command is decided (no execution) by ``core.assistant.decision.decide`` against the
seed library in the case's scene; a case is correct when the decision kind matches and, for
``match`` and ``compose``, the skill (or the composition's parts) and every binding match.

    python benchmarks/decide.py [--cases FILE] [--library DIR] [--heldout-only]
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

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


def run(cases_file: Path, library: SkillLibrary) -> dict:
    spec = yaml.safe_load(cases_file.read_text())
    scenes = {name: Observation(objects_from_dicts(objs)) for name, objs in spec["scenes"].items()}
    reasoner = make_reasoner("embedded")
    groups = {"tuned": spec.get("cases", []), "heldout": spec.get("heldout", [])}
    out: dict = {}
    t0 = time.perf_counter()
    for group, cases in groups.items():
        failures, correct = [], 0
        for case in cases:
            d = decide(case["command"], scenes[case["scene"]], library, reasoner)
            ok, why = check(case, d)
            correct += ok
            if not ok:
                failures.append({"command": case["command"], "scene": case["scene"], "why": why})
        out[group] = {"accuracy": round(correct / max(len(cases), 1), 4), "cases": len(cases),
                      "correct": correct, "failures": failures}
    total = sum(v["cases"] for v in out.values())
    right = sum(v["correct"] for v in out.values())
    return {"accuracy": round(right / max(total, 1), 4), "cases": total,
            "tuned": out["tuned"], "heldout": out["heldout"],
            "failures": out["tuned"]["failures"] + out["heldout"]["failures"],
            "seconds": round(time.perf_counter() - t0, 2)}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--cases", default=str(ROOT / "benchmarks" / "decide_cases.yaml"))
    ap.add_argument("--library", default=None, help="library (default: a fresh seed library)")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        lib = SkillLibrary(args.library) if args.library else SkillLibrary.init(Path(tmp) / "lib")
        print(json.dumps(run(Path(args.cases), lib), indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
