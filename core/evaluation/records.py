"""Trial records and their aggregation: success rates come only from the physics outcomes.

A trial record is a JSON-able dict with at least ``suite``, ``group``, ``index``, ``seed``,
``config``, ``decision``, ``success`` (bool, from a physics check) and ``reason``.
"""

from __future__ import annotations

from collections import defaultdict

__all__ = ["PAPER", "rate", "summarize", "summarize_gap"]

PAPER = {
    # the paper's real-robot figures: (successes, trials) and the failure causes it names
    "object": (40, 44, "grasp-size mismatch; crushing the cracker box"),
    "pose_vision": (23, 29, "pose errors from occlusion with one camera"),
    "pose_manual": (29, 29, "none"),
    "composition": (16, 16, "none"),
    "gap": (19, 20, "one missed capability gap"),
    "insert": (11, 15, "all four failures at a 180-degree station rotation"),
}
"""Paper figures: key -> (successes, trials, the paper's failure causes)."""


def rate(successes: int, trials: int) -> float:
    """Success rate in percent (0 for no trials)."""
    return 100.0 * successes / trials if trials else 0.0


def summarize(records: list[dict], key: str = "group") -> dict[str, dict]:
    """Successes and trials per value of ``key`` (one entry per group).

    A record counts as a success only if its ``success`` field is ``True`` (the physics check);
    anything else (False, a missing field, a crashed trial) is a failure. A trial marked
    ``unreachable`` (no posture of the arm reaches one of its objects, checked by IK before it
    ran) is not counted; ``unreachable`` says how many there were.

    Parameters
    ----------
    records : list of dict
    key : str or callable
        Record field to group by, or ``key(record) -> str``.

    Returns
    -------
    dict of str to dict
        ``{group: {"successes", "trials", "rate", "ci95", "unreachable", "failures": {reason
        head: count}}}``.
    """
    from core.evaluation.splits import wilson

    out: dict[str, dict] = {}
    groups: dict[str, list[dict]] = defaultdict(list)
    for r in records:
        groups[str(key(r) if callable(key) else r.get(key))].append(r)
    for g, every in groups.items():
        rs = [r for r in every if not r.get("unreachable")]
        ok = sum(r.get("success") is True for r in rs)
        failures: dict[str, int] = defaultdict(int)
        for r in rs:
            if r.get("success") is not True:
                failures[_reason_head(str(r.get("reason", "unknown")))] += 1
        out[g] = {"successes": ok, "trials": len(rs), "rate": round(rate(ok, len(rs)), 1),
                  "ci95": list(wilson(ok, len(rs))), "unreachable": len(every) - len(rs),
                  "failures": dict(failures)}
    return out


def summarize_gap(records: list[dict]) -> dict:
    """Detection rate and false alarms of the capability-gap suite.

    Records carry ``needs_demo`` (the request needs a skill the library lacks) and ``decision``.
    A gap request is detected (``success``) when the decision is ``request_demo``; a servable
    request that gets ``request_demo`` is a false alarm.
    """
    gaps = [r for r in records if r["needs_demo"]]
    served = [r for r in records if not r["needs_demo"]]
    detected = sum(r["decision"] == "request_demo" for r in gaps)
    false_alarms = sum(r["decision"] == "request_demo" for r in served)
    correct_served = sum(r.get("success") is True for r in served)
    from core.evaluation.splits import wilson

    return {"successes": detected, "trials": len(gaps), "rate": round(rate(detected, len(gaps)), 1),
            "ci95": list(wilson(detected, len(gaps))), "false_alarms": false_alarms,
            "served_requests": len(served),
            "served_correctly": correct_served}


def _reason_head(reason: str) -> str:
    """A short failure class for the report, from a check's or a safety stop's reason."""
    rules = [("cannot be grasped", "object wider than the gripper: no demonstration possible"),
             ("training", "skill could not be trained"),
             ("leaves the workspace", "refused: trajectory leaves the workspace"),
             ("out of reach", "refused: trajectory out of reach"),
             ("contact force", "safety stop (contact force)"),
             ("velocity", "safety stop (joint velocity)"),
             ("tracking error", "safety stop (tracking error)"),
             ("not detected", "object not detected"),
             ("unreachable", "unreachable for the arm (IK)"),
             ("thin feature", "balanced on a thin feature"),
             ("outside its footprint", "not placed on / in the target"),
             ("particles", "pour missed the target"),
             ("axis offset", "ring not seated on the shaft"),
             ("offset (", "not placed on / in the target"),
             ("finger", "not grasped and lifted")]
    for needle, head in rules:
        if needle in reason:
            return head
    return reason.split(":")[0][:60]
