"""Bad files inside a library: the skill is broken (listed with its reason, skipped by the
reasoner), the library and the CLI stay up; layout errors name the repair; no symbolic link is
followed; ``check`` reports every problem and ``check --repair`` fixes leftovers and unreferenced
files without touching a referenced one."""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import time
import tracemalloc
import zipfile
from pathlib import Path

import numpy as np
import pytest
import yaml
from library_support import make_skill, predict, single_blas_thread

from clasp_tui.headless import run_file
from core.robot.recording import Recording, RecordingError
from core.tpkmp import TPKMP
from core.tpkmp.serial import FieldError
from skill_library import SEEDS_DIR, LibraryError, SkillLibrary, load_skill_dir
from skill_library.cli import library_main
from skill_library.yaml_io import load_yaml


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


def _demo(lib, k=1, name="pick_and_place") -> Path:
    return lib.path(name) / "demos" / f"demo_{k:03d}.npz"


def _write_npz(path: Path, header: bytes, rec: Recording, **extra) -> None:
    with open(path, "wb") as f:
        np.savez(f, header=np.frombuffer(header, np.uint8), time=rec.time, position=rec.position,
                 quaternion=rec.quaternion, gripper=rec.gripper, **extra)


def _header(rec: Recording, **change) -> bytes:
    h = {"version": 1, "rate": rec.rate, "objects": rec.objects, "objects_end": rec.objects_end,
         "meta": rec.meta}
    h.update(change)
    return json.dumps(h).encode()


def _assert_broken(lib, capsys, expected: str) -> str:
    """pick_and_place is broken for ``expected``; put_apple works; list and check say so."""
    broken = lib.broken()
    assert list(broken) == ["pick_and_place"] and expected in broken["pick_and_place"], broken
    assert [s.name for s in lib.skills()] == ["put_apple"]
    assert [s.skill_name for s in lib.schemas()] == ["put_apple"]
    assert [p.kind for p in lib.problems()] == ["broken"]
    code = library_main(["list", "--library", str(lib.root)])
    out, _ = capsys.readouterr()
    assert code == 0
    lines = out.splitlines()
    assert lines[0].startswith("pick_and_place") and "[broken]" in lines[0] and expected in lines[0]
    assert lines[1].startswith("put_apple") and "[broken]" not in lines[1]
    assert library_main(["check", "--library", str(lib.root)]) == 1
    out, err = capsys.readouterr()
    assert expected in out and "1 broken" in err
    return broken["pick_and_place"]


RECORDING_DAMAGE = {
    "header_is_a_list": (lambda r: json.dumps([{"version": 1}]).encode(),
                         "field 'header' is [{'version': 1}]; allowed: a JSON object"),
    "rate_is_a_string": (lambda r: _header(r, rate="100"),
                         "field 'rate' is '100' (str); allowed: a number >= 1"),
    "negative_rate": (lambda r: _header(r, rate=-5.0), "field 'rate' is -5.0"),
    "object_without_label": (lambda r: _header(r, objects=[{"position": [0.5, 0, 0]}]),
                             "field 'objects[0].label' is None"),
    "object_pose_nan": (lambda r: _header(r, objects=[{"label": "apple",
                                                       "position": [float("nan"), 0, 0]}]),
                        "field 'objects[0].position' holds nan at [0]"),
    "object_far_away": (lambda r: _header(r, objects=[{"label": "apple",
                                                       "position": [1e308, 0, 0]}]),
                        "allowed: a number >= -5 and <= 5 m"),
    "objects_not_a_list": (lambda r: _header(r, objects="apple"), "field 'objects' is 'apple'"),
    "header_too_deep": (lambda r: b'{"version": 1, "meta": ' + b"[" * 3000 + b"]" * 3000 + b"}",
                        "field 'header' is not valid JSON"),
    "header_not_utf8": (lambda r: b"\xff\xfe{", "field 'header' is not valid JSON"),
}


@pytest.mark.parametrize("case", sorted(RECORDING_DAMAGE))
def test_bad_recording_header_breaks_one_skill(lib, skills, capsys, case):
    header, expected = RECORDING_DAMAGE[case]
    rec = skills[0].recordings[1]
    _write_npz(_demo(lib), header(rec), rec)
    message = _assert_broken(lib, capsys, expected)
    assert message.startswith(f"{lib.path('pick_and_place') / 'skill.yaml'}: field demos[1]: "
                              f"{_demo(lib)}: field ")


