"""Vision mode in the real simulated workcell: labels, poses, fusion, motion and occlusion.

Every world here renders with the default randomized appearance (shades, textures, lights,
camera calibration error, sensor noise), drawn per seed."""

from __future__ import annotations

import numpy as np
import pybullet as p
import pytest

from core.objects import base_label, model_for
from core.perception import Perception
from core.perception.fitting import verify
from core.robot.scenes import ObjectPlacement, SceneSpec, make_scene
from core.robot.world import World

POS_TOL = 0.005  # m, the benchmark's median goal
ROT_TOL = 3.0  # degrees, modulo symmetry


def _yaw(q) -> float:
    x, y, z, w = q
    return float(np.arctan2(2 * (x * y + z * w), 1 - 2 * (y * y + z * z)))


def _yaw_error_deg(est, true, symmetry: str) -> float:
    period = {"z2": np.pi, "z4": np.pi / 2, "none": 2 * np.pi}.get(symmetry)
    if period is None:
        return 0.0
    d = (_yaw(est) - _yaw(true) + period / 2) % period - period / 2
    return abs(float(np.degrees(d)))


@pytest.fixture(scope="module")
def observed():
    """Vision with one and two cameras on two seeds of both scenes, with the truth."""
    out = []
    for scene in ("tabletop", "ring_station"):
        for seed in (11, 12):
            with World(seed=seed) as world:
                world.load_scene(make_scene(scene, seed))
                truth = world.objects_truth()
                for n in (1, 2):
                    obs = Perception("vision", cameras=n).observe(world)
                    out.append((scene, seed, n, truth, obs))
    return out


def test_every_object_is_found_with_its_label_and_pose(observed):
    for scene, seed, n, truth, obs in observed:
        where = f"{scene} seed {seed}, {n} camera(s)"
        assert sorted(obs.labels()) == sorted(t["label"] for t in truth), where
        for t in truth:
            det = obs.get(t["label"])
            m = model_for(t["label"])
            err = np.linalg.norm(det.position - np.asarray(t["position"]))
            assert err < POS_TOL, f"{where}: {t['label']} off by {1000 * err:.1f} mm"
            assert _yaw_error_deg(det.quaternion, t["quaternion"], m.symmetry) < ROT_TOL, where
            assert det.confidence >= 0.7 and det.source == "vision"
            np.testing.assert_allclose(det.size, m.size)


def test_symmetric_objects_carry_canonical_orientations(observed):
    for *_, obs in observed:
        for det in obs.objects:
            sym = model_for(det.label).symmetry
            yaw = _yaw(det.quaternion) % (2 * np.pi)
            if sym in ("z", "full"):
                np.testing.assert_allclose(det.quaternion, [0, 0, 0, 1], atol=1e-12)
            elif sym == "z2":
                assert 0 <= yaw < np.pi + 1e-9
            elif sym == "z4":
                assert 0 <= yaw < np.pi / 2 + 1e-9


def _hidden_apple_scene(apple_y: float) -> SceneSpec:
    """The cracker box broadside to the side camera with the apple right behind it."""
    return SceneSpec("hidden", [
        ObjectPlacement("cracker_box", [0.52, -0.10], np.pi / 2),
        ObjectPlacement("apple", [0.52, apple_y]),
        ObjectPlacement("plate", [0.45, 0.20]),
    ])


def test_apple_hidden_behind_the_box_is_not_invented_and_the_second_camera_finds_it():
    with World(seed=0) as world:
        world.load_scene(_hidden_apple_scene(-0.02))
        one = Perception("vision", cameras=1)
        obs = one.observe(world)
        apple, _ = world.object_pose("apple")
        side = one.cameras[0]
        assert verify("apple", apple, 0.0, [one.last_images[0].depth], [side]).visibility < 0.05
        assert sorted(obs.labels()) == ["cracker_box", "plate"]
        fused = Perception("vision", cameras=2).observe(world)
        assert sorted(fused.labels()) == ["apple", "cracker_box", "plate"]
        assert np.linalg.norm(fused.get("apple").position - apple) < POS_TOL


