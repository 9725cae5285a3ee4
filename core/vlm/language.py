"""Sentence-level reading of a command: mood, clauses, and per clause the action, the objects in
their roles, the spatial relation and negation.

Pure string processing, no model. The embedded reasoner decides from this reading (with sentence
embeddings only for what the words do not settle), and the semantic gate checks every backend's
decision against the same reading, so the two never disagree about what a command says.

Terms
-----
mood
    ``command`` (imperative or polite request: "could you put ..."), ``question`` ("what do you
    see?", "can I put ...?"), ``hypothetical`` ("what would happen if ...", "suppose you ...") or
    ``statement`` ("the apple is on the plate").
clause
    One action of a compound command ("put the apple on the plate and then push it"): its verb
    and verb class (``transfer``, ``grasp``, ``pour``, ``insert``, ``other``), its theme (the
    object acted on), goal (where it goes) with the relation (``on``, ``in``, ``under``,
    ``next_to``, ``behind``, ...), source, and whether it is negated ("don't pour ...").
action
    What a clause asks for: ``place``, ``pour``, ``insert``, ``grasp``, a capability no seed
    skill has (``stack``, ``push``, ...), or None when no verb settles it (then the embeddings do,
    unless the clause's structure says it: :attr:`Clause.implied`, "apple on the plate").
where-word and locator
    What picks one of several objects of a kind: a where-word of the phrase ("the left can", "the
    can on the right": :data:`WHERE`), or a phrase right after the theme when a destination
    follows ("pour the can beside the plate into the box": :attr:`Clause.locator`). The
    positions decide (:func:`core.vlm.gate.located`).

Before the reading, the words are put the way they were meant: typos and homophones where a
verb must stand ("poor the spam"), size comparatives ("the smaller can"), a light verb ("give
the box a pour into the can"), a spoken repair ("on the box, no, the plate").
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from functools import lru_cache
from itertools import pairwise

from core.vlm.grounding import (
    ACTION_WORDS,
    DETERMINERS,
    GENERIC,
    NON_OBJECTS,
    PHASE_VERBS,
    SYNONYMS,
    _candidates,
    _phrase_table,
)

__all__ = [
    "RELATIONS",
    "WHERE",
    "Clause",
    "Command",
    "ObjectRef",
    "lemma",
    "normalise",
    "parse",
    "relation_words",
]

# ---------------------------------------------------------------------- vocabulary
VERB_CLASS: dict[str, str] = {
    **{v: "grasp" for v, ph in PHASE_VERBS.items() if ph == "grasp"},
    **dict.fromkeys(("hold", "raise", "remove", "extract", "pluck", "withdraw"), "grasp"),
    **{v: "transfer" for v, ph in PHASE_VERBS.items() if ph == "place"},
    **dict.fromkeys(("stow", "pop", "stick", "park", "slide", "arrange",
                     "hide", "tuck", "sit", "stand", "lower", "send", "load", "stash"),
                    "transfer"),
    **{v: "pour" for v, ph in PHASE_VERBS.items() if ph == "pour"},
    **{v: "insert" for v, ph in PHASE_VERBS.items() if ph == "insert"},
    **dict.fromkeys(("attach", "assemble"), "insert"),
    **dict.fromkeys(("want", "need", "require"), "transfer"),
}
"""Verb lemma -> class for the verbs the seed phases cover."""

OTHER_ACTIONS: dict[str, str] = {
    **{v: a for v, a in ACTION_WORDS.items() if v not in VERB_CLASS},
    **dict.fromkeys(("swap", "switch", "exchange", "interchange", "trade"), "swap"),
    **dict.fromkeys(("balance", "lean", "prop"), "balance"),
    **dict.fromkeys(("clear", "tidy"), "clear"),
    **dict.fromkeys(("topple", "tumble", "overturn", "upend"), "strike"),
    **dict.fromkeys(("juggle", "bounce", "catch"), "juggle"),
    **dict.fromkeys(("hide",), "hide"),
}
"""Verb lemma -> capability name for actions the seed skills do not have."""
OTHER_ACTIONS.pop("hide", None)  # hide X under Y: a placement whose relation is the gap

#: Verbs that move an object somewhere only when a destination is named ("arrange the apple on the
#: plate" is a placement, "arrange the objects" is sorting, "slide the box" a push).
NEEDS_GOAL = {"arrange": "sort", "slide": "push", "shift": "push"}

RELATIONS: dict[str, str] = {
    "on": "on", "onto": "on", "on to": "on", "upon": "on", "atop": "on", "on top of": "on",
    "on the top of": "on", "onto the top of": "on", "on top": "on", "over": "over",
    "down": "on",  # "slide the ring down the shaft"; a later phrase wins ("down beside the plate")
    "in": "in", "into": "in", "in to": "in", "inside": "in", "inside of": "in", "within": "in",
    "to": "to", "at": "to", "over to": "to", "back to": "to", "back in": "in", "back on": "on",
    "toward": "toward", "towards": "toward",
    "under": "under", "underneath": "under", "below": "under", "beneath": "under",
    "next to": "next_to", "beside": "next_to", "besides": "next_to", "by": "next_to",
    "near": "next_to", "nearby": "next_to", "close to": "next_to", "alongside": "next_to",
    "adjacent to": "next_to", "by the side of": "next_to", "to the side of": "next_to",
    "at the side of": "next_to", "near to": "next_to", "right next to": "next_to",
    "beside of": "next_to", "closer to": "next_to", "nearer to": "next_to",
    "behind": "behind", "in back of": "behind", "at the back of": "behind",
    "in front of": "in_front_of", "at the front of": "in_front_of",
    "left of": "left_of", "to the left of": "left_of", "on the left of": "left_of",
    "on the left side of": "left_of", "to the left side of": "left_of",
    "right of": "right_of", "to the right of": "right_of", "on the right of": "right_of",
    "on the right side of": "right_of", "to the right side of": "right_of",
    "between": "between", "in between": "between", "around": "around", "round": "around",
    "against": "against", "above": "above", "over the top of": "above",
    "from": "from", "out of": "from", "off": "from", "off of": "from", "away from": "away",
    "of": "of", "with": "with", "using": "with",
}
"""Preposition phrase -> relation (longest phrase wins)."""

_REL_WORDS = {"on": "on", "in": "into", "over": "over", "to": "to", "toward": "toward",
              "under": "under", "next_to": "next to", "behind": "behind",
              "in_front_of": "in front of", "left_of": "to the left of",
              "right_of": "to the right of", "between": "between", "around": "around",
              "against": "against", "above": "above", "away": "away from"}
GOAL_RELATIONS = set(_REL_WORDS)
PLACE_RELATIONS = {"on", "over", "in", "to", "under", "next_to", "behind", "in_front_of",
                   "left_of", "right_of", "between", "against", "above"}
"""Relations that put the theme somewhere: a verbless "X <relation> Y" is a placement."""
DIRECTIONS = {"left", "right", "forward", "forwards", "backward", "backwards", "aside", "away",
              "closer", "sideways", "nearer", "further", "farther", "around"}
WHERE: dict[str, tuple[int, float]] = {
    **dict.fromkeys(("left", "leftmost"), (1, 1.0)),
    **dict.fromkeys(("right", "rightmost"), (1, -1.0)),
    **dict.fromkeys(("front", "far", "farthest", "furthest", "farther", "further"), (0, 1.0)),
    **dict.fromkeys(("back", "behind", "rear", "near", "nearest", "closest", "nearer", "closer"),
                    (0, -1.0)),
}
"""Where-words that pick one of several objects of a kind -> (axis, sign) of the one to take, in
the robot's frame as the arm's jogs use it (x away from its base, y to its left; near is near
the arm): "the left can", "the can on the right", "the one nearest to you"."""
SURFACES = {"table", "desk", "counter", "workbench", "bench", "tabletop", "surface", "floor",
            "worktop"}
"""What every object stands on: a source of no task ("from the table"), no goal a skill has."""
SHAFT_WORDS = {"shaft", "peg", "post", "spindle", "pin", "rod", "pole"}
PRONOUNS = {"it", "them", "this", "that", "these", "those", "one"}
WH = {"what", "which", "where", "how", "why", "who", "when", "whose", "whats", "whom"}
AUX_Q = {"is", "are", "was", "were", "do", "does", "did", "have", "has", "had", "should",
         "shall", "may", "might", "must", "am"}
MODALS = {"can", "could", "would", "will"}
SUBJECTS_YOU = {"you", "u", "ya"}
INFO_VERBS = {"tell", "say", "explain", "describe", "show", "list", "see", "know", "remember",
              "name", "count", "find", "help", "hear", "understand", "think", "recognise",
              "recognize", "identify", "do"}
HYPOTHETICAL = (("what", "if"), ("what", "would"), ("what", "happens"), ("what", "will", "happen"),
                ("would", "happen"), ("suppose",), ("supposing",), ("imagine",),
                ("hypothetically",), ("theoretically",), ("in", "theory"), ("pretend",),
                ("assuming",), ("assume",), ("let", "us", "say"), ("were", "you", "to"),
                ("in", "principle"), ("could", "you", "theoretically"))
POLITE_IF = (("if", "possible"), ("if", "you", "can"), ("if", "you", "could"),
             ("if", "you", "would"), ("if", "you", "do", "not", "mind"),
             ("if", "you", "please"), ("if", "that", "is", "ok"), ("if", "that", "is", "okay"),
             ("if", "you", "will"), ("if", "you", "are", "able"))
NOT_NEGATION = (("do", "not", "forget", "to"), ("never", "forget", "to"),
                ("do", "not", "hesitate", "to"), ("not", "only"), ("why", "not"),
                ("do", "not", "forget"), ("no", "problem"), ("not", "too"))
NEGATORS = {"not", "never", "no", "nothing", "neither", "nor"}
DESIRE_VERBS = {"want", "need", "require"}
"""Verbs of wanting: "I want the apple on the plate" asks for a placement; "I need you to pour
the can" asks for the pour."""
SUBJECTS = {"i", "we", "he", "she", "they", "someone", "somebody", "everyone", "there",
            "you"}
