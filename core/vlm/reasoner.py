"""The reasoner protocol, its validated decisions, and the backend factory.

Every backend returns these dataclasses, and every one passes through the ``validate_*``
functions here: an unknown skill, an object that is not detected, a missing or duplicated binding
is a :class:`DecisionError`, never a decision the caller could execute.

Configuration
-------------
``make_reasoner(name, **config)`` builds a backend; ``make_reasoner(config_file="r.yaml")`` reads
a YAML mapping whose ``reasoner`` key names the backend and whose other keys are its config
(``clasp --reasoner-config r.yaml``)::

    reasoner: openai                     # embedded | transformers | openai
    base_url: http://127.0.0.1:8000/v1   # openai: an OpenAI-compatible server
    model: qwen3-vl-8b
    api_key_env: OPENAI_API_KEY          # optional: name of the variable holding the key
    tool_choice: required                # falls back to auto if the server refuses it
    timeout: 60
    retries: 2

    reasoner: transformers
    model_path: /models/Qwen3-VL-2B-Instruct   # a model directory or a .gguf file
    max_new_tokens: 256

Settings missing from the file come from the environment: ``CLASP_OPENAI_BASE_URL``,
``CLASP_OPENAI_MODEL``, ``CLASP_OPENAI_API_KEY`` (openai) and ``CLASP_MODEL_PATH``
(transformers). A setting missing from both is a :class:`ReasonerError` naming the file key and
the variable; an unknown key is one too.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Protocol, runtime_checkable

import yaml

from core.perception.types import Observation
from core.vlm.motion import MotionSummary
from core.vlm.schema import SkillSchema

__all__ = [
    "KINDS",
    "CompositionPart",
    "CompositionProposal",
    "DecisionError",
    "DemoRequest",
    "MatchResult",
    "Reasoner",
    "ReasonerError",
    "make_reasoner",
    "missing_setting",
    "validate_composition",
    "validate_match",
]

KINDS = ("match", "no_match", "clarify", "reply", "plan")


class DecisionError(ValueError):
    """A decision does not fit the skills or the scene; the message says why."""


class ReasonerError(RuntimeError):
    """A backend could not be reached or configured (HTTP error, missing model, bad config)."""


@dataclass
class MatchResult:
    """The reasoner's answer to a command.

    Attributes
    ----------
    kind : str
        ``match`` (skill + bindings), ``no_match`` (missing capability), ``clarify`` (question),
        ``reply`` (text) or ``plan`` (``steps``, one result per step of a compound command).
    skill : str or None
        The matched skill's name.
    bindings : dict of str to str
        Role -> detected label, every role of the skill, no label twice.
    missing : str or None
        For no_match: the missing capability, e.g. the action verb ``insert``.
    question, text : str or None
        For clarify and reply.
    score : float
        Confidence in [0, 1].
    reason : str
        Why (one or two sentences).
    refused : bool
        True when a backend produced nothing valid and this is a safe refusal (kind ``reply``).
    steps : list of MatchResult
        For plan: the steps in execution order (each match, no_match or clarify).
    command : str or None
        The command this result decides, as a standalone sentence (a plan step's own text).
    slot : dict or None
        For clarify: what the answer fills in (see :mod:`core.vlm.followup`).
    """

    kind: str
    skill: str | None = None
    bindings: dict[str, str] = field(default_factory=dict)
    missing: str | None = None
    question: str | None = None
    text: str | None = None
    score: float = 0.0
    reason: str = ""
    refused: bool = False
    steps: list[MatchResult] = field(default_factory=list)
    command: str | None = None
    slot: dict | None = None

    def to_dict(self) -> dict:
        return {"kind": self.kind, "skill": self.skill, "bindings": dict(self.bindings),
                "missing": self.missing, "question": self.question, "text": self.text,
                "score": round(float(self.score), 4), "reason": self.reason,
                "refused": self.refused, "steps": [s.to_dict() for s in self.steps],
                "command": self.command}


@dataclass
class CompositionPart:
    """One part of a composition: the frame ``frame_role`` of ``skill``, named ``role`` in it."""

    skill: str
    frame_role: str
    role: str

    def to_dict(self) -> dict:
        return {"skill": self.skill, "frame_role": self.frame_role, "role": self.role}


@dataclass
class CompositionProposal:
    """Parts (in phase order) and the bindings of the composed roles to detected labels."""

    parts: list[CompositionPart]
    bindings: dict[str, str]
    score: float = 0.0
    reason: str = ""

    def to_dict(self) -> dict:
        return {"parts": [p.to_dict() for p in self.parts], "bindings": dict(self.bindings),
                "score": round(float(self.score), 4), "reason": self.reason}


@dataclass
class DemoRequest:
    """What to ask the user when no skill (or composition) fits."""

    message: str
    missing: str
    command: str

    def to_dict(self) -> dict:
        return {"message": self.message, "missing": self.missing, "command": self.command}


@runtime_checkable
class Reasoner(Protocol):
    """What every backend offers; each method returns a validated decision."""

    name: str

    def match(self, command: str, observation: Observation,
              skills: list[SkillSchema]) -> MatchResult: ...

    def propose_composition(self, command: str, observation: Observation,
                            skills: list[SkillSchema],
                            models_info: dict | None = None) -> CompositionProposal | None: ...

    def write_schema(self, motion: MotionSummary, observation: Observation,
                     name_hint: str | None = None) -> SkillSchema: ...

    def verify_schema(self, schema: SkillSchema, motion: MotionSummary,
                      observation: Observation) -> tuple[SkillSchema, list[str]]: ...

    def demo_request(self, command: str, missing: str) -> DemoRequest: ...


# ---------------------------------------------------------------------- validation
def _check_bindings(bindings: dict, roles: list[str], observation: Observation,
                    what: str) -> None:
    if not isinstance(bindings, dict):
        raise DecisionError(f"{what}: bindings must be a mapping role -> object")
    missing = [r for r in roles if r not in bindings]
    if missing:
        raise DecisionError(f"{what}: missing argument(s) {', '.join(missing)}")
    extra = [r for r in bindings if r not in roles]
    if extra:
        raise DecisionError(f"{what}: unknown argument(s) {', '.join(map(str, extra))}; "
                            f"expected {', '.join(roles)}")
    detected = observation.labels()
    for role, label in bindings.items():
        if not isinstance(label, str) or label not in detected:
            raise DecisionError(f"{what}: {role}={label!r} is not a detected object "
                                f"(detected: {', '.join(detected) or 'none'})")
    labels = list(bindings.values())
    if len(set(labels)) != len(labels):
        raise DecisionError(f"{what}: the same object is bound to two roles ({bindings})")


def validate_match(result: MatchResult, observation: Observation,
                   skills: list[SkillSchema]) -> MatchResult:
    """Return ``result`` if it is a valid decision, else raise :class:`DecisionError`."""
    if result.kind not in KINDS:
        raise DecisionError(f"unknown decision kind {result.kind!r}")
    if not 0.0 <= float(result.score) <= 1.0:
        raise DecisionError(f"score {result.score} is outside [0, 1]")
    if result.kind == "match":
        by_name = {s.skill_name: s for s in skills}
        if result.skill not in by_name:
            raise DecisionError(f"unknown skill {result.skill!r}; known: "
                                f"{', '.join(by_name) or 'none'}")
        _check_bindings(result.bindings, by_name[result.skill].roles, observation, result.skill)
    elif result.kind == "no_match":
        if not result.missing:
            raise DecisionError("no_match must name the missing capability")
    elif result.kind == "clarify":
        if not result.question:
            raise DecisionError("clarify must carry a question")
    elif result.kind == "plan":
        if not result.steps:
            raise DecisionError("a plan needs at least one step")
        for step in result.steps:
            if step.kind == "plan":
                raise DecisionError("a plan step cannot itself be a plan")
            validate_match(step, observation, skills)
    elif not result.text:
        raise DecisionError("reply must carry a text")
    return result


def validate_composition(proposal: CompositionProposal, observation: Observation,
                         skills: list[SkillSchema]) -> CompositionProposal:
    """Return ``proposal`` if its parts name real skill frames and its bindings detected objects."""
    by_name = {s.skill_name: s for s in skills}
    if len(proposal.parts) < 2:
        raise DecisionError("a composition needs at least two parts")
    if len({p.skill for p in proposal.parts}) < 2:
        raise DecisionError("a composition must draw on at least two skills")
    roles = []
    for i, part in enumerate(proposal.parts):
        if part.skill not in by_name:
            raise DecisionError(f"parts[{i}]: unknown skill {part.skill!r}")
        if part.frame_role not in by_name[part.skill].parameters:
            raise DecisionError(f"parts[{i}]: skill {part.skill} has no frame "
                                f"{part.frame_role!r} ({', '.join(by_name[part.skill].roles)})")
        roles.append(part.role)
    if len(set(roles)) != len(roles):
        raise DecisionError(f"composed roles must be distinct: {roles}")
    _check_bindings(proposal.bindings, roles, observation, "composition")
    return proposal


# ---------------------------------------------------------------------- factory
ENVIRONMENT = {
    "openai": {"base_url": "CLASP_OPENAI_BASE_URL", "model": "CLASP_OPENAI_MODEL",
               "api_key": "CLASP_OPENAI_API_KEY"},
    "transformers": {"model_path": "CLASP_MODEL_PATH"},
}
"""Backend -> setting -> the environment variable it falls back to."""
REQUIRED = {"openai": ("base_url", "model"), "transformers": ("model_path",)}


def missing_setting(backend: str, key: str) -> ReasonerError:
    """The one-line error for a setting that is neither configured nor in the environment."""
    var = ENVIRONMENT.get(backend, {}).get(key)
    where = f"`{key}:` in the --reasoner-config file" + (f" or the variable {var}" if var else "")
    return ReasonerError(f"the {backend} reasoner needs {key}: set {where}")


def _load_config(config_file: str | Path) -> dict:
    try:
        data = yaml.safe_load(Path(config_file).read_text(encoding="utf-8")) or {}
    except (OSError, yaml.YAMLError) as exc:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise ReasonerError(f"{config_file}: cannot read the reasoner config ({first})") from exc
    if not isinstance(data, dict):
        raise ReasonerError(f"{config_file}: the reasoner config must be a mapping of settings")
    return data


def _backend(name: str):
    if name == "embedded":
        from core.vlm.embedded import EmbeddedReasoner
        return EmbeddedReasoner
    if name == "transformers":
        from core.vlm.transformers_backend import TransformersReasoner
        return TransformersReasoner
    if name == "openai":
        from core.vlm.openai_backend import OpenAIReasoner
        return OpenAIReasoner
    raise ReasonerError(f"unknown reasoner {name!r}; choose embedded, transformers or openai")


def make_reasoner(name: str | None = "embedded", config_file: str | Path | None = None,
                  **config) -> Reasoner:
    """Build a reasoner backend (see the module docstring for the config file format).

    Parameters
    ----------
    name : str
        ``embedded`` (default), ``transformers`` or ``openai``; the file's ``reasoner`` key is
        used when ``config_file`` is given and ``name`` is None (or ``embedded``).
    config_file : path, optional
        YAML mapping; explicit keyword arguments override its values.

    Raises
    ------
    ReasonerError
        Unreadable file, unknown backend or setting, a required setting missing (the message
        names the file key and the environment variable).
    """
    import inspect

    source = "settings"
    if config_file is not None:
        data = _load_config(config_file)
        file_name = data.pop("reasoner", None)
        name = name if name not in (None, "embedded") else (file_name or "embedded")
        config = {**data, **config}
        source = str(config_file)
    name = name or "embedded"
    cls = _backend(name)
    for key, var in ENVIRONMENT.get(name, {}).items():
        if config.get(key) in (None, "") and os.environ.get(var):
            config[key] = os.environ[var]
    for key in REQUIRED.get(name, ()):
        if config.get(key) in (None, ""):
            raise missing_setting(name, key)
    accepted = set(inspect.signature(cls.__init__).parameters) - {"self"}
    unknown = sorted(set(config) - accepted)
    if unknown:
        raise ReasonerError(f"{source}: unknown setting(s) {', '.join(unknown)} for the {name} "
                            f"reasoner; known: {', '.join(sorted(accepted))}")
    try:
        return cls(**config)
    except (TypeError, ValueError) as exc:
        raise ReasonerError(f"{source}: bad {name} reasoner setting ({exc})") from exc
