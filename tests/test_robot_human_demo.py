"""Human-style demonstrations (variation as people give it) and the check of every demonstration
against the task it was meant to show."""

import numpy as np
import pytest

from core.robot.demo_check import check_demonstration
from core.robot.demonstrator import Habits, scripted_demo
from core.robot.scenes import make_scene
from core.robot.teach import Teleop
from core.robot.world import World


def test_habits_follow_their_documented_distributions():
    assert Habits.draw("scripted", np.random.default_rng(0)) == Habits()
    rng = np.random.default_rng(1)
    draws = [Habits.draw("human", rng) for _ in range(200)]
    for h in draws:
        assert h.speed == (0.6, 1.6) and h.warp == 0.5
        assert 1 <= len(h.pauses) <= 2
        assert all(0 <= i < 8 and 0.2 <= s <= 1.0 for i, s in h.pauses)
        amp, hz, _ = h.tremor
        assert 0.001 <= amp <= 0.002 and 8.0 <= hz <= 12.0
        assert h.grasp_shift == 0.010 and h.grasp_turn == pytest.approx(np.radians(10))
    assert {len(h.pauses) for h in draws} == {1, 2}
    with pytest.raises(ValueError, match="unknown demonstration style"):
        Habits.draw("robotic", rng)


def _demo(style: str, seed: int = 3):
    spec = make_scene("pick_place", seed=seed)
    with World(seed=seed) as world:
        world.load_scene(spec)
        rec = scripted_demo(world, "pick_and_place", rng=np.random.default_rng(seed),
                            style=style)
        verdict = check_demonstration(world, rec, "pick_and_place", rec.meta["roles"])
    return rec, verdict


@pytest.fixture(scope="module")
def demos():
    return {style: _demo(style) for style in ("scripted", "human")}


def test_a_human_style_demonstration_still_shows_the_task(demos):
    for style, (rec, verdict) in demos.items():
        assert verdict.ok, (style, verdict.reason)
        assert rec.meta["style"] == style and rec.meta["safety"] is None


def _band_amplitude(rec, lo: float = 8.0, hi: float = 12.0) -> float:
    """Amplitude (m) of the TCP's motion within [lo, hi] Hz (band-passed by FFT, the slow
    motion removed first with a 0.25 s moving average)."""
    k = np.ones(25) / 25
    slow = np.column_stack([np.convolve(rec.position[:, a], k, "same") for a in range(3)])
    r = (rec.position - slow)[50:-50]
    spec = np.fft.rfft(r, axis=0)
    f = np.fft.rfftfreq(len(r), 1.0 / rec.rate)
    spec[(f < lo) | (f > hi)] = 0.0
    band = np.fft.irfft(spec, n=len(r), axis=0)
    return float(np.sqrt(2.0 * (band**2).sum(axis=1).mean()))


def test_the_hand_trembles_at_8_to_12_hz_by_1_to_2_mm(demos):
    human = _band_amplitude(demos["human"][0])
    assert 0.0008 < human < 0.0025  # 1-2 mm drawn, as the TCP shows it
    assert _band_amplitude(demos["scripted"][0]) < 0.1 * human


def test_a_person_grasps_somewhat_off_centre_and_the_habits_are_recorded(demos):
    rec, _ = demos["human"]
    habits = rec.meta["habits"]
    assert habits["speed"] == [0.6, 1.6] and 1 <= len(habits["pauses"]) <= 2
    starts = {o["label"]: np.asarray(o["position"]) for o in rec.objects}
    close = int(np.flatnonzero(rec.gripper < 0.04)[0])
    off = rec.position[close, :2] - starts["apple"][:2]
    s_rec, _ = demos["scripted"]
    s_close = int(np.flatnonzero(s_rec.gripper < 0.04)[0])
    s_off = s_rec.position[s_close, :2] - {o["label"]: np.asarray(o["position"])
                                           for o in s_rec.objects}["apple"][:2]
    assert np.linalg.norm(s_off) < 0.004
    assert np.linalg.norm(off) <= 0.015  # within the +-10 mm shift and the tremor


def test_an_aimless_or_missed_demonstration_is_refused_with_the_reason():
    spec = make_scene("pick_place", seed=1)
    with World(seed=1) as world:
        world.load_scene(spec)
        tele = Teleop(world)
        tele.start_recording()
        tele.translate(x=3)
        tele.step(1.0)
        aimless = tele.stop_recording()
        verdict = check_demonstration(world, aimless, "pick_and_place",
                                      {"pick": "apple", "place": "plate"})
        assert not verdict.ok and verdict.reason.startswith("the gripper never closed")
        assert not check_demonstration(world, aimless, None, {}).ok
        # closing the gripper in mid-air, far from the apple
        tele.start_recording()
        tele.translate(z=-2)
        tele.step(0.5)
        tele.toggle_gripper()
        tele.step(0.8)
        missed = tele.stop_recording()
        tele.close()
        verdict = check_demonstration(world, missed, "pick_and_place",
                                      {"pick": "apple", "place": "plate"})
    assert not verdict.ok and "never closed near the apple" in verdict.reason