@pytest.mark.parametrize("case", ["extra_member", "pickled_header", "time_reversed",
                                  "quaternion_zero", "empty_file", "directory"])
def test_bad_recording_arrays_break_one_skill(lib, skills, capsys, case):
    rec, path = skills[0].recordings[1], _demo(lib)
    expected = {"extra_member": "field 'junk.npy' is not part of a recording",
                "pickled_header": "not a plain numeric array",
                "time_reversed": "field 'time' goes back",
                "quaternion_zero": "field 'quaternion' holds a quaternion of norm 0",
                "empty_file": "not a readable recording",
                "directory": "is not a regular file"}[case]
    if case == "extra_member":
        _write_npz(path, _header(rec), rec, junk=np.zeros(3))
    elif case == "pickled_header":
        with open(path, "wb") as f:
            np.savez(f, header=np.array([{"version": 1}], dtype=object), time=rec.time,
                     position=rec.position, quaternion=rec.quaternion, gripper=rec.gripper)
    elif case == "time_reversed":
        Recording(rec.time[::-1], rec.position, rec.quaternion, rec.gripper).save(path)
    elif case == "quaternion_zero":
        Recording(rec.time, rec.position, np.zeros_like(rec.quaternion), rec.gripper).save(path)
    elif case == "empty_file":
        path.write_bytes(b"")
    else:
        path.unlink()
        path.mkdir()
    _assert_broken(lib, capsys, expected)


def _bomb(path: Path, rows: int) -> None:
    """A recording whose members inflate to ``rows`` samples of zeros (rows * 72 bytes)."""
    header = json.dumps({"version": 1, "rate": 100.0}).encode()
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as z:
        with z.open("header.npy", "w") as f:
            np.lib.format.write_array(f, np.frombuffer(header, np.uint8))
        for name, cols in (("time", ()), ("position", (3,)), ("quaternion", (4,)),
                           ("gripper", ())):
            with z.open(f"{name}.npy", "w", force_zip64=True) as f:
                np.lib.format.write_array_header_1_0(
                    f, {"descr": "<f8", "fortran_order": False, "shape": (rows, *cols)})
                block = bytes(2**22)
                left = rows * 8 * (cols[0] if cols else 1)
                while left > 0:
                    f.write(block[: min(left, len(block))])
                    left -= len(block)


def test_zip_bomb_is_refused_from_its_headers(lib, capsys):
    _bomb(_demo(lib), 1_000_000)  # 72 MB inflated, 70 kB on disk
    assert _demo(lib).stat().st_size < 200_000
    tracemalloc.start()
    t0 = time.perf_counter()
    with pytest.raises(RecordingError, match=r"field 'time' has shape \(1000000,\).*\[2, 72000\]"):
        Recording.load(_demo(lib))
    seconds = time.perf_counter() - t0
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    assert seconds < 0.5 and peak < 2_000_000  # nothing was inflated
    _assert_broken(lib, capsys, "field 'time' has shape (1000000,)")


def test_member_size_must_match_its_array_header(lib, skills):
    """position.npy states (H, 3) but holds fewer bytes: refused before reading it."""
    rec, path = skills[0].recordings[1], _demo(lib)
    rec.save(path)
    with zipfile.ZipFile(path) as z:
        members = {i.filename: z.read(i) for i in z.infolist()}
    members["position.npy"] = members["position.npy"][:-240]
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as z:
        for name, raw in members.items():
            z.writestr(name, raw)
    with pytest.raises(RecordingError, match=r"field 'position': the zip says .* bytes, its "
                                             r"array header"):
        Recording.load(path)


def test_alias_bomb_in_a_library_skill_yaml_is_refused_at_once(lib, capsys):
    path = lib.path("pick_and_place") / "skill.yaml"
    bomb = "".join(f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}" if i else "lol"] * 9) + "]\n"
                   for i in range(10))
    path.write_text(bomb + path.read_text().replace("parents: []", "parents: *a9"))
    t0 = time.perf_counter()
    _assert_broken(lib, capsys, "field (document): not valid YAML for CLASP: uses an anchor")
    assert time.perf_counter() - t0 < 5.0
    assert library_main(["show", "pick_and_place", "--library", str(lib.root)]) == 2
    _, err = capsys.readouterr()
    assert "uses an anchor (&a0) at line 1" in err and len(err) < 500


