"""Randomized appearance: looks per scene seed, sensor noise against its model, the calibration
error and how the table and the arm take it out again."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from core.objects import OBJECTS
from core.objects.appearance import SCENE_SPREAD, TEXTURES, draw_look, texture_image
from core.perception import Perception
from core.perception.cameras import default_cameras
from core.perception.segmentation import level_camera, prepare
from core.perception.selffilter import arm_model
from core.robot.appearance import Appearance, Sensor, add_depth_noise
from core.robot.scenes import ObjectPlacement, SceneSpec, make_scene
from core.robot.world import World


def test_looks_are_drawn_per_seed_within_the_shade_range():
    a = Appearance.named("randomized")
    for label, m in OBJECTS.items():
        one, again = a.draw((3, 0, 7)).look(label), a.draw((3, 0, 7)).look(label)
        other = a.draw((3, 0, 8)).look(label)
        np.testing.assert_array_equal(one.texture, again.texture)  # the seed fixes the look
        assert not np.array_equal(one.texture, other.texture)
        base = np.asarray(m.rgba[:3])
        ratio = np.asarray(one.rgb) / np.maximum(base, 1e-9)
        lo, hi = SCENE_SPREAD.shade
        ok = (base > 0.02) & (np.asarray(one.rgb) < 1.0)  # unclipped channels
        assert np.all((ratio[ok] >= lo - 1e-9) & (ratio[ok] <= hi + 1e-9)), label
    assert Appearance.named("clean").draw((3, 0, 7)).look("apple") is None
    with pytest.raises(ValueError, match="randomized, clean"):
        Appearance.named("fancy")


def test_plain_training_scenes_are_flat_in_any_colour_under_the_default_light():
    """The classifier's training data renders a share of its scenes as ``clean`` does, but in
    flat looks whose colour is often not the catalogue's, so that hue names no class there."""
    a = Appearance.training()
    plain = [r for r in (a.draw((s, 0, s)) for s in range(300)) if r.plain]
    assert 0.15 < len(plain) / 300 < 0.35
    off = 0
    for r in plain:
        assert r.lighting is None
        for label in ("apple", "cracker_box"):
            look = r.look(label)
            assert np.all(look.texture.reshape(-1, 3).std(axis=0) == 0), label  # no texture
            off += np.linalg.norm(np.subtract(look.rgb, OBJECTS[label].rgba[:3])) > 0.25
    assert off > 0.4 * 2 * len(plain)


def test_textures_carry_print_and_mottling_not_a_flat_colour():
    rng = np.random.default_rng(0)
    for kind in TEXTURES:
        img = texture_image(kind, (0.5, 0.3, 0.2), rng)
        assert img.shape == (128, 128, 3) and img.dtype == np.uint8
        spread = img.reshape(-1, 3).std(axis=0).mean()
        assert (spread == 0) if kind == "plain" else (spread > 1.0), kind
    # a printed can has a label of another colour: many pixels far from the body colour
    can = draw_look("master_chef_can", np.random.default_rng(1))
    body = np.asarray(can.rgb) * 255
    far = np.linalg.norm(can.texture.reshape(-1, 3) - body, axis=1) > 60
    assert far.mean() > 0.1


def test_depth_noise_grows_with_the_square_of_the_distance_and_edges_drop():
    sensor = Sensor(depth_std_at_1m=0.002, edge_jump=0.02, edge_drop=0.6, rgb_std=0.0)
    rng = np.random.default_rng(0)
    for z in (0.5, 1.0, 1.5):
        flat = np.full((200, 200), z)
        noisy = add_depth_noise(flat, 3.0, sensor, rng)
        assert np.all(noisy < 3.0)  # no edges, nothing dropped
        assert np.std(noisy - z) == pytest.approx(0.002 * z * z, rel=0.03)
    step = np.full((100, 100), 1.0)
    step[:, 50:] = 1.2  # a 20 cm depth edge down the middle
    noisy = add_depth_noise(step, 3.0, sensor, rng)
    dropped = noisy >= 3.0
    assert dropped[:, 49:51].mean() == pytest.approx(0.6, abs=0.08)
    assert not dropped[:, :48].any() and not dropped[:, 52:].any()


