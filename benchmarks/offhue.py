"""Vision on objects repainted flat in colours the workcell never shows them in.

Each case loads a workcell layout (``tabletop`` or ``ring_station``) with one seed, repaints one
object flat (every link, texture removed) in one colour and runs vision on the first camera.
Per object and per colour it counts ``found`` (a detection of the right label within 3 cm of the
truth) and ``wrong`` (a detection of another catalogue label there); ``unknown`` counts the times
it was reported as an unknown object. ``--appearance clean`` renders the flat catalogue colours
under the default light, ``randomized`` the workcell's randomized looks and lights (the repainted
object stays flat in its colour). Seeds are the dev split's (0..S-1).

``--distractors`` checks the other side: clutter scenes (four catalogue objects, three
distractors) with every distractor repainted flat in one colour, the catalogue objects' own
colours among them (a red ball must stay ``unknown``); it counts distractors given a catalogue
label (``labelled``) and reported ``unknown``. Prints one JSON object.

Usage: ``python benchmarks/offhue.py [--appearance clean|randomized] [--seeds 5]
[--objects apple,plate] [--colours green,navy] [--distractors]``
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from core.objects import OBJECTS, base_label

COLOURS: dict[str, tuple[float, float, float]] = {
    "green": (0.35, 0.65, 0.20),
    "yellow": (0.90, 0.80, 0.15),
    "dull_red": (0.70, 0.20, 0.15),
    "blue": (0.15, 0.25, 0.75),
    "black": (0.06, 0.06, 0.06),
    "grey": (0.50, 0.50, 0.50),
    "white": (0.95, 0.95, 0.95),
    "orange": (1.00, 0.50, 0.05),
    "pink": (0.95, 0.50, 0.75),
    "cyan": (0.10, 0.80, 0.85),
    "brown": (0.40, 0.25, 0.10),
    "olive": (0.45, 0.45, 0.10),
    "navy": (0.05, 0.08, 0.35),
    "lime": (0.60, 0.95, 0.20),
    "purple": (0.45, 0.15, 0.65),
}
"""Colours to repaint with (the first three are the issue's apple shades)."""
CATALOGUE_COLOURS = {label: tuple(m.rgba[:3]) for label, m in OBJECTS.items()}
"""The catalogue's own colours, to paint distractors with."""
SCENE_OF = {"apple": "tabletop", "plate": "tabletop", "potted_meat_can": "tabletop",
            "cracker_box": "tabletop", "master_chef_can": "tabletop",
            "bearing_ring": "ring_station", "ring_box": "ring_station",
            "measurement_station": "ring_station"}


def repaint(world, label: str, rgb) -> None:
    """Paint every link of an object flat in ``rgb`` (its texture removed)."""
    import pybullet as pb

    body = world.bodies[label]
    for link in range(-1, pb.getNumJoints(body, physicsClientId=world.client)):
        pb.changeVisualShape(body, link, rgbaColor=[*rgb, 1.0], textureUniqueId=-1,
                             physicsClientId=world.client)


def run_case(label: str, colour: str, seed: int, appearance: str) -> dict:
    """One scene: the object's outcome (found / wrong label / unknown / missed)."""
    from core.evaluation.trials import perceive
    from core.robot.scenes import make_scene
    from core.robot.world import World

    with World(seed=seed, appearance=appearance) as w:
        w.load_scene(make_scene(SCENE_OF[label], seed=seed))
        repaint(w, label, COLOURS[colour])
        truth = np.asarray(w.object_pose(label)[0])
        obs = perceive(w, "vision", 1)
    near = sorted(((float(np.linalg.norm(d.position - truth)), d.label)
                   for d in obs.objects), key=lambda t: t[0])
    near = [(d, lb) for d, lb in near if d < 0.05]
    right = any(base_label(lb) == label and d < 0.03 for d, lb in near)
    other = near[0][1] if near else None
    return {"found": right, "as": None if other is None else other.rstrip("_0123456789")}


def run_distractors(colour: str, seed: int, appearance: str) -> dict:
    """One clutter scene with its distractors repainted: how they were reported."""
    import pybullet as pb

    from core.evaluation.trials import perceive
    from core.robot.clutter import make_clutter
    from core.robot.world import World

    rgb = COLOURS.get(colour) or CATALOGUE_COLOURS[colour]
    with World(seed=seed, appearance=appearance) as w:
        w.load_scene(make_clutter(seed, n=7, distractors=3))
        for body in w.distractors.values():
            for link in range(-1, pb.getNumJoints(body, physicsClientId=w.client)):
                pb.changeVisualShape(body, link, rgbaColor=[*rgb, 1.0], textureUniqueId=-1,
                                     physicsClientId=w.client)
        truth = [np.asarray(d["position"]) for d in w.distractors_truth()]
        obs = perceive(w, "vision", 1)
    out = {"distractors": len(truth), "labelled": 0, "unknown": 0}
    for t in truth:
        near = [d for d in obs.objects if np.linalg.norm(d.position - t) < 0.05]
        if any(d.label.startswith("unknown") for d in near):
            out["unknown"] += 1
        elif near:
            out["labelled"] += 1
    return out


def distractor_report(args) -> dict:
    colours = [*CATALOGUE_COLOURS, *args.colours.split(",")]
    per = {}
    for colour in colours:
        rows = [run_distractors(colour, s, args.appearance) for s in range(args.seeds)]
        per[colour] = {k: sum(r[k] for r in rows) for k in rows[0]}
        print(colour, per[colour], file=sys.stderr, flush=True)
    return {k: sum(v[k] for v in per.values()) for k in ("distractors", "labelled", "unknown")} | {
        "per_colour": per}


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--appearance", choices=("clean", "randomized"), default="clean")
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--objects", default=",".join(OBJECTS))
    ap.add_argument("--colours", default=",".join(COLOURS))
    ap.add_argument("--distractors", action="store_true",
                    help="repaint the distractors of clutter scenes instead")
    args = ap.parse_args(argv)
    if args.distractors:
        t0 = time.perf_counter()
        report = {"appearance": args.appearance, "seeds": args.seeds, **distractor_report(args),
                  "wall_time_s": round(time.perf_counter() - t0, 1)}
        print(json.dumps(report))
        return report
    objects, colours = args.objects.split(","), args.colours.split(",")
    t0 = time.perf_counter()
    per: dict = {}
    for label in objects:
        for colour in colours:
            rows = [run_case(label, colour, s, args.appearance) for s in range(args.seeds)]
            per.setdefault(label, {})[colour] = {
                "found": sum(r["found"] for r in rows),
                "wrong": sum(not r["found"] and r["as"] not in (None, "unknown") for r in rows),
                "unknown": sum(not r["found"] and r["as"] == "unknown" for r in rows)}
            print(label, colour, per[label][colour], file=sys.stderr, flush=True)
    cases = len(objects) * len(colours) * args.seeds
    found = sum(v["found"] for o in per.values() for v in o.values())
    wrong = sum(v["wrong"] for o in per.values() for v in o.values())
    report = {"appearance": args.appearance, "seeds": args.seeds, "cases": cases,
              "found": found, "wrong": wrong,
              "per_object": {k: {"found": sum(v["found"] for v in o.values()),
                                 "wrong": sum(v["wrong"] for v in o.values()),
                                 "of": len(o) * args.seeds} for k, o in per.items()},
              "per_colour": per, "wall_time_s": round(time.perf_counter() - t0, 1)}
    print(json.dumps(report))
    return report


if __name__ == "__main__":
    main()
