"""Vision accuracy against the simulator's ground truth, with one and with two cameras.

For every seed, the randomized ``tabletop`` and ``ring_station`` scenes are loaded in a World, both
default cameras render once, and vision runs on the first camera alone and on both. Detections are
matched to the truth per label (Hungarian on x-y distance, gated at 5 cm). An object is counted as
``occluded`` in a configuration when less than half of its camera-facing model is visible from
its best camera at the true pose; recall is reported for unoccluded and occluded objects apart.
Orientation errors are taken modulo each object's symmetry.

The same frames are also evaluated with simulated sensor noise (Gaussian depth noise of
``--depth-noise`` m at 1 m growing with depth squared, colour noise of ``--rgb-noise`` levels),
under ``noisy``.

A separate occlusion set (as many seeds) puts the apple behind the cracker box, seen from the side
camera, and reports per visibility bin how often the apple is reported and how well (``occlusion``).

Prints one JSON object: ``{"seeds", "scenes", "one_camera": {...}, "two_cameras": {...},
"noisy": {"depth_noise_at_1m_m", "rgb_noise", "one_camera", "two_cameras"}, "occlusion": {...}}``.

Usage: ``python benchmarks/perception.py [--seeds 50] [--workers 2] [--depth-noise 0.002]``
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

from core.objects import base_label, model_for
from core.perception.cameras import default_cameras
from core.perception.fitting import verify
from core.perception.vision import detect

SCENES = ("tabletop", "ring_station")
GATE = 0.05
OCCLUDED_BELOW = 0.5


def _rotation(q) -> np.ndarray:
    x, y, z, w = np.asarray(q, dtype=float) / np.linalg.norm(q)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def rotation_error_deg(q_est, q_true, symmetry: str) -> float:
    """Angle between two orientations modulo the object's symmetry (degrees)."""
    Re, Rt = _rotation(q_est), _rotation(q_true)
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


def _yaw(q) -> float:
    x, y, z, w = q
    return float(np.arctan2(2 * (x * y + z * w), 1 - 2 * (y * y + z * z)))


def _match(dets, truth, visible) -> list[dict]:
    """One record per truth object (matched detection errors or a miss) plus false positives."""
    rows = []
    used = set()
    for label in sorted({base_label(t["label"]) for t in truth}):
        ts = [t for t in truth if base_label(t["label"]) == label]
        ds = [(i, d) for i, d in enumerate(dets) if base_label(d.label) == label]
        cost = np.array([[np.linalg.norm(d.position[:2] - np.asarray(t["position"][:2]))
                          for _, d in ds] for t in ts]).reshape(len(ts), len(ds))
        pairs = dict(zip(*linear_sum_assignment(cost), strict=True)) if ds else {}
        sym = model_for(label).symmetry
        for ti, t in enumerate(ts):
            row = {"label": label, "occluded": visible[t["label"]] < OCCLUDED_BELOW,
                   "visibility": round(visible[t["label"]], 3), "found": False}
            di = pairs.get(ti)
            if di is not None and cost[ti, di] < GATE:
                i, d = ds[di]
                used.add(i)
                row.update(found=True, confidence=d.confidence,
                           pos_err_mm=1000 * float(np.linalg.norm(d.position - t["position"])),
                           rot_err_deg=rotation_error_deg(d.quaternion, t["quaternion"], sym))
            rows.append(row)
    fps = [d.label for i, d in enumerate(dets) if i not in used]
    return rows + [{"label": base_label(f), "false_positive": True} for f in fps]


def run_one(task: tuple[str, int, float, float]) -> dict:
    """Load one randomized scene, render both cameras, run vision with one and two cameras."""
    from core.robot.scenes import make_scene
    from core.robot.world import World

    scene, seed, depth_noise, rgb_noise = task
    with World(seed=seed) as world:
        world.load_scene(make_scene(scene, seed))
        truth = world.objects_truth()
        images = [c.render(world.client) for c in default_cameras(2)]
        rng = np.random.default_rng(seed)
        noisy = [c.render(world.client, rng)
                 for c in default_cameras(2, depth_noise=depth_noise, rgb_noise=rgb_noise)]
    out = {}
    configs = (("one_camera", images[:1]), ("two_cameras", images),
               ("noisy_one_camera", noisy[:1]), ("noisy_two_cameras", noisy))
    for key, ims in configs:
        depths = [im.depth for im in ims]
        visible = {}
        for t in truth:
            vis = [verify(t["label"], np.asarray(t["position"]), _yaw(t["quaternion"]), [dd],
                          [im.camera]).visibility for dd, im in zip(depths, ims, strict=True)]
            visible[t["label"]] = max(vis)
        t0 = time.perf_counter()
        dets = detect(ims)
        out[key] = {"rows": _match(dets, truth, visible), "time": time.perf_counter() - t0}
    return out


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