DESIRE = {"want", "wants", "need", "needs", "would", "should", "must", "can", "could", "will",
          "have", "got", "wish", "shall", "may", "might", "better", "ought", "do", "please",
          "kindly", "just", "also", "now", "then", "really", "am", "are"}
"""After a subject, the words that make the sentence a request ("I want ...", "we need ...",
"you should ...", "I am going to need ..."); any other verb makes it a statement."""
FUNCTION = {"the", "a", "an", "and", "or", "but", "then", "please", "kindly", "now", "so", "up",
            "down", "back", "out", "off", "over", "away", "it", "them", "you", "i", "me", "we",
            "us", "my", "your", "its", "to", "of", "for", "with", "from", "in", "on", "into",
            "onto", "at", "by", "is", "are", "be", "was", "were", "will", "would", "could",
            "can", "should", "do", "does", "did", "not", "just", "also", "too", "very", "there",
            "here", "this", "that", "these", "those", "some", "all", "both", "each", "again",
            "once", "first", "next", "finally", "after", "before", "carefully", "gently",
            "slowly", "quickly", "softly", "well", "ok", "okay", "thanks", "thank", "hello",
            "hi", "hey", "yes", "no", "robot", "arm", "one", "other", "another", "like",
            "want", "need", "let", "lets", "go", "get", "got", "make", "have", "has", "had",
            "am", "if", "what", "which", "where", "how", "why", "who", "when", "mind", "help",
            "able", "possible", "sure", "right", "left", "top", "side", "front", "bottom",
            "afterwards", "afterward", "later", "soon", "instead", "rather", "than", "while",
            "until", "inside", "under", "behind", "near", "beside", "between",
            "around", "above", "below", "toward", "towards", "against", "little", "bit"}
ADVERBS = {"carefully", "gently", "slowly", "quickly", "softly", "please", "now", "again",
           "just", "then", "also", "too", "very", "really", "immediately", "right", "straight",
           "properly", "neatly", "firmly", "smoothly", "safely", "back", "down", "up", "out",
           "over", "away", "afterwards", "afterward", "later", "first", "kindly", "once", "soon",
           "there", "here", "for", "me", "us", "at", "all", "completely", "fully", "well",
           "off", "in", "along", "together", "somewhere", "anywhere"}
IDIOM_NOUNS = {"lot", "lots", "ton", "tons", "bunch", "while", "little", "favour", "favor",
               "try", "minute", "sec", "look", "chance", "break", "rest", "question", "joke",
               "day", "night", "morning", "evening", "name", "problem", "pity", "shame", "idea",
               "mess", "moment", "robot", "arm", "hand"}
"""Nouns after a determiner that name no object ("thanks a lot", "have a look", "good idea")."""
SEPARATORS = {";", ".", "!", "?"}
THEN_WORDS = {"then", "afterwards", "afterward", "next", "finally", "later", "subsequently",
              "lastly", "thereafter", "after"}


# ---------------------------------------------------------------------- data
@dataclass
class ObjectRef:
    """An object phrase: text, token span, the detected labels it may mean, its relation.

    ``candidates`` empty with ``known`` True: a catalogue object not in view; ``known`` False: a
    noun the catalogue does not know. ``relation`` is the preposition's relation before it (None
    for a direct object); ``part`` is ``shaft`` when the phrase names the station's shaft.
    """

    text: str
    start: int
    end: int
    candidates: list[str]
    known: bool
    relation: str | None = None
    part: str | None = None
    negated: bool = False
    generic: bool = False
    pronoun: bool = False
    plural: bool = False
    where: str | None = None

    @property
    def label(self) -> str | None:
        """The one detected label this phrase names, or None (unknown, unseen or ambiguous)."""
        return self.candidates[0] if len(self.candidates) == 1 else None


