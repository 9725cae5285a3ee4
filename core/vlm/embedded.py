"""The embedded reasoner: a sentence-level reading of the command plus offline sentence
embeddings, on the CPU, with no torch.

The command is read as a whole (:mod:`core.vlm.language`): its mood, its clauses (a compound
command becomes a ``plan``), and per clause the action, the objects in their roles and the
spatial relation. Verbs the tables know settle the action; otherwise the command, with its object
phrases masked, is compared with action prototypes in the embedding space of all-MiniLM-L6-v2
(:mod:`core.vlm.minilm`, numpy). A skill is chosen among those whose goal and demonstrated
relations fit; calibrated thresholds make a command with no skill behind it a gap (``no_match``)
and a relation no skill was demonstrated for a gap too ("place under"), never the nearest skill.
Every decision then passes the semantic gate (:mod:`core.vlm.gate`), as every backend's does.
"""

from __future__ import annotations

import numpy as np

from core.perception.types import Observation
from core.vlm import writer
from core.vlm.gate import check_match, located, nearest_action
from core.vlm.language import (
    DETERMINERS,
    FUNCTION,
    SURFACES,
    Clause,
    Command,
    ObjectRef,
    parse,
    relation_words,
)
from core.vlm.motion import MotionSummary
from core.vlm.reasoner import (
    CompositionPart,
    CompositionProposal,
    DemoRequest,
    MatchResult,
    validate_composition,
    validate_match,
)
from core.vlm.scene_qa import answer as scene_answer
from core.vlm.schema import SkillSchema
from core.vlm.semantics import (
    CHAT_MARGIN,
    GOALS,
    IMPLIED_CONFIDENCE,
    PROTOTYPES,
    T_ACTION,
    T_CHAT,
    action_scores,
    affordance_problems,
    embed,
    fits_kind,
    narrow,
    role_kinds,
    skill_goal,
    skill_relations,
    skill_similarity,
    skill_verbs,
)

__all__ = ["PROTOTYPES", "EmbeddedReasoner", "demo_request", "embed", "gerund"]

VERB_CONFIDENCE = 0.9
"""Confidence of a decision whose action a known verb settles (the objects grounded exactly);
a verb-less command's confidence is its cosine to the nearest action prototype (0.42-0.85)."""
TYPO_PENALTY = 0.1
"""Confidence lost when a word had to be read as a typo of another."""
UNKNOWN_VERB_CONFIDENCE = 0.55
"""Confidence ceiling of a decision guessed from the embeddings for a verb no table knows
("plonk the apple on the plate"): below the session's confirmation threshold (0.6), so the app
asks "Shall I ...?" before moving."""

_PREP = {"place": "on", "pour": "into", "insert": "onto", "grasp": "on"}
_VERB = {"place": "put", "pour": "pour", "insert": "insert", "grasp": "put"}
_IRREGULAR = {"put": "putting", "cut": "cutting", "stir": "stirring", "hand over": "handing over",
              "swap": "swapping", "strike": "striking", "juggle": "juggling", "shake": "shaking",
              "move": "moving", "place": "placing", "close": "closing", "squeeze": "squeezing",
              "assemble": "assembling", "balance": "balancing", "gesture": "gesturing",
              "measure": "measuring", "rotate": "rotating", "sort": "sorting",
              "insert": "inserting", "pour": "pouring", "grasp": "grasping"}


def gerund(capability: str) -> str:
    """'place under' -> 'placing under', 'hand over' -> 'handing over', 'stack' -> 'stacking'."""
    if capability in _IRREGULAR:
        return _IRREGULAR[capability]
    head, _, rest = capability.partition(" ")
    if head in _IRREGULAR:
        g = _IRREGULAR[head]
    elif not head.isalpha():
        return capability
    elif head.endswith("e") and not head.endswith("ee"):
        g = head[:-1] + "ing"
    else:
        g = head + "ing"
    return f"{g} {rest}".strip()


