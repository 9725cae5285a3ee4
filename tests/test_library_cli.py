"""``clasp library init | list | show | export | import | check | delete | rename``."""

from __future__ import annotations

import pytest
import yaml
from library_support import make_skill, single_blas_thread

from skill_library import SkillLibrary
from skill_library.cli import library_main


@pytest.fixture(scope="module", autouse=True)
def _one_blas_thread():
    with single_blas_thread():
        yield


@pytest.fixture(scope="module")
def skill():
    return make_skill()


@pytest.fixture
def root(tmp_path, skill):
    lib = SkillLibrary.init(tmp_path / "lib", empty=True)
    lib.add(skill)
    return str(lib.root)


def _run(capsys, *argv):
    code = library_main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_init_empty_and_list(tmp_path, capsys):
    target = tmp_path / "new"
    code, out, _ = _run(capsys, "init", str(target), "--empty")
    assert code == 0 and "0 skills" in out
    assert yaml.safe_load((target / "library.yaml").read_text())["format"] == "clasp-library"
    assert _run(capsys, "list", "--library", str(target)) == (0, "", "")


def test_list_one_line_per_skill_name_first(root, capsys):
    code, out, _ = _run(capsys, "list", "--library", root)
    (line,) = out.splitlines()
    assert code == 0
    assert line.split()[:3] == ["pick_and_place", "apple,plate", "3"]
    assert line.endswith("Pick up an object and place it on a target surface.")


def test_show(root, capsys):
    code, out, _ = _run(capsys, "show", "pick_and_place", "--library", root)
    doc = yaml.safe_load(out)
    assert code == 0 and doc["name"] == "pick_and_place" and doc["frames"] == ["apple", "plate"]
    assert len(doc["demos"]) == 3 and doc["demos"][0]["samples"] == 150
    assert doc["schema"]["parameters"]["pick_object"]["object"] == "apple"


def test_export_import_round_trip(tmp_path, root, capsys):
    code, out, _ = _run(capsys, "export", "pick_and_place", "--library", root)
    assert code == 0 and yaml.safe_load(out)["format"] == "clasp-skill-export"
    f = tmp_path / "x.yaml"
    code, out, _ = _run(capsys, "--library", root, "export", "pick_and_place", "-o", str(f))
    assert code == 0 and str(f) in out
    assert yaml.safe_load(f.read_text()) == yaml.safe_load(
        SkillLibrary(root).export_yaml("pick_and_place"))
    code, out, _ = _run(capsys, "import", str(f), "--name", "copy", "--library", root)
    assert code == 0 and out.startswith("imported copy")
    assert SkillLibrary(root).names() == ["copy", "pick_and_place"]


def test_rename_delete_check(root, capsys):
    assert _run(capsys, "rename", "pick_and_place", "put", "--library", root)[0] == 0
    assert _run(capsys, "check", "--library", root)[0] == 0
    code, out, _ = _run(capsys, "delete", "put", "--library", root)
    assert code == 0 and "/trash/put-" in out
    assert SkillLibrary(root).names() == []


def test_missing_library_is_created_with_seeds(tmp_path, capsys):
    target = tmp_path / "auto"
    code, _, err = _run(capsys, "list", "--library", str(target))
    assert code == 0 and err == ""
    assert (target / "library.yaml").is_file()
    assert SkillLibrary(target).names() == sorted(
        p.name for p in SkillLibrary.init(tmp_path / "ref").skills_dir.iterdir())


@pytest.mark.parametrize("argv, expected", [
    (["show", "nope"], "no skill named 'nope'"),
    (["export", "Bad Name"], "not snake_case"),
    (["import", "/nonexistent.yaml"], "does not exist"),
    (["rename", "pick_and_place", "pick_and_place"], "named 'pick_and_place' exists"),
])
def test_errors_are_one_line_and_exit_2(root, capsys, argv, expected):
    code, out, err = _run(capsys, *argv, "--library", root)
    assert code == 2 and out == ""
    assert len(err.strip().splitlines()) == 1 and expected in err


def test_broken_skill_is_reported_not_fatal(root, capsys, skill):
    lib = SkillLibrary(root)
    lib.add(make_skill("other", model=skill.model))
    (lib.path("other") / "skill.yaml").write_text("version: 1\n")
    code, out, _ = _run(capsys, "list", "--library", root)
    # listed as broken, with the reason, in name order
    good, broken = sorted(out.splitlines(), key=lambda ln: not ln.startswith("pick"))
    assert code == 0 and good.split()[0] == "pick_and_place" and "[broken]" not in good
    assert broken.split()[0] == "other" and "[broken]" in broken
    assert "other/skill.yaml: field format: is missing" in broken
    code, out, _ = _run(capsys, "check", "--library", root)
    assert code == 1 and "field format" in out


def test_not_a_library_and_usage_errors(tmp_path, capsys):
    (tmp_path / "f.txt").write_text("x")
    code, _, err = _run(capsys, "list", "--library", str(tmp_path))
    assert code == 2 and "not a CLASP library" in err
    assert _run(capsys)[0] == 2
    assert _run(capsys, "frobnicate")[0] == 2
