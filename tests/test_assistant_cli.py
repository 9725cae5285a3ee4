"""The command line as a new user meets it: scene names checked at launch and listed, --help on
every sub-command, options before or after the action, --version, `clasp decide` on the example
scene files with rounded quaternions, text rendered for a terminal, JSON only with --json, quiet
stderr, `clasp run`'s exit status and summary."""

from __future__ import annotations

import io
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from clasp_tui.cli import main
from clasp_tui.headless import run_file
from core import __version__
from core.assistant.runner import RunSummary, classify
from core.assistant.scene_source import resolve_scene
from core.perception.manual import SceneFileError, load_scene_file
from core.robot.scenes import SCENES

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples" / "scenes"


def test_unknown_scene_is_refused_at_launch_with_the_names(capsys):
    for argv in (["--scene", "bogus"], ["run", "x.clasp", "--scene", "bogus"],
                 ["decide", "hello", "--scene", "bogus"]):
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert "unknown scene 'bogus'" in err
        assert all(name in err for name in SCENES)
    assert main(["decide", "hello", "--scene", "missing/scene.yaml"]) == 2
    assert "no scene file 'missing/scene.yaml'" in capsys.readouterr().err


def test_help_everywhere_lists_the_scenes_and_the_library_variable(capsys):
    for argv in (["--help"], ["run", "--help"], ["decide", "--help"]):
        with pytest.raises(SystemExit) as exc:
            main(argv)
        assert exc.value.code == 0
        out = capsys.readouterr().out
        assert all(f"  {name}  " in out for name in SCENES), argv
    with pytest.raises(SystemExit):
        main(["--help"])
    assert "CLASP_LIBRARY" in capsys.readouterr().out
    for action in ([], ["init"], ["list"], ["show"], ["export"], ["import"], ["check"]):
        assert main(["library", *action, "--help"]) == 0
        assert "usage: clasp library" in capsys.readouterr().out
    with pytest.raises(SystemExit) as exc:
        main(["--version"])
    assert exc.value.code == 0 and capsys.readouterr().out.strip() == f"clasp {__version__}"


