"""Answers to clarifying questions: the pending command with the answer filled in.

A ``clarify`` decision carries a *slot* saying what the answer supplies:

``{"type": "mention", "phrase": P, "candidates": [...]}``
    an object phrase that was not seen or was ambiguous ("Which can do you mean?"): the answer
    names the object ("the master chef can", "the second one", "apple_2"); every occurrence of
    ``P`` in the command is replaced by it;
``{"type": "target", "clause": C, "prep": "on"}``
    the goal is missing ("Where should I put the apple?"): "on the plate" or "the plate" is
    appended to the clause ``C`` (with ``prep`` when the answer has no preposition);
``{"type": "theme", "clause": C, "verb": V}``
    the object is missing ("What should I put on the plate?"): it is inserted after the verb;
``{"type": "action", "object": O}``
    the action is missing ("What should I do with the apple?"): the answer is a command whose
    pronoun (or missing object) is ``O``;
``{"type": "confirm", "command": C}``
    a yes/no question ("Shall I put the apple on the plate?"): "yes" gives ``C``.

:func:`resume` returns the command to decide, or None when the answer is a new command of its
own (or does not answer the question), in which case it is handled as one.
"""

from __future__ import annotations

from core.vlm.gate import pick_where
from core.vlm.language import (
    DETERMINERS,
    OTHER_ACTIONS,
    RELATIONS,
    VERB_CLASS,
    WHERE,
    lemma,
    normalise,
    parse,
)

__all__ = ["NO", "YES", "is_no", "is_yes", "resume"]

YES = {"yes", "y", "ok", "okay", "sure", "yes please", "go ahead", "do it", "please do", "yep",
       "yeah", "correct", "right", "confirm", "affirmative", "please", "yes do it", "go"}
NO = {"no", "n", "nope", "cancel", "not now", "no thanks", "never mind", "nevermind", "stop",
      "don't", "do not", "no thank you", "forget it", "abort"}
ANY_ONE = {"either", "whichever", "any"}
"""Answers that leave the choice to the robot ("either", "whichever": the first candidate)."""
_ORDINALS = {"first": 0, "1st": 0, "second": 1, "2nd": 1, "third": 2, "3rd": 2, "last": -1}


def _clean(text: str) -> str:
    return text.lower().strip(" .!?,")


def is_yes(text: str) -> bool:
    return _clean(text).replace("'", "") in YES | {t.replace("'", "") for t in YES}


def is_no(text: str) -> bool:
    return _clean(text) in NO


def _join(tokens: list[str]) -> str:
    out = " ".join(tokens)
    for p in (",", ".", "?", "!", ";"):
        out = out.replace(f" {p}", p)
    return out


def _replace(tokens: list[str], old: list[str], new: list[str]) -> list[str] | None:
    out, i, hit = [], 0, False
    n = len(old)
    while i < len(tokens):
        if n and tokens[i:i + n] == old:
            while out and out[-1] in DETERMINERS and new[:1] and new[0] in DETERMINERS:
                out.pop()
            out.extend(new)
            i += n
            hit = True
        else:
            out.append(tokens[i])
            i += 1
    return out if hit else None


def _by_place(toks: list[str], cands: list[str], positions: dict | None) -> str | None:
    """The candidate an answer picks by where it stands ("the one on the left"), or None."""
    said = [t for t in toks if t in WHERE]
    if not said or not positions or not all(c in positions for c in cands):
        return None
    return pick_where(cands, said[0], positions)


def _object_phrase(answer: str, slot: dict, labels: list[str],
                   positions: dict | None = None) -> list[str] | None:
    """The object the answer names, as tokens ("the master chef can"), or None."""
    toks, _ = normalise(answer, labels)
    cands = list(slot.get("candidates") or [])
    placed = _by_place(toks, cands, positions) if cands else None
    if placed is not None:
        return ["the", *placed.replace("_", " ").split()]
    if cands:
        for w in toks:
            if w in _ORDINALS:
                return ["the", *cands[_ORDINALS[w]].replace("_", " ").split()]
        if set(toks) & ANY_ONE:  # "either", "whichever": the first is as good
            return ["the", *cands[0].replace("_", " ").split()]
    head = normalise(str(slot.get("phrase", "")), labels)[0][-1:]
    if head and "one" in toks:  # "the blue one": the blue can
        answer = _join([w for t in toks for w in (head if t == "one" else [t])])
    for lb in labels:
        if answer.strip().lower() == lb:
            return ["the", *lb.replace("_", " ").split()]
    reading = parse(answer, labels)
    objs = [o for o in reading.objects if not o.negated]
    if len(objs) == 1 and objs[0].candidates:
        o = objs[0]
        if cands and len(o.candidates) > 1:
            narrowed = [c for c in o.candidates if c in cands]
            if len(narrowed) == 1:
                return ["the", *narrowed[0].replace("_", " ").split()]
        return ["the", *o.text.split()]
    if len(objs) == 1 and not objs[0].candidates:
        return ["the", *objs[0].text.split()]  # an unseen object: the next decision says so
    return None


