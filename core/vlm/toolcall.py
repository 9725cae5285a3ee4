"""Parse tool calls out of chat-model text.

Handles the documented formats of local chat models and their known failure modes:

- Hermes / Qwen: ``<tool_call>{"name": ..., "arguments": {...}}</tool_call>`` (one or several);
- the closing tag missing, or the closing brace missing (truncated generation);
- Llama 3.1 style ``{"name": ..., "parameters": {...}}`` and ``<|python_tag|>``;
- Mistral ``[TOOL_CALLS] [{...}, ...]``;
- a bare JSON call inside the content, with text around it;
- ``arguments`` given as a JSON string (OpenAI style);
- Python-literal dicts with single quotes.

Text with no call gives no calls; a call that cannot be repaired is an error string, never a
guessed call.
"""

from __future__ import annotations

import ast
import json
import re
from dataclasses import dataclass, field

__all__ = ["ParsedOutput", "ToolCall", "parse_arguments", "parse_tool_calls"]


@dataclass
class ToolCall:
    """A parsed call: ``name`` and ``arguments`` (a mapping)."""

    name: str
    arguments: dict


@dataclass
class ParsedOutput:
    """All calls found in a model's text, the errors met, and the remaining prose."""

    calls: list[ToolCall] = field(default_factory=list)
    errors: list[str] = field(default_factory=list)
    content: str = ""


_TAG = re.compile(r"<tool_call>(.*?)(?:</tool_call>|(?=<tool_call>)|$)", re.S)


def _load(text: str) -> object:
    """JSON, else a repaired JSON (missing closing braces), else a Python literal."""
    text = text.strip()
    try:
        return json.loads(text)
    except json.JSONDecodeError:
        pass
    opened = text.count("{") - text.count("}")
    if opened > 0:
        try:
            return json.loads(text + "}" * opened)
        except json.JSONDecodeError:
            pass
    for candidate in (text, text + "}" * max(opened, 0)):
        try:
            value = ast.literal_eval(candidate)
        except (ValueError, SyntaxError, MemoryError, RecursionError):
            continue
        if isinstance(value, dict | list):
            return value
    raise ValueError(f"not valid JSON: {text[:80]!r}")


def parse_arguments(raw: object) -> dict:
    """Arguments as a mapping; accepts a mapping or a JSON (or Python-literal) string."""
    if isinstance(raw, dict):
        return raw
    if isinstance(raw, str):
        value = _load(raw) if raw.strip() else {}
        if isinstance(value, dict):
            return value
    raise ValueError(f"arguments must be an object, got {raw!r:.80}")


def _to_call(obj: object) -> ToolCall:
    if not isinstance(obj, dict):
        raise ValueError(f"a tool call must be an object, got {type(obj).__name__}")
    if "function" in obj and isinstance(obj["function"], dict):  # OpenAI message shape
        obj = obj["function"]
    name = obj.get("name")
    if not isinstance(name, str) or not name:
        raise ValueError(f"tool call without a name: {json.dumps(obj)[:80]}")
    args = obj.get("arguments", obj.get("parameters", {}))
    return ToolCall(name, parse_arguments(args))


def _json_objects(text: str) -> list[tuple[int, int]]:
    """Spans of top-level brace-balanced substrings (an unclosed last one runs to the end)."""
    spans, depth, start, in_str, esc, quote = [], 0, -1, False, False, ""
    for i, ch in enumerate(text):
        if in_str:
            if esc:
                esc = False
            elif ch == "\\":
                esc = True
            elif ch == quote:
                in_str = False
            continue
        if ch in "\"'" and depth > 0:
            in_str, quote = True, ch
        elif ch == "{":
            if depth == 0:
                start = i
            depth += 1
        elif ch == "}" and depth > 0:
            depth -= 1
            if depth == 0:
                spans.append((start, i + 1))
    if depth > 0 and start >= 0:
        spans.append((start, len(text)))
    return spans


def parse_tool_calls(text: str) -> ParsedOutput:
    """Every tool call in ``text`` (see the module docstring for the formats)."""
    out = ParsedOutput()
    text = text or ""
    if "<tool_call>" in text:
        for m in _TAG.finditer(text):
            body = m.group(1).strip()
            if not body:
                continue
            try:
                out.calls.append(_to_call(_load(body)))
            except ValueError as exc:
                out.errors.append(f"malformed <tool_call>: {exc}")
        out.content = _TAG.sub("", text).strip()
        return out
    body = text
    for marker in ("[TOOL_CALLS]", "<|python_tag|>"):
        if marker in body:
            body = body.split(marker, 1)[1]
    stripped = body.strip()
    if stripped.startswith("["):
        try:
            items = _load(stripped)
            if isinstance(items, list):
                for item in items:
                    try:
                        out.calls.append(_to_call(item))
                    except ValueError as exc:
                        out.errors.append(str(exc))
                return out
        except ValueError:
            pass
    rest, last = [], 0
    for a, b in _json_objects(body):
        chunk = body[a:b]
        if '"name"' not in chunk and "'name'" not in chunk:
            continue
        try:
            out.calls.append(_to_call(_load(chunk)))
        except ValueError as exc:
            out.errors.append(f"malformed call in content: {exc}")
        rest.append(body[last:a])
        last = b
    rest.append(body[last:])
    out.content = "".join(rest).strip()
    return out
