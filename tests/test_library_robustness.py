"""Broken files and interrupted saves: errors name the file and field; nothing is lost."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest
import yaml
from library_support import make_skill, predict, single_blas_thread

from skill_library import LibraryError, Skill, SkillLibrary, make_provenance
from skill_library.yaml_io import dump_yaml


@pytest.fixture(scope="module", autouse=True)
def _one_blas_thread():
    with single_blas_thread():
        yield


@pytest.fixture(scope="module")
def skills():
    a = make_skill("pick_and_place")
    return a, make_skill("put_apple", model=a.model)


@pytest.fixture
def lib(tmp_path, skills):
    lib = SkillLibrary(tmp_path / "lib")
    for s in skills:
        lib.add(s)
    return lib


def _yaml_path(lib) -> Path:
    return lib.path("pick_and_place") / "skill.yaml"


def _edit(path: Path, change) -> None:
    doc = yaml.safe_load(path.read_text())
    change(doc)
    path.write_text(dump_yaml(doc))


def _assert_isolated(lib, message: str, expected: str) -> None:
    """The broken skill raises ``expected``; the other stays usable; check() reports it."""
    assert expected in message, message
    assert lib.names() == ["pick_and_place", "put_apple"]
    assert [s.name for s in lib.skills()] == ["put_apple"]
    assert [s.skill_name for s in lib.schemas()] == ["put_apple"]
    assert lib.check() == [message]


SKILL_YAML_CASES = {
    "wrong_version": (lambda d: d.update(version=7), "field version: is 7 (written by a newer"),
    "wrong_format": (lambda d: d.update(format="clasp-skil"), "field format: is 'clasp-skil'"),
    "no_model": (lambda d: d.pop("model"), "field model: is missing"),
    "model_shape": (lambda d: d["model"].update(version="x"), "field model.version: is 'x'"),
    "schema": (lambda d: d["schema"].pop("parameters"), "field schema: SchemaError"),
    "name": (lambda d: d.update(name="put_apple"), "field name: is 'put_apple' but the dir"),
    "schema_name": (lambda d: d["schema"].update(skill_name="zzz"),
                    "field schema.skill_name: is 'zzz'"),
    "demo_path": (lambda d: d["demos"].__setitem__(0, "../../x.npz"), "field demos[0]: '../../x"),
    "demos_type": (lambda d: d.update(demos="demos/"), "field demos: must be list, got str"),
    "too_few": (lambda d: d.update(demos=d["demos"][:1]), "field demos: skill 'pick_and_place' "
                "has 1 recordings"),
    "provenance": (lambda d: d.update(provenance=[1]), "field provenance: must be a mapping"),
}


@pytest.mark.parametrize("case", sorted(SKILL_YAML_CASES))
def test_bad_skill_yaml(lib, case):
    change, expected = SKILL_YAML_CASES[case]
    _edit(_yaml_path(lib), change)
    with pytest.raises(LibraryError) as info:
        lib.load("pick_and_place")
    assert str(info.value).startswith(f"{_yaml_path(lib)}: field ")
    _assert_isolated(lib, str(info.value), expected)


@pytest.mark.parametrize("cut", [0, 10, 0.5])
def test_truncated_skill_yaml(lib, cut):
    path = _yaml_path(lib)
    text = path.read_text()
    path.write_text(text[: int(cut * len(text)) if isinstance(cut, float) else cut])
    with pytest.raises(LibraryError) as info:
        lib.load("pick_and_place")
    _assert_isolated(lib, str(info.value), f"{path}: field ")


def test_garbage_skill_yaml(lib):
    path = _yaml_path(lib)
    path.write_bytes(b"\x00\xff{{{: [unclosed")
    with pytest.raises(LibraryError) as info:
        lib.load("pick_and_place")
    _assert_isolated(lib, str(info.value), f"{path}: field (")


def test_missing_demo_file(lib):
    npz = lib.path("pick_and_place") / "demos" / "demo_001.npz"
    npz.unlink()
    with pytest.raises(LibraryError) as info:
        lib.load("pick_and_place")
    _assert_isolated(lib, str(info.value), f"{_yaml_path(lib)}: field demos[1]: {npz}")


@pytest.mark.parametrize("damage", ["truncate", "garbage", "version", "shape"])
def test_bad_npz(lib, skills, damage):
    npz = lib.path("pick_and_place") / "demos" / "demo_002.npz"
    rec = skills[0].recordings[2]
    if damage == "truncate":
        npz.write_bytes(npz.read_bytes()[:300])
        expected = "not a readable recording"
    elif damage == "garbage":
        npz.write_bytes(os.urandom(2000))
        expected = "not a readable recording"
    elif damage == "version":
        data = {k: getattr(rec, k) for k in ("time", "position", "quaternion", "gripper")}
        header = np.frombuffer(b'{"version": 9}', dtype=np.uint8)
        with open(npz, "wb") as f:
            np.savez(f, header=header, **data)
        expected = "field 'version' is 9"
    else:
        data = {k: getattr(rec, k) for k in ("time", "quaternion", "gripper")}
        header = np.frombuffer(b'{"version": 1}', dtype=np.uint8)
        with open(npz, "wb") as f:
            np.savez(f, header=header, position=rec.position[:, :2], **data)
        expected = "field 'position' has shape"
    with pytest.raises(LibraryError) as info:
        lib.load("pick_and_place")
    msg = str(info.value)
    assert msg.startswith(f"{_yaml_path(lib)}: field demos[2]: {npz}")
    _assert_isolated(lib, msg, expected)


def test_bad_library_yaml(tmp_path, lib):
    meta = lib.root / "library.yaml"
    meta.write_text("format: clasp-library\nversion: 3\n")
    with pytest.raises(LibraryError, match=f"{meta}: field version: is 3"):
        SkillLibrary(lib.root)
    meta.write_text("format: [")
    with pytest.raises(LibraryError, match=f"{meta}: field \\(document\\): not valid YAML"):
        SkillLibrary(lib.root)
    assert len(list((lib.root / "skills").iterdir())) == 2  # nothing was touched


def _crash_on(monkeypatch, predicate):
    """Make os.replace raise (a simulated crash) when ``predicate(src, dst)`` holds."""
    real = os.replace

    def replace(src, dst, *a, **k):
        if predicate(Path(src), Path(dst)):
            raise OSError("simulated crash between write and rename")
        return real(src, dst, *a, **k)

    monkeypatch.setattr(os, "replace", replace)


def test_interrupted_new_skill_leaves_library_as_before(tmp_path, lib, skills, monkeypatch):
    new = make_skill("third", model=skills[0].model)
    _crash_on(monkeypatch, lambda src, dst: dst.name == "third")
    with pytest.raises(OSError, match="simulated crash"):
        lib.add(new)
    monkeypatch.undo()
    assert lib.names() == ["pick_and_place", "put_apple"] and lib.check() == []
    assert [p.name for p in lib.skills_dir.iterdir() if p.name.startswith(".")] == []
    lib.add(new)
    assert "third" in lib


def test_interrupted_overwrite_keeps_previous_version(lib, skills, monkeypatch):
    old = skills[0]
    before = predict(lib.load("pick_and_place").model).position
    newer = Skill(old.name, make_skill(seeds=(5, 6)).model, old.schema,
                  make_skill(seeds=(5, 6), model=old.model).recordings,
                  make_provenance(n_demos=2))
    _crash_on(monkeypatch, lambda src, dst: dst.name == "skill.yaml")
    with pytest.raises(OSError, match="simulated crash"):
        lib.add(newer, overwrite=True)
    monkeypatch.undo()
    fresh = SkillLibrary(lib.root)
    loaded = fresh.load("pick_and_place")
    np.testing.assert_array_equal(predict(loaded.model).position, before)
    assert len(loaded.recordings) == 3
    # the new raw recordings were written before the crash and are still on disk; check
    # reports them as unreferenced (nothing is broken)
    assert len(list((fresh.path("pick_and_place") / "demos").glob("*.npz"))) == 5
    assert [(p.kind, p.path.name) for p in fresh.problems()] == [
        ("unreferenced", "demo_003.npz"), ("unreferenced", "demo_004.npz")]
    fresh.add(newer, overwrite=True)
    assert len(fresh.load("pick_and_place").recordings) == 2


def test_interrupted_learning_keeps_raw_recordings(tmp_path, skills, monkeypatch):
    lib = SkillLibrary(tmp_path / "lib")
    paths = lib.save_recordings("pick_and_place", skills[0].recordings)
    _crash_on(monkeypatch, lambda src, dst: dst.name == "skill.yaml")
    with pytest.raises(OSError):
        lib.add(skills[0])
    monkeypatch.undo()
    assert lib.names() == [] and lib.pending() == {"pick_and_place": paths}
    lib.add(skills[0])
    assert len(lib.load("pick_and_place").recordings) == 3


def test_interrupted_rename_keeps_original(lib, monkeypatch):
    _crash_on(monkeypatch, lambda src, dst: dst.name == "renamed")
    with pytest.raises(OSError):
        lib.rename("pick_and_place", "renamed")
    monkeypatch.undo()
    assert lib.names() == ["pick_and_place", "put_apple"] and lib.check() == []


def test_leftover_temp_dir_is_ignored_and_reported(lib):
    leftover = lib.skills_dir / ".tmp-ghost-0000"
    (leftover / "demos").mkdir(parents=True)
    assert lib.names() == ["pick_and_place", "put_apple"]
    (problem,) = lib.check()
    assert problem.startswith(f"{leftover}: field (directory): left over")