@pytest.mark.parametrize("edit, expected", [
    (lambda d: d["model"]["locals"]["apple"]["kmp"].update(cov_scale=float("nan")),
     "field model.locals.apple.kmp.cov_scale: is nan; allowed: a number > 0 and <= 1e+06"),
    (lambda d: d["model"]["locals"]["apple"]["kmp"].update(cov_scale=-1.0),
     "field model.locals.apple.kmp.cov_scale: is -1.0"),
    (lambda d: d["model"]["hyper"].update(fusion_iterations=10**9),
     "field model.hyper.fusion_iterations: is 1000000000; allowed: an integer >= 1 and <= 20"),
    (lambda d: d["model"]["hyper"].update(fusion_floor=[float("nan"), float("nan")]),
     "field model.hyper.fusion_floor[0]: is nan"),
    (lambda d: d["model"]["locals"]["plate"].update(aux_quaternion=[0, 0, 0, 0]),
     "field model.locals.plate.aux_quaternion: [0.0, 0.0, 0.0, 0.0] has norm 0; allowed: a unit"),
    (lambda d: d["model"].update(duration=1e9),
     "field model.duration: is 1000000000.0; allowed: a number >= 0.5 and <= 120 s"),
    (lambda d: d["model"]["locals"]["apple"]["kmp"]["sigma"][3][0].__setitem__(1, 0.5),
     "field model.locals.apple.kmp.sigma[3]: is not symmetric"),
    (lambda d: d["model"]["locals"]["apple"]["kmp"]["mu"][4].__setitem__(0, 7.0),
     "field model.locals.apple.kmp.mu[4]: has a position of norm 7"),
    (lambda d: (d["provenance"].update(parents=[{"skill": "a", "frame": "apple"},
                                                {"skill": "b", "frame": "plate"}]),
                d.update(demos=[])),
     "field provenance.parents: names 2 parent skills but the model was not composed"),
    (lambda d: d["provenance"].update(frames="sideways"),
     "field provenance.frames: is 'sideways'; allowed: one of held-anchor, anchored, centre"),
    (lambda d: d["schema"].update(explanation="x" * 5000),
     "field schema.explanation: is a string of 5000 characters; allowed: at most 4096"),
])
def test_semantic_violations_name_field_value_and_range(lib, capsys, edit, expected):
    path = lib.path("pick_and_place") / "skill.yaml"
    doc = yaml.safe_load(path.read_text())
    edit(doc)
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    _assert_broken(lib, capsys, expected)


def test_prediction_outside_the_workspace_is_refused(lib, capsys):
    """Every local mean in bounds, but all far out along x: the TCP would leave the cell."""
    path = lib.path("pick_and_place") / "skill.yaml"
    doc = yaml.safe_load(path.read_text())
    for loc in doc["model"]["locals"].values():
        for row in loc["kmp"]["mu"]:
            row[0] = 1.9
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    _assert_broken(lib, capsys, "allowed: inside the workspace")


def test_add_refuses_an_invalid_skill_and_writes_nothing(lib, skills):
    bad = make_skill("nan_skill", model=skills[0].model)
    bad.recordings[0].position[5, 0] = np.nan
    with pytest.raises(LibraryError, match=r"nan_skill/skill\.yaml: field recordings\[0\]"
                                           r"\.position: holds non-finite"):
        lib.add(bad)
    assert "nan_skill" not in lib and not lib.path("nan_skill").exists()
    assert lib.problems() == []


