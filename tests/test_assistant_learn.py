"""Learning skills: the shipped seeds retrain to the shipped models, their schemas are right, a
learned pick-and-place generalises to new object poses in the simulated arm, and bad input is a
clear error that loses nothing."""

from __future__ import annotations

import shutil

import numpy as np
import pytest

from core.assistant.learn import LEARN_HYPER, LearningError, fit_model, learn_skill
from core.assistant.seeds import retrain_seeds
from core.assistant.session import Assistant
from core.tpkmp import Frame
from core.vlm.reasoner import make_reasoner
from skill_library.library import SEEDS_DIR, SkillLibrary, load_skill_dir

FRAMES = {
    "pick_and_place": {"object": Frame([0.47, -0.18, 0.0375], [0, 0, 0, 1]),
                       "target": Frame([0.52, 0.20, 0.012], [0, 0, 0, 1])},
    "pick_and_pour": {"source": Frame([0.47, -0.15, 0.041], [0, 0, -0.38, 0.925]),
                      "target": Frame([0.50, 0.17, 0.105], [0, 0, -0.38, 0.925])},
}


@pytest.fixture(scope="module")
def reasoner():
    return make_reasoner("embedded")


@pytest.mark.parametrize("name", ["pick_and_place", "pick_and_pour"])
def test_seed_retrains_to_the_shipped_model(name):
    shipped = load_skill_dir(SEEDS_DIR / name)
    assert len(shipped.recordings) == 4
    model = fit_model(shipped.recordings, shipped.schema, **shipped.provenance["hyperparameters"])
    phase = np.linspace(0, 1, 50)
    a, b = shipped.model.predict(FRAMES[name], phase), model.predict(FRAMES[name], phase)
    np.testing.assert_allclose(b.position, a.position, atol=1e-9)
    np.testing.assert_allclose(b.quaternion, a.quaternion, atol=1e-9)
    np.testing.assert_allclose(b.covariance, a.covariance, atol=1e-12)


def test_retraining_the_seeds_keeps_their_recordings(tmp_path):
    """``python -m core.assistant.seeds --retrain``: the model is trained again with the current
    learning; the demonstrations and the schema are the shipped ones, byte for byte."""
    shutil.copytree(SEEDS_DIR / "pick_and_place", tmp_path / "pick_and_place")
    model_path = tmp_path / "pick_and_place" / "skill.yaml"
    text = model_path.read_text()
    model_path.write_text(text.replace("extrapolation: true", "extrapolation: false"))
    assert not load_skill_dir(model_path.parent).model.hyper["extrapolation"]
    assert retrain_seeds(tmp_path, only=["pick_and_place"]) == ["pick_and_place"]
    for demo in sorted((SEEDS_DIR / "pick_and_place" / "demos").glob("*.npz")):
        assert (tmp_path / "pick_and_place" / "demos" / demo.name).read_bytes() == demo.read_bytes()
    shipped, again = load_skill_dir(SEEDS_DIR / "pick_and_place"), load_skill_dir(model_path.parent)
    assert again.schema == shipped.schema
    assert all(again.model.hyper[k] == v for k, v in LEARN_HYPER.items())
    phase = np.linspace(0, 1, 30)
    frames = FRAMES["pick_and_place"]
    np.testing.assert_allclose(again.model.predict(frames, phase).position,
                               shipped.model.predict(frames, phase).position, atol=1e-9)


@pytest.mark.parametrize("name, action, phases, params", [
    ("pick_and_place", "pick_and_place", ["grasp", "place"],
     {"object": "apple", "target": "plate"}),
    ("pick_and_pour", "pick_and_pour", ["grasp", "pour"],
     {"source": "potted_meat_can", "target": "cracker_box"}),
])
def test_seed_schemas_from_the_scripted_demonstrations(name, action, phases, params):
    skill = load_skill_dir(SEEDS_DIR / name)
    s = skill.schema
    assert (s.skill_name, s.action, s.phases()) == (name, action, phases)
    assert {r: p.object for r, p in s.parameters.items()} == params
    assert skill.frame_names == list(params)
    assert "m)" in s.example_usage  # object sizes in the example
    assert s.preconditions and s.postconditions


def test_too_few_or_too_many_demonstrations_are_clear_errors(tmp_path, reasoner):
    recs = load_skill_dir(SEEDS_DIR / "pick_and_place").recordings
    lib = SkillLibrary(tmp_path / "lib")
    with pytest.raises(LearningError, match="at least 2 demonstrations; got 1"):
        learn_skill(recs[:1], lib, reasoner)
    with pytest.raises(LearningError, match="at most 5"):
        learn_skill(recs + recs[:2], lib, reasoner)
    assert lib.names() == []


def test_learned_pick_and_place_works_for_new_object_poses(tmp_path, reasoner):
    """Learn from the seed's raw recordings, then run it in scenes not seen in the demos."""
    recs = load_skill_dir(SEEDS_DIR / "pick_and_place").recordings
    lib = SkillLibrary(tmp_path / "lib")
    skill = learn_skill(recs, lib, reasoner, name_hint="place_fruit")
    assert skill.name == "place_fruit" and len(list(lib.path(skill.name).glob("demos/*"))) == 4
    demo_xy = np.array([[o["position"][:2] for o in r.objects] for r in recs])
    a = Assistant(library=lib)
    try:
        for seed in (21, 22):
            a.load_scene("pick_place", seed)
            obs = a.observe()
            xy = np.array([obs.get("apple").position[:2], obs.get("plate").position[:2]])
            assert np.min(np.linalg.norm(demo_xy - xy, axis=2).max(axis=1)) > 0.01  # new poses
            outcome = a.execute(lib.load("place_fruit"), {"object": "apple", "target": "plate"})
            assert outcome["success"], outcome["reason"]
    finally:
        a.close()
