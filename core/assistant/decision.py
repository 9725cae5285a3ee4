"""The decision tree: match one skill, else compose two, else ask for a demonstration."""

from __future__ import annotations

from dataclasses import dataclass, field

from core.perception.types import Observation
from core.tpkmp import compatibility, compose
from core.vlm.reasoner import CompositionProposal, DecisionError, Reasoner
from core.vlm.schema import SkillSchema
from skill_library.library import SkillLibrary
from skill_library.skill import Skill, make_provenance

__all__ = ["Decision", "composed_schema", "decide"]


@dataclass
class Decision:
    """One decision of the tree (what ``clasp decide --json`` prints).

    Attributes
    ----------
    decision : str
        ``match``, ``compose``, ``request_demo``, ``clarify`` or ``reply``.
    message : str
        What to tell the user.
    skill : str or None
        The skill to execute (for ``compose``: the composed skill's name).
    bindings : dict of str to str
        Role -> detected object label.
    composition : dict or None
        ``{"parts": [{"skill", "frame"}], "compatible": bool, "report": {...}}`` when a
        composition was proposed (also on the way to ``request_demo`` if it was rejected).
    missing : str or None
        For ``request_demo``: the missing capability.
    composed : Skill or None
        The composed skill (not yet in the library).
    """

    decision: str
    message: str
    skill: str | None = None
    bindings: dict[str, str] = field(default_factory=dict)
    composition: dict | None = None
    missing: str | None = None
    reason: str = ""
    composed: Skill | None = None
    report: object = None

    def to_dict(self) -> dict:
        return {"decision": self.decision, "skill": self.skill, "bindings": dict(self.bindings),
                "composition": self.composition, "message": self.message,
                "missing": self.missing, "reason": self.reason}


def composed_schema(proposal: CompositionProposal, sources: list[SkillSchema],
                    name: str) -> SkillSchema:
    """The schema of a composition: each part contributes its primitives of the chosen frame."""
    prims, params, order = [], {}, []
    preconditions, postconditions = list(sources[0].preconditions), list(sources[-1].postconditions)
    for part, src in zip(proposal.parts, sources, strict=True):
        for p in src.primitive_skills:
            if p.frame_role == part.frame_role:
                prims.append({"name": p.name, "phase": len(prims) + 1, "frame_role": part.role,
                              "description": f"{p.description} (from {src.skill_name})"})
        par = src.parameters[part.frame_role]
        params[part.role] = {"description": par.description,
                             "object": proposal.bindings.get(part.role, par.object)}
        order.append(part.role)
    names = " then ".join(p["name"] for p in prims)
    example = ", ".join(f"{r}={params[r]['object']}" for r in order)
    return SkillSchema.from_dict({
        "skill_name": name,
        "explanation": f"Composed skill: {names}, taking "
                       + " and ".join(f"the {p.frame_role} frame of {p.skill}"
                                      for p in proposal.parts) + ".",
        "example_usage": f"{name}({example})",
        "preconditions": preconditions,
        "postconditions": postconditions,
        "primitive_skills": prims,
        "parameters": params,
        "object_order": order,
        "action": "composed",
        "verbs": sorted({v for s in sources for v in s.verbs}),
    })


def _composed_name(proposal: CompositionProposal, sources: list[SkillSchema]) -> str:
    phases = []
    for part, src in zip(proposal.parts, sources, strict=True):
        for p in src.primitive_skills:
            if p.frame_role == part.frame_role and p.name not in phases:
                phases.append(p.name)
    return "_and_".join(phases) or "composed"


def try_composition(proposal: CompositionProposal, library: SkillLibrary,
                    tau: float = 0.01) -> tuple[bool, dict, Skill | None, object]:
    """Check the mathematical compatibility of a proposal and build the composed skill."""
    skills = [library.load(p.skill) for p in proposal.parts]
    locals_ = [s.model.local(p.frame_role) for s, p in zip(skills, proposal.parts, strict=True)]
    report = compatibility(locals_[0], locals_[1], tau=tau)
    ok = bool(report.compatible)
    info = {"parts": [{"skill": p.skill, "frame": p.frame_role} for p in proposal.parts],
            "compatible": ok, "report": report.to_dict()}
    if not ok:
        return False, info, None, report
    model = compose([(s.model, p.frame_role) for s, p in zip(skills, proposal.parts,
                                                            strict=True)],
                    names=[p.role for p in proposal.parts])
    sources = [s.schema for s in skills]
    name = _composed_name(proposal, sources)
    schema = composed_schema(proposal, sources, name)
    skill = Skill(name, model, schema, [], make_provenance(
        scene="", demonstrator="composition", n_demos=0,
        parents=[{"skill": p.skill, "frame": p.frame_role} for p in proposal.parts]))
    return True, info, skill, report


def decide(command: str, observation: Observation, library: SkillLibrary,
           reasoner: Reasoner) -> Decision:
    """Walk the decision tree for ``command`` in ``observation`` (nothing is executed)."""
    schemas = library.schemas()
    try:
        m = reasoner.match(command, observation, schemas)
    except DecisionError as exc:
        return Decision("reply", f"I could not make a valid decision: {exc}", reason=str(exc))
    if m.kind == "reply":
        return Decision("reply", m.text or "", reason=m.reason)
    if m.kind == "clarify":
        return Decision("clarify", m.question or "Which object do you mean?", reason=m.reason)
    if m.kind == "match":
        return Decision("match", f"Using **{m.skill}** with "
                        + ", ".join(f"{r} = `{lb}`" for r, lb in m.bindings.items()) + ".",
                        skill=m.skill, bindings=dict(m.bindings), reason=m.reason)
    missing = m.missing or "this task"
    info = {name: {"frames": library.load(name).frame_names} for name in library.names()}
    proposal = reasoner.propose_composition(command, observation, schemas, info)
    composition = None
    if proposal is not None:
        ok, composition, skill, report = try_composition(proposal, library)
        parts = " + ".join(f"{p.skill}.{p.frame_role}" for p in proposal.parts)
        if ok:
            verdict = report.reason if hasattr(report, "reason") else "compatible"
            return Decision("compose", f"No single skill fits; composing {parts} "
                            f"(compatible: {verdict}).", skill=skill.name,
                            bindings={p.role: proposal.bindings[p.role] for p in proposal.parts},
                            composition=composition, reason=proposal.reason, composed=skill,
                            report=report)
        missing_reason = f" The composition {parts} is not compatible: {report.reason}."
    else:
        missing_reason = ""
    request = reasoner.demo_request(command, missing)
    return Decision("request_demo", request.message, missing=missing, composition=composition,
                    reason=(m.reason + missing_reason).strip())