# ---------------------------------------------------------------------------- layout
@pytest.mark.parametrize("damage, field", [
    ("truncated", "field format: is 'clasp-lib'"),
    ("garbage", "field (file): is not UTF-8 text"),
    ("missing", "library.yaml: field (file): is missing"),
    ("directory", "library.yaml: field (file): is not a regular file"),
    ("skills_file", "skills: field (directory): is a file, not a directory"),
    ("skills_link", "skills: field (directory): is a symbolic link"),
])
def test_broken_layout_is_one_message_with_the_repair(lib, tmp_path, capsys, damage, field):
    meta, skills_dir = lib.root / "library.yaml", lib.skills_dir
    moved = tmp_path / "elsewhere"
    if damage == "truncated":
        meta.write_text("format: clasp-lib")
    elif damage == "garbage":
        meta.write_bytes(b"\x00\xff[[[")
    elif damage == "missing":
        meta.unlink()
    elif damage == "directory":
        meta.unlink()
        meta.mkdir()
    elif damage == "skills_file":
        os.rename(skills_dir, moved)
        skills_dir.write_text("x")
    else:
        os.rename(skills_dir, moved)
        skills_dir.symlink_to(moved, target_is_directory=True)
    repair = f"repair with: clasp library check --repair --library {lib.root}"
    with pytest.raises(LibraryError) as info:
        SkillLibrary(lib.root)
    assert field in str(info.value) and str(info.value).endswith(repair)
    for argv in (["list"], ["show", "put_apple"]):
        assert library_main([*argv, "--library", str(lib.root)]) == 2
        _, err = capsys.readouterr()
        assert len(err.splitlines()) == 1 and repair in err
    script = tmp_path / "cmds.clasp"
    script.write_text("/skills\n")
    assert run_file(str(script), library=str(lib.root)) == 2
    _, err = capsys.readouterr()
    assert len(err.splitlines()) == 1 and repair in err and "Traceback" not in err
    # the repair named makes it a library again; nothing it held is lost
    assert library_main(["check", "--repair", "--library", str(lib.root)]) in (0, 1)
    capsys.readouterr()
    if damage in ("skills_file", "skills_link"):
        assert SkillLibrary(lib.root).names() == []  # moved aside, not deleted:
        assert moved.is_dir() and (damage == "skills_link" or any(lib.trash_dir.iterdir()))
        shutil.rmtree(lib.skills_dir)
        os.rename(moved, lib.skills_dir)
    fixed = SkillLibrary(lib.root)
    assert fixed.names() == ["pick_and_place", "put_apple"] and fixed.problems() == []


def test_newer_library_is_not_repaired(lib, capsys):
    meta = lib.root / "library.yaml"
    meta.write_text("format: clasp-library\nversion: 9\n")
    with pytest.raises(LibraryError, match="is 9 \\(written by a newer CLASP\\)") as info:
        SkillLibrary(lib.root)
    assert "--repair" not in str(info.value)
    library_main(["check", "--repair", "--library", str(lib.root)])
    capsys.readouterr()
    assert meta.read_text() == "format: clasp-library\nversion: 9\n"


