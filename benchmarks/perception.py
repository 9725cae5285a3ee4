"""Vision accuracy against the simulator's ground truth, per condition, one and two cameras.

Conditions (each scene rendered once by both default cameras; vision runs on the first camera
alone and on both):

``layouts``  the randomized ``tabletop`` and ``ring_station`` scenes (always);
``clutter``  ``--clutter N``: N objects (catalogue objects and distractors the catalogue does not
             know) packed with 1 cm gaps, the arm bent over the table into the view
             (:func:`core.robot.clutter.make_clutter`);
``lying``    ``--lying``: six objects, every box on a face and every can on its side, one
             distractor;
``occlusion`` the apple behind the cracker box, per visibility bin (``--occlusion``).

``--randomize`` renders every condition with the randomized appearance (shades, textures, lights,
camera calibration error, structured-light depth noise and colour noise, drawn per scene seed);
without it the flat catalogue colours and exact cameras of ``clean``. ``--split dev`` uses seeds
0..S-1 (tuning), ``--split test`` seeds 5000.. (reported figures).

Detections are matched to the truth (catalogue objects and distractors) by the Hungarian method on
the 3-D distance of the box centres, gated at 5 cm, a label mismatch costing 3 cm more. Per
condition: ``recall`` (catalogue objects found with their label), ``precision`` (catalogue-labelled
detections that are right), ``label_accuracy`` (of the catalogue objects something was found at,
the share labelled right), position error median / p95 (mm) and rotation error median (deg, modulo
symmetry) of the right ones, ``unknown_false_labels`` (distractors given a catalogue label),
``unknown_recall`` (distractors reported ``unknown``), recall of unoccluded and occluded objects
(less than half of the camera-facing model visible from the best camera), and the median detection
time (wall clock and CPU). Prints one JSON object.

Usage: ``python benchmarks/perception.py [--seeds 50] [--split dev|test] [--randomize]
[--clutter 8] [--lying] [--occlusion] [--workers 1]``
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from multiprocessing import Pool
from pathlib import Path

import numpy as np
from scipy.optimize import linear_sum_assignment

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from core.objects import OBJECTS, base_label, model_for
from core.perception.cameras import default_cameras
from core.perception.fitting import quat_to_rot, verify
from core.perception.selffilter import arm_model
from core.perception.vision import detect

LAYOUTS = ("tabletop", "ring_station")
GATE = 0.05
LABEL_COST = 0.03
OCCLUDED_BELOW = 0.5
SPLITS = {"dev": 0, "test": 5000}


def rotation_error_deg(q_est, q_true, symmetry: str) -> float:
    """Angle between two orientations modulo the object's symmetry (degrees)."""
    Re, Rt = quat_to_rot(q_est), quat_to_rot(q_true)
    if symmetry == "full":
        return 0.0
    if symmetry == "z":
        return float(np.degrees(np.arccos(np.clip(Re[:, 2] @ Rt[:, 2], -1, 1))))
    n = {"z2": 2, "z4": 4}.get(symmetry, 1)
    best = np.inf
    for k in range(n):
        a = 2 * np.pi * k / n
        Rz = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])
        c = (np.trace(Re.T @ Rt @ Rz) - 1) / 2
        best = min(best, float(np.degrees(np.arccos(np.clip(c, -1, 1)))))
    return best


def _base(label: str) -> str:
    """A detection's label without its instance suffix (``unknown_2`` -> ``unknown``)."""
    head, sep, tail = label.rpartition("_")
    return head if sep and tail.isdigit() and head == "unknown" else base_label(label)


def match(dets, truth: list[dict], distractors: list[dict], visible: dict) -> list[dict]:
    """One row per truth body (catalogue object or distractor) and per unmatched detection."""
    bodies = [("object", t["label"], t) for t in truth] + [("distractor", d["name"], d)
                                                          for d in distractors]
    cost = np.full((len(bodies), len(dets)), 1e3)
    for i, (kind, name, t) in enumerate(bodies):
        for j, d in enumerate(dets):
            dist = float(np.linalg.norm(d.position - np.asarray(t["position"])))
            same = kind == "object" and _base(d.label) == base_label(name)
            cost[i, j] = dist + (0.0 if same else LABEL_COST)
    pairs = {}
    if len(bodies) and len(dets):
        rows, cols = linear_sum_assignment(cost)
        pairs = {r: c for r, c in zip(rows, cols, strict=True) if cost[r, c] < GATE + LABEL_COST}
    used = set(pairs.values())
    out = []
    for i, (kind, name, t) in enumerate(bodies):
        row = {"kind": kind, "label": base_label(name) if kind == "object" else name,
               "found": False, "detected_as": None}
        if kind == "object":
            row["visibility"] = round(visible.get(name, 1.0), 3)
            row["occluded"] = visible.get(name, 1.0) < OCCLUDED_BELOW
        j = pairs.get(i)
        if j is not None:
            d = dets[j]
            dist = float(np.linalg.norm(d.position - np.asarray(t["position"])))
            row["detected_as"] = _base(d.label)
            if kind == "object" and _base(d.label) == base_label(name) and dist < GATE:
                row.update(found=True, confidence=round(d.confidence, 3),
                           pos_err_mm=1000 * dist,
                           rot_err_deg=rotation_error_deg(d.quaternion, t["quaternion"],
                                                          model_for(name).symmetry))
        out.append(row)
    out += [{"kind": "spurious", "label": _base(d.label)}
            for j, d in enumerate(dets) if j not in used]
    return out