def run_occlusion(seed: int) -> dict:
    """Vision with one and two cameras on one occlusion scene; the apple's visibility and fate."""
    from core.robot.world import World

    with World(seed=seed) as world:
        world.load_scene(occlusion_scene(seed))
        truth = world.objects_truth()
        images = [c.render(world.client) for c in default_cameras(2)]
    out = {}
    for key, ims in (("one_camera", images[:1]), ("two_cameras", images)):
        visible = {t["label"]: max(
            verify(t["label"], np.asarray(t["position"]), _yaw(t["quaternion"]), [im.depth],
                   [im.camera]).visibility for im in ims) for t in truth}
        out[key] = _match(detect(ims), truth, visible)
    return out


def _occlusion_summary(rows: list[dict]) -> dict:
    apples = [r for r in rows if r["label"] == "apple" and "false_positive" not in r]
    fps = [r for r in rows if "false_positive" in r]
    out = {"cases": len(apples), "false_positives": len(fps)}
    bins = (("hidden", 0.0, 0.05), ("partly_visible", 0.05, OCCLUDED_BELOW),
            ("visible", OCCLUDED_BELOW, 1.01))
    for name, lo, hi in bins:
        mine = [r for r in apples if lo <= r["visibility"] < hi]
        hit = [r for r in mine if r["found"]]
        errs = [r["pos_err_mm"] for r in hit]
        out[name] = {
            "count": len(mine),
            "reported": len(hit),
            "pos_err_median_mm": round(float(np.median(errs)), 3) if errs else None,
            "pos_err_max_mm": round(float(np.max(errs)), 3) if errs else None,
        }
    return out


def _summary(rows: list[dict], times: list[float]) -> dict:
    objs = [r for r in rows if "false_positive" not in r]
    fps = [r for r in rows if "false_positive" in r]
    found = [r for r in objs if r["found"]]
    clear = [r for r in objs if not r["occluded"]]
    hidden = [r for r in objs if r["occluded"]]

    def q(vals, p):
        return round(float(np.percentile(vals, p)), 3) if vals else None

    pos = [r["pos_err_mm"] for r in found]
    rot = [r["rot_err_deg"] for r in found]
    per = {}
    for label in sorted({r["label"] for r in objs}):
        mine = [r for r in objs if r["label"] == label]
        hit = [r for r in mine if r["found"]]
        per[label] = {
            "n": len(mine),
            "occluded": sum(r["occluded"] for r in mine),
            "recall": round(len(hit) / len(mine), 4),
            "recall_unoccluded": round(sum(r["found"] for r in mine if not r["occluded"])
                                       / max(1, sum(not r["occluded"] for r in mine)), 4),
            "pos_err_median_mm": q([r["pos_err_mm"] for r in hit], 50),
            "pos_err_p95_mm": q([r["pos_err_mm"] for r in hit], 95),
            "rot_err_median_deg": q([r["rot_err_deg"] for r in hit], 50),
            "false_positives": sum(1 for r in fps if r["label"] == label),
        }
    return {
        "objects": len(objs),
        "occluded": len(hidden),
        "recall": round(len(found) / max(1, len(objs)), 4),
        "recall_unoccluded": round(sum(r["found"] for r in clear) / max(1, len(clear)), 4),
        "recall_occluded": round(sum(r["found"] for r in hidden) / max(1, len(hidden)), 4)
        if hidden else None,
        "precision": round(len(found) / max(1, len(found) + len(fps)), 4),
        "false_positives": len(fps),
        "pos_err_median_mm": q(pos, 50),
        "pos_err_p95_mm": q(pos, 95),
        "pos_err_max_mm": q(pos, 100),
        "rot_err_median_deg": q(rot, 50),
        "rot_err_p95_deg": q(rot, 95),
        "detect_time_median_s": q(times, 50),
        "per_object": per,
    }


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=50, help="seeds per scene (default 50)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--depth-noise", type=float, default=0.002, help="depth std at 1 m (m)")
    ap.add_argument("--rgb-noise", type=float, default=4.0, help="colour std (levels)")
    args = ap.parse_args(argv)
    tasks = [(s, k, args.depth_noise, args.rgb_noise) for s in SCENES for k in range(args.seeds)]
    t0 = time.perf_counter()
    with Pool(args.workers) as pool:
        results = pool.map(run_one, tasks, chunksize=1)
        occlusion = pool.map(run_occlusion, range(args.seeds), chunksize=1)
    report = {"seeds": args.seeds, "scenes": list(SCENES)}

    def summary(key: str) -> dict:
        rows = [r for res in results for r in res[key]["rows"]]
        return _summary(rows, [res[key]["time"] for res in results])

    report["one_camera"] = summary("one_camera")
    report["two_cameras"] = summary("two_cameras")
    report["noisy"] = {"depth_noise_at_1m_m": args.depth_noise, "rgb_noise": args.rgb_noise,
                       "one_camera": summary("noisy_one_camera"),
                       "two_cameras": summary("noisy_two_cameras")}
    report["occlusion"] = {
        "scene": "cracker box broadside to the side camera, apple behind it at random",
        "visibility_bins": "hidden < 0.05 <= partly_visible < 0.5 <= visible (best camera)",
        **{key: _occlusion_summary([r for res in occlusion for r in res[key]])
           for key in ("one_camera", "two_cameras")},
    }
    report["wall_time_s"] = round(time.perf_counter() - t0, 1)
    print(json.dumps(report))
    return report


if __name__ == "__main__":
    main()
