"""The on-disk library: save / load round trips, cache, delete to trash, rename, seeds."""

from __future__ import annotations

import os
import shutil

import numpy as np
import pytest
import yaml
from library_support import make_schema, make_skill, predict, single_blas_thread

from core.robot.recording import Recording
from core.tpkmp import compose
from skill_library import LibraryError, Skill, SkillLibrary, make_provenance


@pytest.fixture(scope="module", autouse=True)
def _one_blas_thread():
    with single_blas_thread():
        yield


@pytest.fixture(scope="module")
def skill() -> Skill:
    return make_skill()


@pytest.fixture
def lib(tmp_path) -> SkillLibrary:
    return SkillLibrary(tmp_path / "lib")


def _assert_same_recordings(a, b):
    assert len(a) == len(b)
    for ra, rb in zip(a, b, strict=True):
        for key in ("time", "position", "quaternion", "gripper"):
            np.testing.assert_array_equal(getattr(ra, key), getattr(rb, key))
        assert ra.objects == rb.objects and ra.meta == rb.meta


def test_new_library_layout(tmp_path):
    lib = SkillLibrary(tmp_path / "new" / "lib")
    meta = yaml.safe_load((lib.root / "library.yaml").read_text())
    assert meta == {"format": "clasp-library", "version": 1}
    assert lib.names() == [] and len(lib) == 0 and lib.check() == []
    assert SkillLibrary.default_root().parts[-1] == "library"


def test_save_load_round_trip(lib, skill):
    path = lib.add(skill)
    assert path == lib.root / "skills" / "pick_and_place"
    doc = yaml.safe_load((path / "skill.yaml").read_text())
    assert (doc["format"], doc["version"], doc["name"]) == ("clasp-skill", 1, "pick_and_place")
    assert doc["demos"] == [f"demos/demo_{i:03d}.npz" for i in range(3)]
    assert all((path / d).is_file() for d in doc["demos"])

    again = SkillLibrary(lib.root).load("pick_and_place")
    assert again.schema.to_dict() == skill.schema.to_dict()
    assert again.provenance == skill.provenance
    assert again.frame_names == ["apple", "plate"]
    assert again.duration == pytest.approx(skill.duration, abs=0)
    _assert_same_recordings(again.recordings, skill.recordings)
    a, b = predict(skill.model), predict(again.model)
    np.testing.assert_array_equal(a.position, b.position)
    np.testing.assert_array_equal(a.covariance, b.covariance)
    assert lib.names() == ["pick_and_place"] and "pick_and_place" in lib
    assert [s.name for s in lib.skills()] == ["pick_and_place"]
    assert lib.schemas()[0].skill_name == "pick_and_place"


def test_add_refuses_existing_and_overwrite_keeps_previous(lib, skill):
    lib.add(skill)
    with pytest.raises(LibraryError, match="field name: a skill named 'pick_and_place' exists"):
        lib.add(skill)
    fewer = Skill(skill.name, skill.model, skill.schema, skill.recordings[:2],
                  make_provenance(n_demos=2))
    lib.add(fewer, overwrite=True)
    assert len(lib.load(skill.name).recordings) == 2
    # the previous version, whole, is in the trash; the live dir keeps only what it references
    (backup,) = (lib.root / "trash").iterdir()
    assert backup.name.startswith("pick_and_place-") and backup.name.endswith("-replaced")
    assert sorted(p.name for p in (backup / "demos").iterdir()) == [
        "demo_000.npz", "demo_001.npz", "demo_002.npz"]
    assert len(list((lib.path(skill.name) / "demos").iterdir())) == 2
    old = yaml.safe_load((backup / "skill.yaml").read_text())
    assert len(old["demos"]) == 3


def test_save_recordings_first_then_add_reuses_them(lib, skill):
    paths = lib.save_recordings("pick_and_place", skill.recordings)
    assert [p.name for p in paths] == ["demo_000.npz", "demo_001.npz", "demo_002.npz"]
    assert "pick_and_place" not in lib and lib.names() == []
    assert list(lib.pending()) == ["pick_and_place"]
    assert "learning did not finish" in lib.check()[0]
    stamps = [p.stat().st_mtime_ns for p in paths]
    rec = skill.recordings[0]
    lib.add(skill)
    assert [p.stat().st_mtime_ns for p in paths] == stamps  # reused, not rewritten
    assert len(list(paths[0].parent.iterdir())) == 3
    assert lib.pending() == {} and lib.check() == []
    # recordings compare as stored: a tuple in the metadata is the list read back
    copy = Recording(rec.time, rec.position, rec.quaternion, rec.gripper, rec.objects,
                     meta={**rec.meta, "box": (1, 2)})
    lib.save_recordings("other", [copy, rec])
    lib.add(Skill("other", skill.model, make_schema("other"), [copy, rec], skill.provenance))
    assert len(list((lib.path("other") / "demos").iterdir())) == 2
    # more recordings later get fresh names, never overwriting
    more = lib.save_recordings("pick_and_place", skill.recordings[:1])
    assert more[0].name == "demo_003.npz"


def test_cache_reloads_when_files_change(lib, skill):
    lib.add(skill)
    first = lib.load("pick_and_place")
    assert lib.load("pick_and_place") is first
    other = SkillLibrary(lib.root)  # e.g. the CLI, while the app runs
    other.add(Skill(skill.name, skill.model, skill.schema, skill.recordings[:2],
                    make_provenance(n_demos=2)), overwrite=True)
    assert len(lib.skills()[0].recordings) == 2
    other.delete("pick_and_place")
    assert lib.skills() == []


