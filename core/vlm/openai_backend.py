"""OpenAI-compatible backend: ``POST {base_url}/chat/completions`` with tools (stdlib urllib).

Works with vLLM, Ollama, llama.cpp server and the like: strict tool schemas whose object
parameters are enums of the detected labels, images as base64 data URIs, ``tool_calls`` in the
answer (or Hermes ``<tool_call>`` text in ``content`` for servers without a tool parser).

Robustness:

- ``tool_choice: "required"`` falls back to ``"auto"`` (once, remembered, with a warning) when the
  server refuses it: an HTTP error whose body names ``tool_choice``, or any HTTP error on the
  first request made with "required" (llama.cpp's function-calling handler answers 500);
- an answer with neither ``tool_calls`` nor a call in its text means the server dropped the
  tools (no tool parser, or a chat format that ignores them): the backend switches to the JSON
  protocol (the schemas in the system message, no ``tools`` field) with a warning;
- transport failures (connection refused, timeout, HTTP errors, non-JSON bodies) raise
  :class:`~core.vlm.reasoner.ReasonerError` with the URL and status.
"""

from __future__ import annotations

import json
import os
import urllib.error
import urllib.request

from core.vlm.llm import ChatReasoner, to_openai_messages
from core.vlm.reasoner import ReasonerError, missing_setting
from core.vlm.toolcall import ParsedOutput, ToolCall, parse_arguments, parse_tool_calls

__all__ = ["HTTPStatusError", "OpenAIReasoner"]


class HTTPStatusError(ReasonerError):
    """The server answered with an HTTP error status."""

    def __init__(self, message: str, status: int, body: str) -> None:
        super().__init__(message)
        self.status = status
        self.body = body


class OpenAIReasoner(ChatReasoner):
    """Reasoner backed by an OpenAI-compatible chat-completions server.

    Parameters
    ----------
    base_url : str, optional
        E.g. ``http://127.0.0.1:8000/v1`` (default: ``CLASP_OPENAI_BASE_URL``).
    model : str, optional
        The served model's name (default: ``CLASP_OPENAI_MODEL``).
    api_key : str, optional
        Sent as a bearer token; else read from the variable named by ``api_key_env``, else from
        ``CLASP_OPENAI_API_KEY``.
    timeout : float
        Seconds per request.
    tool_choice : str
        ``required`` (default) or ``auto``.
    protocol : str
        ``tools`` (default) or ``json`` (tool schemas in the system message).
    retries : int
        Re-asks after an invalid answer.
    """

    name = "openai"

    def __init__(self, base_url: str | None = None, model: str | None = None,
                 api_key: str | None = None, api_key_env: str | None = None,
                 timeout: float = 60.0, tool_choice: str = "required",
                 temperature: float = 0.0, retries: int = 2, max_tokens: int = 512,
                 protocol: str = "tools") -> None:
        super().__init__(retries=retries, protocol=protocol)
        base_url = base_url or os.environ.get("CLASP_OPENAI_BASE_URL")
        model = model or os.environ.get("CLASP_OPENAI_MODEL")
        if not base_url:
            raise missing_setting("openai", "base_url")
        if not model:
            raise missing_setting("openai", "model")
        if tool_choice not in ("required", "auto"):
            raise ReasonerError(f"tool_choice must be 'required' or 'auto', got {tool_choice!r}")
        self.base_url = str(base_url).rstrip("/")
        self.model = str(model)
        self.api_key = api_key or (os.environ.get(api_key_env) if api_key_env else None) \
            or os.environ.get("CLASP_OPENAI_API_KEY")
        self.timeout = float(timeout)
        self.tool_choice = tool_choice
        self.temperature = float(temperature)
        self.max_tokens = int(max_tokens)
        self._required_tried = False

    def load(self) -> None:
        """Nothing to load (the server holds the model)."""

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
            raise HTTPStatusError(f"{url}: HTTP {exc.code} {exc.reason}: {detail}", exc.code,
                                  detail) from exc
        except (urllib.error.URLError, TimeoutError, ConnectionError, OSError) as exc:
            raise ReasonerError(f"{url}: cannot reach the server ({exc})") from exc
        try:
            return json.loads(body)
        except json.JSONDecodeError as exc:
            raise ReasonerError(f"{url}: the answer is not JSON ({body[:120]!r})") from exc

    def _post(self, payload: dict) -> dict:
        """One request; ``required`` is retried as ``auto`` when the server refuses it."""
        if payload.get("tool_choice") != "required":
            return self.request(payload)
        first = not self._required_tried
        self._required_tried = True
        try:
            return self.request(payload)
        except HTTPStatusError as exc:
            if "tool_choice" not in exc.body and not first:
                raise
            try:
                data = self.request({**payload, "tool_choice": "auto"})
            except ReasonerError as again:
                raise ReasonerError(f"{exc}; retried with tool_choice 'auto': {again}") from exc
            self.tool_choice = "auto"
            self.warn(f"the server refused tool_choice 'required' (HTTP {exc.status}); "
                      "using 'auto'")
            return data

    def _complete(self, messages: list[dict], tools: list[dict]) -> ParsedOutput:
        payload = {"model": self.model, "messages": to_openai_messages(messages),
                   "temperature": self.temperature, "max_tokens": self.max_tokens}
        if self.protocol == "tools":
            payload["tools"] = tools
            payload["tool_choice"] = self.tool_choice
        data = self._post(payload)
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

    def _tools_dropped(self, parsed: ParsedOutput) -> bool:
        return not parsed.calls and not parsed.errors
