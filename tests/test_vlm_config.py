"""Configuring the real backends: --reasoner-config, CLASP_* variables, one-line errors."""

from __future__ import annotations

import json

import pytest
import yaml
from openai_stub import StubServer

from clasp_tui.cli import main
from core.vlm.openai_backend import OpenAIReasoner
from core.vlm.reasoner import ReasonerError, make_reasoner
from core.vlm.transformers_backend import TransformersReasoner

VARS = ("CLASP_OPENAI_BASE_URL", "CLASP_OPENAI_MODEL", "CLASP_OPENAI_API_KEY", "CLASP_MODEL_PATH")
SCENE = {"objects": [{"label": "apple", "position": [0.50, -0.20, 0.0375]},
                     {"label": "plate", "position": [0.55, 0.15, 0.012]}]}


@pytest.fixture(autouse=True)
def clean_env(monkeypatch):
    for v in VARS:
        monkeypatch.delenv(v, raising=False)


def test_environment_variables_configure_the_openai_backend(monkeypatch):
    monkeypatch.setenv("CLASP_OPENAI_BASE_URL", "http://127.0.0.1:9/v1/")
    monkeypatch.setenv("CLASP_OPENAI_MODEL", "qwen3")
    monkeypatch.setenv("CLASP_OPENAI_API_KEY", "k")
    r = make_reasoner("openai")
    assert isinstance(r, OpenAIReasoner)
    assert (r.base_url, r.model, r.api_key) == ("http://127.0.0.1:9/v1", "qwen3", "k")


def test_the_config_file_wins_over_the_environment(tmp_path, monkeypatch):
    monkeypatch.setenv("CLASP_OPENAI_MODEL", "from-env")
    cfg = tmp_path / "r.yaml"
    cfg.write_text("reasoner: openai\nbase_url: http://h:1/v1\nmodel: from-file\n")
    r = make_reasoner(None, config_file=cfg)
    assert (r.base_url, r.model) == ("http://h:1/v1", "from-file")


@pytest.mark.parametrize(("name", "needles"), [
    ("openai", ["base_url", "--reasoner-config", "CLASP_OPENAI_BASE_URL"]),
    ("transformers", ["model_path", "--reasoner-config", "CLASP_MODEL_PATH"]),
])
def test_a_missing_setting_names_the_key_and_the_variable(name, needles):
    with pytest.raises(ReasonerError) as info:
        make_reasoner(name)
    msg = str(info.value)
    assert "\n" not in msg and all(n in msg for n in needles), msg


def test_model_missing_and_unknown_keys(tmp_path, monkeypatch):
    monkeypatch.setenv("CLASP_OPENAI_BASE_URL", "http://h:1/v1")
    with pytest.raises(ReasonerError, match=r"needs model.*CLASP_OPENAI_MODEL"):
        make_reasoner("openai")
    cfg = tmp_path / "r.yaml"
    cfg.write_text("reasoner: openai\nbase_url: http://h:1/v1\nmodel: m\nmodle_name: x\n")
    with pytest.raises(ReasonerError, match=r"unknown setting.*modle_name"):
        make_reasoner(None, config_file=cfg)
    cfg.write_text("reasoner: [openai\n")
    with pytest.raises(ReasonerError, match="cannot read the reasoner config"):
        make_reasoner(None, config_file=cfg)


def test_model_path_from_the_environment(tmp_path, monkeypatch):
    monkeypatch.setenv("CLASP_MODEL_PATH", str(tmp_path))
    r = make_reasoner("transformers")
    assert isinstance(r, TransformersReasoner) and r.model_path == str(tmp_path)
    assert not r.gguf


@pytest.mark.parametrize("argv", [
    ["decide", "put the apple on the plate", "--reasoner", "openai"],
    ["decide", "put the apple on the plate", "--reasoner", "transformers"],
    ["run", "FILE", "--reasoner", "openai"],
])
def test_cli_without_settings_is_one_line_not_a_traceback(tmp_path, capsys, argv):
    scene = tmp_path / "scene.yaml"
    scene.write_text(yaml.safe_dump(SCENE))
    script = tmp_path / "cmds.clasp"
    script.write_text("put the apple on the plate\n")
    argv = [str(script) if a == "FILE" else a for a in argv]
    if argv[0] == "decide":
        argv += ["--scene", str(scene)]
    code = main([*argv, "--library", str(tmp_path / "lib")])
    err = capsys.readouterr().err.strip()
    assert code == 2
    assert len(err.splitlines()) == 1 and "Traceback" not in err
    assert "--reasoner-config" in err and "CLASP_" in err


def test_cli_decide_with_a_reasoner_config_reaches_the_server(tmp_path, capsys):
    s = StubServer(lambda c, b: ("pick_and_place", {"object": "apple", "target": "plate"}),
                   refuse_required=True)
    try:
        cfg = tmp_path / "r.yaml"
        cfg.write_text(f"reasoner: openai\nbase_url: {s.url}\nmodel: smollm2\ntimeout: 5\n")
        scene = tmp_path / "scene.yaml"
        scene.write_text(yaml.safe_dump(SCENE))
        code = main(["decide", "put the apple on the plate", "--scene", str(scene),
                     "--library", str(tmp_path / "lib"), "--json", "--reasoner-config",
                     str(cfg)])
        out = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
        assert code == 0
        assert (out["decision"], out["skill"]) == ("match", "pick_and_place")
        assert s.requests and s.requests[0]["model"] == "smollm2"
        # the same call for "hello" is stopped by the gate
        code = main(["decide", "hello", "--scene", str(scene), "--library",
                     str(tmp_path / "lib"), "--json", "--reasoner-config", str(cfg)])
        assert json.loads(capsys.readouterr().out.strip())["decision"] == "clarify"
    finally:
        s.close()