def demo_request(command: str, missing: str) -> DemoRequest:
    """A :class:`DemoRequest` naming the missing capability in the gerund."""
    what = " and then ".join(gerund(m) for m in missing.split("+"))
    return DemoRequest(
        message=f"I don't have a skill for {what}. Please demonstrate by physically guiding the "
                "end effector.",
        missing=missing, command=command)


def _a(text: str) -> str:
    return f"an {text}" if text[:1] in "aeiou" else f"a {text}"


def _the(o: ObjectRef) -> str:
    return o.text if o.text.split()[0] in DETERMINERS else f"the {o.text}"


class EmbeddedReasoner:
    """Offline reasoner (the default backend). Thresholds are keyword-configurable.

    Parameters
    ----------
    t_action, t_chat : float
        See :data:`core.vlm.semantics.T_ACTION` and ``T_CHAT``.
    gate : bool
        Pass every decision through the semantic gate (the decision tree gates again).
    """

    name = "embedded"

    def __init__(self, t_action: float = T_ACTION, t_chat: float = T_CHAT,
                 gate: bool = True) -> None:
        self.t_action = float(t_action)
        self.t_chat = float(t_chat)
        self.gate = bool(gate)

    def load(self) -> None:
        """Load the sentence-embedding model (once per process) and embed the prototypes."""
        action_scores("warm up")

    # ---------------------------------------------------------------- scoring
    def action_scores(self, text: str) -> dict[str, float]:
        """Max cosine of ``text`` to each action's prototypes."""
        return action_scores(text)

    def skill_scores(self, command: str, skills: list[SkillSchema]) -> dict[str, float]:
        """Cosine of the command with each skill's explanation and example usage (max)."""
        return skill_similarity(command, skills)

    # ---------------------------------------------------------------- match
    def match(self, command: str, observation: Observation,
              skills: list[SkillSchema]) -> MatchResult:
        """Decide: match (skill + bindings), no_match (gap), clarify, reply, or plan."""
        reading = parse(command, observation.labels())
        result = validate_match(self._decide(reading, observation, skills), observation, skills)
        if self.gate:  # a plan collapsed to one step is checked against that step's words
            one = result.command if result.kind != "plan" and result.command else command
            result = check_match(one, observation, skills, result)
        return result

    def _decide(self, reading: Command, obs: Observation,
                skills: list[SkillSchema]) -> MatchResult:
        fixed = ("; read " + ", ".join(f"{a!r} as {b!r}" for a, b in reading.corrections)
                 if reading.corrections else "")
        if reading.mood == "question":
            return self._question(reading, obs, skills)
        if reading.mood == "hypothetical":
            todo = [c for c in reading.clauses if c.action is not None]
            if todo:
                what = " and then ".join(_imperative(c) for c in todo)
                return MatchResult("clarify", question="That sounds hypothetical, so I won't move. "
                                   f"Shall I {what}?", score=0.5, slot={
                                       "type": "confirm", "command": what},
                                   reason="hypothetical or conditional command: not executed")
            return self._reply(reading, obs, skills)
        if reading.mood == "statement":
            if not reading.objects:
                return self._reply(reading, obs, skills)
            return MatchResult("reply", text="Noted. Tell me what to do with the objects.",
                               score=0.6, reason="a statement, not a request")
        if not reading.clauses:
            if reading.negated:
                what = " and ".join(_imperative(c) for c in reading.negated)
                return MatchResult("clarify", question=f"OK, I won't {what}. What should I do "
                                   "instead?", score=0.6, reason="negated command: not executed")
            return self._reply(reading, obs, skills)
        if len(reading.clauses) > 1:
            steps = []
            for c in reading.clauses:
                r = self._clause(reading, c, obs, skills)
                r.command = c.text()
                steps.append(r)
            if all(s.kind == "reply" for s in steps):
                return steps[0]
            steps = [s for s in steps if s.kind != "reply"]
            if len(steps) == 1:
                return steps[0]
            return MatchResult("plan", steps=steps, score=min(s.score for s in steps),
                               reason=f"{len(steps)} steps" + fixed,
                               command=" and then ".join(s.command or "" for s in steps))
        c = reading.clauses[0]
        r = self._clause(reading, c, obs, skills)
        r.command = c.text()
        r.reason += fixed
        return r

    # ---------------------------------------------------------------- one clause
    def _clause(self, reading: Command, c: Clause, obs: Observation,
                skills: list[SkillSchema]) -> MatchResult:
        objs = [o for o in c.objects if not o.negated]
        masked = reading.masked(c)
        if c.action is None and c.implied is not None:
            action, conf = c.implied, IMPLIED_CONFIDENCE
            how = f"no verb: {c.theme.text} {c.relation} {c.goal.text} reads as {action}"
        elif c.action is None:
            scores = action_scores(masked)
            chat = scores["chat"]
            best_task = max(v for k, v in scores.items() if k not in ("chat", "observe"))
            chatty = chat >= self.t_chat or chat + CHAT_MARGIN >= best_task
            content = [t for t in masked.split() if t not in FUNCTION and t != "object"
                       and t not in DETERMINERS]
            if not objs and (chatty or not content):
                return self._reply(reading, obs, skills)
            if objs and not content and c.relation is None:
                names = " and ".join(_the(o) for o in objs)
                return MatchResult("clarify", question=f"What should I do with {names}?",
                                   score=0.5, reason="objects named without an action",
                                   slot={"type": "action", "object": names})
            action = nearest_action(scores, c)
            conf = scores[action]
            how = f"embedding prototypes ({action} {conf:.2f})"
            if not objs and chat >= conf:
                return self._reply(reading, obs, skills)
            if conf < self.t_action:
                missing = c.leading or "this action"
                return MatchResult("no_match", missing=missing, score=1.0 - conf,
                                   reason=f"the command resembles no known action "
                                          f"(best {action} at {conf:.2f})")
            if action == "observe":
                return MatchResult("no_match", missing=c.leading or "that", score=conf,
                                   reason=f"the command is nearest to looking at or describing "
                                          f"objects, not moving them ({how})")
            if c.leading is not None:  # a word no table knows: a guess, confirmed first
                conf = min(conf, UNKNOWN_VERB_CONFIDENCE)
                how += f"; {c.leading!r} is no verb I know"
        else:
            action, how = c.action, f"verb {c.verb!r}"
            conf = VERB_CONFIDENCE - (TYPO_PENALTY if reading.corrections else 0.0)
        if action not in GOALS:
            owner = [s for s in skills if (c.verb_class in ("other", None) and c.verb in
                                           skill_verbs(s)) or action in skill_verbs(s)]
            if owner:
                return self._bind(owner[0], c, obs, 0.8, f"the skill's verb {c.verb or action!r}")
            return MatchResult("no_match", missing=action, score=conf,
                               reason=f"no skill can {action} ({how})")
        eligible = [s for s in skills if "grasp" in s.phases()
                    and (skill_goal(s) == action or action == "grasp")]
        if not eligible:
            return MatchResult("no_match", missing=action, score=conf,
                               reason=f"no skill grasps and does {action} ({how})")
        if c.relation is not None:
            fit = [s for s in eligible if c.relation in skill_relations(s)]
            if not fit:
                rel = relation_words(c.relation)
                return MatchResult("no_match", missing=f"{action} {rel}", score=conf,
                                   reason=f"no skill was demonstrated to {action} an object "
                                          f"{rel} another ({how})")
            eligible = fit
        order = {"grasp": 0, "place": 1}
        sims = skill_similarity(masked, eligible) if len(eligible) > 1 else {}
        eligible.sort(key=lambda s: (order.get(skill_goal(s), 2) if action == "grasp" else 0,
                                     len(set(s.phases()) - {"grasp", action}),
                                     -sims.get(s.skill_name, 0.0)))
        return self._bind(eligible[0], c, obs, float(np.clip(conf, 0.0, 1.0)), how)

    def _bind(self, skill: SkillSchema, c: Clause, obs: Observation, score: float,
              how: str) -> MatchResult:
        """Bind the clause's theme and goal to the skill's roles; clarify what is missing."""
        seen = ", ".join(obs.labels()) or "nothing"
        kinds = role_kinds(skill)
        goal = skill_goal(skill)
        held = next((r for r, k in kinds.items() if k == "held"), None)
        targets = [r for r, k in kinds.items() if k in ("place", "pour", "insert")]
        why = f"{skill.skill_name} fits ({how})"
        objs = [o for o in c.objects if not o.negated]
        for o in objs:
            if not o.candidates and o.text in SURFACES:
                return MatchResult("clarify", question=f"I put things on or in an object I "
                                   f"see, not on the {o.text} itself. I can see: {seen}. Which "
                                   "object do you mean?", score=score,
                                   reason=f"{why} but the {o.text} is no object",
                                   slot={"type": "mention", "phrase": o.text})
            if not o.candidates:
                return MatchResult("clarify", question=f"I don't see {_a(o.text)} here. I can "
                                   f"see: {seen}. Which object do you mean?", score=score,
                                   reason=f"{why} but an object is not in view",
                                   slot={"type": "mention", "phrase": o.text})
        labels: dict[int, str] = {}
        for o in objs:
            kind = "held" if o is c.theme else (kinds.get(targets[-1]) if o is c.goal and
                                                targets else None)
            taken = {q.candidates[0] for q in objs if q is not o and len(q.candidates) == 1}
            left = narrow(located(o, c, obs), taken, kind, goal)
            if len(left) > 1:
                return MatchResult("clarify", question=f"Which {o.text} do you mean: "
                                   + " or ".join(left) + "?", score=score,
                                   reason=f"{why} but '{o.text}' is ambiguous",
                                   slot={"type": "mention", "phrase": o.text,
                                         "candidates": left})
            labels[id(o)] = left[0]
        bindings: dict[str, str] = {}
        verb = c.verb or _VERB.get(goal, "move")
        if held is not None:
            if c.theme is None:
                what = f"What should I {verb}"
                tail = f" {relation_words(c.relation)} {_the(c.goal)}" if c.goal else ""
                return MatchResult("clarify", question=f"{what}{tail}? I can see: {seen}.",
                                   score=score, reason=f"{why}; the object to move is unnamed",
                                   slot={"type": "theme", "clause": c.text(), "verb": verb})
            bindings[held] = labels[id(c.theme)]
        if targets:
            if c.goal is None:
                what = _the(c.theme) if c.theme is not None else "it"
                prep = _PREP.get(goal, "on")
                return MatchResult("clarify", question=f"Where should I {_VERB.get(goal, verb)} "
                                   f"{what}? I can see: {seen}.", score=score,
                                   reason=f"{why}; the target is unnamed",
                                   slot={"type": "target", "clause": c.text(), "prep": prep})
            bindings[targets[-1]] = labels[id(c.goal)]
        for role in skill.object_order:
            if role not in bindings:
                return MatchResult("clarify", question=f"Which object should I use as the {role} "
                                   f"for {skill.skill_name}? I can see: {seen}.", score=score,
                                   reason=f"{why}; role {role} is unbound")
        if len(set(bindings.values())) != len(bindings):
            return MatchResult("clarify", question="The same object cannot fill two roles: "
                               "which objects do you mean?", score=score,
                               reason=f"{why}; one object bound twice")
        extra = [o for o in c.extra if o is not c.source]
        if extra:
            names = " and ".join(_the(o) for o in extra)
            return MatchResult("clarify", question=f"{skill.skill_name} uses one object and one "
                               f"target; what should I do with {names}?", score=score,
                               reason=f"{why}; {names} has no role in it")
        problems = affordance_problems(skill, bindings)
        if problems:
            slot = None
            if held is not None and c.theme is not None and \
                    not fits_kind(bindings[held], "held", goal):
                slot = {"type": "mention", "phrase": c.theme.text}
            elif targets and c.goal is not None:
                slot = {"type": "mention", "phrase": c.goal.text}
            q = "; ".join(problems)
            return MatchResult("clarify", question=q[0].upper() + q[1:] + ". Which object "
                               "should I use instead?", score=score,
                               reason=f"{why}, but the objects do not fit its roles", slot=slot)
        return MatchResult("match", skill=skill.skill_name,
                           bindings={r: bindings[r] for r in skill.object_order}, score=score,
                           reason=f"{skill.skill_name} selected by {how}; bound "
                                  + ", ".join(f"{r}={bindings[r]}" for r in skill.object_order))

    # ---------------------------------------------------------------- talk
    def _question(self, reading: Command, obs: Observation,
                  skills: list[SkillSchema]) -> MatchResult:
        acts = [c for c in reading.clauses if c.action is not None]
        if acts and acts[0].theme is not None:
            r = self._clause(reading, acts[0], obs, skills)
            what = _imperative(acts[0])
            if r.kind == "match":
                text = (f"Yes: I would {what} with {r.skill} ("
                        + ", ".join(f"{k} = {v}" for k, v in r.bindings.items())
                        + "). Say it as a command and I will do it.")
            elif r.kind == "no_match":
                text = (f"Not yet: I have no skill for {gerund(r.missing or 'that')}. You can "
                        "teach me by demonstration.")
            else:
                text = f"Not as it stands: {r.question}"
            return MatchResult("reply", text=text, score=0.6,
                               reason="a question about an action: answered, not executed")
        return self._reply(reading, obs, skills)

    def _reply(self, reading: Command, obs: Observation,
               skills: list[SkillSchema]) -> MatchResult:
        told = scene_answer(reading, obs, skills)
        if told is not None:
            return MatchResult("reply", text=told, score=0.9,
                               reason="a question about the scene or the skills")
        t = set(reading.tokens)
        names = ", ".join(s.skill_name for s in skills) or "none yet"
        known = [o for o in reading.objects if len(o.candidates) == 1]
        question = reading.mood == "question"
        chat = action_scores(reading.masked())["chat"]
        if question and known and not t & {"see", "objects", "detect", "skills", "skill"}:
            o = obs.get(known[0].candidates[0])
            text = (f"The {o.label} is at ({o.position[0]:.2f}, {o.position[1]:.2f}, "
                    f"{o.position[2]:.2f}) m, size {o.size[0]:.3f} x {o.size[1]:.3f} x "
                    f"{o.size[2]:.3f} m.")
        elif t & {"see", "objects", "detect", "detected", "view", "table", "scene"}:
            text = "I can see: " + (", ".join(obs.labels()) or "nothing") + "."
        elif t & {"thanks", "thank", "great", "cheers", "awesome"} or \
                {"good", "job"} <= t or {"well", "done"} <= t:
            text = "You're welcome. What should I do next?"
        elif t & {"hello", "hi", "hey", "morning", "evening", "greetings"}:
            text = f"Hello! I can run these skills: {names}. Tell me what to do."
        elif t & {"bye", "goodbye"}:
            text = "Goodbye!"
        elif not question and not t & {"help", "skills", "skill", "can", "able"}:
            text = f"I'm here to run skills ({names}). What should I do?"
        else:
            text = (f"I know these skills: {names}. Ask me to use one with the objects in view, "
                    "or show me a new skill by demonstration.")
        return MatchResult("reply", text=text, score=float(np.clip(max(chat, 0.5), 0, 1)),
                           reason="small talk or a question, not a task")

    # ---------------------------------------------------------------- composition
    def propose_composition(self, command: str, observation: Observation,
                            skills: list[SkillSchema],
                            models_info: dict | None = None) -> CompositionProposal | None:
        """A grasp from one skill and the goal phase from another, for a one-action command that
        no single skill does; None otherwise.

        ``models_info`` may map a skill name to ``{"frames": [roles]}`` to restrict which frames
        are available.
        """
        reading = parse(command, observation.labels())
        if reading.mood != "command" or len(reading.clauses) != 1 or not skills:
            return None
        c = reading.clauses[0]
        action = c.action
        if action is None:
            scores = action_scores(reading.masked(c))
            action = nearest_action(scores, c)
            if scores[action] < self.t_action:
                return None
        if action not in ("place", "pour", "insert") or c.theme is None or c.goal is None:
            return None
        if c.direction is not None:
            return None
        info = models_info or {}
        sims: dict[str, float] = {}

        def has(s: SkillSchema, ph: str) -> bool:
            role = s.role_of(ph)
            frames = info.get(s.skill_name, {}).get("frames")
            ok = role is not None and (frames is None or role in frames)
            if ok and ph != "grasp" and c.relation is not None:
                ok = c.relation in skill_relations(s)
            return ok

        def pick(ph: str, avoid: str | None) -> SkillSchema | None:
            cands = [s for s in skills if has(s, ph)]
            if len(cands) > 1 and not sims:
                sims.update(skill_similarity(reading.masked(c), skills))
            cands.sort(key=lambda s: (s.skill_name == avoid, -sims.get(s.skill_name, 0.0)))
            return cands[0] if cands else None

        goal_skill = pick(action, None)
        if goal_skill is None:
            return None
        grasp_skill = pick("grasp", goal_skill.skill_name)
        if grasp_skill is None or grasp_skill.skill_name == goal_skill.skill_name:
            return None
        g_role, t_role = grasp_skill.role_of("grasp"), goal_skill.role_of(action)
        parts = [CompositionPart(grasp_skill.skill_name, g_role, g_role),
                 CompositionPart(goal_skill.skill_name, t_role,
                                 t_role if t_role != g_role else f"{t_role}_2")]
        if len(c.theme.candidates) != 1 or len(c.goal.candidates) != 1:
            return None
        bindings = {parts[0].role: c.theme.candidates[0], parts[1].role: c.goal.candidates[0]}
        proposal = CompositionProposal(
            parts, bindings, score=0.8,
            reason=f"grasp then {action}: {grasp_skill.skill_name}.{g_role} for the grasp, "
                   f"{goal_skill.skill_name}.{t_role} for the {action}")
        try:
            return validate_composition(proposal, observation, skills)
        except ValueError:
            return None

    # ---------------------------------------------------------------- schemas
    def write_schema(self, motion: MotionSummary, observation: Observation,
                     name_hint: str | None = None) -> SkillSchema:
        """Schema from the motion summary and the scene (self-verified)."""
        return writer.write_schema(motion, observation, name_hint)

    def verify_schema(self, schema: SkillSchema, motion: MotionSummary,
                      observation: Observation) -> tuple[SkillSchema, list[str]]:
        """Self-verification: fix contradictions with the motion and the scene."""
        return writer.verify_schema(schema, motion, observation)

    def demo_request(self, command: str, missing: str) -> DemoRequest:
        """The message asking for a kinesthetic demonstration of the missing capability."""
        return demo_request(command, missing)


# ---------------------------------------------------------------------- helpers
def _imperative(c: Clause) -> str:
    """The clause as a plain imperative: 'put the apple on the plate'."""
    if c.verb is None or c.theme is None:
        words = c.text().rstrip(" ?.!").split()
        while words and words[0] in ("please", "kindly", "do", "not", "never"):
            words.pop(0)
        return " ".join(words)
    verb = c.verb
    if verb == "fill" and c.goal is not None:
        return f"fill {_the(c.goal)} with {_the(c.theme)}"
    out = f"{verb} {_the(c.theme)}"
    if c.source is not None:
        out += f" from {_the(c.source)}"
    if c.goal is not None:
        out += f" {relation_words(c.relation) or 'on'} {_the(c.goal)}"
    return out