def test_clean_renders_flat_catalogue_colours_and_randomized_renders_vary():
    """Clean: every pixel of the can has the catalogue colour's direction (shading only scales
    it); randomized: its print puts a good share of the pixels far from any one colour."""
    spec = SceneSpec("one", [ObjectPlacement("potted_meat_can", [0.52, 0.02], 0.3)])
    off = {}
    for appearance in ("clean", "randomized"):
        with World(seed=4, appearance=appearance) as world:
            world.load_scene(spec)
            im = Perception("vision", cameras=1).render(world)[0]
            frame = prepare(im, 0, 0.0, arm_model(world))
        rgb = im.rgb[frame.above].astype(float) + 1.0
        unit = rgb / np.linalg.norm(rgb, axis=1, keepdims=True)
        main = np.median(unit, axis=0)
        main /= np.linalg.norm(main)
        angle = np.degrees(np.arccos(np.clip(unit @ main, -1, 1)))
        off[appearance] = float(np.mean(angle > 15.0))
        if appearance == "clean":
            base = np.asarray(OBJECTS["potted_meat_can"].rgba[:3])
            cos = main @ (base / np.linalg.norm(base))
            assert np.degrees(np.arccos(min(cos, 1.0))) < 5.0
    assert off["clean"] < 0.02
    assert off["randomized"] > 0.1


def test_the_table_and_the_arm_take_out_the_camera_calibration_error():
    """Table points seen through the true (disturbed) camera land on the right place once the
    camera is levelled on the table and checked against the arm."""
    probe = np.array([[0.5, 0.0, 0.0], [0.45, 0.2, 0.1], [0.6, -0.2, 0.05]])
    before, after = [], []
    for seed in (0, 3, 4):
        with World(seed=seed) as world:
            world.load_scene(make_scene("ring_station", seed))
            images = Perception("vision", cameras=2).render(world)
            arm = arm_model(world)
            for k, im in enumerate(images):
                cam = im.camera
                dR, dt = world.rendering.camera_error(cam.name)
                angle = np.degrees(np.arccos(np.clip((np.trace(dR) - 1) / 2, -1, 1)))
                assert angle <= 1.0 + 1e-9 and np.linalg.norm(dt) <= 0.003 + 1e-12
                R, t = cam.pose
                Rt, tt = dR @ R, t + dt  # where the camera really is
                local = (probe - tt) @ Rt
                for c, out in ((cam, before), (prepare(im, k, 0.0, arm).camera, after)):
                    Rc, tc = c.pose
                    out.append(np.linalg.norm(local @ Rc.T + tc - probe, axis=1))
    before, after = np.concatenate(before), np.concatenate(after)
    assert np.median(before) > 3e-3  # a degree at a metre is about 17 mm
    assert np.median(after) < 1e-3 and after.max() < 3e-3


def test_levelling_alone_removes_a_tilt_about_the_camera():
    """A camera tilted 1 degree about its own centre: levelling on the table undoes it."""
    from dataclasses import replace

    import cv2

    with World(seed=0, appearance="clean") as world:
        world.load_scene(SceneSpec("empty", []))
        cam = default_cameras(1)[0]
        im = Perception("vision", cameras=[cam]).render(world)[0]
    R, t = cam.pose
    axis = R[:, 0]  # tilt about the camera's x axis (pitch)
    dR, _ = cv2.Rodrigues(axis * np.radians(1.0))
    eye = np.asarray(cam.eye)
    wrong = replace(cam, target=tuple(eye + dR @ (np.asarray(cam.target) - eye)),
                    up=tuple(dR @ np.asarray(cam.up)), _cache={})
    shifted = type(im)(im.rgb, im.depth, wrong)
    fixed, spread = level_camera(shifted, 0.0)
    Rf, tf = fixed.camera.pose
    assert spread < 1e-3
    assert np.degrees(np.arccos(np.clip((np.trace(Rf.T @ R) - 1) / 2, -1, 1))) < 0.05
    np.testing.assert_allclose(tf, t, atol=5e-4)


def test_the_default_appearance_comes_from_the_environment(monkeypatch):
    monkeypatch.delenv("CLASP_APPEARANCE", raising=False)
    with World() as world:
        assert world.appearance.name == "randomized"
        assert world.rendering.lighting is not None
    monkeypatch.setenv("CLASP_APPEARANCE", "clean")
    with World() as world:
        assert world.appearance.name == "clean" and world.rendering.lighting is None
        assert world.appearance.sensor.silent
    monkeypatch.setenv("CLASP_APPEARANCE", "psychedelic")
    with pytest.raises(ValueError, match="CLASP_APPEARANCE"):
        World()


