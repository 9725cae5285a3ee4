"""Object frames: canonical orientations and the symmetric-frame choice ("beyond the paper")."""

import numpy as np
import pytest

from core.assistant.frames import frame_of


def _yaw(q):
    return float(np.angle(np.exp(1j * 2 * np.arctan2(q[2], q[3]))))


def _obj(label, yaw):
    return {"label": label, "position": [0.5, 0.1, 0.05],
            "quaternion": [0.0, 0.0, np.sin(yaw / 2), np.cos(yaw / 2)]}


@pytest.mark.parametrize("deg, expect", [(0, 0), (30, 30), (100, 10), (180, 0), (-130, -40)])
def test_station_frame_takes_the_equivalent_yaw_nearest_the_demonstrated(deg, expect):
    f = frame_of(_obj("measurement_station", np.deg2rad(deg)))  # z4: quarter turns
    assert np.rad2deg(_yaw(f.quaternion)) == pytest.approx(expect, abs=1e-9)
    np.testing.assert_allclose(f.position, [0.5, 0.1, 0.05])


def test_box_has_half_turn_symmetry_and_round_objects_have_none_to_keep():
    assert np.rad2deg(_yaw(frame_of(_obj("cracker_box", np.deg2rad(200))).quaternion)) == \
        pytest.approx(20)
    for label in ("apple", "plate", "master_chef_can", "bearing_ring"):
        np.testing.assert_allclose(frame_of(_obj(label, 1.2)).rotation, np.eye(3), atol=1e-12)


def test_without_the_measure_the_perceived_orientation_is_kept():
    f = frame_of(_obj("measurement_station", np.pi), reference_yaw=None)
    assert abs(_yaw(f.quaternion)) == pytest.approx(np.pi)


def _top_z(label, centre_z=0.05):
    from core.objects import model_for
    return centre_z + model_for(label).size[2] / 2


def test_anchored_frames_sit_where_a_top_grasp_holds_the_object():
    from core.objects import GRASP_REACH
    box = frame_of(_obj("cracker_box", 0.2), anchored=True)
    assert box.position[2] == pytest.approx(_top_z("cracker_box") - GRASP_REACH, abs=1e-12)
    np.testing.assert_allclose(box.position[:2], [0.5, 0.1], atol=1e-12)
    # low and round objects: the centre (a sphere is held at its equator)
    for label in ("apple", "bearing_ring"):
        np.testing.assert_allclose(frame_of(_obj(label, 0.7), anchored=True).position,
                                   [0.5, 0.1, 0.05], atol=1e-12)
    # the 102 mm can is wider than the gripper: held by its wall, on the frame's +x side
    can = frame_of(_obj("master_chef_can", 1.0), anchored=True)
    assert np.rad2deg(_yaw(can.quaternion)) == pytest.approx(-90.0)  # ROUND_YAW
    np.testing.assert_allclose(can.position[:2], [0.5, 0.1 - (0.051 - 0.002)], atol=1e-12)
    assert can.position[2] == pytest.approx(_top_z("master_chef_can") - GRASP_REACH)


def test_a_place_frame_is_where_the_held_object_will_stand():
    from core.objects import model_for
    plate = _obj("plate", 0.0)
    for held in ("bearing_ring", "cracker_box"):
        f = frame_of(plate, anchored=True, held=held)
        anchor = frame_of({**_obj(held, 0.0), "position": [0.5, 0.1, 0.0]}, anchored=True)
        standing = _top_z("plate") + model_for(held).size[2] / 2  # the held object's centre
        assert f.position[2] == pytest.approx(standing + anchor.position[2], abs=1e-12)
    # a 210 mm box is released 194 mm higher than a 16 mm ring (its anchor 75 mm above centre)
    gap = frame_of(plate, anchored=True, held="cracker_box").position[2] - \
        frame_of(plate, anchored=True, held="bearing_ring").position[2]
    assert gap == pytest.approx((0.210 - 0.016) / 2 + 0.075, abs=1e-12)


def test_placements_come_from_the_schema_and_old_skills_keep_centre_frames():
    from library_support import make_skill

    from core.assistant.frames import frames_for, placements, skill_convention, skill_frames
    from core.perception.types import DetectedObject, Observation

    skill = make_skill()
    assert placements(skill.schema) == {"place_target": "pick_object"}
    assert skill_convention(skill) == "centre"  # no "frames" entry: trained before anchoring
    obs = Observation([DetectedObject("apple", [0.45, -0.1, 0.0375], [0, 0, 0, 1],
                                      (0.075,) * 3, 1.0, "truth"),
                       DetectedObject("plate", [0.5, 0.15, 0.012], [0, 0, 0, 1],
                                      (0.258, 0.258, 0.024), 1.0, "truth")])
    bindings = {"pick_object": "apple", "place_target": "plate"}
    old = skill_frames(skill, obs, bindings)
    np.testing.assert_allclose(old["place_target"].position, [0.5, 0.15, 0.012])
    skill.provenance["frames"] = "anchored"
    new = skill_frames(skill, obs, bindings)
    assert new["place_target"].position[2] == pytest.approx(0.024 + 0.0375)  # apple on plate
    with pytest.raises(ValueError, match="unknown frame convention"):
        frames_for(obs, bindings, convention="corner")


def test_a_place_frame_takes_the_held_objects_rim_anchor_turned_with_it():
    """A can held by its rim is placed with its centre over the target: the place frame's origin
    is where the rim anchor is then (the held-anchor convention), turned as the can's frame."""
    from core.assistant.frames import anchor_offset, frame_of
    from core.objects import model_for
    from core.tpkmp import Frame

    plate = {"label": "plate", "position": [0.5, 0.1, 0.012], "quaternion": [0, 0, 0, 1]}
    a = anchor_offset("master_chef_can")
    assert a[0] > 0.04 and a[1] == 0.0  # the rim, 49 mm out
    turned = Frame([0.4, -0.2, 0.07], [0, 0, np.sin(0.6 / 2), np.cos(0.6 / 2)])
    f = frame_of(plate, 0.0, anchored=True, held="master_chef_can",
                 held_rotation=turned.rotation)
    plain = frame_of(plate, 0.0, anchored=True, held="master_chef_can")
    dz = (model_for("plate").size[2] + model_for("master_chef_can").size[2]) / 2 + a[2]
    np.testing.assert_allclose(plain.position, [0.5, 0.1, 0.012 + dz], atol=1e-12)
    np.testing.assert_allclose(f.position - plain.position,
                               turned.rotation @ np.array([a[0], 0.0, 0.0]), atol=1e-12)
