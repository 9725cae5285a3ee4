"""A stub OpenAI-compatible server on a real localhost socket, for the real client code.

It reproduces what a llama.cpp server with a small model did when CLASP was pointed at it:

- ``refuse_required``: ``tool_choice: "required"`` answers HTTP 500 (its function-calling
  handler accepts only "auto");
- ``drop_tools``: the tools never reach the model, which answers in prose; a request without
  tools whose system message carries the schemas (the JSON protocol) is answered with JSON text;
- ``policy(command, body)``: the "model" — returns the tool call ``(name, arguments)`` to send,
  e.g. a grammar-forced valid call with the wrong skill or objects.
"""

from __future__ import annotations

import json
import threading
from collections.abc import Callable
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer


def command_of(body: dict) -> str:
    """The user command in a chat-completions request (text after 'Command: ')."""
    for m in reversed(body.get("messages", [])):
        content = m.get("content")
        if isinstance(content, list):
            content = " ".join(c.get("text", "") for c in content if c.get("type") == "text")
        if m.get("role") == "user" and content and "Command: " in content:
            return content.split("Command: ", 1)[1].split("\n")[0].strip()
    return ""


class StubServer:
    """``/v1/chat/completions`` answering by ``policy``; requests are recorded."""

    def __init__(self, policy: Callable[[str, dict], tuple[str, dict]],
                 refuse_required: bool = False, drop_tools: bool = False) -> None:
        self.policy = policy
        self.refuse_required = refuse_required
        self.drop_tools = drop_tools
        self.requests: list[dict] = []
        outer = self

        class Handler(BaseHTTPRequestHandler):
            def do_POST(self):
                n = int(self.headers.get("Content-Length", 0))
                body = json.loads(self.rfile.read(n))
                outer.requests.append(body)
                status, answer = outer.answer(body)
                data = json.dumps(answer).encode()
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

    def answer(self, body: dict) -> tuple[int, dict]:
        if self.refuse_required and body.get("tool_choice") == "required":
            return 500, {"error": {"code": 500, "message": "Invalid tool_choice: only 'auto' is "
                                                           "supported by chatml-function-calling"}}
        name, args = self.policy(command_of(body), body)
        if "tools" in body and not self.drop_tools:
            return 200, {"choices": [{"index": 0, "finish_reason": "tool_calls", "message": {
                "role": "assistant", "content": None, "tool_calls": [{
                    "id": "call_0", "type": "function",
                    "function": {"name": name, "arguments": json.dumps(args)}}]}}]}
        system = body["messages"][0]["content"]
        if "tools" in body or "Tools (JSON schemas)" not in system:
            text = "Sure! I will take care of that for you right away."
        else:
            text = json.dumps({"name": name, "arguments": args})
        return 200, {"choices": [{"index": 0, "finish_reason": "stop",
                                  "message": {"role": "assistant", "content": text}}]}

    def close(self) -> None:
        self.httpd.shutdown()
        self.httpd.server_close()