OFF_HUES = [("apple", (0.35, 0.65, 0.20)),            # a green apple
            ("apple", (0.70, 0.20, 0.15)),            # the shade
            ("apple", (0.95, 0.85, 0.30)),            # a yellow apple
            ("cracker_box", (0.15, 0.25, 0.75)),      # a blue box
            ("master_chef_can", (0.07, 0.07, 0.07))]  # a black can


def _repaint(world, label: str, rgb) -> None:
    """Every link of a body flat in ``rgb``, its texture removed."""
    import pybullet as pb

    body = world.bodies.get(label, world.distractors.get(label))
    for link in range(-1, pb.getNumJoints(body, physicsClientId=world.client)):
        pb.changeVisualShape(body, link, rgbaColor=[*rgb, 1.0], textureUniqueId=-1,
                             physicsClientId=world.client)


@pytest.mark.parametrize("appearance", ["randomized", "clean"])
@pytest.mark.parametrize("label, rgb", OFF_HUES)
def test_a_colour_vision_never_saw_does_not_make_an_object_vanish(label, rgb, appearance):
    """Repainted flat in a colour outside the randomization, the object is still found, where
    it is, with its label, in the randomized workcell and in the flat ``clean`` rendering alike:
    detection keys on geometry and the classifier, not one colour."""
    from core.evaluation.trials import perceive

    with World(seed=7003, appearance=appearance) as w:
        w.load_scene(make_scene("tabletop", seed=7003))
        _repaint(w, label, rgb)
        truth = {o["label"]: np.asarray(o["position"]) for o in w.objects_truth()}
        obs = perceive(w, "vision", 1)
    assert label in obs, obs.labels()
    assert np.linalg.norm(np.asarray(obs.get(label).position) - truth[label]) < 0.01


@pytest.mark.parametrize("appearance", ["randomized", "clean"])
def test_a_distractor_in_a_catalogue_colour_is_still_unknown(appearance):
    """Hue does not name the class either way: a ball in the apple's red, a cereal box in the
    cracker box's yellow and a cup in the master chef can's teal stay ``unknown``."""
    from core.robot.clutter import DISTRACTORS, ClutterSpec, Distractor

    painted = {"ball": "apple", "cereal_box": "cracker_box", "cup": "master_chef_can"}
    items = []
    for k, (name, like) in enumerate(painted.items()):
        kind, size, _, _ = DISTRACTORS[name]
        items.append(Distractor(name, kind, size, np.array([0.42 + 0.1 * k, -0.2 + 0.2 * k,
                                                            size[2] / 2]),
                                np.array([0.0, 0.0, 0.0, 1.0]), OBJECTS[like].rgba, "plain"))
    spec = ClutterSpec("painted", [ObjectPlacement("plate", [0.36, 0.24])], seed=3,
                       distractors=items)
    with World(seed=3, appearance=appearance) as w:
        w.load_scene(spec)
        for name, like in painted.items():
            _repaint(w, name, OBJECTS[like].rgba[:3])
        truth = w.distractors_truth()
        obs = Perception("vision", cameras=1).observe(w)
    assert "plate" in obs
    for d in truth:
        near = [o for o in obs.objects
                if np.linalg.norm(o.position[:2] - np.asarray(d["position"])[:2]) < 0.05]
        assert near and all(o.label.startswith("unknown") for o in near), (d["name"], near)


def test_loading_a_texture_leaves_no_file_behind_even_when_the_process_skips_atexit(tmp_path):
    """Pool workers exit through ``os._exit``: a texture must not outlive its loading."""
    script = textwrap.dedent("""
        import os
        import numpy as np
        import pybullet as p
        from core.robot.visuals import load_texture
        client = p.connect(p.DIRECT)
        tid = load_texture(client, np.full((8, 8, 3), 200, np.uint8))
        print(tid)
        os._exit(0)
    """)
    env = {**os.environ, "TMPDIR": str(tmp_path)}
    out = subprocess.run([sys.executable, "-c", script], env=env, capture_output=True,
                         text=True, timeout=120, cwd=Path(__file__).parents[1])
    assert out.returncode == 0, out.stderr
    assert int(out.stdout.split()[-1]) >= 0
    assert list(tmp_path.iterdir()) == []