@dataclass
class Clause:
    """One action of a command (see the module docstring)."""

    tokens: list[str]
    verb: str | None = None
    verb_class: str | None = None
    capability: str | None = None
    theme: ObjectRef | None = None
    goal: ObjectRef | None = None
    source: ObjectRef | None = None
    relation: str | None = None
    direction: str | None = None
    negated: bool = False
    objects: list[ObjectRef] = field(default_factory=list)
    extra: list[ObjectRef] = field(default_factory=list)
    themes: list[ObjectRef] = field(default_factory=list)
    pronoun: str | None = None
    copula: bool = False
    leading: str | None = None
    locator: ObjectRef | None = None

    @property
    def action(self) -> str | None:
        """``place``, ``pour``, ``insert``, ``grasp``, a capability, or None (no known verb)."""
        if self.verb_class == "other":
            return self.capability
        if self.verb_class == "pour":
            return "pour"
        if self.verb_class == "insert":
            return "insert"
        if self.verb_class in ("transfer", "grasp"):
            if self.verb_class == "transfer" and self.verb in NEEDS_GOAL and self.goal is None:
                return NEEDS_GOAL[self.verb]
            if self.goal is None and self.direction is not None:
                return f"move {self.direction}"
            if self.goal is None:
                return "place" if self.verb_class == "transfer" else "grasp"
            if self.goal is not None and self.goal.part == "shaft":
                return "insert"
            if self.verb in ("slide", "thread") and self.goal is not None and \
                    self.relation in ("on", "over") and _is_shaft(self.goal):
                return "insert"
            return "place"
        return None

    @property
    def implied(self) -> str | None:
        """The action of a clause without a verb that still says one: a thing, a spatial
        relation and a goal ("apple on the plate", "the ring on the peg please") is a placement,
        an insertion when the goal names the station's shaft. None with a verb, an unknown
        leading word ("plonk the apple on the plate" is a guess, confirmed first), a copula or
        a missing role."""
        if self.verb is not None or self.leading is not None or self.copula or \
                self.theme is None or self.goal is None or self.relation not in PLACE_RELATIONS:
            return None
        if self.relation in ("on", "over", "to") and self.goal.part == "shaft":
            return "insert"  # "ring -> shaft"
        return "place"

    def text(self) -> str:
        """The clause as a standalone command (pronouns and elided verbs filled in)."""
        return " ".join(t for t in self.tokens if t not in (",",))

    def named(self) -> list[ObjectRef]:
        """Every object phrase of the clause that is not negated."""
        return [o for o in self.objects if not o.negated]


@dataclass
class Command:
    """The whole reading of a command."""

    text: str
    tokens: list[str]
    mood: str = "command"
    clauses: list[Clause] = field(default_factory=list)
    negated: list[Clause] = field(default_factory=list)
    corrections: list[tuple[str, str]] = field(default_factory=list)
    objects: list[ObjectRef] = field(default_factory=list)

    @property
    def compound(self) -> bool:
        return len(self.clauses) > 1

    def masked(self, clause: Clause | None = None) -> str:
        """The clause (or the command) with each object phrase replaced by 'object'."""
        toks = clause.tokens if clause is not None else self.tokens
        objs = _find_spans(toks)
        out, i = [], 0
        while i < len(toks):
            if i in objs:
                out.append("object")
                i = objs[i]
            else:
                if toks[i] not in (",", ".", ";", "!", "?"):
                    out.append(toks[i])
                i += 1
        return " ".join(out)


# ---------------------------------------------------------------------- normalisation
_CONTRACTIONS = [
    (r"\b(do|does|did|is|are|was|were|have|has|had|should|would|could|must|need)n'?t\b",
     r"\1 not"),
    (r"\bwon'?t\b", "will not"), (r"\bcan'?t\b", "can not"), (r"\bcannot\b", "can not"),
    (r"\bain'?t\b", "is not"), (r"\bi'm\b", "i am"), (r"\blet's\b", "let us"),
    (r"\b(i|you|we|they)'d\b", r"\1 would"), (r"\b(i|you|we|they)'ll\b", r"\1 will"),
    (r"\b(you|we|they)'re\b", r"\1 are"), (r"\b(i|you|we|they)'ve\b", r"\1 have"),
    (r"\b(what|it|that|there|where|who|how)'s\b", r"\1 is"), (r"'s\b", ""), (r"s'\b", "s"),
    (r"\blets\b", "let us"), (r"\bwhats\b", "what is"), (r"\bim\b", "i am"),
    (r"\bdont\b", "do not"), (r"\bdoesnt\b", "does not"), (r"\bdidnt\b", "did not"),
    (r"\bcant\b", "can not"), (r"\bshouldnt\b", "should not"), (r"\bisnt\b", "is not"),
]


def _normalise(text: str) -> list[str]:
    t = text.lower().replace("\u2019", "'").replace("_", " ")
    t = re.sub(r"\s*(->|=>|\u2192)\s*", " to ", t)  # "apple -> plate"
    t = t.replace("-", " ")
    for pat, rep in _CONTRACTIONS:
        t = re.sub(pat, rep, t)
    return re.findall(r"[a-z0-9]+|[,;.!?]", t)


@lru_cache(maxsize=1)
def _english() -> frozenset[str]:
    """Whole words of the sentence model's vocabulary (words that are not typos)."""
    try:
        from core.vlm.minilm import model_dir

        words = (model_dir() / "vocab.txt").read_text(encoding="utf-8").split("\n")
    except (OSError, FileNotFoundError):
        return frozenset()
    return frozenset(w for w in words if w.isalpha())


@lru_cache(maxsize=1)
def _content_vocab() -> frozenset[str]:
    """Words worth correcting a typo to: object names, verbs, relation words."""
    words = set(VERB_CLASS) | set(OTHER_ACTIONS) | SHAFT_WORDS
    for phrases in SYNONYMS.values():
        for p in phrases:
            words.update(_normalise(p))
    words.update(GENERIC)
    for p in RELATIONS:
        words.update(p.split())
    return frozenset(w for w in words if w.isalpha() and len(w) >= 3)


def _distance(a: str, b: str, limit: int) -> int:
    """Damerau-Levenshtein distance (adjacent transpositions), capped at ``limit + 1``."""
    if abs(len(a) - len(b)) > limit:
        return limit + 1
    prev2, prev = None, list(range(len(b) + 1))
    for i in range(1, len(a) + 1):
        cur = [i] + [0] * len(b)
        for j in range(1, len(b) + 1):
            cost = a[i - 1] != b[j - 1]
            cur[j] = min(prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + cost)
            if prev2 is not None and i > 1 and j > 1 and a[i - 1] == b[j - 2] \
                    and a[i - 2] == b[j - 1]:
                cur[j] = min(cur[j], prev2[j - 2] + 1)
        prev2, prev = prev, cur
    return prev[-1]


def _correct(word: str, labels_vocab: frozenset[str]) -> str | None:
    """The vocabulary word ``word`` is a typo of, or None.

    Only words no vocabulary knows are corrected; 3-letter words only by a missing letter,
    4-letter words only by a swapped, missing or extra letter (not a substituted one: "bake" is
    not "take"), longer words by one edit, words of 8 letters or more by two. The closest
    candidate must be unique.
    """
    if len(word) < 3 or not word.isalpha():
        return None
    vocab = _content_vocab() | labels_vocab
    if len(word) == 3:  # only a missing letter: "pur" -> "pour" (not "put": a substitution)
        hits = [v for v in vocab if len(v) == 4 and v[0] == word[0] and any(
            v[:k] + v[k + 1:] == word for k in range(4))]
        return hits[0] if len(hits) == 1 else None
    limit = 1 if len(word) < 8 else 2
    best, best_d = [], limit + 1
    for v in vocab:
        if abs(len(v) - len(word)) > limit or (v[0] != word[0] and len(word) < 6 and \
                not (len(word) > 1 and v[:2] == word[1::-1])):
            continue
        d = _distance(word, v, limit)
        if len(word) == 4 and d == 1 and len(v) == 4 and sorted(v) != sorted(word):
            continue  # a substitution in a 4-letter word is as likely another word
        if d < best_d:
            best, best_d = [v], d
        elif d == best_d:
            best.append(v)
    return best[0] if len(best) == 1 and best_d <= limit else None


