"""Two-part compositions as the suites build them: checked, then built whatever the verdict."""

from __future__ import annotations

import math

__all__ = ["compose_skills", "finite", "report_dict"]


def compose_skills(proposal, library) -> tuple[bool, dict, object, object]:
    """Check a two-part composition and build the composed skill, whatever the verdict.

    The rules of :func:`core.assistant.decision.try_composition` (a part demonstrated with the
    object already in the hand is sequenced after the other's grasp; two parts of one skill need
    no check), except that the skill is also built when the check fails: the suites execute
    every composition and record the verdict beside the physics outcome.

    Returns
    -------
    (compatible, info, Skill, CompatibilityReport)
    """
    from core.assistant.decision import build_composed, composition_locals, sequence_warps
    from core.tpkmp import compatibility
    from core.tpkmp.compatibility import eq1_literal

    skills = [library.load(p.skill) for p in proposal.parts]
    warps, duration = sequence_warps(skills, proposal)
    local = composition_locals(skills, proposal, warps)
    report = compatibility(local[0], local[1])
    same = proposal.parts[0].skill == proposal.parts[1].skill
    ok = same or bool(report.compatible)
    info = {"parts": [{"skill": p.skill, "frame": p.frame_role} for p in proposal.parts],
            "compatible": ok, "same_skill": same, "sequenced": any(w is not None for w in warps),
            "report": report_dict(report),
            "eq1_literal": eq1_literal(local[0], local[1]).to_dict()}
    return ok, info, build_composed(skills, proposal, warps, duration, "composed"), report


def report_dict(report) -> dict:
    """The JSON-able essentials of a compatibility report."""
    return {"compatible": bool(report.compatible), "reason": report.reason,
            "worst_margin": finite(report.worst_margin), "tau": report.tau,
            "regions": [[round(r.start, 4), round(r.end, 4), r.owner] for r in report.regions],
            "fractions": {o: round(report.fraction(o), 4)
                          for o in ("a", "b", "none", "conflict", "transit")}}


def finite(x) -> float | None:
    """``x`` rounded, or None for NaN (JSON has no NaN)."""
    x = float(x)
    return None if math.isnan(x) else round(x, 5)
