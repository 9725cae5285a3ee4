"""The OpenAI-compatible client against a local HTTP server that speaks /v1/chat/completions."""

import json
import threading
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer

import cv2
import numpy as np
import pytest

from core.perception.types import DetectedObject, Observation
from core.vlm.cases import seed_schemas
from core.vlm.openai_backend import OpenAIReasoner
from core.vlm.reasoner import ReasonerError, make_reasoner

SKILLS = seed_schemas()


class Server:
    """Answers each POST with the next scripted (status, body); records the requests."""

    def __init__(self):
        self.script: list[tuple[int, object]] = []
        self.requests: list[dict] = []
        outer = self

        class Handler(BaseHTTPRequestHandler):
            def do_POST(self):
                n = int(self.headers.get("Content-Length", 0))
                outer.requests.append({"path": self.path, "auth": self.headers.get(
                    "Authorization"), "body": json.loads(self.rfile.read(n))})
                status, body = outer.script.pop(0) if outer.script else (500, {"error": "x"})
                data = body.encode() if isinstance(body, str) else json.dumps(body).encode()
                self.send_response(status)
                self.send_header("Content-Type", "application/json")
                self.send_header("Content-Length", str(len(data)))
                self.end_headers()
                self.wfile.write(data)

            def log_message(self, *args):
                pass

        self.httpd = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
        self.url = f"http://127.0.0.1:{self.httpd.server_address[1]}/v1"
        self.thread = threading.Thread(target=self.httpd.serve_forever, daemon=True)
        self.thread.start()

    def close(self):
        self.httpd.shutdown()
        self.httpd.server_close()


def call(name, arguments, content=None):
    args = arguments if isinstance(arguments, str) else json.dumps(arguments)
    return (200, {"id": "c1", "object": "chat.completion", "choices": [{
        "index": 0, "finish_reason": "tool_calls", "message": {
            "role": "assistant", "content": content, "tool_calls": [{
                "id": "call_1", "type": "function",
                "function": {"name": name, "arguments": args}}]}}]})


def text(content):
    return (200, {"choices": [{"index": 0, "message": {"role": "assistant",
                                                       "content": content}}]})


@pytest.fixture
def server():
    s = Server()
    yield s
    s.close()


@pytest.fixture
def obs(tmp_path):
    img = tmp_path / "view.png"
    cv2.imwrite(str(img), np.full((8, 8, 3), 200, np.uint8))
    return Observation([DetectedObject(lb, [0.5, 0.0, 0.05], [0, 0, 0, 1], [0.05] * 3)
                        for lb in ("apple", "plate", "cracker_box")], image_path=str(img))


def test_tool_call_becomes_a_match_and_the_request_is_complete(server, obs):
    server.script = [call("pick_and_place", {"object": "apple", "target": "plate"})]
    r = OpenAIReasoner(server.url, "qwen3-vl", api_key="k", timeout=5)
    res = r.match("put the apple on the plate", obs, SKILLS)
    assert (res.kind, res.skill, res.bindings) == ("match", "pick_and_place",
                                                   {"object": "apple", "target": "plate"})
    req = server.requests[0]
    assert req["path"] == "/v1/chat/completions" and req["auth"] == "Bearer k"
    body = req["body"]
    assert body["model"] == "qwen3-vl" and body["tool_choice"] == "required"
    names = [t["function"]["name"] for t in body["tools"]]
    assert names == ["pick_and_place", "pick_and_pour", "no_match", "clarify", "reply"]
    fn = body["tools"][0]["function"]
    assert fn["strict"] is True
    assert fn["parameters"]["properties"]["target"]["enum"] == ["apple", "plate", "cracker_box"]
    user = body["messages"][1]["content"]
    assert user[1]["image_url"]["url"].startswith("data:image/png;base64,iVBORw0KGgo")
    assert "Command: put the apple on the plate" in user[0]["text"]


def test_malformed_arguments_are_rejected_then_retried(server, obs):
    server.script = [call("pick_and_place", "object=apple, target=plate"),
                     call("pick_and_place", {"object": "apple", "target": "plate"})]
    res = OpenAIReasoner(server.url, "m", timeout=5).match("apple on plate", obs, SKILLS)
    assert res.kind == "match" and len(server.requests) == 2
    retry = server.requests[1]["body"]["messages"][-1]["content"]
    assert retry.startswith("Your answer was rejected") and "not valid JSON" in retry