@lru_cache(maxsize=1)
def _joined() -> dict[str, list[str]]:
    """Multi-word object names written as one word ("crackerbox") -> their words."""
    out = {}
    for phrases in SYNONYMS.values():
        for p in phrases:
            words = _normalise(p)
            if len(words) > 1:
                out["".join(words)] = words
    return out


COMPARATIVES = {f"{base}{end}": base for base, ends in (
    ("small", ("er", "est")), ("tall", ("er", "est")), ("short", ("er", "est")),
    ("large", ("r", "st"))) for end in ends} | {"bigger": "big", "biggest": "big",
                                                "littler": "little", "littlest": "little"}
"""Size comparatives read as the adjective the object names use: "the smaller can" is the small
can when two cans are in view."""
HOMOPHONES = {"poor": "pour", "pore": "pour", "plaice": "place"}
"""Real words written for a verb they sound like; read as the verb only where a verb must stand
(:func:`_homophone`)."""
_VERB_SLOT = {"please", "kindly", "and", "then", ",", "you", "now", "first", "also", "to"}


def _homophone(toks: list[str], i: int) -> str | None:
    """The verb ``toks[i]`` was written for ("poor the spam into the box"): a homophone of a verb
    where a verb must stand (a clause's start, before a determiner), else None."""
    t = toks[i]
    if t not in HOMOPHONES or i + 1 >= len(toks) or toks[i + 1] not in DETERMINERS:
        return None
    return HOMOPHONES[t] if i == 0 or toks[i - 1] in _VERB_SLOT else None


def normalise(text: str, labels: list[str] | None = None) -> tuple[list[str],
                                                                   list[tuple[str, str]]]:
    """Lower-case tokens with contractions expanded and typos corrected; (tokens, corrections)."""
    toks = _normalise(text)
    lab = frozenset(w for lb in (labels or []) for w in _normalise(lb) if w.isalpha())
    known = _content_vocab() | lab | FUNCTION
    english = _english()
    joined = _joined()
    out, fixes = [], []
    for i, t in enumerate(toks):
        verb = _homophone(toks, i)
        if verb is not None:
            fixes.append((t, verb))
            out.append(verb)
            continue
        if t in joined and t not in known:
            out.extend(joined[t])
            continue
        if t in known or t in english or not t.isalpha():
            out.append(t)
            continue
        fix = _correct(t, lab)
        if fix is not None:
            fixes.append((t, fix))
            out.append(fix)
        else:
            out.append(t)
    return [COMPARATIVES.get(t, t) for t in out], fixes


# ---------------------------------------------------------------------- object phrases
def _lemma(word: str) -> str:
    known = VERB_CLASS.keys() | OTHER_ACTIONS.keys()
    if word in known:
        return word
    for cut, add in ((1, ""), (2, ""), (3, ""), (3, "e"), (4, ""), (2, "e"), (3, "y"), (1, "e")):
        if len(word) - cut >= 2 and word.endswith(("s", "ed", "ing", "d")):
            cand = word[: len(word) - cut] + add
            if cand in known:
                return cand
    return word


def lemma(word: str) -> str:
    """The verb form the tables know: 'moved' -> 'move', 'putting' -> 'put'."""
    return _lemma(word)


def _is_verb_at(toks: list[str], i: int) -> bool:
    """Whether ``toks[i]`` reads as a verb (known lemma, not after a determiner or 'to be')."""
    lem = _lemma(toks[i])
    if lem not in VERB_CLASS and lem not in OTHER_ACTIONS:
        return False
    prev = toks[i - 1] if i > 0 else ""
    if prev in DETERMINERS or prev in ("its", "their", "of"):
        return False
    nxt = toks[i + 1] if i + 1 < len(toks) else ""
    if lem in ("close", "turn", "pass", "point", "line", "position", "rest", "next", "set") and \
            nxt in ("to", "by", "of") and lem != "set":
        return False
    return toks[i] not in ("post", "top", "left", "right")


@lru_cache(maxsize=64)
def _table(labels: tuple[str, ...]):
    return _phrase_table(list(labels))


def _modal_can(toks: list[str], i: int) -> bool:
    nxt = toks[i + 1] if i + 1 < len(toks) else ""
    prev = toks[i - 1] if i > 0 else ""
    return (i == 0 or nxt in ("you", "i", "we", "u", "it", "not", "he", "she", "they")
            or prev in ("you", "i", "we", "u", "it", "they", "he", "she")
            or _lemma(nxt) in VERB_CLASS or nxt in ("please", "also", "be"))


def _objects(toks: list[str], labels: list[str]) -> list[ObjectRef]:
    """Object phrases of the catalogue (synonyms, generic nouns, instances) and unknown nouns."""
    table = _table(tuple(labels))
    out: list[ObjectRef] = []
    used = [False] * len(toks)
    i = 0
    while i < len(toks):
        hit = None
        plural = False
        for phrase, bases, specific in table:
            n = len(phrase)
            window = tuple(toks[i:i + n])
            if window == phrase:
                if phrase in (("can",), ("tin",)) and _modal_can(toks, i):
                    continue
                if phrase == ("post",) and i > 0 and toks[i - 1] not in DETERMINERS \
                        and not used[i - 1]:
                    continue  # "post" a noun after "the" or a name ("the station post")
                hit = (n, bases, phrase, specific)
                break
            if len(window) == n and window[:-1] == phrase[:-1] and \
                    window[-1] in (phrase[-1] + "s", phrase[-1] + "es"):
                hit, plural = (n, bases, phrase, specific), True  # "the apples"
                break
        if hit is None:
            i += 1
            continue
        n, bases, phrase, specific = hit
        cands = _candidates(bases, labels, phrase)
        start = i
        if i > 0 and toks[i - 1] in ("second", "2nd", "other") and len(cands) > 1:
            cands = [c for c in cands if c.endswith("_2")] or cands
            start = i - 1
        elif i > 0 and toks[i - 1] in ("third", "3rd") and len(cands) > 2:
            cands = [c for c in cands if c.endswith("_3")] or cands
            start = i - 1
        elif i > 0 and toks[i - 1] in ("first", "1st") and len(cands) > 1:
            cands = [c for c in cands if not c.rsplit("_", 1)[-1].isdigit()]
            start = i - 1
        if i + n < len(toks) and toks[i + n].isdigit() and len(bases) == 1:
            base = next(iter(bases))
            suffixed = f"{base}_{toks[i + n]}"
            if suffixed in labels or toks[i + n] == "1":
                cands = [suffixed] if suffixed in labels else [lb for lb in labels if lb == base]
                n += 1
        part = "shaft" if set(phrase) & SHAFT_WORDS else None
        out.append(ObjectRef(" ".join(toks[start:i + n]), start, i + n, cands, True,
                             part=part, generic=not specific, plural=plural))
        for k in range(start, i + n):
            used[k] = True
        i += n
    _unknown_nouns(toks, used, out)
    out.sort(key=lambda o: o.start)
    return _merge_parts(toks, out)