def test_library_options_before_or_after_the_action_and_from_the_environment(
        tmp_path, capsys, monkeypatch):
    lib = tmp_path / "lib"
    for argv in (["library", "--library", str(lib), "list"],
                 ["library", "list", "--library", str(lib)],
                 ["--library", str(lib), "library", "list"]):
        assert main(argv) == 0, argv
        lines = capsys.readouterr().out.splitlines()
        assert [line.split()[0] for line in lines] == ["pick_and_place", "pick_and_pour"]
    other = tmp_path / "from_env"
    monkeypatch.setenv("CLASP_LIBRARY", str(other))
    assert main(["library", "list"]) == 0
    assert (other / "skills" / "pick_and_place").is_dir()
    capsys.readouterr()
    # --library wins over the variable
    assert main(["decide", "put the apple on the plate", "--library", str(lib), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["skill"] == "pick_and_place"


def test_decide_on_example_scene_files_and_names(tmp_path, capsys):
    lib = str(tmp_path / "lib")
    assert main(["decide", "put the apple on the plate", "--scene",
                 str(EXAMPLES / "tabletop.yaml"), "--library", lib]) == 0
    out = capsys.readouterr()
    assert "**" not in out.out and "`" not in out.out  # rendered, not raw Markdown
    assert "decision    match pick_and_place" in out.out
    assert "object = apple, target = plate" in out.out and out.err == ""
    # a scene name works too; --json gives JSON only
    assert main(["decide", "--scene", "ring_station", "--library", lib, "--json",
                 "insert the bearing ring into the measurement station"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["decision"] == "request_demo" and d["missing"] == "insert"
    # the rounded quaternion [0, 0, 0.38, 0.92] (norm 0.995) is normalised, with a warning
    assert main(["decide", "put the apple on the plate", "--scene",
                 str(EXAMPLES / "rotated_box.yaml"), "--library", lib, "--json"]) == 0
    out = capsys.readouterr()
    assert json.loads(out.out)["decision"] == "match"
    assert out.err.count("norm 0.9954; normalised") == 1


def test_quaternions_a_rounding_off_are_normalised_others_refused(tmp_path):
    def scene(q):
        path = tmp_path / "s.yaml"
        path.write_text(yaml.safe_dump({"objects": [
            {"label": "cracker_box", "position": [0.6, 0, 0.105], "quaternion": q}]}))
        return path

    with pytest.warns(UserWarning, match="normalised"):
        (box,) = load_scene_file(scene([0, 0, 0.38, 0.92]))
    assert np.linalg.norm(box.quaternion) == pytest.approx(1.0, abs=1e-12)
    np.testing.assert_allclose(box.quaternion, np.array([0, 0, 0.38, 0.92]) / 0.99539, atol=1e-5)
    src = resolve_scene(str(scene([0, 0, 0.38, 0.92])))
    assert len(src.warnings) == 1
    yaw = src.spec().objects[0].yaw
    assert yaw == pytest.approx(2 * np.arctan2(0.38, 0.92), abs=1e-6)
    for bad in ([0, 0, 0.3, 0.9], [0, 0, 0, 0], [0, 0, 0.5, 0.9]):  # norms 0.949, 0, 1.030
        with pytest.raises(SceneFileError, match="unit norm"):
            load_scene_file(scene(bad))


def test_example_scene_files_match_the_named_layouts():
    for name in ("tabletop", "ring_station"):
        src = resolve_scene(str(EXAMPLES / f"{name}.yaml"))
        named = resolve_scene(name).spec()
        assert src.warnings == []
        spec = src.spec()
        assert spec.labels() == named.labels()
        for a, b in zip(spec.objects, named.objects, strict=True):
            np.testing.assert_allclose(a.position, b.position, atol=1e-4)
            assert a.yaw == pytest.approx(b.yaw, abs=1e-3) and a.particles == b.particles


def test_run_summary_and_exit_status_rules():
    from core.assistant.events import Event

    ok = [Event("outcome", "**succeeded**", {"success": True})]
    failed = [Event("outcome", "**failed**", {"success": False})]
    refused = [Event("outcome", "**not started**", {"success": False, "executed": False})]
    error = [Event("error", "ValueError: x", {})]
    reply = [Event("reply", "hello", {})]
    assert [classify(e) for e in (ok, failed, refused, error, reply)] == \
        ["success", "failure", "failure", "failure", "none"]
    s = RunSummary()
    for line, events in (("a", ok), ("b", reply)):
        s.add(line, events)
    assert s.exit_code == 0
    s.add("c", refused)
    assert s.exit_code == 1
    assert s.line().startswith("3 commands: 1 succeeded, 1 failed, 1 without an outcome")
    assert s.line().endswith("; failed: c")


def test_clasp_run_fails_on_a_refused_command_and_says_so(tmp_path):
    """The apple already rests on the plate: the command is refused by its precondition
    (nothing moves), the run exits 1 and its last line is the summary."""
    scene = tmp_path / "apple_on_plate.yaml"
    scene.write_text(yaml.safe_dump({"objects": [
        {"label": "apple", "position": [0.55, 0.15, 0.0615]},
        {"label": "plate", "position": [0.55, 0.15, 0.012]}]}))
    script = tmp_path / "s.clasp"
    script.write_text("# a comment\n/help\nput the apple on the plate\n")
    out = io.StringIO()
    code = run_file(str(script), library=str(tmp_path / "lib"), out=out, scene=str(scene))
    text = out.getvalue()
    assert code == 1
    lines = text.splitlines()
    assert lines[-1].startswith("summary     2 commands: 0 succeeded, 1 failed, 1 without an "
                                "outcome")
    assert "not started: the apple is already on the plate" in text
    assert "execute" not in text and "**" not in text
    out = io.StringIO()
    assert run_file(str(script), library=str(tmp_path / "lib"), out=out, scene=str(scene),
                    as_json=True) == 1
    events = [json.loads(line) for line in out.getvalue().splitlines()]
    assert events[-1]["event"] == "summary"
    assert events[-1]["data"] == {**events[-1]["data"], "commands": 2, "successes": 0,
                                  "failures": 1, "exit_code": 1}
    refusal = next(e for e in events if e["event"] == "outcome")
    assert refusal["data"]["executed"] is False
    assert refusal["data"]["precondition"]["problems"][0].startswith("the `apple` is already on")


def test_headless_stderr_is_quiet_unless_verbose(tmp_path):
    """PyBullet's build banner (printed by its C library on import) and the model loader's
    progress bar stay off stderr; --verbose lets them through."""
    env = {k: v for k, v in os.environ.items()
           if k not in ("HF_HUB_DISABLE_PROGRESS_BARS", "TRANSFORMERS_VERBOSITY")}
    cmd = [sys.executable, "-m", "clasp_tui.cli", "decide", "put the apple on the plate",
           "--library", str(tmp_path / "lib")]
    quiet = subprocess.run(cmd, capture_output=True, text=True, env=env, cwd=ROOT, timeout=300)
    assert quiet.returncode == 0, quiet.stderr
    assert quiet.stderr == ""
    assert "match pick_and_place" in quiet.stdout
    loud = subprocess.run([*cmd, "--verbose"], capture_output=True, text=True, env=env,
                          cwd=ROOT, timeout=300)
    # the embedded reasoner's encoder is numpy now: no model loader writes a progress bar
    assert loud.returncode == 0 and "match pick_and_place" in loud.stdout
    script = tmp_path / "scene.clasp"
    script.write_text("/scene ring_station\n")  # builds the simulated workcell
    run = [sys.executable, "-m", "clasp_tui.cli", "run", str(script), "--library",
           str(tmp_path / "lib")]
    quiet = subprocess.run(run, capture_output=True, text=True, env=env, cwd=ROOT, timeout=300)
    assert quiet.returncode == 0 and quiet.stderr == ""
    assert "scene ring_station: bearing_ring" in quiet.stdout
    loud = subprocess.run([*run, "-v"], capture_output=True, text=True, env=env, cwd=ROOT,
                          timeout=300)
    assert "pybullet build time" in loud.stderr
