"""What the language-model backends share: prompts, tools, parsing into decisions, retries.

A backend implements only ``_complete(messages, tools) -> ParsedOutput``. Everything the model
says passes through :func:`~core.vlm.reasoner.validate_match` (or ``validate_composition``); a
rejected answer is asked again from the original conversation plus one line naming the reason
(the model's own rejected text is never fed back), up to ``retries`` times, and then refused (a
``reply`` with ``refused=True``), never passed on. The semantic gate (:mod:`core.vlm.gate`)
checks what survives. Schema writing, verification and demo requests use the embedded
reasoner's deterministic code (no model is needed for them).

Two protocols: ``tools`` (the tool schemas go in the request or the chat template) and ``json``
(for templates and servers that drop tools: the schemas are written into the system message and
the model answers with one JSON object ``{"name": ..., "arguments": {...}}``).
"""

from __future__ import annotations

import base64
import json
import logging
import mimetypes
from pathlib import Path

from core.perception.types import Observation
from core.vlm import writer
from core.vlm.embedded import demo_request
from core.vlm.motion import MotionSummary
from core.vlm.reasoner import (
    CompositionPart,
    CompositionProposal,
    DecisionError,
    DemoRequest,
    MatchResult,
    validate_composition,
    validate_match,
)
from core.vlm.schema import SkillSchema
from core.vlm.toolcall import ParsedOutput

__all__ = ["CONTROL_TOOLS", "ChatReasoner", "image_data_uri", "json_protocol_prompt"]

log = logging.getLogger(__name__)

MAX_REASON = 240
"""Characters of a rejection reason repeated to the model on a retry."""

SYSTEM = (
    "You control a robot arm that runs learned skills. Answer every user command by calling "
    "exactly one tool. Call a skill tool when one skill does what the command asks, binding each "
    "argument to one of the detected objects (never the same object twice). Call no_match when "
    "no skill can do the requested action, naming the missing action verb. Call clarify when an "
    "object is named that is not detected or a reference is ambiguous. Call reply for small talk "
    "and questions."
)


def _tool(name: str, description: str, props: dict[str, str]) -> dict:
    return {"type": "function", "function": {
        "name": name, "description": description,
        "parameters": {"type": "object",
                       "properties": {k: {"type": "string", "description": v}
                                      for k, v in props.items()},
                       "required": list(props), "additionalProperties": False},
        "strict": True}}


CONTROL_TOOLS = [
    _tool("no_match", "No skill can do this command.",
          {"missing": "the missing capability, e.g. the action verb 'insert'",
           "reason": "why no skill fits"}),
    _tool("clarify", "Ask the user a question before acting.",
          {"question": "the question (object not detected, or ambiguous)"}),
    _tool("reply", "Answer small talk or a question; no action.", {"text": "the answer"}),
]


def json_protocol_prompt(tools: list[dict]) -> str:
    """The system-message block of the JSON protocol: the tool schemas and the answer format."""
    specs = [{"name": t["function"]["name"], "description": t["function"].get("description", ""),
              "parameters": t["function"].get("parameters", {})} for t in tools]
    return ("\n\nTools (JSON schemas):\n" + json.dumps(specs, indent=None)
            + '\n\nAnswer with exactly one JSON object and nothing else: '
              '{"name": "<tool name>", "arguments": {<argument>: <value>, ...}}')


def image_data_uri(path: str | Path) -> str:
    """``data:<mime>;base64,...`` for an image file."""
    path = Path(path)
    mime = mimetypes.guess_type(path.name)[0] or "image/png"
    return f"data:{mime};base64,{base64.b64encode(path.read_bytes()).decode()}"


def _scene_text(obs: Observation) -> str:
    rows = [f"- {o.label}: at ({o.position[0]:.3f}, {o.position[1]:.3f}, {o.position[2]:.3f}) m, "
            f"size {o.size[0]:.3f} x {o.size[1]:.3f} x {o.size[2]:.3f} m" for o in obs.objects]
    return "Detected objects:\n" + ("\n".join(rows) or "- none")