def _unknown_nouns(toks: list[str], used: list[bool], out: list[ObjectRef]) -> None:
    """'the banana': a determiner followed by words that name no known object."""
    for i, t in enumerate(toks[:-1]):
        if t not in DETERMINERS or used[i + 1]:
            continue
        j, words = i + 1, []
        while j < len(toks) and not used[j] and len(words) < 3:
            w = toks[j]
            if not w.isalnum() or w in RELATIONS or (w in FUNCTION and w not in ("top", "side")) \
                    or w in ADVERBS:
                break
            words.append(w)
            j += 1
        if j < len(toks) and used[j]:
            continue  # an adjective before a known object ("the red apple")
        if not words or any(w in NON_OBJECTS or w in IDIOM_NOUNS for w in words):
            continue
        if _lemma(words[0]) in VERB_CLASS or _lemma(words[0]) in OTHER_ACTIONS:
            continue
        out.append(ObjectRef(" ".join(words), i + 1, j, [], False))
        for k in range(i + 1, j):
            used[k] = True


def _merge_parts(toks: list[str], objs: list[ObjectRef]) -> list[ObjectRef]:
    """'the shaft of the station', 'the station shaft': one phrase naming the station's shaft;
    'the spam tin': a specific name before a generic noun it narrows, one phrase."""
    out: list[ObjectRef] = []
    for o in objs:
        if out:
            prev = out[-1]
            if prev.end == o.start and o.generic and not prev.generic and prev.known:
                out[-1] = ObjectRef(" ".join(toks[prev.start:o.end]), prev.start, o.end,
                                    prev.candidates, True, part=prev.part)
                continue
            gap = toks[prev.end:o.start]
            same = prev.candidates == o.candidates and prev.known and o.known
            if same and (gap in ([], ["of"], ["of", "the"], ["on"], ["on", "the"])) and \
                    (prev.part or o.part):
                out[-1] = ObjectRef(" ".join(toks[prev.start:o.end]), prev.start, o.end,
                                    prev.candidates, True, part="shaft")
                continue
        out.append(o)
    return out


def _find_spans(toks: list[str]) -> dict[int, int]:
    """Start -> end of the object phrases in ``toks`` (catalogue phrases, for masking)."""
    return {o.start: o.end for o in _objects(toks, [])}


def _is_shaft(o: ObjectRef) -> bool:
    from core.objects import has_affordance

    return o.part == "shaft" or any(has_affordance(c, "shaft") for c in o.candidates)


def relation_words(relation: str | None) -> str:
    """A relation as English ("next_to" -> "next to")."""
    return _REL_WORDS.get(relation or "", relation or "")


# ---------------------------------------------------------------------- relations
_REL_PHRASES = {tuple(k.split()) for k in RELATIONS} - {("of",), ("with",), ("using",),
                                                         ("from",), ("to",)}
_REL_TABLE = sorted(((tuple(k.split()), v) for k, v in RELATIONS.items()), key=lambda t: -len(t[0]))


def _relation_before(toks: list[str], lo: int, hi: int) -> tuple[str | None, bool, int]:
    """(relation, negated, start) of the preposition phrase closest before ``hi`` in
    ``toks[lo:hi]``; a negator ("not", "instead of", "rather than") there negates the phrase."""
    rel, at, i = None, hi, lo
    while i < hi:
        for phrase, r in _REL_TABLE:
            n = len(phrase)
            if i + n <= hi and tuple(toks[i:i + n]) == phrase:
                rel, at = r, i
                i += n - 1
                break
        i += 1
    window = toks[lo:hi]
    neg = any(w in ("not", "never", "except", "excluding") for w in window) or any(
        _has(window, p) for p in (("instead", "of"), ("rather", "than"), ("other", "than"),
                                  ("anywhere", "but"), ("anything", "but"), ("apart", "from"),
                                  ("away", "from", "the", "top")))
    return rel, neg, at


def _has(seq: list[str], sub: tuple[str, ...]) -> bool:
    n = len(sub)
    return any(tuple(seq[i:i + n]) == sub for i in range(len(seq) - n + 1))


# ---------------------------------------------------------------------- mood
def _strip_polite(toks: list[str]) -> list[str]:
    out = list(toks)
    for pat in POLITE_IF:
        n = len(pat)
        for i in range(len(out) - n + 1):
            if tuple(out[i:i + n]) == pat:
                del out[i:i + n]
                break
    while out and out[0] in ("please", "kindly", "ok", "okay", "so", "now", "alright", "right",
                             "robot", "arm", "hey", ",", "and", "well", "oh", "um", "uh"):
        if out[0] == "hey" and (len(out) == 1 or out[1] not in ("robot", "arm", ",")):
            break
        out.pop(0)
    return out


def _mood(toks: list[str]) -> str:
    t = _strip_polite(toks)
    if not t:
        return "command"
    for pat in HYPOTHETICAL:
        if _has(t, pat):
            return "hypothetical"
    if "if" in t:
        return "hypothetical"
    first = t[0]
    nxt = t[1] if len(t) > 1 else ""
    rest = t[2:]
    if first in WH:
        if first == "how" and nxt == "about":
            return "command" if any(_lemma(w) in VERB_CLASS for w in rest) else "question"
        return "question"
    if first in MODALS and nxt in SUBJECTS_YOU:
        r = [w for w in rest if w not in ("please", "kindly", "just", "now", "also")]
        if r[:1] == ["not"]:
            return "question"
        if r[:1] and r[0] in INFO_VERBS:
            return "question"
        if r[:2] == ["be", "able"] or r[:1] == ["mind"]:
            return "command"
        return "command" if any(_lemma(w) in VERB_CLASS or _lemma(w) in OTHER_ACTIONS
                                for w in r[:3]) else "question"
    if first in MODALS and nxt in ("i", "we", "it", "the", "a", "this", "that"):
        return "question"
    if first in AUX_Q:
        if first == "do" and nxt in ("not", "never"):
            return "command"
        if first in ("do", "does") and nxt in ("you", "u") and rest[:1] == ["mind"]:
            return "command"
        return "question"
    if toks and toks[-1] == "?" and not any(_lemma(w) in VERB_CLASS or _lemma(w) in
                                            OTHER_ACTIONS for w in t):
        return "question"
    if first in SUBJECTS and nxt not in DESIRE and not (first == "you" and nxt in VERB_CLASS):
        return "statement"  # "I love the apple on the plate", "someone left it there"
    return "command"