def scene_for(condition: str, name: str, seed: int, n: int):
    from core.robot.clutter import make_clutter
    from core.robot.scenes import make_scene

    if condition == "layouts":
        return make_scene(name, seed)
    if condition == "clutter":
        return make_clutter(seed, n=n, arm=True)
    if condition == "lying":
        return make_clutter(seed, n=6, distractors=1, lying=True)
    return occlusion_scene(seed)


def occlusion_scene(seed: int):
    """The cracker box roughly broadside to the side camera, the apple somewhere behind it."""
    from core.robot.scenes import ObjectPlacement, SceneSpec

    rng = np.random.default_rng(10_000 + seed)
    eye = np.asarray(default_cameras(1)[0].eye)
    box = np.array([rng.uniform(0.44, 0.60), rng.uniform(-0.20, -0.02)])
    view = (box - eye[:2]) / np.linalg.norm(box - eye[:2])
    side = np.array([-view[1], view[0]])
    yaw = float(np.arctan2(view[1], view[0]) + rng.uniform(-0.15, 0.15))  # long side across
    behind = 0.03 + 0.0375 + rng.uniform(0.015, 0.16)
    apple = box + behind * view + rng.uniform(-0.07, 0.07) * side
    return SceneSpec("occlusion", [ObjectPlacement("cracker_box", box, yaw),
                                   ObjectPlacement("apple", apple)], seed=seed)


def run_one(task: tuple) -> dict | None:
    """Load one scene, render both cameras, run vision with one and two cameras."""
    from core.robot.world import World

    condition, name, seed, n, appearance = task
    try:
        spec = scene_for(condition, name, seed, n)
    except RuntimeError:
        return None  # a seed whose objects do not fit in their regions
    out: dict = {"condition": condition, "scene": name, "seed": seed}
    with World(seed=seed, appearance=appearance) as world:
        world.load_scene(spec)
        truth = world.objects_truth()
        distractors = world.distractors_truth()
        cams = default_cameras(2)
        images = []
        for cam in cams:
            rgb, depth = world.render(cam)
            images.append(cam.sense(rgb, depth))
        arm = arm_model(world)
    for key, ims in (("one_camera", images[:1]), ("two_cameras", images)):
        visible = {t["label"]: max(
            verify(t["label"], np.asarray(t["position"]), t["quaternion"], [im.depth],
                   [im.camera]).visibility for im in ims) for t in truth}
        t0, c0 = time.perf_counter(), time.process_time()
        dets = detect(ims, arm=arm)
        out[key] = {"rows": match(dets, truth, distractors, visible),
                    "time": time.perf_counter() - t0, "cpu": time.process_time() - c0}
    return out


def _q(vals, p):
    return round(float(np.percentile(vals, p)), 3) if len(vals) else None