class ChatReasoner:
    """Base of the chat-model backends; subclasses implement :meth:`_complete`."""

    name = "chat"

    def __init__(self, retries: int = 2, system_prompt: str = SYSTEM,
                 protocol: str = "tools") -> None:
        if protocol not in ("tools", "json"):
            raise ValueError(f"protocol must be 'tools' or 'json', got {protocol!r}")
        self.retries = int(retries)
        self.system_prompt = system_prompt
        self.protocol = protocol
        self.warnings: list[str] = []

    def warn(self, message: str) -> None:
        """Record a warning about the backend (the session shows it once)."""
        if message not in self.warnings:
            self.warnings.append(message)
            log.warning("%s reasoner: %s", self.name, message)

    def drain_warnings(self) -> list[str]:
        """The warnings recorded since the last call."""
        out, self._shown = self.warnings[getattr(self, "_shown", 0):], len(self.warnings)
        return out

    # ---------------------------------------------------------------- backend hook
    def _complete(self, messages: list[dict], tools: list[dict]) -> ParsedOutput:
        """Send ``messages`` (each ``{role, content, image?}``) with ``tools``; parse the reply.

        With ``self.protocol == "json"`` the tools are already in the system message
        (:meth:`_conversation`) and are not to be sent."""
        raise NotImplementedError

    def _tools_dropped(self, parsed: ParsedOutput) -> bool:
        """Whether an answer shows the tools never reached the model (switch to JSON)."""
        return False

    # ---------------------------------------------------------------- shared loop
    def _conversation(self, user: str, obs: Observation, tools: list[dict]) -> list[dict]:
        system = self.system_prompt
        if self.protocol == "json":
            system += json_protocol_prompt(tools)
        return [{"role": "system", "content": system},
                {"role": "user", "content": f"{_scene_text(obs)}\n\nCommand: {user}",
                 "image": obs.image_path}]

    def _ask(self, user: str, obs: Observation, tools: list[dict], decide) -> tuple[object, str]:
        """Ask, validate with ``decide(parsed)``, re-ask naming the rejection; (decision, error).

        Every attempt starts from the original conversation: a rejected answer is not shown to
        the model again, only the reason (at most :data:`MAX_REASON` characters)."""
        error = ""
        attempts, switched = 0, False
        while attempts <= self.retries:
            messages = self._conversation(user, obs, tools)
            if error:
                messages.append({"role": "user", "content": "Your answer was rejected: "
                                 f"{error[:MAX_REASON]}. Call exactly one of the tools with "
                                 "valid arguments."})
            parsed = self._complete(messages, tools)
            if not switched and self.protocol == "tools" and self._tools_dropped(parsed):
                switched = True
                self.protocol = "json"
                self.warn("the model answered without calling a tool: the tools seem not to "
                          "reach it; switched to the JSON-in-prompt protocol")
                continue
            attempts += 1
            try:
                return decide(parsed), ""
            except (DecisionError, ValueError) as exc:
                error = str(exc)
        return None, error

    @staticmethod
    def _single(parsed: ParsedOutput) -> tuple[str, dict]:
        if parsed.errors and not parsed.calls:
            raise DecisionError("; ".join(parsed.errors))
        if not parsed.calls:
            raise DecisionError("no tool call in the answer")
        if len(parsed.calls) > 1:
            raise DecisionError(f"expected exactly one tool call, got {len(parsed.calls)}: "
                                + ", ".join(c.name for c in parsed.calls))
        return parsed.calls[0].name, parsed.calls[0].arguments

    def match(self, command: str, observation: Observation,
              skills: list[SkillSchema]) -> MatchResult:
        """Ask the model to call one tool; validated, retried, else refused."""
        tools = [s.to_tool(observation) for s in skills] + CONTROL_TOOLS if observation.objects \
            else list(CONTROL_TOOLS)
        names = {s.skill_name for s in skills}

        def decide(parsed: ParsedOutput) -> MatchResult:
            name, args = self._single(parsed)
            text = lambda k: str(args.get(k, "")).strip()  # noqa: E731
            if name in names:
                r = MatchResult("match", skill=name, bindings=dict(args), score=0.8,
                                reason=f"{self.name} called {name}")
            elif name == "no_match":
                r = MatchResult("no_match", missing=text("missing"), score=0.8,
                                reason=text("reason") or f"{self.name}: no skill fits")
            elif name == "clarify":
                r = MatchResult("clarify", question=text("question"), score=0.8,
                                reason=f"{self.name} asked")
            elif name == "reply":
                r = MatchResult("reply", text=text("text"), score=0.8,
                                reason=f"{self.name} replied")
            else:
                raise DecisionError(f"unknown tool {name!r}; call one of "
                                    f"{', '.join([*names, 'no_match', 'clarify', 'reply'])}")
            return validate_match(r, observation, skills)

        result, error = self._ask(command, observation, tools, decide)
        if result is None:
            return MatchResult("reply", text=f"I could not reach a valid decision ({error}). "
                               "Please rephrase the command.", score=0.0, refused=True,
                               reason=f"{self.name}: {self.retries + 1} invalid answers; last: "
                                      f"{error}")
        return result

    def propose_composition(self, command: str, observation: Observation,
                            skills: list[SkillSchema],
                            models_info: dict | None = None) -> CompositionProposal | None:
        """Ask for parts [{skill, frame_role}] and bindings; validated, else None."""
        if len(skills) < 2 or not observation.objects:
            return None
        frames = sorted({r for s in skills for r in s.roles})
        catalogue = "\n".join(f"- {s.skill_name}: frames " + ", ".join(
            f"{p.frame_role} ({p.name} phase)" for p in s.primitive_skills) for s in skills)
        tool = {"type": "function", "function": {
            "name": "compose",
            "description": "Compose a new skill from frames of existing skills, in phase order. "
                           "Bindings map each part's role (its frame_role, suffixed _2 when "
                           "repeated) to a detected object.",
            "parameters": {"type": "object", "properties": {
                "parts": {"type": "array", "items": {"type": "object", "properties": {
                    "skill": {"type": "string", "enum": [s.skill_name for s in skills]},
                    "frame_role": {"type": "string", "enum": frames}},
                    "required": ["skill", "frame_role"], "additionalProperties": False}},
                "bindings": {"type": "object"}},
                "required": ["parts", "bindings"]}}}
        none_tool = _tool("no_composition", "No composition of the skills does this.",
                          {"reason": "why"})

        def decide(parsed: ParsedOutput) -> CompositionProposal | None:
            name, args = self._single(parsed)
            if name == "no_composition":
                return None
            if name != "compose":
                raise DecisionError(f"unknown tool {name!r}; call compose or no_composition")
            raw = args.get("parts")
            if not isinstance(raw, list):
                raise DecisionError("compose: 'parts' must be a list")
            parts: list[CompositionPart] = []
            for i, p in enumerate(raw):
                if not isinstance(p, dict) or "skill" not in p or "frame_role" not in p:
                    raise DecisionError(f"compose: parts[{i}] needs skill and frame_role")
                role, k = str(p["frame_role"]), 2
                while role in {q.role for q in parts}:
                    role, k = f"{p['frame_role']}_{k}", k + 1
                parts.append(CompositionPart(str(p["skill"]), str(p["frame_role"]), role))
            prop = CompositionProposal(parts, dict(args.get("bindings") or {}), score=0.7,
                                       reason=f"{self.name} proposed")
            return validate_composition(prop, observation, skills)

        user = f"{command}\n\nSkills and their frames:\n{catalogue}"
        result, _ = self._ask(user, observation, [tool, none_tool], decide)
        return result

    # ---------------------------------------------------------------- deterministic parts
    def write_schema(self, motion: MotionSummary, observation: Observation,
                     name_hint: str | None = None) -> SkillSchema:
        """The embedded (deterministic) schema writer; no model is needed."""
        return writer.write_schema(motion, observation, name_hint)

    def verify_schema(self, schema: SkillSchema, motion: MotionSummary,
                      observation: Observation) -> tuple[SkillSchema, list[str]]:
        return writer.verify_schema(schema, motion, observation)

    def demo_request(self, command: str, missing: str) -> DemoRequest:
        return demo_request(command, missing)


def to_openai_messages(messages: list[dict]) -> list[dict]:
    """Neutral messages -> OpenAI chat messages (images as base64 data URIs)."""
    out = []
    for m in messages:
        if m.get("image"):
            out.append({"role": m["role"], "content": [
                {"type": "text", "text": m["content"]},
                {"type": "image_url", "image_url": {"url": image_data_uri(m["image"])}}]})
        else:
            out.append({"role": m["role"], "content": m["content"]})
    return out
