"""Demonstrations that start with the object already in the hand (the Fig. 1 insert skill), and a
pour whose TCP is beside, not above, the target's mouth."""

import numpy as np
import pytest
from test_vlm_motion import RINGS, TABLE, _obj, _record, _up

from core.perception.types import DetectedObject, Observation
from core.vlm.motion import summarize
from core.vlm.writer import write_schema


def held_insert(station_xy=(0.55, 0.15), descent_time=4.0):
    """The ring is in the closed gripper at the start (at home), carried to the station and
    slid down its shaft; the gripper opens at the seat."""
    s = np.array([*station_xy, 0.0])
    ring_in_hand = _obj("bearing_ring", (0.4, 0.0), z=0.296)
    objs = [ring_in_hand, RINGS[1], _obj("measurement_station", station_xy)]
    return _record([(0, (0.4, 0, 0.3), 0, 0.0), (1.5, s + _up(0.2), 0, 0.0),
                    (1.5 + descent_time, s + _up(0.08), 0, 0.0),
                    (1.8 + descent_time, s + _up(0.08), 0, 0.08),
                    (2.5 + descent_time, s + _up(0.25), 0, 0.08)], objs)


def _obs(rec):
    return Observation([DetectedObject(o["label"], o["position"], o["quaternion"], o["size"])
                        for o in rec.objects])


def test_held_object_is_not_a_frame_and_the_goal_is_found():
    recs = [held_insert(), held_insert((0.50, 0.10))]
    m = summarize(recs)
    assert m.action == "insert"
    assert m.held == "bearing_ring"
    assert [(f.role, f.label) for f in m.frames] == [("station", "measurement_station")]
    assert m.events[0].kind == "held" and m.events[0].phase == 0.0


def test_held_schema_has_one_frame_and_a_holding_precondition():
    recs = [held_insert(), held_insert((0.50, 0.10))]
    schema = write_schema(summarize(recs), _obs(recs[0]), name_hint="insert")
    assert schema.skill_name == "insert"
    assert schema.action == "insert"
    assert schema.phases() == ["insert"]          # no grasp: it composes with another's grasp
    assert schema.object_order == ["station"]
    assert schema.parameters["station"].object == "measurement_station"
    assert "the bearing ring is held in the gripper" in schema.preconditions
    assert all("{" not in p for p in schema.preconditions + schema.postconditions)


def test_pour_with_the_tcp_beside_the_target_mouth_is_a_pour():
    c = np.array([0.45, 0.0, 0.041])
    box = TABLE[3]  # cracker box at (0.65, -0.05), 0.158 long
    beside = np.array([box["position"][0] + 0.10, box["position"][1], 0.30])  # off its rim
    rec = _record([(0, (0.4, 0, 0.3), 0, 0.08), (1.5, c + _up(0.1), 0, 0.08),
                   (2.5, c, 0, 0.08), (2.8, c, 0, 0.0), (3.5, c + _up(0.2), 0, 0.0),
                   (5.0, beside, 0, 0.0), (6.0, beside, 100.0, 0.0),
                   (7.0, beside, 100.0, 0.0), (8.0, beside, 0, 0.0)], TABLE)
    m = summarize([rec])
    assert m.action == "pick_and_pour"
    assert [(f.role, f.label) for f in m.frames] == [("source", "potted_meat_can"),
                                                     ("target", "cracker_box")]
    assert np.rad2deg(m.max_tilt) == pytest.approx(100.0, abs=0.5)