# ---------------------------------------------------------------------- clauses
def _split(toks: list[str], objs: list[ObjectRef]) -> list[tuple[int, int, bool]]:
    """Clause spans ``(start, end, earlier)`` in textual order; ``earlier`` marks a clause that
    happens before the one preceding it in the text ("X after Y-ing", "before Y, X").

    Boundaries: sentence punctuation, 'then' (with its 'and' / comma), 'after that',
    'afterwards' / 'next' / 'finally' before a verb, 'and' or a comma followed by a verb,
    'before' / 'after' followed by a verb.
    """
    inside = set()
    for o in objs:
        inside.update(range(o.start, o.end))
    n = len(toks)

    def verb_ahead(k: int) -> bool:
        while k < n and toks[k] in ("then", "also", "please", "you", "just", "now", "next",
                                    "finally", ",", "carefully", "gently", "i", "want", "to",
                                    "can", "could", "would", "will", "should", "do", "not",
                                    "never", "kindly", "go", "and"):
            k += 1
        return k < n and k not in inside and _is_verb_at(toks, k)

    cuts: list[tuple[int, int, str]] = []  # (cut start, clause resumes at, cue word)
    i = 0
    while i < n:
        t = toks[i]
        if t in SEPARATORS and i < n - 1:
            cuts.append((i, i + 1, t))
        elif t == "then" or (t == "after" and i + 1 < n and toks[i + 1] == "that") or \
                (t in ("afterwards", "afterward", "finally", "subsequently", "lastly",
                       "thereafter", "next") and verb_ahead(i + 1)
                 and (i + 1 >= n or toks[i + 1] != "to")):
            a = i
            while a > 0 and toks[a - 1] in ("and", ","):
                a -= 1
            b = i + (2 if t == "after" else 1)
            while b < n and toks[b] == ",":
                b += 1
            cuts.append((a, b, "then"))
            i = b
            continue
        elif (t in ("and", ",") and i + 1 < n and verb_ahead(i + 1)) or \
                (t in ("before", "after") and i > 0 and verb_ahead(i + 1)):
            cuts.append((i, i + 1, t))
        i += 1
    spans, start, cue = [], 0, ""
    lead = next((w for w in toks if w not in ("please", "kindly", ",")), "")
    for a, b, word in cuts:
        if a > start:
            spans.append((start, a, cue))
        start, cue = b, word
    if start < n:
        spans.append((start, n, cue))
    out = []
    for k, (a, b, word) in enumerate(spans):
        if not any(tok.isalnum() for tok in toks[a:b]):
            continue
        earlier = word == "after" or (k == 1 and lead == "before")
        out.append((a, b, earlier))
    return out


def _clause(toks: list[str], objs: list[ObjectRef]) -> Clause:
    """Read one clause: verb, negation, object roles, relation (``objs`` are its phrases, spans
    relative to ``toks``)."""
    c = Clause(tokens=list(toks), objects=list(objs))
    inside = set()
    for o in objs:
        inside.update(range(o.start, o.end))
    v_at = None
    for i, _t in enumerate(toks):
        if i not in inside and _is_verb_at(toks, i):
            v_at = i
            break
    # the first word of an imperative that no table knows ("juggle the apple")
    body = [w for w in toks if w not in ("please", "kindly", ",")]
    if v_at is None and body and body[0] not in FUNCTION and body[0] not in DETERMINERS and \
            body[0].isalpha() and 0 not in inside and body[0] not in WH | AUX_Q | MODALS:
        c.leading = body[0]
    if v_at is not None and _lemma(toks[v_at]) in DESIRE_VERBS:
        # "I need you to pour ...": the wanted action is the verb
        later = next((i for i in range(v_at + 1, len(toks)) if i not in inside
                      and _is_verb_at(toks, i) and _lemma(toks[i]) not in DESIRE_VERBS), None)
        if later is not None:
            v_at = later
    if v_at is not None:
        c.verb = _lemma(toks[v_at])
        if c.verb in VERB_CLASS:
            c.verb_class = VERB_CLASS[c.verb]
        else:
            c.verb_class, c.capability = "other", OTHER_ACTIONS[c.verb]
        nxt = toks[v_at + 1] if v_at + 1 < len(toks) else ""
        if c.verb == "put" and nxt == "together":
            c.verb_class, c.capability = "other", "assemble"
        if c.verb in ("turn", "flip", "roll") and nxt in ("over", "around", "upside"):
            c.verb_class, c.capability = "other", "rotate"
        pre = toks[:v_at]
        neg = [w for w in pre if w in NEGATORS]
        if neg and not any(_has(toks, p) for p in NOT_NEGATION):
            c.negated = True
    if c.verb_class == "transfer" and any(w in ("contents", "content") for w in toks):
        c.verb_class = "pour"  # "transfer the contents of the tin into the can"
    if v_at is None:  # "please don't touch the apple": a negated verb the tables do not know
        body = [w for w in toks if w not in ("please", "kindly", ",")]
        if (body[:2] == ["do", "not"] or body[:1] == ["never"]) and \
                not any(_has(toks, p) for p in NOT_NEGATION):
            c.negated = True
    c.copula = v_at is None and any(w in ("is", "are", "was", "were", "sits", "lies")
                                    for w in toks)
    anchor = v_at + 1 if v_at is not None else 0
    for o in objs:
        lo = anchor
        rel, neg, _ = _relation_before(toks, lo, o.start)
        o.relation, o.negated = rel, neg or o.negated
        anchor = o.end
    # "take the apple off the table": the table holds every object, no role in the task
    c.objects = [o for o in c.objects if not (o.relation == "from" and not o.candidates
                                              and o.text in SURFACES)]
    said = _where(toks, objs)
    tail = toks[objs[-1].end:] if objs else toks[(v_at or 0) + 1:]
    for w in tail:
        if w in DIRECTIONS:
            c.direction = w
            break
    if c.direction is None and v_at is not None and objs:
        for i in range(v_at + 1, objs[0].start):
            if toks[i] in ("left", "right", "aside", "away", "sideways", "forward",
                           "backward") and i not in said:
                c.direction = toks[i]
    pron = [t for i, t in enumerate(toks) if t in PRONOUNS and i not in inside
            and not (t == "that" and i + 1 < len(toks) and toks[i + 1] in ("is", "was"))
            and not (t == "one" and i > 0 and toks[i - 1] not in ("this", "that", "the"))]
    c.pronoun = pron[0] if pron else None
    _roles(c)
    return c


LIGHT_ADJECTIVES = {"quick", "little", "gentle", "good", "small", "careful", "slow", "short",
                    "light", "firm", "bit", "of"}
"""Words between "a" and the action noun of "give the box a quick pour"."""


def _light_verbs(toks: list[str]) -> list[str]:
    """"give the box a quick pour into the can" -> "pour the box into the can": the action a
    light verb's noun names, when it is an action's verb given to an object ("give me the apple"
    and "give me a hand" stay)."""
    out = list(toks)
    for i in range(len(toks)):
        if i >= len(out) or _lemma(out[i]) != "give":
            continue
        for k in range(i + 1, len(out)):
            if out[k] in (",", "and", "then"):
                break
            if out[k] not in ("a", "an"):
                continue
            j = k + 1
            while j < len(out) and out[j] in LIGHT_ADJECTIVES:
                j += 1
            given = [w for w in out[i + 1:k] if w not in ("me", "us", "you")]
            if given and j < len(out) and out[j] != "hand" and \
                    (_lemma(out[j]) in VERB_CLASS or _lemma(out[j]) in OTHER_ACTIONS):
                out = out[:i] + [out[j]] + out[i + 1:k] + out[j + 1:]
            break
    return out