def test_an_object_moved_between_two_observations_is_seen_moved():
    with World(seed=3) as world:
        world.load_scene(make_scene("tabletop", 3))
        perception = Perception("vision", cameras=1)
        before = perception.observe(world).get("potted_meat_can")
        body = world.bodies["potted_meat_can"]
        pos, _ = world.object_pose("potted_meat_can")
        target = pos + np.array([0.06, 0.03, 0.0])
        quat = p.getQuaternionFromEuler([0, 0, 0.9])
        p.resetBasePositionAndOrientation(body, target.tolist(), quat, physicsClientId=world.client)
        world.step(200)
        truth_pos, truth_quat = world.object_pose("potted_meat_can")
        after = perception.observe(world).get("potted_meat_can")
    assert np.linalg.norm(after.position - before.position) == pytest.approx(
        np.linalg.norm(truth_pos - pos), abs=0.004)
    assert np.linalg.norm(after.position - truth_pos) < POS_TOL
    assert _yaw_error_deg(after.quaternion, truth_quat, "z2") < ROT_TOL


def test_repeated_objects_get_instance_suffixes():
    spec = SceneSpec("two_apples", [
        ObjectPlacement("apple", [0.42, -0.15]),
        ObjectPlacement("apple_2", [0.58, 0.05]),
        ObjectPlacement("master_chef_can", [0.40, 0.12]),
    ])
    with World(seed=0) as world:
        world.load_scene(spec)
        obs = Perception("vision", cameras=1).observe(world)
        truth = {t["label"]: np.asarray(t["position"]) for t in world.objects_truth()}
    assert sorted(obs.labels()) == ["apple", "apple_2", "master_chef_can"]
    apples = [o for o in obs.objects if base_label(o.label) == "apple"]
    for det in apples:  # instance order is vision's own (by x); match by position
        err = min(np.linalg.norm(det.position - truth[k]) for k in ("apple", "apple_2"))
        assert err < POS_TOL
    assert np.linalg.norm(apples[0].position - apples[1].position) > 0.15


def test_ring_seated_on_the_grey_shaft_is_told_apart_from_the_station():
    """One 3-D cluster: the station's model explains the base and the shaft, the ring is what
    it leaves over (no colour key)."""
    station = model_for("measurement_station")
    ring_z = station.params["base_height"] + model_for("bearing_ring").size[2] / 2 + 0.001
    spec = SceneSpec("seated", [
        ObjectPlacement("measurement_station", [0.50, 0.12], 0.3),
        ObjectPlacement("bearing_ring", [0.50, 0.12, ring_z]),
    ])
    with World(seed=0) as world:
        world.load_scene(spec)
        obs = Perception("vision", cameras=1).observe(world)
        ring, _ = world.object_pose("bearing_ring")
    assert sorted(obs.labels()) == ["bearing_ring", "measurement_station"]
    assert np.linalg.norm(obs.get("bearing_ring").position - ring) < POS_TOL


def test_noisy_sensor_still_meets_the_accuracy_goal():
    from core.perception.cameras import default_cameras

    cams = default_cameras(1, depth_noise=0.003, rgb_noise=6.0)
    with World(seed=21) as world:
        world.load_scene(make_scene("tabletop", 21))
        truth = {t["label"]: np.asarray(t["position"]) for t in world.objects_truth()}
        obs = Perception("vision", cameras=cams).observe(world)
        exact = Perception("vision", cameras=1).observe(world)
    assert sorted(obs.labels()) == sorted(truth)
    errors = [np.linalg.norm(obs.get(k).position - truth[k]) for k in truth]
    assert max(errors) < POS_TOL
    # the noise is real: the estimates differ from the noise-free ones
    assert max(np.linalg.norm(obs.get(k).position - exact.get(k).position) for k in truth) > 2e-4
