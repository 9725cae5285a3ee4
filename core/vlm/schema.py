"""Skill schemas: the paper's structured description of a skill, rendered as a tool definition.

A schema names a skill, explains it, lists its primitive phases (each acting relative to one frame
role) and its parameters (one per frame role, each bound to a detected object at run time). It is
plain data (``to_dict``/``from_dict`` round-trip through YAML) and renders as an OpenAI-style strict
tool whose object parameters are enums of the labels currently detected.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

from core.perception.types import Observation

__all__ = [
    "ACTIONS",
    "PHASES",
    "RELATIONS",
    "Parameter",
    "Primitive",
    "SchemaError",
    "SkillSchema",
]

ACTIONS = ("pick_and_place", "pick_and_pour", "insert", "pick", "composed")
"""Known action types (matching metadata)."""

PHASES = ("grasp", "place", "pour", "insert", "release", "approach", "retreat")
"""Known primitive names."""

RELATIONS = ("on", "in", "over", "to", "toward", "under", "next_to", "behind", "in_front_of",
             "left_of", "right_of", "between", "around", "against", "above", "away")
"""Spatial relations a skill's goal can realise (``SkillSchema.relations``)."""

_NAME = re.compile(r"^[a-z][a-z0-9_]{0,63}$")


class SchemaError(ValueError):
    """A schema is invalid; the message names the field at fault."""


@dataclass
class Primitive:
    """One primitive phase of a skill.

    Attributes
    ----------
    name : str
        One of :data:`PHASES` (``grasp``, ``place``, ``pour``, ``insert``, ...).
    phase : int
        Order of the primitive within the skill, 1-based, strictly increasing.
    frame_role : str
        The parameter (frame) this primitive acts relative to.
    description : str
        One sentence.
    """

    name: str
    phase: int
    frame_role: str
    description: str = ""

    def to_dict(self) -> dict:
        return {"name": self.name, "phase": int(self.phase), "frame_role": self.frame_role,
                "description": self.description}


@dataclass
class Parameter:
    """One frame role: what it is for and the object it was demonstrated with (the default)."""

    description: str
    object: str

    def to_dict(self) -> dict:
        return {"description": self.description, "object": self.object}


