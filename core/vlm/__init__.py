"""Skill schemas, motion features, and reasoners (embedded, transformers, openai).

Backends are imported lazily by :func:`make_reasoner`; importing this package loads no model.
"""

from core.vlm.motion import FrameChoice, MotionEvent, MotionSummary, summarize
from core.vlm.reasoner import (
    CompositionPart,
    CompositionProposal,
    DecisionError,
    DemoRequest,
    MatchResult,
    Reasoner,
    ReasonerError,
    make_reasoner,
    validate_composition,
    validate_match,
)
from core.vlm.schema import ACTIONS, PHASES, Parameter, Primitive, SchemaError, SkillSchema

__all__ = [
    "ACTIONS",
    "PHASES",
    "CompositionPart",
    "CompositionProposal",
    "DecisionError",
    "DemoRequest",
    "FrameChoice",
    "MatchResult",
    "MotionEvent",
    "MotionSummary",
    "Parameter",
    "Primitive",
    "Reasoner",
    "ReasonerError",
    "SchemaError",
    "SkillSchema",
    "make_reasoner",
    "summarize",
    "validate_composition",
    "validate_match",
]