def _where(toks: list[str], objs: list[ObjectRef]) -> set[int]:
    """Set each phrase's where-word (:data:`WHERE`): "the left can", "the far can", or "the can
    on the right" / "in front" / "nearest to you" before another phrase of the clause ("pour
    the can on the right into the box"; at the end, "put the apple on the left" is a
    direction). Returns the token indices the where-words take."""
    taken: set[int] = set()
    for k, o in enumerate(objs):
        i = o.start - 1
        if i >= 0 and toks[i] in WHERE and (i == 0 or toks[i - 1] in DETERMINERS):
            o.where = toks[i]
            taken.add(i)
            continue
        if k + 1 >= len(objs):
            continue
        seg, skip = toks[o.end:objs[k + 1].start], 0
        while skip < len(seg) and seg[skip] in ("that", "which", "is", "are", "standing",
                                                "sitting"):
            skip += 1
        word, n = _trailing_where(seg[skip:])
        if word is not None:
            o.where = word
            taken.update(range(o.end, o.end + skip + n))
    return taken


def _trailing_where(seg: list[str]) -> tuple[str | None, int]:
    """(where-word, tokens taken) of "on the left", "in front", "at the back", "nearest to
    you" opening ``seg`` (not "on the left of ...": a relation), else (None, 0)."""
    def free(n: int) -> bool:
        return seg[n:n + 1] != ["of"]

    if len(seg) >= 3 and seg[0] in ("on", "at", "to") and seg[1] == "the" and \
            seg[2] in ("left", "right", "back", "front", "far", "rear") and free(3):
        return seg[2], 3
    if seg[:2] == ["in", "front"] and free(2):
        return "front", 2
    if seg[:1] and seg[0] in ("nearest", "closest", "farthest", "furthest", "leftmost",
                              "rightmost"):
        n = 3 if seg[1:3] in (["to", "you"], ["to", "me"], ["to", "us"]) else 1
        return seg[0], n
    return None, 0


def _roles(c: Clause) -> None:
    """Theme, goal and source of a clause from the relations of its phrases and its verb."""
    live = [o for o in c.objects if not o.negated]
    direct = [o for o in live if o.relation is None]
    goals = [o for o in live if o.relation in GOAL_RELATIONS]
    sources = [o for o in live if o.relation in ("from",)]
    withs = [o for o in live if o.relation in ("with", "of")]
    if c.verb == "fill" or c.verb == "refill":
        # "fill the box with the spam": the direct object receives
        if direct:
            g = direct[0]
            g.relation = "in"
            goals.insert(0, g)
            direct = direct[1:]
        direct = withs + sources + direct
        sources, withs = [], []
    elif c.verb_class in ("pour", "grasp", "transfer", "insert"):
        if not direct and withs:
            direct = withs[:1]  # "the contents of the spam can"
            withs = withs[1:]
        if c.verb_class == "pour" and not direct and sources:
            direct, sources = sources[:1], sources[1:]
    elif c.verb_class is None and not direct and withs:
        direct, withs = withs[:1], withs[1:]
    if c.verb_class in ("pour", "transfer", "insert") and direct and len(goals) > 1:
        # "pour the can beside the plate into the box": the phrase right after the theme says
        # where the theme stands; the goal is the destination after it
        first = goals[0]
        between = [t for t in c.tokens[direct[0].end:first.start] if t not in DETERMINERS]
        later = [g.relation in SUPPORTS for g in goals[1:]]
        locates = any(later) and (first.relation not in SUPPORTS or all(later))
        if _relation_only(between) and locates:  # not "on the plate next to the box"
            c.locator = first
            goals = goals[1:]
    c.themes = direct
    c.theme = direct[0] if direct else None
    c.goal = goals[0] if goals else None
    c.relation = c.goal.relation if c.goal is not None else None
    c.source = sources[0] if sources else None
    used = {id(o) for o in (c.theme, c.goal, c.source, c.locator) if o is not None}
    c.extra = [o for o in live if id(o) not in used and o not in direct[1:]]
    c.extra += [o for o in withs if id(o) not in used and o not in c.extra]


SUPPORTS = {"on", "in", "over"}
"""Relations that name a destination outright: "put the apple on the plate next to the box"
goes on the plate (the box only says where the plate is)."""


def _relation_only(words: list[str]) -> bool:
    """Whether ``words`` are one relation phrase ("next to", "beside", "that is by")."""
    while words and words[0] in ("that", "which", "is", "are", "sits", "stands", "standing",
                                 "sitting", "lying"):
        words = words[1:]
    return tuple(words) in _REL_PHRASES


def _offset(objs: list[ObjectRef], a: int, b: int) -> list[ObjectRef]:
    out = []
    for o in objs:
        if o.start >= a and o.end <= b:
            out.append(ObjectRef(o.text, o.start - a, o.end - a, list(o.candidates), o.known,
                                 o.relation, o.part, o.negated, o.generic, o.pronoun,
                                 o.plural))
    return out


def _ref_tokens(o: ObjectRef) -> list[str]:
    return ["the", *o.text.split()] if o.text.split()[0] not in DETERMINERS else o.text.split()


def _replace_pronoun(c: Clause, ante: ObjectRef, labels: list[str]) -> Clause:
    """The clause with its pronoun replaced by the antecedent's phrase, re-read."""
    toks = list(c.tokens)
    for i, t in enumerate(toks):
        if t == c.pronoun:
            j = i + 1 if t in ("this", "that") and i + 1 < len(toks) and toks[i + 1] == "one" \
                else i
            new = toks[:i] + _ref_tokens(ante) + toks[j + 1:]
            return _read(new, labels)
    return c


def _goal_pronoun(c: Clause) -> bool:
    """Whether the clause's pronoun follows a goal preposition ("in it", "on top of it")."""
    toks = c.tokens
    for i, t in enumerate(toks):
        if t == c.pronoun and i > 0:
            rel, _, _ = _relation_before(toks, max(0, i - 4), i)
            return rel in GOAL_RELATIONS
    return False


def _read(toks: list[str], labels: list[str]) -> Clause:
    return _clause(toks, _objects(toks, labels))


def _expand(c: Clause, labels: list[str]) -> list[Clause]:
    """Split coordinated themes ("put the apple and the ring in the box") and elliptical clauses
    ("put the apple on the plate and the ring in the box") into one clause each."""
    if c.verb_class not in ("transfer", "grasp", "pour", "insert") or c.verb is None:
        return [c]
    toks = c.tokens
    v_at = next(i for i, t in enumerate(toks) if _lemma(t) == c.verb and _is_verb_at(toks, i))
    verb_toks = toks[:v_at + 1]
    # elliptical: "... on the plate and the ring in the box"
    live = [o for o in c.objects if not o.negated]
    for k, o in enumerate(live):
        if k == 0 or o.relation is not None:
            continue
        prev = live[k - 1]
        between = toks[prev.end:o.start]
        if prev.relation in GOAL_RELATIONS and between[:1] in (["and"], [","]) and \
                any(q.relation in GOAL_RELATIONS for q in live[k + 1:]):
            at = o.start
            while at > prev.end and toks[at - 1] in DETERMINERS:
                at -= 1
            left = _read(toks[:prev.end], labels)
            right = _read(verb_toks + toks[at:], labels)
            return [*_expand(left, labels), *_expand(right, labels)]
    # coordinated themes sharing one goal
    # "put the apples on the plate": one clause per apple in view
    if c.theme is not None and c.theme.plural and len(c.theme.candidates) > 1 and \
            len(c.themes) == 1:
        t = c.theme
        head = toks[:t.start]
        if head and head[-1] in ("both", "all"):
            head = head[:-1]
        def name(lb: str) -> list[str]:  # "apple" is ambiguous among apples; "first apple" not
            words = lb.replace("_", " ").split()
            return words if words[-1].isdigit() else ["first", *words]

        return [_read(head + name(lb) + toks[t.end:], labels) for lb in t.candidates]

    def joined(a: ObjectRef, b: ObjectRef) -> bool:
        gap = [t for t in toks[a.end:b.start] if t not in DETERMINERS]
        return gap in (["and"], [","], [",", "and"], ["as", "well", "as"])

    if len(c.themes) > 1 and all(joined(a, b) for a, b in zip(c.themes, c.themes[1:],
                                                                strict=False)):
        first, last = c.themes[0], c.themes[-1]
        head, tail = toks[:first.start], toks[last.end:]
        return [_read(head + toks[t.start:t.end] + tail, labels) for t in c.themes]
    return [c]


