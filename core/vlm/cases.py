"""Run the decision test set (``benchmarks/decide_cases.yaml``) through a reasoner's ``match``.

``python -m core.vlm.cases [FILE] [--reasoner NAME]`` prints one JSON object: accuracy on the
tuned and the held-out sections (per batch) and the failures. At this level ``request_demo`` is a
``no_match``, ``compose`` a ``no_match`` followed by a valid composition proposal, and ``plan`` a
plan whose steps are judged one by one.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import yaml

from core.perception.types import DetectedObject, Observation
from core.vlm.reasoner import Reasoner, make_reasoner
from core.vlm.schema import SkillSchema
from core.vlm.writer import schema_for_action

__all__ = ["evaluate", "judge", "load_cases", "scene_observation", "seed_schemas"]

DEFAULT = Path(__file__).resolve().parents[2] / "benchmarks" / "decide_cases.yaml"


def seed_schemas() -> list[SkillSchema]:
    """The seed library's schemas: pick_and_place (apple -> plate), pick_and_pour (can -> box)."""
    return [
        schema_for_action("pick_and_place", ["apple", "plate"], "pick_and_place",
                          {"apple": "apple (0.075 x 0.075 x 0.075 m)",
                           "plate": "plate (0.258 x 0.258 x 0.024 m)"}),
        schema_for_action("pick_and_pour", ["potted_meat_can", "cracker_box"], "pick_and_pour",
                          {"potted_meat_can": "potted_meat_can (0.050 x 0.097 x 0.082 m)",
                           "cracker_box": "cracker_box (0.060 x 0.158 x 0.210 m)"}),
    ]


def scene_observation(scene: dict | list) -> Observation:
    """An observation from a scene file's data: ``{objects: [{label, position, size, ...}]}``."""
    objs = scene["objects"] if isinstance(scene, dict) else scene
    return Observation([DetectedObject.from_dict({"quaternion": [0, 0, 0, 1], **o})
                        for o in objs])


def load_cases(path: str | Path = DEFAULT) -> tuple[dict[str, Observation], list[dict]]:
    """(scenes by name, cases: tuned then held-out) from the YAML file."""
    data = yaml.safe_load(Path(path).read_text())
    scenes = {name: scene_observation(scene) for name, scene in data["scenes"].items()}
    cases = list(data.get("cases", [])) + list(data.get("heldout", []))
    for c in cases:
        if c["scene"] not in scenes:
            raise ValueError(f"{path}: case {c['command']!r} names unknown scene {c['scene']!r}")
    return scenes, cases


def judge(reasoner: Reasoner, case: dict, obs: Observation,
          skills: list[SkillSchema]) -> tuple[bool, dict]:
    """Whether the reasoner decides ``case`` as expected, and what it decided.

    A ``plan`` case lists one expectation per step (each judged on the step's own command); a
    compound command whose first step is a gap is a ``request_demo`` case.
    """
    r = reasoner.match(case["command"], obs, skills)
    return _judge(reasoner, case, r, obs, skills)


def _judge(reasoner: Reasoner, case: dict, r, obs: Observation,
           skills: list[SkillSchema]) -> tuple[bool, dict]:
    got = r.to_dict()
    expect = case["expect"]
    if expect == "plan":
        steps = case.get("steps", [])
        if r.kind != "plan" or len(r.steps) != len(steps):
            return False, got
        oks = [_judge(reasoner, {**sc, "command": st.command or case["command"]}, st, obs,
                      skills)[0] for sc, st in zip(steps, r.steps, strict=True)]
        return all(oks), got
    if r.kind == "plan" and expect == "request_demo":
        return _judge(reasoner, {**case, "command": r.steps[0].command or case["command"]},
                      r.steps[0], obs, skills)
    if expect == "match":
        ok = (r.kind == "match" and r.skill == case.get("skill")
              and (case.get("bindings") is None or r.bindings == case["bindings"]))
    elif expect == "request_demo":
        ok = r.kind == "no_match" and (case.get("missing") is None or r.missing == case["missing"])
        if ok:
            ok = reasoner.propose_composition(case["command"], obs, skills) is None
    elif expect == "compose":
        prop = reasoner.propose_composition(case["command"], obs, skills) \
            if r.kind == "no_match" else None
        got["proposal"] = prop.to_dict() if prop else None
        ok = prop is not None and (case.get("bindings") is None
                                   or sorted(prop.bindings.values())
                                   == sorted(case["bindings"].values()))
    else:
        ok = r.kind == {"clarify": "clarify", "reply": "reply", "match": "match"}.get(expect)
    return ok, got


def evaluate(reasoner: Reasoner, path: str | Path = DEFAULT) -> dict:
    """Accuracy per section plus the failures, as plain data."""
    scenes, cases = load_cases(path)
    skills = seed_schemas()
    tally = {"tuned": [0, 0], "heldout": [0, 0]}
    failures = []
    t0 = time.perf_counter()
    for c in cases:
        ok, got = judge(reasoner, c, scenes[c["scene"]], skills)
        sec = "tuned" if not c.get("heldout") else \
            ("heldout" if c.get("batch", 1) == 1 else f"heldout_{c['batch']}")
        tally.setdefault(sec, [0, 0])
        tally[sec][0] += ok
        tally[sec][1] += 1
        if not ok:
            failures.append({"command": c["command"], "scene": c["scene"], "expect": c["expect"],
                             "got": got, "section": sec})
    out = {sec: {"correct": k, "total": n, "accuracy": round(k / n, 4) if n else None}
           for sec, (k, n) in tally.items()}
    out["seconds_per_case"] = round((time.perf_counter() - t0) / max(len(cases), 1), 4)
    out["failures"] = failures
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("file", nargs="?", default=str(DEFAULT))
    ap.add_argument("--reasoner", default="embedded")
    args = ap.parse_args(argv)
    json.dump(evaluate(make_reasoner(args.reasoner), args.file), sys.stdout, indent=1)
    print()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
