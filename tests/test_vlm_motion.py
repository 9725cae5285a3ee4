"""Motion features on synthetic demonstrations: pick-and-place, pour with tilt, insert."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from core.objects import OBJECTS
from core.robot.recording import Recording
from core.vlm.motion import summarize

DOWN = Rotation.from_quat([1.0, 0.0, 0.0, 0.0])  # tool z pointing down


def _obj(label, xy, z=None):
    size = OBJECTS[label].size
    return {"label": label, "position": [xy[0], xy[1], size[2] / 2 if z is None else z],
            "quaternion": [0, 0, 0, 1], "size": list(size)}


def _up(h):
    return np.array([0.0, 0.0, h])


def _record(waypoints, objects, objects_end=None):
    """Piecewise-linear 100 Hz recording through (t, xyz, tilt_deg, gripper) waypoints."""
    t_way = np.array([w[0] for w in waypoints])
    t = np.arange(0.0, t_way[-1] + 1e-9, 0.01)
    pos = np.stack([np.interp(t, t_way, [w[1][k] for w in waypoints]) for k in range(3)], 1)
    tilt = np.interp(t, t_way, [w[2] for w in waypoints])
    grip = np.interp(t, t_way, [w[3] for w in waypoints])
    quat = (Rotation.from_euler("x", np.deg2rad(tilt)[:, None]) * DOWN).as_quat()
    return Recording(t, pos, quat, grip, objects=objects, objects_end=objects_end or [])


TABLE = [_obj("apple", (0.50, -0.20)), _obj("plate", (0.55, 0.15)),
         _obj("potted_meat_can", (0.45, 0.00)), _obj("cracker_box", (0.65, -0.05))]
RINGS = [_obj("bearing_ring", (0.45, -0.15)), _obj("ring_box", (0.60, -0.10)),
         _obj("measurement_station", (0.55, 0.15))]


def pick_and_place(dx=0.0, closed=0.0):
    a, p = np.array([0.50 + dx, -0.20, 0.0375]), np.array([0.55, 0.15, 0.07])
    end = [dict(o) for o in TABLE]
    end[0] = _obj("apple", (0.55, 0.15), z=0.024 + 0.0375)
    objs = [dict(o) for o in TABLE]
    objs[0] = _obj("apple", (0.50 + dx, -0.20))
    return _record([(0, (0.4, 0, 0.3), 0, 0.08), (1.5, a + _up(0.1), 0, 0.08),
                    (2.5, a, 0, 0.08), (3.0, a, 0, 0.078), (3.3, a, 0, closed),
                    (4.0, a + _up(0.15), 0, closed), (5.5, p + _up(0.1), 0, closed),
                    (6.3, p, 0, closed), (6.6, p, 0, 0.08), (7.5, p + _up(0.15), 0, 0.08)],
                   objs, end)


def pour(tilt=100.0):
    c, b = np.array([0.45, 0.0, 0.041]), np.array([0.65, -0.05, 0.32])
    return _record([(0, (0.4, 0, 0.3), 0, 0.08), (1.5, c + _up(0.1), 0, 0.08),
                    (2.5, c, 0, 0.08), (2.8, c, 0, 0.0), (3.5, c + _up(0.2), 0, 0.0),
                    (5.0, b, 0, 0.0), (6.0, b, tilt, 0.0), (7.0, b, tilt, 0.0),
                    (8.0, b, 0, 0.0), (9.5, c, 0, 0.0), (9.8, c, 0, 0.08),
                    (10.5, c + _up(0.15), 0, 0.08)], TABLE)


def insert(descent_time=4.0):
    r, s = np.array([0.45, -0.15, 0.008]), np.array([0.55, 0.15, 0.0])
    return _record([(0, (0.4, 0, 0.3), 0, 0.08), (1.5, r + _up(0.1), 0, 0.08),
                    (2.5, r, 0, 0.08), (2.8, r, 0, 0.0), (3.5, r + _up(0.2), 0, 0.0),
                    (5.0, s + _up(0.2), 0, 0.0),
                    (5.0 + descent_time, s + _up(0.08), 0, 0.0),
                    (5.3 + descent_time, s + _up(0.08), 0, 0.08),
                    (6.0 + descent_time, s + _up(0.25), 0, 0.08)], RINGS)


def test_pick_and_place_frames_events_and_end_scene():
    m = summarize([pick_and_place()])
    assert m.action == "pick_and_place"
    assert [(f.role, f.label) for f in m.frames] == [("object", "apple"), ("target", "plate")]
    kinds = [(e.kind, e.label) for e in m.events]
    assert kinds == [("grasp", "apple"), ("release", "plate")]
    grasp, release = m.events
    assert grasp.phase == pytest.approx(3.15 / 7.5, abs=0.02)
    assert release.phase == pytest.approx(6.45 / 7.5, abs=0.02)
    assert m.placed_on == {"apple": "plate"}
    assert m.max_tilt < 1e-6


def test_pour_is_a_tilt_above_a_container():
    m = summarize([pour()])
    assert m.action == "pick_and_pour"
    assert [(f.role, f.label) for f in m.frames] == [("source", "potted_meat_can"),
                                                     ("target", "cracker_box")]
    assert np.rad2deg(m.max_tilt) == pytest.approx(100.0, abs=0.5)
    assert any("pour" in e for e in m.evidence)


def test_small_tilt_is_not_a_pour():
    m = summarize([pour(tilt=20.0)])
    assert m.action == "pick_and_place"  # released back where it started: closest approach
    assert m.frames[0].label == "potted_meat_can"


def test_insert_is_a_slow_precise_descent_onto_a_shaft():
    m = summarize([insert()])
    assert m.action == "insert"
    assert [(f.role, f.label) for f in m.frames] == [("ring", "bearing_ring"),
                                                     ("station", "measurement_station")]
    assert [e.kind for e in m.events] == ["grasp", "descent", "release"]


def test_fast_descent_is_a_place_not_an_insert():
    m = summarize([insert(descent_time=0.5)])  # 20 cm/s
    assert m.action == "pick_and_place"
    assert m.frames[1].label == "measurement_station"


def test_majority_vote_over_demonstrations():
    m = summarize([pick_and_place(), pick_and_place(dx=0.02), pour()])
    assert m.action == "pick_and_place" and m.n_demos == 3
    assert m.labels == ["apple", "plate"]
    assert "2/3 demonstrations agree" in m.evidence[-1]


def test_no_grasp_gives_no_frames():
    rec = _record([(0, (0.4, 0, 0.3), 0, 0.08), (2, (0.5, 0, 0.2), 0, 0.08)], TABLE)
    m = summarize([rec])
    assert m.frames == [] and m.action == "unknown"
    with pytest.raises(ValueError):
        summarize([])


@pytest.mark.parametrize(("make", "action", "roles"), [
    (pick_and_place, "pick_and_place", {"object": "apple", "target": "plate"}),
    (pour, "pick_and_pour", {"source": "potted_meat_can", "target": "cracker_box"}),
    (insert, "insert", {"ring": "bearing_ring", "station": "measurement_station"}),
])
def test_schema_written_from_the_motion(make, action, roles):
    from core.perception.types import DetectedObject, Observation
    from core.vlm.writer import write_schema
    rec = make()
    obs = Observation([DetectedObject.from_dict(o) for o in rec.objects])
    schema = write_schema(summarize([rec]), obs)
    assert schema.action == action and schema.skill_name == action
    assert {r: p.object for r, p in schema.parameters.items()} == roles
    assert schema.object_order == list(roles)
    assert schema.phases()[0] == "grasp" and len(schema.phases()) == 2


def test_fingers_stopped_by_the_object_still_count_as_a_grasp():
    m = summarize([pick_and_place(closed=0.0745)])  # the apple holds the fingers 5.5 mm in
    assert m.action == "pick_and_place" and m.labels == ["apple", "plate"]


@pytest.mark.slow
@pytest.mark.parametrize(("task", "objects", "action", "labels"), [
    ("pick_and_place", {"pick": "apple", "place": "plate"}, "pick_and_place",
     ["apple", "plate"]),
    ("pick_and_pour", {"source": "potted_meat_can", "target": "cracker_box"}, "pick_and_pour",
     ["potted_meat_can", "cracker_box"]),
    ("pick_and_pour", {"source": "cracker_box", "target": "master_chef_can"}, "pick_and_pour",
     ["cracker_box", "master_chef_can"]),
    # the ring is handed to the arm before recording: held, not a frame
    ("insert", {"ring": "bearing_ring", "station": "measurement_station"}, "insert",
     ["measurement_station"]),
])
def test_scripted_demonstrations_in_pybullet(task, objects, action, labels):
    from core.robot.demonstrator import demonstration_set
    m = summarize(list(demonstration_set(task, n=2, seed=3, **objects)))
    assert m.action == action
    assert m.labels == labels
