"""Small real skills for the skill-library tests: synthetic pick-and-place recordings, a fitted
TP-KMP and a valid schema (no stand-ins: the real Recording, TPKMP and SkillSchema)."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

import numpy as np

from core.robot.recording import Recording
from core.tpkmp import TPKMP, Demonstration, Frame
from core.vlm.schema import SkillSchema
from skill_library import Skill, make_provenance


@contextmanager
def single_blas_thread() -> Iterator[None]:
    """Run with one BLAS thread: on 2 busy cores, threaded OpenBLAS makes the small Cholesky
    factorisations here ~15x slower (measured 4.3 ms vs 0.26 ms for 175 x 175)."""
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:  # optional: only speed depends on it
        yield
        return
    with threadpool_limits(limits=1, user_api="blas"):
        yield


HYPER = {"n_components": 5, "n_reference": 25, "length_scale": 0.1}
FRAMES = ["apple", "plate"]
DOWN = np.array([1.0, 0.0, 0.0, 0.0])  # gripper pointing down


def pick_place_recording(seed: int, n: int = 150) -> Recording:
    """A 1.5 s demonstration: descend onto the apple, close, carry to above the plate, open."""
    rng = np.random.default_rng(seed)
    apple = np.array([0.5, -0.15, 0.03]) + rng.uniform(-0.05, 0.05, 3) * [1, 1, 0]
    plate = np.array([0.5, 0.2, 0.01]) + rng.uniform(-0.05, 0.05, 3) * [1, 1, 0]
    t = np.linspace(0.0, 1.5, n)
    s = t / t[-1]
    start = np.array([0.4, 0.0, 0.4])
    w1 = np.clip(s / 0.4, 0, 1)[:, None]
    w2 = np.clip((s - 0.5) / 0.4, 0, 1)[:, None]
    smooth = lambda w: w * w * (3 - 2 * w)  # noqa: E731
    grasp = apple + np.array([0, 0, 0.02])
    place = plate + np.array([0, 0, 0.08])
    pos = start + smooth(w1) * (grasp - start) + smooth(w2) * (place - grasp)
    pos = pos + 0.001 * np.sin(7 * s + seed)[:, None]
    gripper = np.where((s > 0.42) & (s < 0.92), 0.02, 0.08)
    objects = [
        {"label": "apple", "position": apple, "quaternion": [0, 0, 0, 1], "size": [0.07] * 3},
        {"label": "plate", "position": plate, "quaternion": [0, 0, 0, 1],
         "size": [0.2, 0.2, 0.02]},
    ]
    return Recording(t, pos, np.tile(DOWN, (n, 1)), gripper, objects=objects,
                     meta={"scene": "synthetic", "seed": seed,
                           "demonstrator": "scripted:pick_and_place", "created": 1.7e9 + seed})


def frames_of(rec: Recording) -> dict[str, Frame]:
    """The recording's objects as task frames."""
    return {o["label"]: Frame(o["position"], o["quaternion"]) for o in rec.objects}


def fit_model(recordings: list[Recording]) -> TPKMP:
    demos = [Demonstration(r.time, r.position, r.quaternion, r.gripper, frames_of(r))
             for r in recordings]
    return TPKMP.fit(demos, frames=FRAMES, **HYPER)


def make_schema(name: str) -> SkillSchema:
    return SkillSchema.from_dict({
        "skill_name": name,
        "explanation": "Pick up an object and place it on a target surface.",
        "example_usage": "put the apple (0.07 m) on the plate (0.20 m)",
        "preconditions": ["the apple is reachable", "the plate is free"],
        "postconditions": ["the apple rests on the plate"],
        "primitive_skills": [
            {"name": "grasp", "phase": 1, "frame_role": "pick_object",
             "description": "grasp the object from above"},
            {"name": "place", "phase": 2, "frame_role": "place_target",
             "description": "carry it above the target and release"},
        ],
        "parameters": {
            "pick_object": {"description": "the object to pick", "object": "apple"},
            "place_target": {"description": "where to put it", "object": "plate"},
        },
        "object_order": ["pick_object", "place_target"],
        "action": "pick_and_place",
        "verbs": ["put", "place"],
    })


def make_skill(name: str = "pick_and_place", seeds: tuple[int, ...] = (0, 1, 2),
               model: TPKMP | None = None) -> Skill:
    """A real skill: recordings from ``seeds``, a TP-KMP fitted to them (or ``model``)."""
    recs = [pick_place_recording(s) for s in seeds]
    model = model if model is not None else fit_model(recs)
    prov = make_provenance(scene="synthetic", demonstrator="scripted:pick_and_place",
                           n_demos=len(recs), hyperparameters=HYPER)
    return Skill(name, model, make_schema(name), recs, prov)


def unseen_frames(shift: float = 0.0) -> dict[str, Frame]:
    """Frames not seen in the demonstrations (rotated plate), for prediction checks."""
    yaw = 0.4 + shift
    return {"apple": Frame([0.45 + shift, -0.1, 0.03], [0, 0, 0, 1]),
            "plate": Frame([0.55, 0.25, 0.01], [0, 0, np.sin(yaw / 2), np.cos(yaw / 2)])}


def predict(model: TPKMP, frames: dict[str, Frame] | None = None, n: int = 50):
    return model.predict(frames or unseen_frames(), np.linspace(0.0, 1.0, n))
