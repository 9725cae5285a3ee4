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
