"""Lexical grounding of commands: object mentions to detected labels, verbs to skill phases.

Pure string processing, no model: the embedded reasoner uses it for what words settle exactly
(which object "the spam" is, whether "the can" is ambiguous, that "pour" means a pour phase), and
its sentence embeddings for what words do not (paraphrases, unlisted verbs, small talk).
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

from core.objects import OBJECTS, base_label

__all__ = [
    "ACTION_WORDS",
    "PHASE_VERBS",
    "SYNONYMS",
    "Mention",
    "Parse",
    "parse_command",
]

SYNONYMS: dict[str, tuple[str, ...]] = {
    "apple": ("apple", "fruit", "red apple", "red fruit", "red ball"),
    "plate": ("plate", "dish", "saucer", "platter", "white plate"),
    "potted_meat_can": ("potted meat can", "potted meat", "meat can", "spam", "spam can",
                        "tin of meat", "meat tin", "blue can", "small can", "blue tin",
                        "short can", "little can", "small tin", "short tin"),
    "cracker_box": ("cracker box", "crackers", "cracker", "box of crackers", "cheez it box",
                    "cheezit box", "yellow box", "cereal box", "big box", "tall box"),
    "master_chef_can": ("master chef can", "master chef", "masterchef can", "chef can",
                        "coffee can", "coffee tin", "coffee", "big can", "large can", "teal can",
                        "cylinder can", "tall can", "big tin", "large tin", "tall tin"),
    "bearing_ring": ("bearing ring", "bearing", "ring", "metal ring", "washer"),
    "ring_box": ("ring box", "purple box", "small box", "tray", "bin"),
    "measurement_station": ("measurement station", "measuring station", "station", "shaft",
                            "peg", "post", "spindle", "pin", "rod", "pole", "test station",
                            "green station"),
}
"""Base label -> phrases naming it (lower case)."""

GENERIC: dict[str, tuple[str, ...]] = {
    "box": ("cracker_box", "ring_box"),
    "can": ("potted_meat_can", "master_chef_can"),
    "tin": ("potted_meat_can", "master_chef_can"),
    "container": ("potted_meat_can", "master_chef_can", "cracker_box", "ring_box"),
}
"""Generic nouns -> the base labels they may refer to (ambiguous when several are in view)."""

PHASE_VERBS: dict[str, str] = {
    **dict.fromkeys(("pick", "grab", "lift", "take", "get", "fetch", "grasp", "seize",
                     "collect", "retrieve", "snatch"), "grasp"),
    **dict.fromkeys(("place", "put", "set", "drop", "lay", "deposit", "leave", "move",
                     "transfer", "bring", "carry", "relocate", "shift", "deliver", "position",
                     "store", "rest", "return"), "place"),
    **dict.fromkeys(("pour", "empty", "tip", "decant", "dump", "fill", "spill", "tilt",
                     "refill", "transfuse"), "pour"),
    **dict.fromkeys(("insert", "mount", "fit", "thread", "slot", "seat", "install", "plug",
                     "sleeve"), "insert"),
}
"""Verb -> skill phase."""

ACTION_WORDS: dict[str, str] = {
    **dict.fromkeys(("stack", "pile", "heap"), "stack"),
    **dict.fromkeys(("wipe", "clean", "scrub", "wash", "polish", "dust"), "wipe"),
    **dict.fromkeys(("open", "uncap", "unlock"), "open"),
    **dict.fromkeys(("close", "shut", "seal", "cap"), "close"),
    **dict.fromkeys(("screw", "unscrew", "twist", "tighten", "loosen"), "screw"),
    **dict.fromkeys(("push", "shove", "nudge", "poke", "press"), "push"),
    **dict.fromkeys(("pull", "drag", "tug"), "pull"),
    **dict.fromkeys(("cut", "slice", "chop", "peel"), "cut"),
    **dict.fromkeys(("throw", "toss", "fling", "hurl", "launch"), "throw"),
    **dict.fromkeys(("shake", "wiggle", "jiggle"), "shake"),
    **dict.fromkeys(("stir", "mix", "whisk"), "stir"),
    **dict.fromkeys(("rotate", "turn", "spin", "flip", "roll", "swivel"), "rotate"),
    **dict.fromkeys(("fold",), "fold"),
    **dict.fromkeys(("squeeze", "crush", "squash"), "squeeze"),
    **dict.fromkeys(("hand", "give", "pass"), "hand over"),
    **dict.fromkeys(("hang", "hook"), "hang"),
    **dict.fromkeys(("wave", "point", "draw", "write", "paint"), "gesture"),
    **dict.fromkeys(("hit", "hammer", "knock", "kick", "smash", "tap"), "strike"),
    **dict.fromkeys(("sort", "arrange", "organize", "organise", "align", "line"), "sort"),
    **dict.fromkeys(("weigh", "measure", "inspect", "scan"), "measure"),
}
"""Verbs of actions the seed skills cannot do -> the capability name reported as missing."""

TARGET_PREPS = ("onto", "into", "on", "in", "inside", "to", "over", "atop", "toward", "towards",
                "on top of", "in to", "on to", "above", "onto the top of", "beside", "near",
                "by", "behind", "under", "underneath", "below", "against", "at", "next to")
SOURCE_PREPS = ("from", "of", "out of", "with")
DETERMINERS = ("the", "a", "an", "this", "that", "my", "your", "its", "some", "those", "these",
               "our", "his", "her")
NON_OBJECTS = {"contents", "content", "stuff", "top", "side", "left", "right", "middle", "center",
               "centre", "front", "back", "way", "thing", "things", "rest", "inside", "bottom",
               "edge", "time", "robot", "arm", "end", "gripper", "same", "other", "one",
               "bit", "moment", "second", "task", "job", "world", "demo", "demonstration"}
_STOP_WORDS = {"and", "please", "then", "down", "up", "now", "for", "'s", "was", "is", "are",
               "were", "be", "been", "will", "would", "can", "could", "should", "you", "i",
               "we", "it", "very", "so", "too", "really", "again", "there", "here", "next",
               "back", "away", "carefully", "gently", "slowly", "quickly"}
PRONOUNS = ("it", "them", "this one", "that one")
QUESTION_STARTS = ("what", "how", "why", "who", "which", "where", "when", "is", "are", "do",
                   "does", "did", "have", "has", "whats", "what's", "tell")
MODAL_SUBJECTS = ("you", "i", "we", "u", "it", "he", "she", "they")


@dataclass
class Mention:
    """An object mention: the phrase, token span, the detected labels it may mean, its role hint.

    ``candidates`` empty with ``known`` True: a catalogue object that is not in view; ``known``
    False: an unknown noun (e.g. "the banana"). ``hint`` is ``target`` (after into/on/...),
    ``source`` (after from/of/with) or ``object`` (direct object).
    """

    text: str
    start: int
    end: int
    candidates: list[str]
    known: bool
    hint: str = "object"


@dataclass
class Parse:
    """The lexical reading of a command."""

    tokens: list[str]
    mentions: list[Mention] = field(default_factory=list)
    phases: list[str] = field(default_factory=list)
    verbs: list[str] = field(default_factory=list)
    unknown_actions: list[tuple[str, str]] = field(default_factory=list)
    question: bool = False
    pronoun: bool = False

    def masked(self) -> str:
        """The command with each object mention replaced by 'the object' (for embeddings)."""
        out, i = [], 0
        spans = {m.start: m for m in self.mentions}
        while i < len(self.tokens):
            if i in spans:
                out.append("object")
                i = spans[i].end
            else:
                out.append(self.tokens[i])
                i += 1
        return " ".join(out)


def tokenize(text: str) -> list[str]:
    """Lower-case word tokens; ``potted_meat_can`` and ``cheez-it`` split into words."""
    text = text.lower().replace("_", " ").replace("-", " ")
    text = re.sub(r"(\w)'(s|d|ll|re|ve|m)\b", r"\1 '\2", text)
    return re.findall(r"[a-z0-9']+", text)


def _phrase_table(labels: list[str]) -> list[tuple[tuple[str, ...], set[str], bool]]:
    """(phrase tokens, base labels, specific?) longest first."""
    table: dict[tuple[str, ...], tuple[set[str], bool]] = {}
    bases = set(SYNONYMS) | {base_label(lb) for lb in labels} | set(OBJECTS)
    for base in bases:
        for phrase in (*SYNONYMS.get(base, ()), base.replace("_", " ")):
            table.setdefault(tuple(tokenize(phrase)), (set(), True))[0].add(base)
    for word, bases_ in GENERIC.items():
        table.setdefault((word,), (set(), False))[0].update(bases_)
    for lb in labels:  # instance labels: "apple 2"
        toks = tuple(tokenize(lb))
        table.setdefault(toks, ({lb}, True))
    return sorted(((k, v[0], v[1]) for k, v in table.items()), key=lambda t: -len(t[0]))


def _candidates(bases: set[str], labels: list[str], tokens: tuple[str, ...]) -> list[str]:
    if tokens and tokens[-1].isdigit():  # an instance label spelled out: "apple 2"
        exact = [lb for lb in labels if tuple(tokenize(lb)) == tokens]
        if exact:
            return exact
    return [lb for lb in labels if base_label(lb) in bases or lb in bases]


def _hint(tokens: list[str], start: int, prev_end: int) -> str:
    """Role hint from the nearest preposition between the previous mention/verb and ``start``."""
    window = tokens[prev_end:start]
    for j in range(len(window) - 1, -1, -1):
        w = window[j]
        two = " ".join(window[max(0, j - 1): j + 1])
        if two in ("out of",):
            return "source"
        if w in TARGET_PREPS or two in TARGET_PREPS:
            return "target"
        if w in SOURCE_PREPS:
            return "source"
        if lemma(w) in PHASE_VERBS or lemma(w) in ACTION_WORDS or w == "and":
            break
    return "object"


def parse_command(command: str, labels: list[str]) -> Parse:
    """Ground a command's words against the detected ``labels``.

    Parameters
    ----------
    command : str
    labels : list of str
        The detected labels (instance-suffixed when repeated).
    """
    tokens = tokenize(command)
    out = Parse(tokens=tokens)
    table = _phrase_table(labels)
    used = [False] * len(tokens)
    i = 0
    last_end = 0
    while i < len(tokens):
        hit = None
        for phrase, bases, _specific in table:
            n = len(phrase)
            if tuple(tokens[i:i + n]) == phrase:
                if phrase in (("can",), ("tin",)) and _modal(tokens, i):
                    continue
                hit = (n, bases, phrase)
                break
        if hit is None:
            i += 1
            continue
        n, bases, phrase = hit
        # an ordinal or "other" before an ambiguous phrase: "second apple"
        cands = _candidates(bases, labels, phrase)
        start = i
        if i > 0 and tokens[i - 1] in ("second", "2nd", "other") and len(cands) > 1:
            cands = [c for c in cands if c.endswith("_2")] or cands
            start = i - 1
        if i > 0 and tokens[i - 1] in ("first", "1st") and len(cands) > 1:
            cands = [c for c in cands if "_" not in c or not c.rsplit("_", 1)[1].isdigit()]
            start = i - 1
        if i + n < len(tokens) and tokens[i + n].isdigit():
            suffixed = f"{'_'.join(sorted(bases))}_{tokens[i + n]}" if len(bases) == 1 else ""
            if suffixed in labels or (tokens[i + n] == "1" and len(bases) == 1):
                cands = [suffixed] if suffixed in labels else sorted(bases & set(labels))
                n += 1
        m = Mention(" ".join(tokens[start:i + n]), start, i + n, cands, True,
                    _hint(tokens, start, last_end))
        out.mentions.append(m)
        for k in range(start, i + n):
            used[k] = True
        last_end = i + n
        i += n
    _unknown_nouns(tokens, used, out)
    out.mentions.sort(key=lambda m: m.start)
    _verbs(tokens, used, out)
    out.pronoun = any(t in ("it", "them") for t in tokens)
    first = tokens[0] if tokens else ""
    out.question = first in QUESTION_STARTS or (command.strip().endswith("?") and not out.phases
                                                and not out.unknown_actions)
    return out


def _modal(tokens: list[str], i: int) -> bool:
    """'can' as a modal verb: 'can you ...', sentence-initial, or 'i can'."""
    nxt = tokens[i + 1] if i + 1 < len(tokens) else ""
    prev = tokens[i - 1] if i > 0 else ""
    return i == 0 or nxt in MODAL_SUBJECTS or prev in MODAL_SUBJECTS or nxt in PHASE_VERBS


def _unknown_nouns(tokens: list[str], used: list[bool], out: Parse) -> None:
    """'the banana': a determiner followed by a word that names no known object."""
    for i, t in enumerate(tokens[:-1]):
        if t not in DETERMINERS or used[i + 1]:
            continue
        j = i + 1
        words = []
        while j < len(tokens) and not used[j] and len(words) < 3:
            w = tokens[j]
            if w in TARGET_PREPS or w in SOURCE_PREPS or w in _STOP_WORDS:
                break
            words.append(w)
            j += 1
        if j < len(tokens) and used[j]:
            continue  # an adjective before a known object ("the red apple")
        if not words or any(w in NON_OBJECTS for w in words) or words[-1] in PHASE_VERBS:
            continue
        if words[0] in PHASE_VERBS or words[0] in ACTION_WORDS:
            continue
        hint = _hint(tokens, i, 0)
        out.mentions.append(Mention(" ".join(words), i + 1, j, [], False, hint))
        for k in range(i + 1, j):
            used[k] = True


def lemma(word: str) -> str:
    """The verb form the tables know: 'moved' -> 'move', 'putting' -> 'put', 'pours' -> 'pour'."""
    known = PHASE_VERBS.keys() | ACTION_WORDS.keys() | {"slide"}
    if word in known:
        return word
    for cut, add in ((1, ""), (2, ""), (3, ""), (3, "e"), (4, ""), (2, "e"), (3, "y")):
        if len(word) - cut >= 2 and word.endswith(("s", "ed", "ing", "d")):
            cand = word[: len(word) - cut] + add
            if cand in known:
                return cand
    return word


def _verbs(tokens: list[str], used: list[bool], out: Parse) -> None:
    for i, raw in enumerate(tokens):
        if used[i]:
            continue
        t = lemma(raw)
        if i > 0 and tokens[i - 1] in DETERMINERS:  # an adjective: "the empty box"
            continue
        nxt = tokens[i + 1] if i + 1 < len(tokens) else ""
        if t == "slide":
            if any(w in ("onto", "over", "on") for w in tokens[i + 1:i + 6]):
                out.phases.append("insert")
                out.verbs.append(t)
            else:
                out.unknown_actions.append((t, "push"))
            continue
        if t in ("close", "turn", "pass", "point", "line", "position", "rest") and \
                nxt in ("to", "by", "out", "in", "of"):
            continue
        if t in PHASE_VERBS:
            phase = PHASE_VERBS[t]
            if t == "put" and nxt in ("together",):
                out.unknown_actions.append((t, "assemble"))
                continue
            out.phases.append(phase)
            out.verbs.append(t)
        elif t in ACTION_WORDS:
            out.unknown_actions.append((t, ACTION_WORDS[t]))