def test_delete_moves_whole_skill_to_trash(lib, skill):
    lib.add(skill)
    dest = lib.delete("pick_and_place")
    assert dest.parent == lib.root / "trash" and dest.name.startswith("pick_and_place-")
    assert sorted(p.name for p in (dest / "demos").iterdir()) == [
        "demo_000.npz", "demo_001.npz", "demo_002.npz"]
    assert (dest / "skill.yaml").is_file()
    assert lib.names() == []
    lib.add(skill)
    assert lib.delete("pick_and_place") != dest  # a second deletion never collides
    with pytest.raises(LibraryError, match="no skill named 'missing'"):
        lib.delete("missing")


def test_rename_keeps_demonstrations_and_updates_schema(lib, skill):
    lib.add(skill)
    new_dir = lib.rename("pick_and_place", "put_on_plate")
    assert lib.names() == ["put_on_plate"]
    s = lib.load("put_on_plate")
    assert s.schema.skill_name == "put_on_plate"
    assert yaml.safe_load((new_dir / "skill.yaml").read_text())["name"] == "put_on_plate"
    _assert_same_recordings(s.recordings, skill.recordings)
    np.testing.assert_array_equal(predict(s.model).position, predict(skill.model).position)
    lib.add(skill)
    with pytest.raises(LibraryError, match="named 'put_on_plate' exists"):
        lib.rename("pick_and_place", "put_on_plate")
    with pytest.raises(LibraryError, match="not snake_case"):
        lib.rename("pick_and_place", "Put On Plate")


@pytest.mark.parametrize("bad", ["Pick", "pick place", "../evil", "", "_x", "a" * 65, "pick-place"])
def test_names_are_validated(lib, skill, bad):
    with pytest.raises(LibraryError, match="not snake_case"):
        lib.load(bad)
    with pytest.raises(ValueError, match="not snake_case"):
        Skill(bad, skill.model, skill.schema, skill.recordings, skill.provenance)
    assert bad not in lib


def test_skill_rules(skill):
    with pytest.raises(ValueError, match="at least 2"):
        Skill(skill.name, skill.model, skill.schema, skill.recordings[:1], skill.provenance)
    with pytest.raises(ValueError, match=r"schema\.skill_name 'other'"):
        Skill(skill.name, skill.model, make_schema("other"), skill.recordings, skill.provenance)
    composed = Skill(skill.name, skill.model, skill.schema, [],
                     make_provenance(parents=[{"skill": "a", "frame": "apple"},
                                              {"skill": "b", "frame": "plate"}]))
    assert composed.is_composed and composed.recordings == []


def test_composed_skill_without_recordings_round_trips(lib, skill):
    prov = make_provenance(parents=[{"skill": "pick_a", "frame": "apple"},
                                    {"skill": "place_b", "frame": "plate"}])
    model = compose([(skill.model, "apple"), (skill.model, "plate")])
    lib.add(Skill("composed", model, make_schema("composed"), [], prov))
    s = lib.load("composed")
    assert s.recordings == [] and s.provenance["parents"][1] == {"skill": "place_b",
                                                                 "frame": "plate"}


def test_init_copies_seeds_dir_and_yaml_seeds(tmp_path, skill):
    seeds = tmp_path / "seeds"
    src = SkillLibrary(tmp_path / "src")
    src.add(skill)
    seeds.mkdir()
    os.rename(src.path(skill.name), seeds / skill.name)  # a seed skill directory
    src.add(make_skill("place_copy", model=skill.model))
    src.export_yaml("place_copy", seeds / "place_copy.yaml")  # an exported seed
    (seeds / "README.md").write_text("not a seed")
    (seeds / "broken").mkdir()
    (seeds / "broken" / "skill.yaml").write_text("format: clasp-skill\nversion: 0\n")
    with pytest.warns(UserWarning, match=r"seed skipped: .*broken/skill\.yaml: field version"):
        lib = SkillLibrary.init(tmp_path / "lib", seeds_dir=seeds)
    assert lib.names() == ["pick_and_place", "place_copy"] and lib.check() == []
    # a seeds directory may itself be a library
    assert SkillLibrary.init(tmp_path / "lib2", seeds_dir=lib.root).names() == lib.names()
    shutil.rmtree(seeds / "broken")
    assert SkillLibrary.init(tmp_path / "lib", seeds_dir=seeds).names() == lib.names()
    assert SkillLibrary.init(tmp_path / "empty", empty=True, seeds_dir=seeds).names() == []
    assert SkillLibrary.init(tmp_path / "none", seeds_dir=tmp_path / "absent").names() == []
    assert SkillLibrary.ensure(tmp_path / "fresh", seeds_dir=seeds).names() == lib.names()


def test_refuses_a_directory_that_is_not_a_library(tmp_path):
    (tmp_path / "docs").mkdir()
    (tmp_path / "docs" / "notes.txt").write_text("mine")
    with pytest.raises(LibraryError, match=r"library\.yaml: field \(file\): is missing"):
        SkillLibrary(tmp_path / "docs")
    assert os.listdir(tmp_path / "docs") == ["notes.txt"]
