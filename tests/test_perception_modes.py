"""Manual mode (scene files, validation), truth mode, canonical orientations, workspace image."""

from __future__ import annotations

import cv2
import numpy as np
import pytest
import yaml

from core.objects import OBJECTS
from core.perception import Perception, SceneFileError, canonical_quaternion, load_scene_file
from core.robot.scenes import make_scene
from core.robot.world import World


def _write(tmp_path, data) -> str:
    path = tmp_path / "scene.yaml"
    path.write_text(yaml.safe_dump(data) if not isinstance(data, str) else data)
    return str(path)


def test_scene_file_loads_with_catalogue_defaults(tmp_path):
    path = _write(tmp_path, {"objects": [
        {"label": "apple", "position": [0.4, -0.1, 0.0375]},
        {"label": "plate", "position": [0.5, 0.2, 0.012],
         "quaternion": [0, 0, 0.3826834, 0.9238795], "size": [0.3, 0.3, 0.02]},
        {"label": "apple_2", "position": [0.6, -0.1, 0.0375], "confidence": 0.9},
    ]})
    obs = Perception("manual").observe(scene_file=path)
    assert obs.labels() == ["apple", "plate", "apple_2"]
    apple = obs.get("apple")
    np.testing.assert_allclose(apple.size, OBJECTS["apple"].size)
    np.testing.assert_allclose(apple.quaternion, [0, 0, 0, 1])
    assert apple.source == "manual" and apple.confidence == 1.0
    np.testing.assert_allclose(obs.get("plate").size, [0.3, 0.3, 0.02])
    assert obs.get("apple_2").confidence == 0.9
    assert obs.image_path is None


@pytest.mark.parametrize(("entry", "message"), [
    ({"label": "banana", "position": [0, 0, 0]}, r"objects\[0\]: field 'label': unknown object"),
    ({"position": [0, 0, 0]}, r"objects\[0\]: field 'label'"),
    ({"label": "apple"}, r"objects\[0\]: missing field 'position'"),
    ({"label": "apple", "position": [0, 0]}, r"field 'position' must be 3 finite numbers"),
    ({"label": "apple", "position": "here"}, r"field 'position' must be 3"),
    ({"label": "apple", "position": [0, 0, 0], "quaternion": [0, 0, 0, 2]},
     r"field 'quaternion' must have unit norm"),
    ({"label": "apple", "position": [0, 0, 0], "size": [0.1, -1, 0.1]},
     r"field 'size' must be positive"),
])
def test_scene_file_errors_name_the_entry_and_field(tmp_path, entry, message):
    path = _write(tmp_path, {"objects": [entry]})
    with pytest.raises(SceneFileError, match=message) as err:
        load_scene_file(path)
    assert str(path) in str(err.value)


def test_scene_file_structure_errors(tmp_path):
    with pytest.raises(SceneFileError, match="'objects' list"):
        load_scene_file(_write(tmp_path, {"things": []}))
    with pytest.raises(SceneFileError, match="not valid YAML"):
        load_scene_file(_write(tmp_path, "objects: [unclosed"))
    dup = [{"label": "apple", "position": [0, 0, 0]}] * 2
    with pytest.raises(SceneFileError, match=r"objects\[1\].*appears twice"):
        load_scene_file(_write(tmp_path, {"objects": dup}))
    with pytest.raises(ValueError, match="exactly one of"):
        Perception("manual").observe()
    with pytest.raises(ValueError, match="mode must be one of"):
        Perception("magic")


def test_canonical_quaternion_removes_only_the_symmetry_rotation():
    def yaw_q(a):
        return np.array([0, 0, np.sin(a / 2), np.cos(a / 2)])

    np.testing.assert_allclose(canonical_quaternion(yaw_q(2.5), "z"), [0, 0, 0, 1], atol=1e-12)
    np.testing.assert_allclose(canonical_quaternion(yaw_q(np.pi + 0.4), "z2"), yaw_q(0.4),
                               atol=1e-12)
    np.testing.assert_allclose(canonical_quaternion(yaw_q(-0.3), "z4"), yaw_q(np.pi / 2 - 0.3),
                               atol=1e-12)
    np.testing.assert_allclose(canonical_quaternion(yaw_q(-0.3), "none"), yaw_q(-0.3),
                               atol=1e-12)
    # a tilt survives: canonicalising about the object's own z keeps its z axis
    tilt = np.array([np.sin(0.05), 0, 0, np.cos(0.05)])
    x1, y1, z1, w1 = yaw_q(2.0)
    x2, y2, z2, w2 = tilt
    q = np.array([w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2, w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
                  w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2, w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2])
    c = canonical_quaternion(q, "z")

    def z_axis(q):
        x, y, z, w = q
        return np.array([2 * (x * z + y * w), 2 * (y * z - x * w), 1 - 2 * (x * x + y * y)])

    np.testing.assert_allclose(z_axis(c), z_axis(q), atol=1e-12)


def test_truth_mode_and_the_annotated_workspace_image(tmp_path):
    image = tmp_path / "ws" / "workspace.png"
    with World(seed=5) as world:
        world.load_scene(make_scene("ring_station", 5))
        truth = Perception("truth", canonical_truth=False).observe(world)
        raw = {t["label"]: t for t in world.objects_truth()}
        vision = Perception("vision", cameras=2, image_path=image)
        obs = vision.observe(world)
        rgb = np.hstack([im.rgb for im in vision.last_images])
    assert sorted(truth.labels()) == sorted(raw)
    for o in truth.objects:
        np.testing.assert_allclose(o.position, raw[o.label]["position"])
        np.testing.assert_allclose(np.abs(o.quaternion @ raw[o.label]["quaternion"]), 1.0,
                                   atol=1e-9)
        assert o.source == "truth" and o.confidence == 1.0
    assert obs.image_path == str(image)
    png = cv2.imread(obs.image_path)
    assert png.shape == (480, 1280, 3)
    changed = np.any(png[:, :, ::-1] != rgb, axis=2)
    assert 0.002 < changed.mean() < 0.2  # labels and axes drawn, the scene still visible
    assert list(image.parent.iterdir()) == [image]  # atomic write left no temporary file