@dataclass
class SkillSchema:
    """A skill as the reasoner sees it.

    Attributes
    ----------
    skill_name : str
        snake_case identifier, also the tool name.
    explanation, example_usage : str
        Natural-language description and an example call (with object sizes).
    preconditions, postconditions : list of str
    primitive_skills : list of Primitive
        In phase order.
    parameters : dict of str to Parameter
        One per frame role.
    object_order : list of str
        The roles in the order the TP-KMP frames are listed.
    action : str
        One of :data:`ACTIONS` (matching metadata).
    verbs : list of str
        Verbs that name this skill (matching metadata).
    relations : list of str
        The spatial relations of :data:`RELATIONS` the goal was demonstrated for (empty: what
        the goal phase does, e.g. on/in for a place).
    """

    skill_name: str
    explanation: str
    example_usage: str
    preconditions: list[str]
    postconditions: list[str]
    primitive_skills: list[Primitive]
    parameters: dict[str, Parameter]
    object_order: list[str]
    action: str = "pick_and_place"
    verbs: list[str] = field(default_factory=list)
    relations: list[str] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.primitive_skills = [p if isinstance(p, Primitive) else _primitive(p, i)
                                 for i, p in enumerate(self.primitive_skills)]
        self.parameters = {str(k): v if isinstance(v, Parameter) else _parameter(k, v)
                           for k, v in dict(self.parameters).items()}
        self.object_order = [str(r) for r in self.object_order]
        self.preconditions = [str(s) for s in self.preconditions]
        self.postconditions = [str(s) for s in self.postconditions]
        self.verbs = [str(v) for v in self.verbs]
        self.relations = [str(r) for r in self.relations]
        self.validate()

    # ------------------------------------------------------------- checks
    def validate(self) -> None:
        """Raise :class:`SchemaError` naming the first offending field."""
        if not isinstance(self.skill_name, str) or not _NAME.match(self.skill_name):
            raise SchemaError(f"skill_name {self.skill_name!r} must be snake_case "
                              "([a-z][a-z0-9_]*, at most 64 characters)")
        for key in ("explanation", "example_usage"):
            if not isinstance(getattr(self, key), str) or not getattr(self, key).strip():
                raise SchemaError(f"{self.skill_name}: field {key!r} must be a non-empty string")
        if self.action not in ACTIONS:
            raise SchemaError(f"{self.skill_name}: field 'action' is {self.action!r}, "
                              f"expected one of {', '.join(ACTIONS)}")
        if not self.parameters:
            raise SchemaError(f"{self.skill_name}: field 'parameters' is empty")
        for rel in self.relations:
            if rel not in RELATIONS:
                raise SchemaError(f"{self.skill_name}: field 'relations' has {rel!r}, expected "
                                  f"some of {', '.join(RELATIONS)}")
        for role, par in self.parameters.items():
            if not _NAME.match(role):
                raise SchemaError(f"{self.skill_name}: parameters role {role!r} is not snake_case")
            if not par.object:
                raise SchemaError(f"{self.skill_name}: parameters.{role}.object is empty")
        if sorted(self.object_order) != sorted(self.parameters):
            raise SchemaError(f"{self.skill_name}: field 'object_order' {self.object_order} must "
                              f"list each parameter role once: {sorted(self.parameters)}")
        if not self.primitive_skills:
            raise SchemaError(f"{self.skill_name}: field 'primitive_skills' is empty")
        last = 0
        for i, p in enumerate(self.primitive_skills):
            where = f"{self.skill_name}: primitive_skills[{i}]"
            if p.name not in PHASES:
                raise SchemaError(f"{where}.name {p.name!r} is not one of {', '.join(PHASES)}")
            if p.frame_role not in self.parameters:
                raise SchemaError(f"{where}.frame_role {p.frame_role!r} is not a parameter role "
                                  f"({', '.join(self.parameters)})")
            if not isinstance(p.phase, int) or p.phase <= last:
                raise SchemaError(f"{where}.phase {p.phase!r} must be an integer greater than "
                                  f"the previous phase ({last})")
            last = p.phase

    # ------------------------------------------------------------- views
    @property
    def roles(self) -> list[str]:
        """The frame roles in ``object_order``."""
        return list(self.object_order)

    def phases(self) -> list[str]:
        """Primitive names in phase order, e.g. ``['grasp', 'place']``."""
        return [p.name for p in self.primitive_skills]

    def role_of(self, phase_name: str) -> str | None:
        """The frame role of the first primitive called ``phase_name`` (None if absent)."""
        for p in self.primitive_skills:
            if p.name == phase_name:
                return p.frame_role
        return None

    def text(self) -> str:
        """The text the embedded reasoner compares commands with."""
        return f"{self.explanation} {self.example_usage}"

    # ------------------------------------------------------------- plain data
    def to_dict(self) -> dict:
        return {
            "skill_name": self.skill_name,
            "explanation": self.explanation,
            "example_usage": self.example_usage,
            "preconditions": list(self.preconditions),
            "postconditions": list(self.postconditions),
            "primitive_skills": [p.to_dict() for p in self.primitive_skills],
            "parameters": {k: v.to_dict() for k, v in self.parameters.items()},
            "object_order": list(self.object_order),
            "action": self.action,
            "verbs": list(self.verbs),
            **({"relations": list(self.relations)} if self.relations else {}),
        }

    @classmethod
    def from_dict(cls, d: dict) -> SkillSchema:
        """Build and validate from plain data; :class:`SchemaError` names a missing field."""
        if not isinstance(d, dict):
            raise SchemaError(f"a schema must be a mapping, got {type(d).__name__}")
        required = ("skill_name", "explanation", "example_usage", "primitive_skills",
                    "parameters", "object_order")
        for key in required:
            if key not in d:
                raise SchemaError(f"schema {d.get('skill_name', '?')!r}: field {key!r} is missing")
        if not isinstance(d["primitive_skills"], list):
            raise SchemaError(f"{d['skill_name']}: field 'primitive_skills' must be a list")
        if not isinstance(d["parameters"], dict):
            raise SchemaError(f"{d['skill_name']}: field 'parameters' must be a mapping")
        return cls(
            skill_name=d["skill_name"],
            explanation=d["explanation"],
            example_usage=d["example_usage"],
            preconditions=list(d.get("preconditions", [])),
            postconditions=list(d.get("postconditions", [])),
            primitive_skills=list(d["primitive_skills"]),
            parameters=dict(d["parameters"]),
            object_order=list(d["object_order"]),
            action=d.get("action", "pick_and_place"),
            verbs=list(d.get("verbs", [])),
            relations=list(d.get("relations", [])),
        )

    def to_tool(self, observation: Observation) -> dict:
        """OpenAI-style strict tool definition; each role is an enum of the detected labels.

        Raises
        ------
        SchemaError
            If nothing is detected (an empty enum is not a valid JSON schema).
        """
        labels = observation.labels()
        if not labels:
            raise SchemaError(f"{self.skill_name}: no detected objects to bind the roles to")
        props = {
            role: {
                "type": "string",
                "enum": list(labels),
                "description": f"{self.parameters[role].description} "
                               f"(demonstrated with {self.parameters[role].object})",
            }
            for role in self.object_order
        }
        return {
            "type": "function",
            "function": {
                "name": self.skill_name,
                "description": f"{self.explanation} Example: {self.example_usage}",
                "parameters": {
                    "type": "object",
                    "properties": props,
                    "required": list(self.object_order),
                    "additionalProperties": False,
                },
                "strict": True,
            },
        }


def _primitive(d: object, i: int) -> Primitive:
    if not isinstance(d, dict):
        raise SchemaError(f"primitive_skills[{i}] must be a mapping, got {type(d).__name__}")
    for key in ("name", "phase", "frame_role"):
        if key not in d:
            raise SchemaError(f"primitive_skills[{i}]: field {key!r} is missing")
    phase = d["phase"]
    if isinstance(phase, bool) or not isinstance(phase, int):
        raise SchemaError(f"primitive_skills[{i}].phase must be an integer, got {phase!r}")
    return Primitive(str(d["name"]), phase, str(d["frame_role"]), str(d.get("description", "")))


def _parameter(role: object, d: object) -> Parameter:
    if not isinstance(d, dict) or "object" not in d:
        raise SchemaError(f"parameters.{role} must be a mapping with 'description' and 'object'")
    return Parameter(str(d.get("description", "")), str(d["object"]))
