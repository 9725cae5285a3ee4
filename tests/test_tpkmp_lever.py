"""A frame is no surer of the hand's turn than of its place (``orientation_lever``)."""

import numpy as np
import pytest

from core.tpkmp import TPKMP, Frame
from core.tpkmp.composition import compose
from core.tpkmp.serial import validate_hyper
from core.tpkmp.synthetic import pick_place_demos

LEVER = 0.5


def _yaw(q: np.ndarray) -> float:
    """Yaw (rad) of a gripper-down quaternion: the angle of its x axis in the table plane."""
    x, y, z, w = q
    return float(np.arctan2(2 * (x * y + z * w), 1 - 2 * (y * y + z * z)))


def _off(a: float, b: float) -> float:
    return float(abs(np.angle(np.exp(1j * (a - b)))))


def test_the_grasp_turns_with_the_object_when_two_demos_never_turned_it():
    """Two demonstrations with both objects at fixed yaws: both frames are at the fusion floor
    on the grasp's turn, so the plain product closes the hand between them for an object
    turned 40 degrees; the target's frame, 10 cm or more unsure of where the hand is, yields
    the turn with the lever, and where the hand goes does not change."""
    demos = pick_place_demos(2, seed=3, yaws={"object": 0.3, "target": -0.2})
    plain = TPKMP.fit(demos)
    lever = TPKMP.fit(demos, orientation_lever=LEVER)
    obj = demos[0].frames["object"]
    half = (0.3 + np.radians(40.0)) / 2
    frames = {"object": Frame(obj.position + [0.03, 0.02, 0.0], [0, 0, np.sin(half), np.cos(half)]),
              "target": demos[0].frames["target"]}
    grasp = np.array([0.47, 0.5])  # the hand at the object, the gripper closing
    yaw = 0.3 + np.radians(40.0)
    assert min(_off(_yaw(q), yaw) for q in plain.predict(frames, grasp).quaternion) > np.radians(5)
    assert max(_off(_yaw(q), yaw) for q in lever.predict(frames, grasp).quaternion) < np.radians(2)
    p_plain, p_lever = plain.predict(frames, grasp).position, lever.predict(frames, grasp).position
    assert np.abs(p_plain - p_lever).max() < 1e-3


def test_with_four_demos_that_turn_the_objects_the_lever_changes_little():
    demos = pick_place_demos(4, seed=5)
    plain = TPKMP.fit(demos)
    lever = TPKMP.fit(demos, orientation_lever=LEVER)
    frames = {"object": Frame([0.45, -0.25, 0.02], [0, 0, np.sin(0.4), np.cos(0.4)]),
              "target": Frame([0.55, 0.3, 0.02], [0, 0, np.sin(-0.3), np.cos(-0.3)])}
    phase = np.linspace(0.0, 1.0, 101)
    a, b = plain.predict(frames, phase), lever.predict(frames, phase)
    assert np.abs(a.position - b.position).max() < 2e-3  # the hand goes where it went
    dots = np.abs(np.sum(a.quaternion * b.quaternion, axis=1))
    turn = np.degrees(2 * np.arccos(np.clip(dots, -1, 1)))
    governed = ((phase >= 0.32) & (phase <= 0.62)) | (phase >= 0.94)  # grasp, carry, place
    assert turn[governed].max() < 1.0
    assert turn.max() < 12.0


def test_a_single_frame_and_a_composition_are_unchanged_and_the_lever_is_bounded():
    demos = pick_place_demos(3, seed=1)
    one = [d.__class__(d.time, d.position, d.quaternion, d.gripper,
                       {"object": d.frames["object"]}) for d in demos]
    a, b = TPKMP.fit(one), TPKMP.fit(one, orientation_lever=LEVER)
    frames = {"object": demos[0].frames["object"]}
    np.testing.assert_allclose(a.predict(frames, 50).quaternion, b.predict(frames, 50).quaternion)
    composed = compose([(TPKMP.fit(demos, orientation_lever=LEVER), "object"),
                        (TPKMP.fit(pick_place_demos(3, seed=2)), "target")])
    assert "orientation_lever" not in composed.hyper  # governance decides there
    validate_hyper({"orientation_lever": None}, "model.hyper")
    validate_hyper({"orientation_lever": 0.5}, "model.hyper")
    for bad in (0.0, -1.0, "0.5", True):
        with pytest.raises(ValueError, match="orientation_lever"):
            validate_hyper({"orientation_lever": bad}, "model.hyper")
