"""Export to one self-contained YAML and import back: identical predictions, exact floats."""

from __future__ import annotations

import copy

import numpy as np
import pytest
import yaml
from library_support import FRAMES, HYPER, make_skill, predict, single_blas_thread, unseen_frames

from skill_library import LibraryError, SkillLibrary
from skill_library.yaml_io import dump_yaml, parse_yaml


@pytest.fixture(scope="module", autouse=True)
def _one_blas_thread():
    with single_blas_thread():
        yield


@pytest.fixture(scope="module")
def skill():
    return make_skill()


@pytest.fixture
def lib(tmp_path, skill):
    lib = SkillLibrary(tmp_path / "lib")
    lib.add(skill)
    return lib


def test_floats_round_trip_bit_exact():
    rng = np.random.default_rng(3)
    values = np.concatenate([rng.normal(size=500) * 10.0 ** rng.integers(-30, 30, 500),
                             [0.1 + 0.2, 5e-324, -0.0, 1e16, 2.0**-1074, np.pi]])
    back = np.asarray(parse_yaml(dump_yaml({"x": values}), "mem")["x"])
    assert back.tobytes() == values.tobytes()


def test_export_is_self_contained(lib, skill):
    text = lib.export_yaml("pick_and_place")
    doc = yaml.safe_load(text)
    assert (doc["format"], doc["version"], doc["name"]) == ("clasp-skill-export", 1,
                                                            "pick_and_place")
    assert doc["frames"] == FRAMES
    assert doc["hyperparameters"] == {**doc["hyperparameters"], **HYPER}  # all, as fitted
    assert doc["schema"]["skill_name"] == "pick_and_place"
    assert doc["provenance"]["demonstrator"] == "scripted:pick_and_place"
    assert len(doc["demonstrations"]) == 3
    d0 = doc["demonstrations"][0]
    np.testing.assert_array_equal(d0["position"], skill.recordings[0].position)
    assert d0["objects"][0]["label"] == "apple" and d0["meta"]["seed"] == 0
    assert "!!python" not in text and "npz" not in text


def test_export_import_gives_identical_predictions(tmp_path, lib, skill):
    path = lib.export_yaml("pick_and_place", tmp_path / "skill.yaml")
    other = SkillLibrary(tmp_path / "other")
    imported = other.import_yaml(path)
    assert other.names() == ["pick_and_place"]
    stored = SkillLibrary(other.root).load("pick_and_place")  # and back from skill.yaml
    for shift in (0.0, 0.07):
        a = predict(skill.model, unseen_frames(shift))
        for model in (imported.model, stored.model):
            b = predict(model, unseen_frames(shift))
            for key in ("position", "quaternion", "gripper", "covariance"):
                np.testing.assert_array_equal(getattr(a, key), getattr(b, key))
    for ra, rb in zip(skill.recordings, imported.recordings, strict=True):
        assert ra.position.tobytes() == rb.position.tobytes()
        assert ra.time.tobytes() == rb.time.tobytes() and ra.meta == rb.meta
    # the imported skill exports to the same document
    assert yaml.safe_load(other.export_yaml("pick_and_place")) == yaml.safe_load(path.read_text())


def test_import_under_another_name_and_overwrite(tmp_path, lib):
    path = lib.export_yaml("pick_and_place", tmp_path / "skill.yaml")
    s = lib.import_yaml(path, name="apple_to_plate")
    assert s.name == "apple_to_plate" and s.schema.skill_name == "apple_to_plate"
    with pytest.raises(LibraryError, match="field name: a skill named 'pick_and_place' exists"):
        lib.import_yaml(path)
    assert lib.import_yaml(path, overwrite=True).name == "pick_and_place"
    with pytest.raises(LibraryError, match=r"skill\.yaml: field name: .*not snake_case"):
        lib.import_yaml(path, name="Bad Name")


def _mutate(tmp_path, lib, doc, change) -> str:
    doc = copy.deepcopy(doc)
    change(doc)
    path = tmp_path / "bad.yaml"
    path.write_text(dump_yaml(doc))
    with pytest.raises(LibraryError) as info:
        lib.import_yaml(path, name="imported")
    assert "imported" not in lib and lib.names() == ["pick_and_place"]
    assert str(info.value).startswith(f"{path}: field ")
    return str(info.value)


def test_bad_exports_name_file_and_field(tmp_path, lib):
    def drop(key):
        return lambda d: d.pop(key)

    def setter(value, *keys):
        def f(d):
            for k in keys[:-1]:
                d = d[k]
            d[keys[-1]] = value
        return f

    cases = {
        "field version: is 2 (written by a newer CLASP)": setter(2, "version"),
        "field format: is 'clasp-skill'": setter("clasp-skill", "format"),
        "field model: is missing": drop("model"),
        "field demonstrations: is missing": drop("demonstrations"),
        "field frames:": setter(["plate", "apple"], "frames"),
        "field schema: SchemaError": setter("Pick!", "schema", "skill_name"),
        "field demonstrations[1].position: has shape": lambda d: d["demonstrations"][1][
            "position"].pop(),
        "field demonstrations[0].gripper: is missing": lambda d: d["demonstrations"][0].pop(
            "gripper"),
        "field model.version: is 'not a list'": setter("not a list", "model", "version"),
        "field provenance.n_demos: must be int": setter("three", "provenance", "n_demos"),
        "field demonstrations: skill 'pick_and_place' has 1 recordings": lambda d: d.__setitem__(
            "demonstrations", d["demonstrations"][:1]),
    }
    doc = yaml.safe_load(lib.export_yaml("pick_and_place"))
    for expected, change in cases.items():
        assert expected in _mutate(tmp_path, lib, doc, change)


def test_truncated_and_unsafe_yaml(tmp_path, lib):
    text = lib.export_yaml("pick_and_place")
    bad = tmp_path / "truncated.yaml"
    bad.write_text(text[: len(text) // 2])
    with pytest.raises(LibraryError, match=f"{bad}: field "):
        lib.import_yaml(bad)
    unsafe = tmp_path / "unsafe.yaml"
    unsafe.write_text("!!python/object/apply:os.system ['echo pwned']\n")
    with pytest.raises(LibraryError, match=f"{unsafe}: field \\(document\\): not valid YAML"):
        lib.import_yaml(unsafe)
    with pytest.raises(LibraryError, match="does not exist"):
        lib.import_yaml(tmp_path / "absent.yaml")
    assert lib.check() == []
