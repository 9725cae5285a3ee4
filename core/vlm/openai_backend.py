"""OpenAI-compatible backend: ``POST {base_url}/chat/completions`` with tools (stdlib urllib).

Works with vLLM, Ollama, llama.cpp server and the like: strict tool schemas whose object
parameters are enums of the detected labels, images as base64 data URIs, ``tool_calls`` in the
answer (or Hermes ``<tool_call>`` text in ``content`` for servers without a tool parser).
Transport failures (connection refused, timeout, HTTP errors, non-JSON bodies) raise
:class:`~core.vlm.reasoner.ReasonerError` with the URL and status.
"""

from __future__ import annotations

import json
import os
import urllib.error
import urllib.request

from core.vlm.llm import ChatReasoner, to_openai_messages
from core.vlm.reasoner import ReasonerError
from core.vlm.toolcall import ParsedOutput, ToolCall, parse_arguments, parse_tool_calls

__all__ = ["OpenAIReasoner"]


class OpenAIReasoner(ChatReasoner):
    """Reasoner backed by an OpenAI-compatible chat-completions server.

    Parameters
    ----------
    base_url : str
        E.g. ``http://127.0.0.1:8000/v1``.
    model : str
    api_key : str, optional
        Sent as a bearer token; else read from the variable named by ``api_key_env``.
    timeout : float
        Seconds per request.
    tool_choice : str
        ``required`` (default) or ``auto``.
    retries : int
        Re-asks after an invalid answer.
    """

    name = "openai"

    def __init__(self, base_url: str, model: str, api_key: str | None = None,
                 api_key_env: str | None = None, timeout: float = 60.0,
                 tool_choice: str = "required", temperature: float = 0.0, retries: int = 2,
                 max_tokens: int = 512) -> None:
        super().__init__(retries=retries)
        if not base_url or not model:
            raise ReasonerError("the openai reasoner needs base_url and model")
        self.base_url = base_url.rstrip("/")
        self.model = model
        self.api_key = api_key or (os.environ.get(api_key_env) if api_key_env else None)
        self.timeout = float(timeout)
        self.tool_choice = tool_choice
        self.temperature = float(temperature)
        self.max_tokens = int(max_tokens)

    def request(self, payload: dict) -> dict:
        """POST ``payload`` to ``/chat/completions``; the decoded JSON answer."""
        url = f"{self.base_url}/chat/completions"
        headers = {"Content-Type": "application/json"}
        if self.api_key:
            headers["Authorization"] = f"Bearer {self.api_key}"
        req = urllib.request.Request(url, data=json.dumps(payload).encode(), headers=headers,
                                     method="POST")
        try:
            with urllib.request.urlopen(req, timeout=self.timeout) as resp:
                body = resp.read()
        except urllib.error.HTTPError as exc:
            detail = exc.read()[:300].decode(errors="replace")
            raise ReasonerError(f"{url}: HTTP {exc.code} {exc.reason}: {detail}") from exc
        except (urllib.error.URLError, TimeoutError, ConnectionError) as exc:
            raise ReasonerError(f"{url}: cannot reach the server ({exc})") from exc
        try:
            return json.loads(body)
        except json.JSONDecodeError as exc:
            raise ReasonerError(f"{url}: the answer is not JSON ({body[:120]!r})") from exc

    def _complete(self, messages: list[dict], tools: list[dict]) -> ParsedOutput:
        payload = {"model": self.model, "messages": to_openai_messages(messages),
                   "tools": tools, "tool_choice": self.tool_choice,
                   "temperature": self.temperature, "max_tokens": self.max_tokens}
        data = self.request(payload)
        try:
            message = data["choices"][0]["message"]
        except (KeyError, IndexError, TypeError) as exc:
            raise ReasonerError(f"{self.base_url}: answer without choices[0].message "
                                f"({json.dumps(data)[:120]})") from exc
        out = ParsedOutput(content=message.get("content") or "")
        for call in message.get("tool_calls") or []:
            fn = call.get("function") or {}
            try:
                out.calls.append(ToolCall(str(fn.get("name", "")),
                                          parse_arguments(fn.get("arguments", {}))))
            except ValueError as exc:
                out.errors.append(f"tool call {fn.get('name')!r}: {exc}")
        if not out.calls and not out.errors and out.content:
            return parse_tool_calls(out.content)
        return out