def _is_command(answer: str, labels: list[str]) -> bool:
    """Whether the answer is a command of its own (a verb acting on something)."""
    reading = parse(answer, labels)
    return any(c.verb is not None and (c.theme is not None or c.goal is not None)
               for c in reading.clauses) or reading.mood != "command"


def _starts_with_relation(tokens: list[str]) -> bool:
    return any(tuple(tokens[:len(k.split())]) == tuple(k.split()) for k in RELATIONS
               if RELATIONS[k] not in ("of", "with", "from"))


def resume(command: str, slot: dict | None, answer: str, labels: list[str],
           positions: dict | None = None) -> str | None:
    """The pending ``command`` with ``answer`` filled into ``slot`` (see the module docstring);
    None when the answer is not an answer to it (treat it as a new command). ``positions``
    (label -> (3,) position, m, base frame) lets "the one on the left" pick a candidate."""
    if not slot:
        return None
    kind = slot.get("type")
    if kind == "confirm":
        return slot.get("command") if is_yes(answer) else None
    if kind == "action":
        obj = str(slot.get("object", "it")).split()
        toks, _ = normalise(answer, labels)
        reading = parse(answer, labels)
        if any(t in ("it", "them") for t in toks):
            return _join([w for t in toks for w in (obj if t in ("it", "them") else [t])])
        verbs = [i for i, t in enumerate(toks) if lemma(t) in VERB_CLASS | OTHER_ACTIONS.keys()]
        if verbs and not any(c.theme is not None for c in reading.clauses):
            at = verbs[0] + 1
            while at < len(toks) and toks[at] in ("up", "down", "out", "back"):
                at += 1
            return _join(toks[:at] + obj + toks[at:])
        if not verbs and _starts_with_relation(toks):
            return _join(["put", *obj, *toks])
        return None
    ctoks, _ = normalise(command, labels)
    if kind == "mention":
        if _is_command(answer, labels):
            return None
        phrase = _object_phrase(answer, slot, labels, positions)
        if phrase is None:
            return None
        old = normalise(str(slot.get("phrase", "")), labels)[0]
        out = _replace(ctoks, old, phrase)
        return _join(out) if out is not None else None
    if kind in ("target", "theme"):
        clause = normalise(str(slot.get("clause", "")), labels)[0]
        atoks, _ = normalise(answer, labels)
        if _is_command(answer, labels) and not _starts_with_relation(atoks):
            return None
        start = next((i for i in range(len(ctoks) - len(clause) + 1)
                      if ctoks[i:i + len(clause)] == clause), None)
        if start is None or not clause:
            return None
        end = start + len(clause)
        if kind == "target":
            while end > start and ctoks[end - 1] in (".", "?", "!", "please"):
                end -= 1
            phrase = atoks if _starts_with_relation(atoks) else \
                [str(slot.get("prep", "on")), *(atoks if atoks[:1] and atoks[0] in DETERMINERS
                                                 else ["the", *atoks])]
            return _join(ctoks[:end] + phrase + ctoks[end:])
        phrase = _object_phrase(answer, slot, labels)
        if phrase is None:
            return None
        pron = next((i for i in range(start, end) if ctoks[i] in ("it", "them")), None)
        if pron is not None:
            return _join(ctoks[:pron] + phrase + ctoks[pron + 1:])
        verb = str(slot.get("verb", ""))
        at = next((i for i in range(start, end) if ctoks[i].startswith(verb[:3])), start)
        at += 1
        while at < end and ctoks[at] in ("up", "down", "out", "back"):
            at += 1
        return _join(ctoks[:at] + phrase + ctoks[at:])
    return None