def _verb_index(c: Clause) -> int | None:
    return next((i for i, t in enumerate(c.tokens) if _lemma(t) == c.verb
                 and _is_verb_at(c.tokens, i)), None)


def _with_theme(c: Clause, theme: ObjectRef, labels: list[str]) -> Clause:
    v = _verb_index(c)
    at = 0 if v is None else v + 1
    while at < len(c.tokens) and c.tokens[at] in ("up", "down", "out", "back"):
        at += 1
    return _read(c.tokens[:at] + _ref_tokens(theme) + c.tokens[at:], labels)


REPAIRS = (("no",), ("sorry",), ("i", "mean"), ("actually",), ("rather",), ("or", "rather"),
           ("no", "wait"), ("wait",), ("oops",))
"""Words that take back the object phrase just said: "put the apple on the box, no, the plate"."""


def _repaired(toks: list[str], labels: list[str]) -> list[str]:
    """The command with a spoken repair applied: "on the box, no, the plate" -> "on the plate",
    "the apple, sorry, the banana on the plate" -> "the banana on the plate". A repair is a
    comma, one of :data:`REPAIRS` (optionally a comma) and an object phrase naming something
    else, right after another object phrase; the later phrase replaces the earlier one."""
    objs = _objects(toks, labels)
    for k, (prev, new) in enumerate(pairwise(objs)):
        gap = [t for t in toks[prev.end:new.start] if t not in DETERMINERS]
        if not gap or gap[0] != "," or prev.candidates == new.candidates:
            continue
        rel, _, at = _relation_before(toks, prev.end, new.start)
        if rel is None:
            said = tuple(t for t in gap if t != ",")
            fixed = toks[:prev.start] + toks[new.start:new.end]
        else:  # "on the box, no wait, on the plate": the relation said again
            said = tuple(t for t in toks[prev.end:at] if t not in (",", *DETERMINERS))
            was_rel, _, was = _relation_before(toks, objs[k - 1].end if k else 0, prev.start)
            if was_rel is None:
                continue  # "the apple, no wait, on the plate": no phrase taken back
            fixed = toks[:was] + toks[at:new.end]
        if said in REPAIRS:
            return _repaired(fixed + toks[new.end:], labels)
    return toks


def parse(command: str, labels: list[str]) -> Command:
    """Read ``command`` against the detected ``labels`` (see the module docstring).

    Returns
    -------
    Command
        Mood, the clauses to act on in execution order (negated clauses apart), the
        corrections applied to typos, and every object phrase of the command.
    """
    toks, fixes = normalise(command, labels)
    toks = _repaired(_light_verbs(toks), labels)
    cmd = Command(text=command, tokens=toks, corrections=fixes, mood=_mood(toks))
    objs = _objects(toks, labels)
    cmd.objects = objs
    clauses: list[Clause] = []
    for a, b, earlier in _split(toks, objs):
        while a < b and toks[a] in ("and", ",", "first", "firstly", "please", "also", "then",
                                    "after", "before", "once", "kindly", "but", "instead"):
            a += 1
        if a >= b:
            continue
        c = _clause(toks[a:b], _offset(objs, a, b))
        if earlier and clauses:
            clauses.insert(len(clauses) - 1, c)
        else:
            clauses.append(c)
    # greetings and fillers around a command are no steps ("hello! could you ...")
    if len(clauses) > 1:
        content = [c for c in clauses if c.verb is not None or c.objects or c.leading is not None
                   or c.copula]
        clauses = content or clauses[:1]
    # a verb-less clause after a verb inherits it ("... and the ring in the box")
    flat: list[Clause] = []
    for c in clauses:
        if c.verb is None and flat and flat[-1].verb is not None and c.objects and \
                not c.copula and c.leading is None:
            prev = flat[-1]
            v = _verb_index(prev)
            c = _read(prev.tokens[:(v or 0) + 1] + c.tokens, labels)
        flat.extend(_expand(c, labels))
    seen: list[Clause] = []
    for c in flat:
        last = seen[-1] if seen else None
        ante = (last.theme or last.goal) if last is not None else None
        if c.pronoun and ante is not None and c.theme is None:
            c = _replace_pronoun(c, ante, labels)
        elif c.pronoun and last is not None and c.goal is None and _goal_pronoun(c):
            # "open the box and then put the apple in it": the target is an earlier object
            prior = [o for o in (last.theme, last.goal) if o is not None and o.candidates and
                     (c.theme is None or o.candidates != c.theme.candidates)]
            if prior:
                c = _replace_pronoun(c, prior[0], labels)
        elif c.theme is None and c.verb_class in ("transfer", "pour", "insert") and \
                last is not None and last.verb_class == "grasp" and last.theme is not None:
            c = _with_theme(c, last.theme, labels)  # "grab the apple and drop onto the plate"
        if "there" in c.tokens and c.goal is None and last is not None and \
                last.goal is not None:
            c = _read([t for t in c.tokens if t != "there"]
                      + [relation_words(last.relation) or "on"] + _ref_tokens(last.goal),
                      labels)
        seen.append(c)
    for c in seen:
        prev = cmd.clauses[-1] if cmd.clauses else None
        if c.negated:
            cmd.negated.append(c)
            continue
        # "pick up the spam and pour it into the box": one action
        if prev is not None and prev.verb_class == "grasp" and prev.goal is None and \
                prev.direction is None and c.verb_class in ("transfer", "pour", "insert") and \
                c.theme is not None and prev.theme is not None and \
                c.theme.candidates == prev.theme.candidates and \
                c.theme.text == prev.theme.text:
            cmd.clauses.pop()
            if prev.source is not None and c.source is None:
                c.source = prev.source
        if prev is not None and _same_step(prev, c):
            continue  # "put it on the plate and leave it there"
        cmd.clauses.append(c)
    if cmd.mood == "command" and len(cmd.clauses) == 1 and cmd.clauses[0].copula and \
            not cmd.negated and not any(w in cmd.tokens for w in
                                        ("should", "must", "needs", "need", "want", "belongs",
                                         "goes", "go", "like", "wish", "please")):
        cmd.mood = "statement"
    return cmd


def _same_step(a: Clause, b: Clause) -> bool:
    """Whether ``b`` repeats ``a`` (same action on the same objects)."""
    def key(c: Clause):
        return (c.action, tuple(c.theme.candidates) if c.theme else None,
                tuple(c.goal.candidates) if c.goal else None, c.relation)
    return key(a) == key(b) and a.theme is not None