def test_hallucinated_object_then_clarify(server, obs):
    server.script = [call("pick_and_place", {"object": "banana", "target": "plate"}),
                     call("clarify", {"question": "I see no banana. Which object?"})]
    res = OpenAIReasoner(server.url, "m", timeout=5).match("banana on plate", obs, SKILLS)
    assert res.kind == "clarify" and "banana" in res.question
    assert "'banana' is not a detected object" in \
        server.requests[1]["body"]["messages"][-1]["content"]


def test_unknown_tool_names_end_in_a_refusal(server, obs):
    server.script = [call("teleport", {"object": "apple"})] * 3
    res = OpenAIReasoner(server.url, "m", timeout=5, retries=2).match("x", obs, SKILLS)
    assert res.kind == "reply" and res.refused and "unknown tool 'teleport'" in res.reason
    assert len(server.requests) == 3


def test_missing_argument_and_no_match(server, obs):
    server.script = [call("pick_and_pour", {"source": "apple"}),
                     call("no_match", {"missing": "insert", "reason": "no insert skill"})]
    res = OpenAIReasoner(server.url, "m", timeout=5).match("insert it", obs, SKILLS)
    assert res.kind == "no_match" and res.missing == "insert"
    assert "missing argument(s) target" in server.requests[1]["body"]["messages"][-1]["content"]


def test_hermes_text_in_content_is_parsed(server, obs):
    server.script = [text('<tool_call>\n{"name": "reply", "arguments": {"text": "Hello!"}}\n'
                          '</tool_call>')]
    res = OpenAIReasoner(server.url, "m", timeout=5).match("hello", obs, SKILLS)
    assert res.kind == "reply" and res.text == "Hello!" and not res.refused


def test_composition_is_validated(server, obs):
    parts = [{"skill": "pick_and_pour", "frame_role": "source"},
             {"skill": "pick_and_place", "frame_role": "target"}]
    server.script = [call("compose", {"parts": parts, "bindings": {"source": "apple",
                                                                   "target": "mug"}}),
                     call("compose", {"parts": parts, "bindings": {"source": "apple",
                                                                   "target": "plate"}})]
    p = OpenAIReasoner(server.url, "m", timeout=5).propose_composition("x", obs, SKILLS)
    assert [(q.skill, q.frame_role) for q in p.parts] == [("pick_and_pour", "source"),
                                                          ("pick_and_place", "target")]
    assert p.bindings == {"source": "apple", "target": "plate"}
    assert len(server.requests) == 2


def test_http_500_and_unreachable_server_raise_clear_errors(server, obs):
    server.script = [(500, {"error": {"message": "model crashed"}})]
    with pytest.raises(ReasonerError, match=r"HTTP 500.*model crashed"):
        OpenAIReasoner(server.url, "m", timeout=5).match("x", obs, SKILLS)
    server.script = [(200, "not json")]
    with pytest.raises(ReasonerError, match="not JSON"):
        OpenAIReasoner(server.url, "m", timeout=5).match("x", obs, SKILLS)
    dead = server.url
    server.close()
    with pytest.raises(ReasonerError, match="cannot reach"):
        OpenAIReasoner(dead, "m", timeout=2).match("x", obs, SKILLS)
    server.close = lambda: None


def test_config_file(tmp_path, monkeypatch):
    monkeypatch.setenv("CLASP_TEST_KEY", "secret")
    cfg = tmp_path / "reasoner.yaml"
    cfg.write_text("reasoner: openai\nbase_url: http://127.0.0.1:9/v1\nmodel: m\n"
                   "api_key_env: CLASP_TEST_KEY\ntimeout: 3\n")
    r = make_reasoner(None, config_file=cfg)
    assert isinstance(r, OpenAIReasoner)
    assert (r.base_url, r.model, r.api_key, r.timeout) == ("http://127.0.0.1:9/v1", "m",
                                                           "secret", 3.0)
    with pytest.raises(ReasonerError, match="unknown reasoner"):
        make_reasoner("gpt")
