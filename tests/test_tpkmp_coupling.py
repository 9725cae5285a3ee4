"""The orientation follows the frame that governs the position: the coupling
(core.tpkmp.coupling) and the orientation lever (``orientation_lever``, a frame no surer of the
hand's turn than of its place)."""

import numpy as np
import pytest

from core.tpkmp import TPKMP, Frame
from core.tpkmp.composition import compose
from core.tpkmp.coupling import GAIN, coupling_scale, coupling_weights
from core.tpkmp.model import DEFAULTS
from core.tpkmp.serial import HYPER_BOUNDS, validate_hyper
from core.tpkmp.synthetic import pick_place_demos

LEVER = 0.5


def _cov(pos_sd: float, rot_sd: float) -> np.ndarray:
    return np.diag([pos_sd**2] * 3 + [rot_sd**2] * 3 + [1e-6])


def _yaw(q: np.ndarray) -> float:
    """Yaw (rad) of a gripper-down quaternion: the angle of its x axis in the table plane."""
    x, y, z, w = q
    ax = np.array([1 - 2 * (y * y + z * z), 2 * (x * y + z * w)])
    return float(np.arctan2(ax[1], ax[0]))


def _angle(a: float, b: float) -> float:
    return float(abs(np.angle(np.exp(1j * (a - b)))))


def test_weights_follow_the_position_governor_unless_outdone_on_orientation():
    # frame 0 knows where the hand is (3 mm) and frame 1 does not (20 cm); their orientation
    # sds are 1.2 and 2 degrees: a tie by Eq. 1's margin, so frame 1 yields
    cov = np.stack([_cov(0.003, np.radians(1.2))[None], _cov(0.2, np.radians(2.0))[None]])
    w = coupling_weights(cov)
    assert w[0, 1, 0] == pytest.approx(1.0)
    assert w[1, 0, 0] == 0.0 and w[0, 0, 0] == 0.0
    # frame 1 clearly surer of the orientation (0.5 vs 3 degrees: 0.044 rad > 2 tau): it keeps it
    cov = np.stack([_cov(0.003, np.radians(3.0))[None], _cov(0.2, np.radians(0.5))[None]])
    assert coupling_weights(cov)[0, 1, 0] == 0.0
    # nobody governs where both are loose, or where both are equally sure of the position
    cov = np.stack([_cov(0.05, 0.02)[None], _cov(0.2, 0.03)[None]])
    assert not coupling_weights(cov).any()
    cov = np.stack([_cov(0.003, 0.02)[None], _cov(0.004, 0.03)[None]])
    assert not coupling_weights(cov).any()
    # halfway up each ramp: margin 1.5 tau, std 1.5 CERTAIN -> 0.5 * 0.5
    cov = np.stack([_cov(0.015, 0.02)[None], _cov(0.03, 0.02)[None]])
    assert coupling_weights(cov)[0, 1, 0] == pytest.approx(0.25)


def test_scale_is_smooth_and_interpolated():
    grid = np.linspace(0.0, 1.0, 201)
    sure, loose = _cov(0.003, 0.02), _cov(0.2, 0.03)
    governed = (grid > 0.4) & (grid < 0.6)
    cov = np.stack([np.where(governed[:, None, None], sure, loose), np.stack([loose] * 201)])
    scale = coupling_scale(np.array([0.1, 0.5, 0.9]), cov, grid)
    assert scale.shape == (2, 3)
    assert np.allclose(scale[0], 1.0)  # frame 0 never yields
    assert scale[1, 1] == pytest.approx(GAIN, rel=1e-3)  # inside the governed stretch
    assert scale[1, [0, 2]] == pytest.approx([1.0, 1.0], abs=1e-3)


def _demos_that_never_turn():
    """Two demonstrations in which neither object is turned (yaws fixed), only moved."""
    return pick_place_demos(2, seed=3, yaws={"object": 0.3, "target": -0.2})


def _turned_frames(demos) -> dict[str, Frame]:
    obj = demos[0].frames["object"]
    half = (0.3 + np.radians(40.0)) / 2
    return {"object": Frame(obj.position + [0.03, 0.02, 0.0], [0, 0, np.sin(half), np.cos(half)]),
            "target": demos[0].frames["target"]}


