"""Synthetic training data and training of the cluster classifier.

``python -m core.perception.train`` regenerates both.

The paper's recipe in the workcell: domain-randomized renders of the catalogue objects
(:meth:`core.robot.appearance.Appearance.training`: wider shades and hue shifts than the scenes,
looks in any colour and without texture, random lights, calibration error and sensor noise, and a
quarter of the scenes rendered as ``clean`` is but in flat looks of any colour), in
random scenes (clutter with distractors, objects lying down, the arm in view, the workcell's own
layouts, objects stacked on others) and look-alike scenes (distractors shaped nearly like catalogue
objects: :func:`lookalike_scene`), seen by the two cameras moved a few centimetres from their
calibrated places. Each frame goes through the same segmentation as at run time
(:func:`~core.perception.segmentation.segment`); a cluster's class is the body most of its pixels
belong to in PyBullet's segmentation mask (used here only, to label the data): a catalogue label,
``unknown`` for a distractor, ``background`` for the arm, the particles or nothing. A cluster of
several bodies (an apple on the plate) also gives each body's part as a sample of its own, as
the explain-away step of :mod:`~core.perception.vision` leaves it.

The small CNN of :mod:`core.perception.classifier` is trained on the crops and features with torch
(one thread, a few minutes; crops mirrored, and their colours shuffled, scaled and washed out:
:func:`colour_mixing`) and written as plain arrays to ``core/perception/weights/
classifier.npz``. Training seeds start at :data:`SEED_BASE`, far from every benchmark seed.

Usage::

    python -m core.perception.train [--scenes 900] [--lookalike-scenes 250] [--epochs 30]
                                    [--data out/perception/data.npz]
                                    [--weights core/perception/weights/classifier.npz]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

from core.objects import OBJECTS, model_for
from core.perception.cameras import Camera, default_cameras
from core.perception.classifier import BACKGROUND, LAYERS, UNKNOWN, WEIGHTS, Classifier
from core.perception.features import cluster_features
from core.perception.segmentation import MIN_PIXELS, Cluster, segment
from core.perception.selffilter import arm_model

__all__ = ["CLASSES", "LOOKALIKE_BASE", "SEED_BASE", "colour_mixing", "generate",
           "lookalike_scene", "main", "scene_for", "train"]

SEED_BASE = 1_000_000
"""Training scenes use seeds from here on (benchmarks use small seeds)."""
LOOKALIKE_BASE = 2_000_000
"""Seeds of the look-alike scenes (:func:`lookalike_scene`)."""
LOOKALIKES = ["ball", "ball", "cereal_box", "toy_block", "book", "tape_roll", "cup", "mug"]
"""Distractors drawn in look-alike scenes: shapes near a catalogue object's (the ball near the
apple, drawn twice as often, the cereal box near the cracker box, the tape roll near the ring)."""
CLASSES = [*OBJECTS, UNKNOWN, BACKGROUND]
DATA = Path("out/perception/data.npz")
CROP_SCALE = 85.0
"""Crops are stored as uint8: value * CROP_SCALE (crop values lie in [0, 3])."""


def scene_for(seed: int):
    """A random training scene (clutter, a workcell layout, stacked objects, a sparse table)."""
    from core.robot.clutter import make_clutter
    from core.robot.scenes import ObjectPlacement, make_scene

    rng = np.random.default_rng([seed, 7])
    kind = rng.choice(["clutter", "layout", "stacked", "sparse"], p=[0.45, 0.15, 0.2, 0.2])
    if kind == "layout":
        try:
            return make_scene(str(rng.choice(["tabletop", "ring_station"])), seed)
        except RuntimeError:
            kind = "clutter"
    if kind == "sparse":
        return make_clutter(seed, n=int(rng.integers(1, 4)), distractors=int(rng.integers(0, 2)),
                            lying=rng.uniform() < 0.4, arm=rng.uniform() < 0.3)
    if kind == "clutter":
        return make_clutter(seed, n=int(rng.integers(4, 11)),
                            distractors=int(rng.integers(0, 4)), lying=rng.uniform() < 0.5,
                            arm=rng.uniform() < 0.4, lying_fraction=0.6)
    spec = make_clutter(seed, n=int(rng.integers(3, 7)), distractors=int(rng.integers(0, 2)),
                        catalogue=["plate", "measurement_station", "cracker_box", "ring_box",
                                   "potted_meat_can", "master_chef_can"], arm=rng.uniform() < 0.3)
    labels = spec.labels()
    if "plate" in labels:  # an apple (or a can) on the plate
        plate = spec.get("plate")
        top = plate.position[2] + model_for("plate").size[2] / 2
        off = rng.uniform(-0.05, 0.05, 2)
        what = "apple" if rng.uniform() < 0.7 else "potted_meat_can"
        if what not in labels:
            spec.objects.append(ObjectPlacement(
                what, [*(plate.position[:2] + off), top + model_for(what).size[2] / 2 + 0.001],
                float(rng.uniform(-np.pi, np.pi))))
    if "measurement_station" in labels and "bearing_ring" not in spec.labels():
        st = spec.get("measurement_station")
        z = model_for("measurement_station").params["base_height"]
        spec.objects.append(ObjectPlacement(
            "bearing_ring", [*st.position[:2], z + model_for("bearing_ring").size[2] / 2 + 0.001]))
    return spec


def lookalike_scene(seed: int):
    """A scene of catalogue objects beside distractors of similar shapes (:data:`LOOKALIKES`):
    with hue no cue, size and shape must tell a ball from the apple."""
    from core.robot.clutter import make_clutter

    rng = np.random.default_rng([seed, 13])
    return make_clutter(seed, n=int(rng.integers(4, 8)), distractors=int(rng.integers(2, 4)),
                        lying=rng.uniform() < 0.3, arm=rng.uniform() < 0.2, lying_fraction=0.5,
                        distractor_pool=LOOKALIKES)


def _cameras(rng: np.random.Generator) -> list[Camera]:
    """The two default cameras, each moved up to 5 cm and aimed up to 5 cm off."""
    out = []
    for cam in default_cameras(2):
        eye = np.asarray(cam.eye) + rng.uniform(-0.05, 0.05, 3)
        target = np.asarray(cam.target) + rng.uniform(-0.05, 0.05, 3)
        out.append(Camera(cam.name, tuple(eye), tuple(target), fov_deg=cam.fov_deg))
    return out


def _classes_of(world) -> dict[int, str]:
    out = {b: model_for(lb).label for lb, b in world.bodies.items()}
    out.update({b: UNKNOWN for b in world.distractors.values()})
    return out


def scene_samples(seed: int) -> dict[str, np.ndarray]:
    """Crops, features and classes of every cluster of one training scene (both cameras)."""
    from core.robot.appearance import Appearance
    from core.robot.world import World

    rng = np.random.default_rng([seed, 11])
    spec = lookalike_scene(seed) if seed >= LOOKALIKE_BASE else scene_for(seed)
    crops, feats, labels, purity = [], [], [], []
    with World(seed=seed, appearance=Appearance.training()) as world:
        world.load_scene(spec, settle=0.1)
        classes = _classes_of(world)
        images, segs = [], []
        for cam in _cameras(rng):
            rgb, depth, seg = world.render(cam, segmentation=True)
            images.append(cam.sense(rgb, depth))
            segs.append(seg)
        frames, clusters = segment(images, 0.0, arm_model(world))
    samples = []
    for c in clusters:
        ids = segs[c.camera][c.pixels[:, 0], c.pixels[:, 1]]
        body = np.where(ids >= 0, ids & ((1 << 24) - 1), -1)
        names = np.array([classes.get(int(b), BACKGROUND) for b in body])
        values, counts = np.unique(names, return_counts=True)
        k = int(np.argmax(counts))
        samples.append((c, str(values[k]), counts[k] / counts.sum()))
        if len(values) > 1:  # what the explain-away step leaves: each body's part on its own
            for name in values:
                part = names == name
                if part.sum() >= MIN_PIXELS and part.mean() < 0.9:
                    samples.append((Cluster(c.camera, c.pixels[part], c.points[part]),
                                    str(name), 1.0))
    for c, name, pure in samples:
        crop, feat = cluster_features(frames[c.camera], c)
        crops.append(np.round(crop * CROP_SCALE).astype(np.uint8))
        feats.append(feat)
        labels.append(CLASSES.index(name))
        purity.append(pure)
    n = len(labels)
    return {"crops": np.asarray(crops, dtype=np.uint8).reshape(n, *((6, 32, 32))),
            "features": np.asarray(feats, dtype=np.float32).reshape(n, -1),
            "labels": np.asarray(labels, dtype=np.int64), "purity": np.asarray(purity),
            "scene": np.full(n, seed, dtype=np.int64)}


def generate(n_scenes: int, seed0: int = SEED_BASE, log=None,
             n_lookalike: int = 0) -> dict[str, np.ndarray]:
    """Samples of ``n_scenes`` training scenes and ``n_lookalike`` look-alike scenes (seeds from
    :data:`LOOKALIKE_BASE`), concatenated."""
    parts = []
    t0 = time.perf_counter()
    seeds = [seed0 + k for k in range(n_scenes)] + [LOOKALIKE_BASE + k for k in range(n_lookalike)]
    for k, seed in enumerate(seeds):
        parts.append(scene_samples(seed))
        if log and (k + 1) % 50 == 0:
            log(f"{k + 1}/{len(seeds)} scenes, {sum(len(p['labels']) for p in parts)} clusters, "
                f"{time.perf_counter() - t0:.0f} s")
    return {key: np.concatenate([p[key] for p in parts]) for key in parts[0]}


def save_data(path: Path, data: dict[str, np.ndarray]) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp.npz")
    np.savez_compressed(tmp, classes=np.array(CLASSES), **data)
    tmp.replace(path)


def load_data(path: Path) -> dict[str, np.ndarray]:
    with np.load(path, allow_pickle=False) as z:
        if [str(c) for c in z["classes"]] != CLASSES:
            raise ValueError(f"{path}: classes {list(z['classes'])} differ from {CLASSES}; "
                             "regenerate the data")
        return {k: z[k] for k in z.files if k != "classes"}


def _net(n_features: int, n_classes: int):
    import torch
    from torch import nn

    class Net(nn.Module):
        def __init__(self) -> None:
            super().__init__()
            for name, cin, cout in LAYERS:
                setattr(self, name, nn.Conv2d(cin, cout, 3, padding=1))
            self.fc1 = nn.Linear(2 * LAYERS[-1][2] + n_features, 96)
            self.fc2 = nn.Linear(96, n_classes)
            self.drop = nn.Dropout(0.2)

        def forward(self, x, f):
            for name, _, _ in LAYERS:
                x = nn.functional.max_pool2d(torch.relu(getattr(self, name)(x)), 2)
            pooled = torch.cat([x.mean(dim=(2, 3)), x.amax(dim=(2, 3))], dim=1)
            h = torch.relu(self.fc1(torch.cat([pooled, f], dim=1)))
            return self.fc2(self.drop(h))

    return Net()


def colour_mixing(rng: np.random.Generator, n: int, permute: float = 0.5,
                  grey: float = 0.15) -> np.ndarray:
    """Random colour transforms of crops, shape (n, 3, 3), applied to the colour channels.

    Each is a gain per channel (0.8-1.2) times one overall (0.85-1.15); with probability
    ``permute`` the channels are also shuffled (a red apple becomes a green or a blue one) and
    with probability ``grey`` the colour is partly washed out towards its grey, so that hue alone
    does not name a class.
    """
    eye = np.eye(3, dtype=np.float32)
    out = np.empty((n, 3, 3), dtype=np.float32)
    for k in range(n):
        m = eye[rng.permutation(3)] if rng.uniform() < permute else eye.copy()
        m = (rng.uniform(0.8, 1.2, 3) * rng.uniform(0.85, 1.15))[:, None] * m
        if rng.uniform() < grey:
            a = rng.uniform(0.3, 1.0)
            m = (1 - a) * m + a * np.full((3, 3), 1 / 3, dtype=np.float32) @ m
        out[k] = m
    return out


def train(data: dict[str, np.ndarray], epochs: int = 30, seed: int = 0,
          log=None) -> Classifier:
    """Train the classifier on samples (:func:`generate`); one torch thread."""
    import torch

    torch.set_num_threads(1)
    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    crops = data["crops"].astype(np.float32) / CROP_SCALE
    feats = data["features"].astype(np.float32)
    labels = data["labels"]
    mean, std = feats.mean(axis=0), feats.std(axis=0) + 1e-6
    X = torch.from_numpy(crops)
    F = torch.from_numpy((feats - mean) / std)
    Y = torch.from_numpy(labels)
    counts = np.bincount(labels, minlength=len(CLASSES)).astype(float)
    weight = torch.tensor(1.0 / np.sqrt(np.maximum(counts, 1.0)), dtype=torch.float32)
    weight *= len(CLASSES) / weight.sum()
    net = _net(feats.shape[1], len(CLASSES))
    opt = torch.optim.AdamW(net.parameters(), lr=3e-3, weight_decay=1e-4)
    steps = epochs * int(np.ceil(len(Y) / 128))
    sched = torch.optim.lr_scheduler.OneCycleLR(opt, max_lr=3e-3, total_steps=steps)
    loss_fn = torch.nn.CrossEntropyLoss(weight=weight)
    for epoch in range(epochs):
        net.train()
        order = rng.permutation(len(Y))
        total = 0.0
        for start in range(0, len(order), 128):
            idx = torch.from_numpy(order[start:start + 128])
            x, f, y = X[idx], F[idx], Y[idx]
            if rng.uniform() < 0.5:  # mirror images (labels and print read either way)
                x = torch.flip(x, dims=[3])
            mix = torch.from_numpy(colour_mixing(rng, len(idx)))
            x = torch.cat([torch.einsum("bij,bjhw->bihw", mix, x[:, :3]).clamp(0.0, 3.0),
                           x[:, 3:]], dim=1)
            f = f + 0.05 * torch.randn_like(f)
            opt.zero_grad()
            loss = loss_fn(net(x, f), y)
            loss.backward()
            opt.step()
            sched.step()
            total += float(loss.detach()) * len(idx)
        if log:
            log(f"epoch {epoch + 1}/{epochs}: loss {total / len(Y):.4f}")
    net.eval()
    params = {k: v.detach().numpy().copy() for k, v in net.state_dict().items()}
    return Classifier(params, CLASSES, mean, std)


def evaluate(clf: Classifier, data: dict[str, np.ndarray]) -> dict:
    """Accuracy of a classifier on samples, overall and per class (pure clusters only)."""
    keep = data["purity"] >= 0.8
    probs = clf.probabilities(data["crops"][keep].astype(np.float32) / CROP_SCALE,
                              data["features"][keep])
    pred = probs.argmax(axis=1)
    y = data["labels"][keep]
    per = {CLASSES[k]: round(float(np.mean(pred[y == k] == k)), 4)
           for k in range(len(CLASSES)) if np.any(y == k)}
    return {"clusters": int(keep.sum()), "accuracy": round(float(np.mean(pred == y)), 4),
            "per_class": per}


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description="Regenerate the perception classifier's data and "
                                             "weights.")
    ap.add_argument("--scenes", type=int, default=900, help="training scenes (default 900)")
    ap.add_argument("--val-scenes", type=int, default=100, help="held-out scenes (default 100)")
    ap.add_argument("--lookalike-scenes", type=int, default=250,
                    help="look-alike scenes, the last tenth held out (default 250)")
    ap.add_argument("--epochs", type=int, default=30)
    ap.add_argument("--data", type=Path, default=DATA, help="cache of the rendered samples")
    ap.add_argument("--reuse", action="store_true", help="train on the cached data if present")
    ap.add_argument("--weights", type=Path, default=WEIGHTS)
    args = ap.parse_args(argv)

    def log(msg: str) -> None:
        print(msg, file=sys.stderr, flush=True)

    t0 = time.perf_counter()
    if args.reuse and args.data.exists():
        data = load_data(args.data)
    else:
        data = generate(args.scenes + args.val_scenes, log=log,
                        n_lookalike=args.lookalike_scenes)
        save_data(args.data, data)
    scene = data["scene"]
    val = ((scene >= SEED_BASE + args.scenes) & (scene < LOOKALIKE_BASE)) | (
        scene >= LOOKALIKE_BASE + args.lookalike_scenes - args.lookalike_scenes // 10)
    split = {k: v[~val] for k, v in data.items()}, {k: v[val] for k, v in data.items()}
    t1 = time.perf_counter()
    clf = train(split[0], epochs=args.epochs, log=log)
    clf.save(args.weights)
    report = {"scenes": args.scenes, "val_scenes": args.val_scenes,
              "lookalike_scenes": args.lookalike_scenes,
              "train_clusters": int((~val).sum()), "data_s": round(t1 - t0, 1),
              "train_s": round(time.perf_counter() - t1, 1), "weights": str(args.weights),
              "train": evaluate(clf, split[0]), "validation": evaluate(clf, split[1])}
    print(json.dumps(report))
    return report


if __name__ == "__main__":
    main()
