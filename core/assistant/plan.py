"""What the assistant does with a decision: confirm it, run a plan step by step, and resume a
pending command from the answer to a question.

- A decision to move (match, compose, plan) whose confidence is below the assistant's
  ``confirm_below`` is asked first ("Shall I ...?"); "yes" runs it, "no" drops it, anything else
  is a new command.
- A plan runs its steps in order. Before each step after the first the scene is perceived again
  and the step decided again on what is there now; the plan stops at the first step that fails
  (an execution judged unsuccessful, a step that needs a demonstration, or one that is unclear),
  and what remains of it is kept pending: a demonstration, or the answer to the question,
  resumes it.
- A ``clarify`` decision keeps its command and slot pending; the answer is filled in
  (:func:`core.vlm.followup.resume`) and the completed command decided again.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

from core.vlm.followup import is_no, is_yes, resume

if TYPE_CHECKING:
    from core.assistant.decision import Decision
    from core.assistant.session import Assistant

__all__ = ["CONFIRM_BELOW", "act", "answer_pending", "has_pending", "run_decision", "run_plan"]

CONFIRM_BELOW = 0.6
"""Confidence under which a decision to move is confirmed first. Decisions a known verb settles
score 0.9 (0.8 when a word was read as a typo); verb-less commands score their cosine to the
nearest action prototype, 0.42-0.85, so the unusual phrasings (below 0.6) are asked."""

Stop = Callable[[], bool] | None


def has_pending(a: Assistant) -> bool:
    """Whether the next line answers a question (confirmation or clarification)."""
    return a.pending_confirm is not None or a.pending_clarify is not None


def _question(d: Decision) -> str:
    what = d.summary()
    if d.decision == "plan":
        return f"I'm not sure I understood. Shall I run this plan: {what}?"
    return f"I'm not sure I understood. Shall I run {what}?"


def act(a: Assistant, d: Decision, command: str, should_stop: Stop = None) -> None:
    """Carry out decision ``d`` of ``command`` (see the module docstring)."""
    if d.decision == "reply":
        a.emit("reply", d.message, text=d.message)
    elif d.decision == "clarify":
        a.pending_clarify = {"command": d.command or command, "slot": d.slot,
                             "question": d.message}
        message = a.clarify_message(d, command)
        a.emit("clarify", message, question=message, slot=d.slot)
    elif d.decision == "request_demo":
        shown = (d.steps[0].command if d.steps else d.command) or command
        if not a.can_learn(d, shown):
            return
        a.pending, a.pending_command = d, d.command or command
        a.emit("demo_request", d.message, missing=d.missing, message=d.message,
               command=d.command or command)
    elif d.confidence < a.confirm_below:
        a.pending_confirm = d
        q = _question(d)
        a.emit("clarify", q, question=q, confirm=True, confidence=round(d.confidence, 3))
    elif d.decision == "plan":
        run_plan(a, d, should_stop)
    else:
        run_decision(a, d, should_stop)


def run_decision(a: Assistant, d: Decision, should_stop: Stop = None) -> dict:
    """Execute a match or a composition (the composed skill is added to the library first);
    a skill whose preconditions fail in the scene raises
    :class:`~core.assistant.preconditions.PreconditionError` before it starts."""
    if d.decision == "compose":
        a._require(d.composed, d.bindings)
        a.library.add(d.composed, overwrite=True)
        a.emit("skill_added", f"added composed skill **{d.composed.name}**",
               skill=d.composed.name, schema=d.composed.schema.to_dict(),
               parents=d.composed.provenance.get("parents", []))
        return a.execute(d.composed, d.bindings, should_stop)
    skill = a.library.load(d.skill)
    a._require(skill, d.bindings)
    return a.execute(skill, d.bindings, should_stop)


def run_plan(a: Assistant, d: Decision, should_stop: Stop = None) -> bool:
    """Run the plan's steps in order; True if every step succeeded."""
    steps = list(d.steps)
    n = len(steps)
    for k, step in enumerate(steps):
        rest = " and then ".join(s.command or "" for s in steps[k:])
        if should_stop is not None and should_stop():
            a.emit("info", f"plan cancelled before step {k + 1} of {n}", plan_step=k + 1)
            return False
        a.emit("info", f"plan step {k + 1} of {n}: {step.command}", plan_step=k + 1,
               plan_steps=n, command=step.command)
        if k > 0:  # the scene changed: perceive it and decide the step again
            step = a.decide(step.command or "", a.observe())
        if step.decision in ("match", "compose"):
            outcome = run_decision(a, step, should_stop)
            if not outcome.get("success"):
                a.emit("info", f"plan stopped at step {k + 1} of {n}: {outcome.get('reason')}",
                       plan_step=k + 1, stopped=True)
                return False
        elif step.decision == "request_demo":
            if not a.can_learn(step, step.command or rest):
                return False
            a.pending, a.pending_command = step, rest
            a.emit("demo_request", step.message, missing=step.missing, message=step.message,
                   command=rest)
            return False
        elif step.decision == "clarify":
            a.pending_clarify = {"command": rest, "slot": step.slot, "question": step.message}
            a.emit("clarify", step.message, question=step.message, slot=step.slot)
            return False
        else:
            a.emit("reply", step.message, text=step.message)
    a.emit("info", f"plan done: {n} steps", plan_steps=n, done=True)
    return True


def answer_pending(a: Assistant, line: str, should_stop: Stop = None) -> None:
    """Handle ``line`` as the answer to the pending confirmation or clarification."""
    if a.pending_confirm is not None:
        d, a.pending_confirm = a.pending_confirm, None
        if is_yes(line):
            if d.decision == "plan":
                run_plan(a, d, should_stop)
            else:
                run_decision(a, d, should_stop)
        elif is_no(line):
            a.emit("reply", "OK, I won't do it.", text="cancelled")
        else:
            a.command(line, should_stop)
        return
    pending, a.pending_clarify = a.pending_clarify, None
    if is_no(line):
        a.emit("reply", "OK, never mind.", text="cancelled")
        return
    obs = a.last_observation or a.observe()
    filled = resume(pending["command"], pending.get("slot"), line, obs.labels(),
                    {o.label: o.position for o in obs.objects})
    if filled is None:
        a.command(line, should_stop)
        return
    a.emit("info", f"resuming: {filled}", command=filled, resumed=True)
    a.command(filled, should_stop)