def summary(rows: list[dict], times: list[float], cpu: list[float] | None = None) -> dict:
    """The figures of one condition and camera configuration."""
    objs = [r for r in rows if r["kind"] == "object"]
    dis = [r for r in rows if r["kind"] == "distractor"]
    spurious = [r for r in rows if r["kind"] == "spurious"]
    found = [r for r in objs if r["found"]]
    seen = [r for r in objs if r["detected_as"] is not None]
    wrong = [r for r in objs if r["detected_as"] not in (None, "unknown") and not r["found"]]
    catalogue_dets = (len(found) + len(wrong) + sum(r["detected_as"] in OBJECTS for r in dis)
                      + sum(r["label"] in OBJECTS for r in spurious))
    clear = [r for r in objs if not r["occluded"]]
    hidden = [r for r in objs if r["occluded"]]
    pos = [r["pos_err_mm"] for r in found]
    rot = [r["rot_err_deg"] for r in found]
    per = {}
    for label in sorted({r["label"] for r in objs}):
        mine = [r for r in objs if r["label"] == label]
        hit = [r for r in mine if r["found"]]
        per[label] = {"n": len(mine), "recall": round(len(hit) / len(mine), 4),
                      "pos_err_median_mm": _q([r["pos_err_mm"] for r in hit], 50),
                      "rot_err_median_deg": _q([r["rot_err_deg"] for r in hit], 50)}
    return {
        "objects": len(objs),
        "occluded": len(hidden),
        "recall": round(len(found) / max(1, len(objs)), 4),
        "recall_unoccluded": round(sum(r["found"] for r in clear) / max(1, len(clear)), 4),
        "recall_occluded": (round(sum(r["found"] for r in hidden) / len(hidden), 4)
                            if hidden else None),
        "precision": round(len(found) / max(1, catalogue_dets), 4),
        "label_accuracy": round(len(found) / max(1, len(seen)), 4),
        "false_positives": catalogue_dets - len(found),
        "pos_err_median_mm": _q(pos, 50),
        "pos_err_p95_mm": _q(pos, 95),
        "pos_err_max_mm": _q(pos, 100),
        "rot_err_median_deg": _q(rot, 50),
        "rot_err_p95_deg": _q(rot, 95),
        "distractors": len(dis),
        "unknown_false_labels": sum(r["detected_as"] in OBJECTS for r in dis),
        "unknown_recall": (round(sum(r["detected_as"] == "unknown" for r in dis) / len(dis), 4)
                           if dis else None),
        "spurious_unknown": sum(r["label"] == "unknown" for r in spurious),
        "detect_time_median_s": _q(times, 50),
        "detect_cpu_median_s": _q(cpu or [], 50),
        "per_object": per,
    }


def _occlusion_summary(rows: list[dict]) -> dict:
    apples = [r for r in rows if r["kind"] == "object" and r["label"] == "apple"]
    out = {"cases": len(apples), "false_positives": sum(r["kind"] == "spurious" for r in rows)}
    bins = (("hidden", 0.0, 0.05), ("partly_visible", 0.05, OCCLUDED_BELOW),
            ("visible", OCCLUDED_BELOW, 1.01))
    for name, lo, hi in bins:
        mine = [r for r in apples if lo <= r["visibility"] < hi]
        errs = [r["pos_err_mm"] for r in mine if r["found"]]
        out[name] = {"count": len(mine), "reported": len(errs),
                     "pos_err_median_mm": _q(errs, 50), "pos_err_max_mm": _q(errs, 100)}
    return out


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=50, help="seeds per scene (default 50)")
    ap.add_argument("--split", choices=sorted(SPLITS), default="dev")
    ap.add_argument("--randomize", action="store_true", help="randomized appearance and noise")
    ap.add_argument("--clutter", type=int, default=0, metavar="N", help="add clutter of N")
    ap.add_argument("--lying", action="store_true", help="add objects lying down")
    ap.add_argument("--occlusion", action="store_true", help="add the apple-behind-box set")
    ap.add_argument("--no-layouts", action="store_true", help="skip the workcell layouts")
    ap.add_argument("--workers", type=int, default=1)
    args = ap.parse_args(argv)
    appearance = "randomized" if args.randomize else "clean"
    seeds = [SPLITS[args.split] + k for k in range(args.seeds)]
    tasks = []
    if not args.no_layouts:
        tasks += [("layouts", s, k, 0, appearance) for s in LAYOUTS for k in seeds]
    if args.clutter:
        tasks += [("clutter", f"clutter{args.clutter}", k, args.clutter, appearance)
                  for k in seeds]
    if args.lying:
        tasks += [("lying", "lying", k, 6, appearance) for k in seeds]
    if args.occlusion:
        tasks += [("occlusion", "occlusion", k, 2, appearance) for k in seeds]
    t0 = time.perf_counter()
    if args.workers > 1:
        with Pool(args.workers) as pool:
            results = pool.map(run_one, tasks, chunksize=1)
    else:
        results = [run_one(t) for t in tasks]
    skipped = [t[1:3] for t, r in zip(tasks, results, strict=True) if r is None]
    results = [r for r in results if r is not None]
    report: dict = {"split": args.split, "seeds": args.seeds, "appearance": appearance,
                    "skipped_scenes": [list(s) for s in skipped]}
    for cond in dict.fromkeys(t[0] for t in tasks):
        mine = [r for r in results if r["condition"] == cond]
        if cond == "occlusion":
            report[cond] = {key: _occlusion_summary([row for r in mine for row in r[key]["rows"]])
                            for key in ("one_camera", "two_cameras")}
            continue
        report[cond] = {"scenes": len(mine), **{
            key: summary([row for r in mine for row in r[key]["rows"]],
                         [r[key]["time"] for r in mine], [r[key]["cpu"] for r in mine])
            for key in ("one_camera", "two_cameras")}}
    report["wall_time_s"] = round(time.perf_counter() - t0, 1)
    print(json.dumps(report))
    return report


if __name__ == "__main__":
    main()
