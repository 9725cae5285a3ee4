"""Real skills and libraries for the TUI tests (imported by the other test_tui_* files).

The skills are real: recordings, a TP-KMP fitted on synthetic pick-and-place demonstrations
(``core.tpkmp.synthetic``) and a valid schema.
"""

from __future__ import annotations

import functools
import time

import numpy as np

from core.robot.recording import Recording
from core.tpkmp import TPKMP
from core.tpkmp.synthetic import pick_place_demos
from core.vlm.schema import SkillSchema
from skill_library.library import SkillLibrary
from skill_library.skill import Skill, make_provenance

HYPER = {"n_components": 6, "n_reference": 40, "length_scale": 0.08, "gmm_samples": 120,
         "dtw_samples": 120}
SIZES = {"apple": [0.075, 0.075, 0.075], "plate": [0.26, 0.26, 0.02]}


def schema(name: str) -> SkillSchema:
    return SkillSchema.from_dict({
        "skill_name": name,
        "explanation": "Pick up an object and place it on a target surface.",
        "example_usage": f"{name}(object=apple, target=plate)",
        "preconditions": ["the object is reachable"],
        "postconditions": ["the object rests on the target"],
        "primitive_skills": [
            {"name": "grasp", "phase": 1, "frame_role": "object",
             "description": "grasp the object from above"},
            {"name": "place", "phase": 2, "frame_role": "target",
             "description": "carry it above the target and release"},
        ],
        "parameters": {"object": {"description": "the object to pick", "object": "apple"},
                       "target": {"description": "where to put it", "object": "plate"}},
        "object_order": ["object", "target"],
        "action": "pick_and_place",
        "verbs": ["put", "place"],
    })


@functools.cache
def _fitted(seed: int) -> tuple[TPKMP, tuple[Recording, ...]]:
    demos = pick_place_demos(n_demos=3, duration=2.0, seed=seed)
    recs = []
    for d in demos:
        objects = [{"label": label, "position": d.frames[role].position,
                    "quaternion": d.frames[role].quaternion, "size": SIZES[label]}
                   for role, label in (("object", "apple"), ("target", "plate"))]
        recs.append(Recording(d.time, d.position, d.quaternion, d.gripper, objects=objects,
                              meta={"scene": "synthetic", "demonstrator": "scripted:pick_and_place",
                                    "created": 1.8e9}))
    return TPKMP.fit(demos, frames=["object", "target"], **HYPER), tuple(recs)


def synthetic_skill(name: str = "pick_and_place", seed: int = 0) -> Skill:
    """A real pick-and-place skill with frames ``object`` (apple) and ``target`` (plate)."""
    model, recs = _fitted(seed)
    prov = make_provenance(scene="synthetic", demonstrator="scripted:pick_and_place",
                           n_demos=len(recs), hyperparameters=HYPER,
                           created="2026-01-01T00:00:00+00:00")
    return Skill(name, model, schema(name), list(recs), prov)


def library_with(root, names=("pick_and_place", "place_fruit")) -> SkillLibrary:
    """A library at ``root`` holding synthetic skills under ``names``."""
    lib = SkillLibrary.init(root, empty=True)
    for i, n in enumerate(names):
        lib.add(synthetic_skill(n, seed=i))
    return lib


async def wait_idle(pilot, app, timeout: float = 30.0) -> None:
    """Pause until no core job runs (and its messages are handled)."""
    t0 = time.monotonic()
    await pilot.pause(0.05)
    while app.busy:
        if time.monotonic() - t0 > timeout:
            raise TimeoutError(f"still busy with {app.job_name}")
        await pilot.pause(0.05)
    await pilot.pause(0.05)


async def type_line(pilot, text: str, keys: bool = True) -> None:
    """Type ``text`` key by key (or paste it when ``keys`` is false) and press enter."""
    if keys:
        for ch in text:
            await pilot.press("space" if ch == " " else ch)
    else:
        pilot.app.chat.query_one("#command").value = text
    await pilot.press("enter")


async def wait_rows(pilot, n: int, timeout: float = 30.0) -> None:
    """Pause until the library screen's table shows ``n`` rows."""
    t0 = time.monotonic()
    while pilot.app.screen.query_one("DataTable").row_count != n:
        if time.monotonic() - t0 > timeout:
            raise TimeoutError("library rows not shown")
        await pilot.pause(0.05)
    await pilot.pause(0.1)


async def wait_detail(pilot, text: str, timeout: float = 30.0) -> None:
    """Pause until the library screen's detail pane (loaded off the UI thread) shows ``text``."""
    t0 = time.monotonic()
    while text not in str(pilot.app.screen.query_one("#detail").render()):
        if time.monotonic() - t0 > timeout:
            raise TimeoutError(f"detail {text!r} not shown")
        await pilot.pause(0.05)


def test_synthetic_skill_round_trips_through_a_library(tmp_path):
    lib = library_with(tmp_path / "lib", names=("pick_and_place",))
    s = lib.load("pick_and_place")
    assert s.frame_names == ["object", "target"] and len(s.recordings) == 3
    traj = s.model.predict({"object": _frame(s, 0, "apple"),
                            "target": _frame(s, 0, "plate")}, 50)
    # the grasp happens at the apple of the first demonstration (within 2 cm)
    apple = np.asarray(s.recordings[0].object("apple")["position"])
    assert np.min(np.linalg.norm(traj.position - apple, axis=1)) < 0.02


def _frame(skill, i, label):
    from core.tpkmp import Frame

    o = skill.recordings[i].object(label)
    return Frame(o["position"], o["quaternion"])
