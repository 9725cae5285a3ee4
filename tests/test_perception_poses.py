"""6-DoF poses: resting poses from the geometry, canonical orientations of tilted and lying
objects, and vision fitting objects that lie on a side or a face."""

from __future__ import annotations

import numpy as np
import pytest

from core.objects import OBJECTS, model_for
from core.objects.poses import resting_poses
from core.perception import Perception
from core.perception.fitting import canonical_quaternion, quat_to_rot, rot_z
from core.robot.scenes import ObjectPlacement, SceneSpec
from core.robot.world import World
from core.tpkmp.poses import rot_to_quat


def _angle_deg(Ra: np.ndarray, Rb: np.ndarray) -> float:
    return float(np.degrees(np.arccos(np.clip((np.trace(Ra.T @ Rb) - 1) / 2, -1, 1))))


def _error_deg(q_est, q_true, symmetry: str) -> float:
    """Rotation error modulo the object's symmetry about its own z axis."""
    Re, Rt = quat_to_rot(q_est), quat_to_rot(q_true)
    if symmetry == "full":
        return 0.0
    if symmetry == "z":
        return float(np.degrees(np.arccos(np.clip(Re[:, 2] @ Rt[:, 2], -1, 1))))
    n = {"z2": 2, "z4": 4}.get(symmetry, 1)
    return min(_angle_deg(Re, Rt @ rot_z(2 * np.pi * k / n)) for k in range(n))


def test_resting_poses_turn_their_up_axis_to_the_world_z_and_have_the_extent_as_height():
    for label, m in OBJECTS.items():
        poses = resting_poses(label)
        assert poses[0].name == "upright" and poses[0].height == pytest.approx(m.size[2])
        for r in poses:
            R = quat_to_rot(r.quaternion)
            np.testing.assert_allclose(R @ np.asarray(r.up), [0, 0, 1], atol=1e-12)
            assert r.height == pytest.approx(float(np.abs(np.asarray(r.up)) @ m.size))
    counts = {label: len(resting_poses(label)) for label in OBJECTS}
    assert counts["apple"] == counts["plate"] == counts["measurement_station"] == 1
    assert counts["master_chef_can"] == 3  # upright, upside down, on its side
    assert counts["cracker_box"] == 4  # upright, upside down, on its x face, on its y face
    assert counts["ring_box"] == 3  # square: its x and y faces look alike


def test_canonical_orientation_of_a_lying_object_keeps_its_axis_and_is_idempotent():
    rng = np.random.default_rng(0)
    for symmetry in ("z", "z2", "z4"):
        for _ in range(20):
            v = rng.normal(size=3)
            q = rot_to_quat(quat_to_rot(np.append(v / np.linalg.norm(v) * np.sin(1.0),
                                                  np.cos(1.0))))
            c = canonical_quaternion(q, symmetry)
            np.testing.assert_allclose(quat_to_rot(c)[:, 2], quat_to_rot(q)[:, 2], atol=1e-9)
            np.testing.assert_allclose(canonical_quaternion(c, symmetry), c, atol=1e-9)
            # the two differ by a turn about the object's own axis that the symmetry allows
            assert _error_deg(c, q, symmetry) < 1e-4
    # upright, it is the yaw reduced modulo the symmetry (as before)
    yaw = np.array([0, 0, np.sin(2.0), np.cos(2.0)])  # 4 rad
    np.testing.assert_allclose(canonical_quaternion(yaw, "z2"), rot_to_quat(rot_z(4.0 - np.pi)),
                               atol=1e-12)


def _lying_scene() -> SceneSpec:
    """A can on its side showing its closed end to the side camera, a cracker box on its broad
    face, a potted meat can on its narrow side; turned about the vertical at random angles."""
    s = np.sqrt(0.5)

    def turned(yaw: float, q) -> np.ndarray:
        return rot_to_quat(rot_z(yaw) @ quat_to_rot(q))

    side = [0.0, -s, 0.0, s]  # the object's +x axis up, its z axis horizontal
    return SceneSpec("lying", [
        ObjectPlacement("master_chef_can", [0.45, 0.16], orientation=turned(-np.pi / 2, side)),
        ObjectPlacement("cracker_box", [0.56, -0.10], orientation=turned(0.4, side)),
        ObjectPlacement("potted_meat_can", [0.35, -0.17],
                        orientation=turned(2.2, [s, 0.0, 0.0, s])),
    ])


@pytest.mark.parametrize("cameras", [1, 2])
def test_objects_lying_down_are_found_with_their_full_orientation(cameras):
    with World(seed=2) as world:
        world.load_scene(_lying_scene())
        truth = {t["label"]: t for t in world.objects_truth()}
        obs = Perception("vision", cameras=cameras).observe(world)
    assert sorted(o.label for o in obs.objects if o.label in OBJECTS) == sorted(truth)
    for label, t in truth.items():
        det = obs.get(label)
        assert np.linalg.norm(det.position - t["position"]) < 0.005, label
        err = _error_deg(det.quaternion, t["quaternion"], model_for(label).symmetry)
        assert err < 5.0, f"{label}: {err:.1f} deg"
        # really lying: the detected z axis is horizontal
        assert abs(quat_to_rot(det.quaternion)[2, 2]) < 0.1, label