# ---------------------------------------------------------------------------- symlinks
def _tree(root: Path) -> dict[str, str]:
    return {str(p.relative_to(root)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(root.rglob("*")) if p.is_file()}


def test_skill_directory_linked_outside_is_never_written(lib, tmp_path):
    export = lib.export_yaml("pick_and_place", tmp_path / "export.yaml")
    outside = tmp_path / "outside"
    shutil.copytree(lib.path("pick_and_place"), outside)
    before = _tree(outside)
    shutil.rmtree(lib.path("pick_and_place"))
    lib.path("pick_and_place").symlink_to(outside, target_is_directory=True)
    with pytest.raises(LibraryError, match="pick_and_place: field \\(path\\): is a symbolic link"):
        lib.import_yaml(export, overwrite=True)
    with pytest.raises(LibraryError, match="is a symbolic link"):
        lib.save_recordings("pick_and_place", lib.load("put_apple").recordings)
    with pytest.raises(LibraryError, match="a library never reads through links"):
        lib.load("pick_and_place")
    assert _tree(outside) == before
    assert lib.broken().keys() == {"pick_and_place"}
    (problem,) = lib.problems()
    assert problem.kind == "stray" and "is a symbolic link" in problem.message
    lib.repair()  # the link goes to the trash, its target stays
    assert _tree(outside) == before and lib.names() == ["put_apple"]


def test_demo_linked_to_a_file_outside_is_not_read(lib, tmp_path):
    secret = tmp_path / "secret.npz"
    shutil.copy(_demo(lib), secret)
    _demo(lib).unlink()
    _demo(lib).symlink_to(secret)
    with pytest.raises(LibraryError, match=r"demos\[1\]: .*demo_001\.npz: field \(path\): is a "
                                           r"symbolic link"):
        lib.load("pick_and_place")
    (lib.path("put_apple") / "demos").rename(tmp_path / "demos")
    (lib.path("put_apple") / "demos").symlink_to(tmp_path / "demos", target_is_directory=True)
    with pytest.raises(LibraryError, match=r"put_apple/demos: field \(path\): is a symbolic"):
        lib.load("put_apple")


def test_trash_linked_outside_is_not_written(lib, tmp_path):
    outside = tmp_path / "outside"
    outside.mkdir()
    lib.trash_dir.symlink_to(outside, target_is_directory=True)
    with pytest.raises(LibraryError, match="trash: field \\(directory\\): is a symbolic link"):
        SkillLibrary(lib.root).delete("put_apple")
    assert list(outside.iterdir()) == []


# ---------------------------------------------------------------------------- check / repair
def test_check_reports_every_problem_and_repair_never_touches_a_referenced_file(lib, skills,
                                                                                capsys):
    referenced = _tree(lib.skills_dir)
    before = predict(lib.load("pick_and_place").model).position
    # interrupted saves: temporary dirs and files, unreferenced recordings; and stray entries
    for k in range(3):
        (lib.skills_dir / f".tmp-x-{k}" / "demos").mkdir(parents=True)
    tmp_files = [lib.path("put_apple") / "demos" / ".demo_005.npz.ab12cd.tmp",
                 lib.path("put_apple") / ".skill.yaml.zz99.tmp", lib.root / ".library.yaml.q.tmp"]
    for f in tmp_files:
        f.write_bytes(b"partial")
    orphans = [lib.path("pick_and_place") / "demos" / f"demo_{k:03d}.npz" for k in (7, 8)]
    for f in orphans:
        skills[0].recordings[0].save(f)
    (lib.path("put_apple") / "notes.txt").write_text("mine")
    (lib.skills_dir / "Not A Skill").mkdir()
    kinds = sorted(p.kind for p in lib.problems())
    assert kinds == ["leftover"] * 6 + ["stray"] + ["unreferenced"] * 3
    assert library_main(["check", "--library", str(lib.root)]) == 1
    out, err = capsys.readouterr()
    assert len(out.splitlines()) == 10
    assert "3 unreferenced, 6 leftover, 1 stray" in err and "--repair" in err
    assert library_main(["check", "--repair", "--library", str(lib.root)]) == 0
    out, err = capsys.readouterr()
    assert len(out.splitlines()) == 10 and "no problems" in err
    fresh = SkillLibrary(lib.root)
    assert fresh.problems() == [] and fresh.names() == ["pick_and_place", "put_apple"]
    assert _tree(lib.skills_dir) == referenced  # every referenced file as it was
    np.testing.assert_array_equal(predict(fresh.load("pick_and_place").model).position, before)
    kept = {p.name for p in lib.trash_dir.rglob("*") if p.is_file()}
    assert {"demo_007.npz", "demo_008.npz", "notes.txt"} <= kept  # moved, not deleted


def test_broken_skill_files_are_left_alone_by_repair(lib, capsys):
    path = lib.path("pick_and_place") / "skill.yaml"
    path.write_text(path.read_text()[:500])  # truncated: which recordings it used is unknown
    demos = _tree(lib.path("pick_and_place") / "demos")
    lib.repair()
    assert _tree(lib.path("pick_and_place") / "demos") == demos
    assert [p.kind for p in lib.problems()] == ["broken"]


# ---------------------------------------------------------------------------- seeds
@pytest.mark.parametrize("name", ["pick_and_place", "pick_and_pour"])
def test_seeds_load_and_predict_bit_identically(name):
    """Validation only reads: the model built from the seed file as it stands predicts the same
    bits as the validated skill."""
    from core.tpkmp import Frame

    skill = load_skill_dir(SEEDS_DIR / name, name, confine=True)
    raw = TPKMP.from_dict(load_yaml(SEEDS_DIR / name / "skill.yaml")["model"])
    objects = skill.recordings[0].objects
    frames = {f: Frame(o["position"], o["quaternion"])
              for f, o in zip(skill.frame_names, objects, strict=False)}
    a, b = skill.model.predict(frames), raw.predict(frames)
    for key in ("position", "quaternion", "gripper", "covariance"):
        assert getattr(a, key).tobytes() == getattr(b, key).tobytes()


def test_recording_validate_names_the_field(skills):
    rec = skills[0].recordings[0]
    bad = Recording(rec.time, rec.position, rec.quaternion, rec.gripper, rate=0.0)
    with pytest.raises(FieldError, match=r"rate: is 0\.0; allowed: a number >= 1 and <= 1000"):
        bad.validate()


def test_a_library_root_that_is_a_link_works(lib, tmp_path, skills):
    link = tmp_path / "lib_link"
    link.symlink_to(lib.root, target_is_directory=True)
    via = SkillLibrary(link)
    via.add(make_skill("third", model=skills[0].model))
    assert via.names() == ["pick_and_place", "put_apple", "third"] and via.problems() == []


def test_the_library_knows_every_frame_convention_the_assistant_builds():
    from core.assistant.frames import CONVENTIONS
    from skill_library.validation import FRAME_CONVENTIONS

    assert set(FRAME_CONVENTIONS) == set(CONVENTIONS)
