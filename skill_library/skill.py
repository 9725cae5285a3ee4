"""A skill: a TP-KMP, its schema, the raw demonstrations it was learned from, and provenance."""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from datetime import UTC, datetime
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from core.robot.recording import Recording
    from core.tpkmp import TPKMP
    from core.vlm.schema import SkillSchema

__all__ = ["MIN_DEMOS", "NAME_PATTERN", "Skill", "make_provenance", "validate_name"]

NAME_PATTERN = re.compile(r"[a-z][a-z0-9_]{0,63}")
"""Skill names: snake_case, a lowercase letter first, at most 64 characters."""

MIN_DEMOS = 2
"""A learned skill needs at least this many recordings; a composed skill may have none."""


def validate_name(name: object) -> str:
    """Return ``name`` if it is a valid skill name, else raise ValueError saying why."""
    if not isinstance(name, str) or NAME_PATTERN.fullmatch(name) is None:
        shown = repr(name) if len(repr(name)) <= 80 else \
            f"{repr(name)[:80]}... ({len(name) if isinstance(name, str) else '?'} characters)"
        raise ValueError(
            f"skill name {shown} is not snake_case: use a lowercase letter then [a-z0-9_], "
            "at most 64 characters"
        )
    return name


def make_provenance(
    *,
    scene: str = "",
    demonstrator: str = "",
    n_demos: int = 0,
    hyperparameters: dict[str, Any] | None = None,
    parents: list[dict[str, Any]] | None = None,
    created: datetime | str | None = None,
    **extra: Any,
) -> dict[str, Any]:
    """Build a provenance dictionary in the library's layout.

    Parameters
    ----------
    scene, demonstrator : str
        Where and by whom (``scripted:<task>``, ``teleop``) the demonstrations were recorded.
    n_demos : int
        Number of demonstrations the model was trained on.
    hyperparameters : dict, optional
        The TP-KMP training hyperparameters.
    parents : list of dict, optional
        For composed skills, one ``{skill, frame}`` entry per source skill.
    created : datetime or str, optional
        Creation time; default now (UTC, ISO 8601).
    **extra
        Anything else worth keeping (plain data only).
    """
    if created is None:
        created = datetime.now(UTC)
    if isinstance(created, datetime):
        created = created.isoformat(timespec="seconds")
    return {
        "created": created,
        "scene": scene,
        "demonstrator": demonstrator,
        "n_demos": int(n_demos),
        "parents": list(parents or []),
        "hyperparameters": dict(hyperparameters or {}),
        **extra,
    }


@dataclass
class Skill:
    """A learned (or composed) skill.

    Attributes
    ----------
    name : str
        snake_case identifier; equal to ``schema.skill_name``.
    model : TPKMP
        The task-parameterized KMP.
    schema : SkillSchema
        The skill's description and parameters (one per frame role).
    recordings : list of Recording
        The raw demonstrations, at least :data:`MIN_DEMOS` unless the skill is composed
        (``provenance["parents"]`` non-empty).
    provenance : dict
        ``created`` (ISO time), ``scene``, ``demonstrator``, ``n_demos``, ``parents``,
        ``hyperparameters``; see :func:`make_provenance`.
    """

    name: str
    model: TPKMP
    schema: SkillSchema
    recordings: list[Recording] = field(default_factory=list)
    provenance: dict[str, Any] = field(default_factory=make_provenance)

    def __post_init__(self) -> None:
        validate_name(self.name)
        self.recordings = list(self.recordings)
        if not isinstance(self.provenance, dict):
            raise ValueError("provenance must be a mapping")
        schema_name = getattr(self.schema, "skill_name", None)
        if schema_name != self.name:
            raise ValueError(
                f"schema.skill_name {schema_name!r} differs from the skill name {self.name!r}"
            )
        if not self.is_composed and len(self.recordings) < MIN_DEMOS:
            raise ValueError(
                f"skill {self.name!r} has {len(self.recordings)} recordings; a learned skill "
                f"needs at least {MIN_DEMOS} (only a composed skill, with provenance parents, "
                "may have none)"
            )

    @property
    def is_composed(self) -> bool:
        """True if the skill was composed from other skills (its provenance names parents)."""
        return bool(self.provenance.get("parents"))

    @property
    def frame_names(self) -> list[str]:
        """The model's frame names, in order."""
        return list(self.model.frame_names)

    @property
    def duration(self) -> float:
        """Default execution duration in seconds (the model's)."""
        return float(self.model.duration)

    @property
    def explanation(self) -> str:
        """The schema's one-line explanation (empty if it has none)."""
        return str(getattr(self.schema, "explanation", "") or "")
