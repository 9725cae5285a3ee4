"""Clutter: distractors the catalogue does not know are ``unknown`` and never a catalogue label;
objects stacked on others and touching each other are told apart; the arm in view is not an
object; cluttered scenes are built without overlaps."""

from __future__ import annotations

import numpy as np
import pytest

from core.objects import OBJECTS, model_for
from core.perception import Perception
from core.robot.clutter import (
    DISTRACTORS,
    REGION,
    ClutterSpec,
    Distractor,
    _footprint,
    _overlap,
    make_clutter,
)
from core.robot.scenes import ObjectPlacement, SceneSpec
from core.robot.world import World


def _nearest(obs, position) -> tuple[str, float]:
    best = min(obs.objects, key=lambda o: np.linalg.norm(o.position[:2] - position[:2]))
    return best.label, float(np.linalg.norm(best.position[:2] - position[:2]))


def _distractor_scene(names: list[str], seed: int) -> ClutterSpec:
    """Distractors in a row across the table, upright, and an apple for company."""
    ys = np.linspace(-0.24, 0.26, len(names))
    items = []
    for k, (name, y) in enumerate(zip(names, ys, strict=True)):
        kind, size, rgba, tex = DISTRACTORS[name]
        x = 0.46 + 0.12 * (k % 2)
        items.append(Distractor(name, kind, size, np.array([x, y, size[2] / 2]),
                                np.array([0, 0, np.sin(0.3 * k), np.cos(0.3 * k)]), rgba, tex,
                                {"inner": 0.35 * size[0]}))
    return ClutterSpec("distractors", [ObjectPlacement("apple", [0.62, 0.0])], seed=seed,
                       distractors=items)


@pytest.mark.parametrize("names", [list(DISTRACTORS)[:5], list(DISTRACTORS)[5:]])
def test_distractors_are_unknown_never_a_catalogue_object(names):
    with World(seed=len(names[0])) as world:
        world.load_scene(_distractor_scene(names, 1))
        others = world.distractors_truth()
        obs = Perception("vision", cameras=1).observe(world)
    assert "apple" in obs
    reported = 0
    for d in others:
        label, dist = _nearest(obs, np.asarray(d["position"]))
        if dist < 0.05:
            assert label.split("_")[0] == "unknown" or label not in OBJECTS, (d["name"], label)
            assert not any(label == k or label.startswith(k + "_") for k in OBJECTS), d["name"]
            reported += label.startswith("unknown")
    assert reported >= len(names) - 1  # at most one hidden or too flat to report
    for o in obs.objects:
        if o.label.startswith("unknown"):
            assert o.source == "vision" and np.all(o.size > 0)


def test_an_apple_on_the_plate_and_boxes_side_by_side_are_told_apart():
    plate = model_for("plate")
    apple_z = plate.size[2] + model_for("apple").size[2] / 2 + 0.001
    spec = SceneSpec("stacked", [
        ObjectPlacement("plate", [0.50, 0.15]),
        ObjectPlacement("apple", [0.52, 0.13, apple_z]),
        ObjectPlacement("potted_meat_can", [0.45, -0.12], 0.0),
        ObjectPlacement("cracker_box", [0.45 + 0.025 + 0.030 + 0.004, -0.12], 0.0),
    ])
    with World(seed=6) as world:
        world.load_scene(spec)
        truth = {t["label"]: np.asarray(t["position"]) for t in world.objects_truth()}
        obs = Perception("vision", cameras=1).observe(world)
    assert sorted(o.label for o in obs.objects) == sorted(truth)
    for label, pos in truth.items():
        assert np.linalg.norm(obs.get(label).position - pos) < 0.006, label


def test_clutter_of_eight_with_the_arm_in_view():
    """Three cluttered scenes (the arm bent over the table): two cameras find nearly every
    catalogue object, and no distractor and no part of the arm is taken for one."""
    found = total = 0
    for seed in (101, 102, 103):
        spec = make_clutter(seed, 8, arm=True)
        with World(seed=seed) as world:
            world.load_scene(spec)
            truth = {t["label"]: np.asarray(t["position"]) for t in world.objects_truth()}
            fakes = [np.asarray(d["position"]) for d in world.distractors_truth()]
            obs = Perception("vision", cameras=2).observe(world)
        for label, pos in truth.items():
            total += 1
            found += label in obs and np.linalg.norm(obs.get(label).position - pos) < 0.01
        for o in obs.objects:
            if o.label in OBJECTS or o.label.rsplit("_", 1)[0] in OBJECTS:
                # every catalogue detection is a catalogue object of that label
                assert any(np.linalg.norm(o.position - p) < 0.02
                           for lb, p in truth.items() if lb.startswith(o.label.rsplit("_")[0])
                           or o.label.startswith(lb)), (seed, o.label)
                assert all(np.linalg.norm(o.position[:2] - f[:2]) > 0.03 for f in fakes)
    assert found / total >= 0.9, f"{found}/{total}"


def test_clutter_scenes_are_seeded_and_free_of_overlaps():
    a, b = make_clutter(7, 8, lying=True), make_clutter(7, 8, lying=True)
    assert a.labels() == b.labels() and [d.name for d in a.distractors] == [
        d.name for d in b.distractors]
    np.testing.assert_allclose([o.position for o in a.objects], [o.position for o in b.objects])
    assert len(a.objects) + len(a.distractors) == 8 and len(a.distractors) == 2
    polys = []
    for o in a.objects:
        m = model_for(o.label)
        x, y, z, w = o.quaternion
        row = np.array([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)])
        upright = row[2] > 1 - 1e-9
        circle = m.shape in ("sphere", "cylinder", "ring", "open_cylinder") and upright
        polys.append(_footprint(m.size, o.quaternion, o.position[:2], circle))
        # resting: the centre is half the rotated extent above the table
        assert o.position[2] == pytest.approx(float(np.abs(row) @ m.size) / 2)
    for d in a.distractors:
        x, y, z, w = d.quaternion
        round_ = d.kind in ("sphere", "ring", "cone", "cup", "bottle") and (
            1 - 2 * (x * x + y * y) > 1 - 1e-9)
        polys.append(_footprint(d.size, d.quaternion, d.position[:2], round_))
    x0, x1, y0, y1 = REGION
    for i, pa in enumerate(polys):
        assert pa[:, 0].min() > x0 - 0.031 and pa[:, 0].max() < x1 + 0.031
        assert pa[:, 1].min() > y0 - 0.031 and pa[:, 1].max() < y1 + 0.031
        for pb in polys[i + 1:]:
            assert not _overlap(pa, pb, 0.0)
    lying = [o for o in a.objects if abs(o.quaternion[3]) < 0.99
             and abs(o.quaternion[0]) + abs(o.quaternion[1]) > 0.1]
    assert lying  # boxes and cans lie down