def test_grasp_turns_with_the_object_when_the_demos_never_turned_it():
    demos = _demos_that_never_turn()
    plain = TPKMP.fit(demos)
    coupled = TPKMP.fit(demos, coupling=True)
    frames = _turned_frames(demos)
    grasp = np.array([0.47, 0.5])  # the hand at the object, gripper closing (synthetic keyframes)
    yaw = 0.3 + np.radians(40.0)
    off_plain = [_angle(_yaw(q), yaw) for q in plain.predict(frames, grasp).quaternion]
    off_coupled = [_angle(_yaw(q), yaw) for q in coupled.predict(frames, grasp).quaternion]
    # both frames were "certain" of the grasp yaw: the plain product closes between them
    assert min(off_plain) > np.radians(5.0)
    assert max(off_coupled) < np.radians(1.0)
    # where the hand goes is the same either way (the object frame governs it already)
    p_plain = plain.predict(frames, grasp).position
    p_coupled = coupled.predict(frames, grasp).position
    assert np.abs(p_plain - p_coupled).max() < 1e-3


@pytest.mark.parametrize("hyper", [{"coupling": True}, {"orientation_lever": LEVER}])
def test_place_keeps_the_orientation_of_the_frame_sure_of_it(hyper):
    demos = pick_place_demos(4, seed=5)
    plain = TPKMP.fit(demos)
    coupled = TPKMP.fit(demos, **hyper)
    frames = {"object": Frame([0.45, -0.25, 0.02], [0, 0, np.sin(0.4), np.cos(0.4)]),
              "target": Frame([0.55, 0.3, 0.02], [0, 0, np.sin(-0.3), np.cos(-0.3)])}
    phase = np.linspace(0.0, 1.0, 101)
    a, b = plain.predict(frames, phase), coupled.predict(frames, phase)
    # four demonstrations that turn both objects: where a frame governs, the data already
    # decided (grasp and carry off in the object's frame, place in the target's) and the
    # orientation moves by less than a degree; the hand goes where it went
    assert np.abs(a.position - b.position).max() < 2e-3
    dots = np.abs(np.sum(a.quaternion * b.quaternion, axis=1))
    turn = np.degrees(2 * np.arccos(np.clip(dots, -1, 1)))
    governed = ((phase >= 0.32) & (phase <= 0.62)) | (phase >= 0.94)
    assert turn[governed].max() < 1.0
    # in between, the geometric hand-over keeps the turn within 12 degrees of the plain product's
    assert turn.max() < 12.0


def test_with_the_lever_the_grasp_turns_with_the_object_the_demos_never_turned():
    """Both frames at the fusion floor on the grasp's turn; the target's frame, 10 cm or more
    unsure of where the hand is, yields the turn with the lever, and where the hand goes does
    not change."""
    demos = _demos_that_never_turn()
    plain = TPKMP.fit(demos)
    lever = TPKMP.fit(demos, orientation_lever=LEVER)
    frames = _turned_frames(demos)
    grasp = np.array([0.47, 0.5])  # the hand at the object, the gripper closing
    yaw = 0.3 + np.radians(40.0)
    off_plain = [_angle(_yaw(q), yaw) for q in plain.predict(frames, grasp).quaternion]
    off_lever = [_angle(_yaw(q), yaw) for q in lever.predict(frames, grasp).quaternion]
    assert min(off_plain) > np.radians(5)
    assert max(off_lever) < np.radians(2)
    p_plain, p_lever = plain.predict(frames, grasp).position, lever.predict(frames, grasp).position
    assert np.abs(p_plain - p_lever).max() < 1e-3


def test_the_lever_leaves_a_single_frame_and_a_composition_alone_and_is_bounded():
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


def test_composition_drops_the_parts_coupling():
    a = TPKMP.fit(pick_place_demos(3, seed=1), coupling=True)
    b = TPKMP.fit(pick_place_demos(3, seed=2), coupling=True)
    composed = compose([(a, "object"), (b, "target")])
    assert "coupling" not in composed.hyper


def test_every_hyperparameter_has_a_bound_and_coupling_is_a_bool():
    assert set(DEFAULTS) <= set(HYPER_BOUNDS)
    validate_hyper({"coupling": True}, "model.hyper")
    with pytest.raises(ValueError, match="coupling"):
        validate_hyper({"coupling": 3}, "model.hyper")
