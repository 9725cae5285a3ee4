"""The decision tree: match one skill, else compose two, else ask for a demonstration; a
compound command is a ``plan`` whose steps each go through the tree.

Every backend's match and composition passes the semantic gate (:mod:`core.vlm.gate`) before it
can become an executable decision; a backend failure (:class:`~core.vlm.reasoner.ReasonerError`)
becomes a ``reply`` that says why.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from core.assistant.frames import skill_convention
from core.perception.types import Observation
from core.tpkmp import KMP, compatibility, compose, retime
from core.tpkmp.compatibility import eq1_literal
from core.vlm.gate import check_composition, check_match
from core.vlm.language import parse
from core.vlm.reasoner import CompositionProposal, DecisionError, Reasoner, ReasonerError
from core.vlm.schema import SkillSchema
from skill_library.library import SkillLibrary
from skill_library.skill import Skill, make_provenance

__all__ = ["Decision", "composed_schema", "decide"]

EXECUTABLE = ("match", "compose")


@dataclass
class Decision:
    """One decision of the tree (what ``clasp decide --json`` prints).

    Attributes
    ----------
    decision : str
        ``match``, ``compose``, ``request_demo``, ``clarify``, ``reply`` or ``plan``.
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
    steps : list of Decision
        For ``plan`` (and a ``request_demo`` or ``clarify`` that stands for one): the steps in
        execution order, each a match, compose, request_demo or clarify.
    command : str or None
        The command as decided, a standalone sentence (a plan's steps joined by "and then").
    slot : dict or None
        For ``clarify``: what the answer fills in (:func:`core.vlm.followup.resume`).
    confidence : float
        In [0, 1]; executable decisions below the session's threshold are confirmed first.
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
    steps: list[Decision] = field(default_factory=list)
    command: str | None = None
    slot: dict | None = None
    confidence: float = 0.0

    def to_dict(self) -> dict:
        return {"decision": self.decision, "skill": self.skill, "bindings": dict(self.bindings),
                "composition": self.composition, "message": self.message,
                "missing": self.missing, "reason": self.reason,
                "confidence": round(float(self.confidence), 3),
                "steps": [s.to_dict() for s in self.steps], "command": self.command}

    def summary(self) -> str:
        """One line naming what would run: 'pick_and_place (object=apple, target=plate)'."""
        if self.decision in EXECUTABLE:
            return f"{self.skill} (" + ", ".join(f"{r}={lb}" for r, lb in
                                                 self.bindings.items()) + ")"
        if self.decision == "plan":
            return "; ".join(f"{i + 1}. {s.summary()}" for i, s in enumerate(self.steps))
        if self.decision == "request_demo":
            return f"a demonstration of {self.missing}"
        return self.decision


def composed_schema(proposal: CompositionProposal, sources: list[SkillSchema],
                    name: str | None = None) -> SkillSchema:
    """The schema of a composition: each part contributes its primitives of the chosen frame.

    ``name`` defaults to the primitives joined in order, e.g. ``grasp_and_insert``.
    """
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
    if name is None:
        name = "_and_".join(dict.fromkeys(p["name"] for p in prims)) or "composed"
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


def report_dict(report) -> dict:
    """A compatibility report as plain data (regions, margin, verdict; no per-sample arrays)."""
    return {
        "compatible": bool(report.compatible),
        "reason": report.reason,
        "worst_margin": float(report.worst_margin) if np.isfinite(report.worst_margin) else None,
        "tau": float(report.tau),
        "dims": [int(d) for d in report.dims],
        "regions": [{"start": r.start, "end": r.end, "owner": r.owner} for r in report.regions],
        "fractions": {k: report.fraction(k) for k in ("a", "b", "none", "conflict", "transit")},
    }


GRASP_RELEASE_STD = 0.02
"""Position std (m) at which a grasp part's local KMP is loose again after its grasp."""


def grasp_end(kmp: KMP, level: float = GRASP_RELEASE_STD) -> float:
    """Phase at which a grasp part has done its work: after its most certain sample, the first
    phase where some position std exceeds ``level`` (the object is lifted and carried off)."""
    s = np.linspace(0.0, 1.0, 201)
    _, cov = kmp.predict(s)
    sd = np.sqrt(np.diagonal(cov, axis1=1, axis2=2)[:, :3]).max(axis=1)
    k = int(np.argmin(sd))
    after = np.nonzero(sd[k:] > level)[0]
    return float(s[k + after[0]]) if len(after) else 1.0


def sequence_warps(skills: list[Skill], proposal: CompositionProposal) -> tuple[list, float]:
    """Phase windows for a composition whose later part starts with the object in the hand.

    A skill demonstrated with the object already held (its first primitive is not a grasp)
    begins where another part's grasp ends: the grasp part keeps its phase up to its grasp end
    ``s*``, then runs on; the held part is frozen at its start (and uninformative) until then,
    then runs its whole phase. Returns ``(warps, duration)``; warps are all None (the common
    phase) when no part is held.
    """
    held = [i for i, sk in enumerate(skills) if i > 0 and sk.schema.phases()[0] != "grasp"]
    if len(skills) != 2 or not held:
        return [None] * len(skills), float(np.mean([sk.duration for sk in skills]))
    a, b = skills
    s_star = grasp_end(a.model.local(proposal.parts[0].frame_role))
    t_a, t_b = s_star * a.duration, b.duration
    c = t_a / (t_a + t_b)
    return [([0.0, c, 1.0], [0.0, s_star, 1.0], None),
            ([0.0, c, 1.0], [0.0, 0.0, 1.0], (0.0, c))], t_a + t_b


def composition_locals(skills: list[Skill], proposal: CompositionProposal,
                       warps: list) -> list[KMP]:
    """The local KMP of each part, retimed as it will execute (see :func:`sequence_warps`)."""
    locals_ = [s.model.local(p.frame_role) for s, p in zip(skills, proposal.parts, strict=True)]
    return [k if w is None else retime(k, *w) for k, w in zip(locals_, warps, strict=True)]


def build_composed(skills: list[Skill], proposal: CompositionProposal, warps: list,
                   duration: float, name: str | None = None) -> Skill:
    """The composed skill (model, schema, provenance naming its parts); nothing is checked
    but that the parts' frames were built the same way (a DecisionError says which to retrain)."""
    conventions = {s.name: skill_convention(s) for s in skills}
    if len(set(conventions.values())) > 1:
        raise DecisionError("cannot compose skills whose frames were built differently ("
                            + ", ".join(f"{k}: {v}" for k, v in conventions.items())
                            + "); retrain the older one from its recordings")
    model = compose([(s.model, p.frame_role) for s, p in zip(skills, proposal.parts,
                                                            strict=True)],
                    names=[p.role for p in proposal.parts], warps=warps, duration=duration)
    schema = composed_schema(proposal, [s.schema for s in skills], name)
    return Skill(schema.skill_name, model, schema, [], make_provenance(
        scene="", demonstrator="composition", n_demos=0,
        frames=next(iter(conventions.values())),
        parents=[{"skill": p.skill, "frame": p.frame_role} for p in proposal.parts]))


def try_composition(proposal: CompositionProposal, library: SkillLibrary,
                    tau: float = 0.01) -> tuple[bool, dict, Skill | None, object]:
    """Check the mathematical compatibility of a proposal and build the composed skill.

    Every pair of parts taken from *different* skills must satisfy the compatibility constraint
    (parts of one skill were learned together and need no check). Returns ``(ok, info,
    skill, report)`` where ``report`` is the first failing (or the first) pairwise report.
    """
    skills = [library.load(p.skill) for p in proposal.parts]
    warps, duration = sequence_warps(skills, proposal)
    locals_ = composition_locals(skills, proposal, warps)
    pairs = [(i, j) for i in range(len(skills)) for j in range(i + 1, len(skills))
             if proposal.parts[i].skill != proposal.parts[j].skill]
    if not pairs:
        raise DecisionError("a composition needs parts from at least two skills")
    reports = [(i, j, compatibility(locals_[i], locals_[j], tau=tau)) for i, j in pairs]
    failing = [r for r in reports if not r[2].compatible]
    ok = not failing
    i, j, report = (failing or reports)[0]

    def name(k: int) -> str:
        return f"{proposal.parts[k].skill}.{proposal.parts[k].frame_role}"

    info = {"parts": [{"skill": p.skill, "frame": p.frame_role} for p in proposal.parts],
            "compatible": ok, "report": {**report_dict(report), "a": name(i), "b": name(j)},
            "eq1_literal": eq1_literal(locals_[i], locals_[j], tau=tau).to_dict(),
            "pairs": [{"a": name(a), "b": name(b), "compatible": bool(r.compatible),
                       "reason": r.reason} for a, b, r in reports]}
    if not ok:
        return False, info, None, report
    return True, info, build_composed(skills, proposal, warps, duration), report


def decide(command: str, observation: Observation, library: SkillLibrary,
           reasoner: Reasoner) -> Decision:
    """Walk the decision tree for ``command`` in ``observation`` (nothing is executed).

    A compound command ("put the apple on the plate and then push it") is split by
    :func:`core.vlm.language.parse` for every backend; each step goes through the tree. The plan
    is a ``clarify`` when a step is unclear (asked before anything moves) and a
    ``request_demo`` when its first step needs a demonstration (nothing can run before it).
    """
    reading = parse(command, observation.labels())
    schemas = library.schemas()
    if reading.mood == "command" and len(reading.clauses) > 1:
        steps = [_decide_one(c.text(), observation, library, reasoner, schemas)
                 for c in reading.clauses]
        return plan_decision(steps)
    return _decide_one(command, observation, library, reasoner, schemas)


def plan_decision(steps: list[Decision]) -> Decision:
    """Combine the decisions of a compound command's steps (see :func:`decide`)."""
    live = [s for s in steps if s.decision != "reply"] or steps[:1]
    if len(live) == 1:
        return live[0]
    joined = " and then ".join(s.command or "" for s in live)
    for k, s in enumerate(live):
        if s.decision == "clarify":
            return Decision("clarify", s.message if len(live) == 1 else
                            f"Before I start (step {k + 1}, {s.command}): {s.message}",
                            reason=s.reason, steps=live, command=joined, slot=s.slot,
                            confidence=s.confidence)
    gaps = [s for s in live if s.decision == "request_demo"]
    conf = min([s.confidence for s in live if s.decision in EXECUTABLE] or [0.5])
    if live[0].decision == "request_demo":
        rest = "; ".join(s.command or "" for s in live[1:])
        return Decision("request_demo", f"{live[0].message} (After that: {rest}.)",
                        missing=live[0].missing, reason=live[0].reason, steps=live,
                        command=joined, composition=live[0].composition, confidence=conf)
    lines = []
    for k, s in enumerate(live):
        what = s.summary() if s.decision in EXECUTABLE else \
            f"no skill yet for {s.missing}: I will ask you to demonstrate it then"
        lines.append(f"{k + 1}. {s.command}: {what}")
    return Decision("plan", f"Plan of {len(live)} steps: " + "; ".join(lines) + ".",
                    missing=gaps[0].missing if gaps else None, steps=live, command=joined,
                    reason=f"{len(live)} steps", confidence=conf)


def _failure(exc: Exception, what: str) -> Decision:
    msg = f"{what}: {exc}"
    return Decision("reply", f"I could not make a decision ({msg}). Nothing was executed.",
                    reason=msg)


def _decide_one(command: str, observation: Observation, library: SkillLibrary,
                reasoner: Reasoner, schemas: list[SkillSchema]) -> Decision:
    """The tree for one action: match (gated), else compose (gated, compatible), else request."""
    try:
        m = reasoner.match(command, observation, schemas)
        m = check_match(command, observation, schemas, m)
    except DecisionError as exc:
        return _failure(exc, "invalid decision")
    except ReasonerError as exc:
        return _failure(exc, f"the {getattr(reasoner, 'name', 'reasoner')} reasoner failed")
    if m.kind == "plan":  # a backend that plans on its own: each step through the tree
        return plan_decision([_decide_one(s.command or command, observation, library, reasoner,
                                          schemas) for s in m.steps])
    cmd = command
    if m.kind == "reply":
        return Decision("reply", m.text or "", reason=m.reason, command=cmd,
                        confidence=m.score)
    if m.kind == "clarify":
        return Decision("clarify", m.question or "Which object do you mean?", reason=m.reason,
                        command=cmd, slot=m.slot, confidence=m.score)
    if m.kind == "match":
        return Decision("match", f"Using **{m.skill}** with "
                        + ", ".join(f"{r} = `{lb}`" for r, lb in m.bindings.items()) + ".",
                        skill=m.skill, bindings=dict(m.bindings), reason=m.reason, command=cmd,
                        confidence=m.score)
    missing = m.missing or "this task"
    info = {name: {"frames": library.load(name).frame_names} for name in library.names()}
    try:
        proposal = reasoner.propose_composition(command, observation, schemas, info)
    except DecisionError as exc:
        return _failure(exc, "invalid composition")
    except ReasonerError as exc:
        return _failure(exc, f"the {getattr(reasoner, 'name', 'reasoner')} reasoner failed")
    composition = None
    missing_reason = ""
    if proposal is not None:
        by_name = {s.skill_name: s for s in schemas}
        verdict = check_composition(command, observation, schemas, proposal, composed_schema(
            proposal, [by_name[p.skill] for p in proposal.parts]))
        parts = " + ".join(f"{p.skill}.{p.frame_role}" for p in proposal.parts)
        if not verdict.ok:
            missing_reason = f" The composition {parts} was rejected: {verdict.reason}."
            proposal = None
    if proposal is not None:
        ok, composition, skill, report = try_composition(proposal, library)
        if ok:
            verdict_text = report.reason if hasattr(report, "reason") else "compatible"
            return Decision("compose", f"No single skill fits; composing {parts} "
                            f"(compatible: {verdict_text}).", skill=skill.name,
                            bindings={p.role: proposal.bindings[p.role] for p in proposal.parts},
                            composition=composition, reason=proposal.reason, composed=skill,
                            report=report, command=cmd, confidence=proposal.score)
        missing_reason = f" The composition {parts} is not compatible: {report.reason}."
    request = reasoner.demo_request(command, missing)
    return Decision("request_demo", request.message, missing=missing, composition=composition,
                    reason=(m.reason + missing_reason).strip(), command=cmd,
                    confidence=m.score)
