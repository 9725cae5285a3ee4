"""Probe the skill library and the runner with bad files from outside; prints one JSON object.

Categories (counts are of cases tried):

- ``fuzz``: mutated exported skill files imported with the Python API (truncation, byte flips,
  wrong types and values, NaN / inf / huge numbers, non-SPD covariances, bad quaternions, alias
  bombs, YAML tags, oversized strings, faked provenance, broken demonstrations), each in a worker
  process with a time and memory limit; an accepted skill is loaded again and used (the app's
  trajectory at its demonstrations' frames).
- ``library``: files corrupted inside a library, then ``clasp library list / show / check``,
  ``clasp decide`` and ``clasp run`` as a user would call them.
- ``kills``: ``kill -9`` at random moments of a loop of saves; corruptions and leftovers, then
  ``clasp library check`` and ``check --repair``.
- ``commands``: command files with binary garbage, bidirectional controls, bare slash commands
  and 50 MB names.
- ``symlinks``: a skill directory and a demonstration that are symbolic links out of the library.

    OPENBLAS_NUM_THREADS=1 python benchmarks/robustness.py [--cases 360] [--kills 60] [--only fuzz]

``CLASP_CODE=DIR`` probes the code in DIR instead of this checkout (e.g. an older commit).
"""

from __future__ import annotations

import argparse
import contextlib
import copy
import hashlib
import json
import math
import os
import random
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CODE = Path(os.environ.get("CLASP_CODE", ROOT)).resolve()
sys.path.insert(0, str(CODE))

HANG_S = 30.0
"""A case running longer than this is a hang (the worker is killed)."""
MEMORY = 6 * 2**30
"""Address-space limit of the worker processes (bytes)."""
BOX = ((-1.5, 1.5), (-1.5, 1.5), (-0.5, 2.0))
"""The workspace a trajectory must stay in (m, robot base frame)."""
BIDI = "\u202a\u202b\u202c\u202d\u202e\u2066\u2067\u2068\u2069\u200e\u200f\u061c"


def env() -> dict:
    e = dict(os.environ, PYTHONPATH=str(CODE), OPENBLAS_NUM_THREADS="1", PYTHONHASHSEED="0")
    e.pop("PYTHONWARNINGS", None)
    return e


# ============================================================================ sources
def make_sources(work: Path) -> dict[str, Path]:
    """Exported skills to mutate: a seed, a small synthetic skill and a composed one."""
    import numpy as np

    from core.robot.recording import Recording
    from core.tpkmp import TPKMP, Demonstration, Frame, compose
    from core.vlm.schema import SkillSchema
    from skill_library import Skill, SkillLibrary, make_provenance

    lib = SkillLibrary.init(work / "source_lib")
    out = {"seed": lib.export_yaml("pick_and_place", work / "seed.yaml")}
    recs = []
    for seed in range(3):
        rng = np.random.default_rng(seed)
        apple = np.array([0.5, -0.15, 0.03]) + rng.uniform(-0.05, 0.05, 3) * [1, 1, 0]
        plate = np.array([0.5, 0.2, 0.01]) + rng.uniform(-0.05, 0.05, 3) * [1, 1, 0]
        t = np.linspace(0.0, 1.5, 120)
        s = t / t[-1]
        w1 = np.clip(s / 0.4, 0, 1)[:, None]
        w2 = np.clip((s - 0.5) / 0.4, 0, 1)[:, None]
        start = np.array([0.4, 0.0, 0.4])
        grasp, place = apple + [0, 0, 0.02], plate + [0, 0, 0.08]
        pos = start + w1 * (grasp - start) + w2 * (place - grasp)
        grip = np.where((s > 0.42) & (s < 0.92), 0.02, 0.08)
        objs = [{"label": "apple", "position": apple, "quaternion": [0, 0, 0, 1],
                 "size": [0.07] * 3},
                {"label": "plate", "position": plate, "quaternion": [0, 0, 0, 1],
                 "size": [0.2, 0.2, 0.02]}]
        recs.append(Recording(t, pos, np.tile([1.0, 0, 0, 0], (len(t), 1)), grip, objects=objs,
                              meta={"scene": "synthetic", "seed": seed, "created": 1.7e9}))
    demos = [Demonstration(r.time, r.position, r.quaternion, r.gripper,
                           {o["label"]: Frame(o["position"], o["quaternion"]) for o in r.objects})
             for r in recs]
    model = TPKMP.fit(demos, frames=["apple", "plate"], n_components=5, n_reference=25,
                      length_scale=0.1)
    seed_schema = lib.load("pick_and_place").schema.to_dict()
    schema = SkillSchema.from_dict({**seed_schema, "skill_name": "small_place",
                                    "parameters": {"apple": {"description": "pick",
                                                             "object": "apple"},
                                                   "plate": {"description": "target",
                                                             "object": "plate"}},
                                    "object_order": ["apple", "plate"],
                                    "primitive_skills": [
                                        {"name": "grasp", "phase": 1, "frame_role": "apple",
                                         "description": "grasp"},
                                        {"name": "place", "phase": 2, "frame_role": "plate",
                                         "description": "place"}]})
    small = Skill("small_place", model, schema, recs,
                  make_provenance(scene="synthetic", demonstrator="script", n_demos=3))
    lib.add(small)
    out["small"] = lib.export_yaml("small_place", work / "small.yaml")
    a, b = lib.load("pick_and_place"), lib.load("pick_and_pour")
    cmodel = compose([(a.model, "object"), (b.model, "target")], names=["object", "target"])
    cschema = SkillSchema.from_dict({**a.schema.to_dict(), "skill_name": "place_pour",
                                     "action": "composed"})
    composed = Skill("place_pour", cmodel, cschema, [], make_provenance(
        demonstrator="composition", frames=a.provenance.get("frames", "centre"),
        parents=[{"skill": "pick_and_place", "frame": "object"},
                 {"skill": "pick_and_pour", "frame": "target"}]))
    lib.add(composed)
    out["composed"] = lib.export_yaml("place_pour", work / "composed.yaml")
    return out


# ============================================================================ mutations
NUMBERS = [math.nan, math.inf, -math.inf, 1e308, -1e308, 0.0, -1.0, 1e9, -1e-300, 2**70,
           1e-320, 3600.0]
OTHERS = ["x", None, [], {}, True, [1, 2], {"a": 1}, "1e3", "-" * 300]


def _leaves(doc, path=()):
    if isinstance(doc, dict):
        for k, v in doc.items():
            yield from _leaves(v, (*path, k))
    elif isinstance(doc, list):
        if doc and all(isinstance(v, int | float) for v in doc) and len(doc) > 8:
            for i in (0, len(doc) // 2, len(doc) - 1):
                yield (*path, i), doc[i]
        else:
            for i, v in enumerate(doc):
                yield from _leaves(v, (*path, i))
    else:
        yield path, doc


def _containers(doc, path=()):
    if isinstance(doc, dict | list):
        yield path, doc
        items = doc.items() if isinstance(doc, dict) else enumerate(doc)
        for k, v in items:
            if isinstance(v, dict) or (isinstance(v, list) and v and isinstance(v[0], dict | list)
                                       and len(v) < 50):
                yield from _containers(v, (*path, k))


def _get(doc, path):
    for k in path:
        doc = doc[k]
    return doc


def _set(doc, path, value):
    _get(doc, path[:-1])[path[-1]] = value


def _dump(doc) -> bytes:
    import yaml

    return yaml.dump(doc, Dumper=getattr(yaml, "CSafeDumper", yaml.SafeDumper), sort_keys=False,
                     default_flow_style=None, width=100, allow_unicode=True).encode()


def _locals(doc):
    return list(doc["model"]["locals"].values())


def structural(rng: random.Random, doc: dict) -> tuple[str, dict | bytes]:
    """One structural mutation of the parsed document."""
    d = copy.deepcopy(doc)
    kind = rng.choice(["leaf_number", "leaf_other", "key_drop", "key_add", "type_swap", "sigma",
                       "aux", "hyper", "kmp_scalar", "duration", "provenance", "recording",
                       "schema", "model_shape", "frames", "governance"])
    loc = rng.choice(_locals(d))
    kmp = loc["kmp"]
    hyper = d["model"].setdefault("hyper", {})
    if kind == "leaf_number":
        leaves = [p for p, v in _leaves(d)
                  if isinstance(v, int | float) and not isinstance(v, bool)]
        _set(d, rng.choice(leaves), rng.choice(NUMBERS))
    elif kind == "leaf_other":
        leaves = [p for p, _ in _leaves(d)]
        _set(d, rng.choice(leaves), copy.deepcopy(rng.choice(OTHERS + NUMBERS)))
    elif kind == "key_drop":
        conts = [(p, c) for p, c in _containers(d) if isinstance(c, dict) and c]
        p, c = rng.choice(conts)
        c.pop(rng.choice(list(c)))
    elif kind == "key_add":
        conts = [(p, c) for p, c in _containers(d) if isinstance(c, dict)]
        p, c = rng.choice(conts)
        c[rng.choice(["extra", "governance", "composed_from", "parents", "x" * 80])] = \
            copy.deepcopy(rng.choice(OTHERS + NUMBERS))
    elif kind == "type_swap":
        conts = [(p, c) for p, c in _containers(d) if p]
        p, c = rng.choice(conts)
        _set(d, p, rng.choice(["text", 3, None, [c] if isinstance(c, dict) else {"a": c}]))
    elif kind == "sigma":
        i = rng.randrange(len(kmp["sigma"]))
        m = kmp["sigma"][i]
        how = rng.choice(["negate", "asym", "zero", "huge", "nan_one", "rank1"])
        if how == "negate":
            kmp["sigma"][i] = [[-v for v in row] for row in m]
        elif how == "asym":
            m[0][1] = m[0][1] + 0.5
        elif how == "zero":
            kmp["sigma"][i] = [[0.0] * len(m) for _ in m]
        elif how == "huge":
            kmp["sigma"][i] = [[1e300 if r == c else 0.0 for c in range(len(m))]
                               for r in range(len(m))]
        elif how == "nan_one":
            m[3][3] = math.nan
        else:
            kmp["sigma"][i] = [[1.0] * len(m) for _ in m]
    elif kind == "aux":
        loc["aux_quaternion"] = rng.choice([[0, 0, 0, 0], [2, 0, 0, 0], [math.nan] * 4, [1, 0, 0],
                                            [0.5, 0.5, 0.5, 0.5001], "up"])
    elif kind == "hyper":
        key, val = rng.choice([("fusion_iterations", 10**9), ("fusion_iterations", 0),
                               ("fusion_iterations", -3), ("fusion_floor", [math.nan, math.nan]),
                               ("fusion_floor", [-1, -1]), ("fusion_floor", [1e300, 1e300]),
                               ("fusion_floor", [0.001]), ("n_reference", 10**7),
                               ("n_components", 10**6), ("dtw_samples", 10**9),
                               ("gmm_samples", -5), ("kernel", "laplace"),
                               ("fusion_iterations", 2.5), ("shrinkage", 7.0)])
        hyper[key] = val
    elif kind == "kmp_scalar":
        key = rng.choice(["cov_scale", "length_scale", "lambda_mean", "lambda_cov"])
        kmp[key] = rng.choice([-1.0, 0.0, math.nan, 1e300, 1e-300, math.inf, "auto"])
    elif kind == "duration":
        val = rng.choice([1e9, 3600.0, 0.0, -5.0, math.nan, 0.1, 121.0, 1e300])
        d["model"]["duration"] = val
        if rng.random() < 0.5:
            d["duration"] = val
    elif kind == "provenance":
        prov = d.setdefault("provenance", {})
        how = rng.choice(["fake_parents", "n_demos", "created", "parents_junk", "hyper_junk"])
        if how == "fake_parents":
            prov["parents"] = [{"skill": "pick_and_place", "frame": "object"},
                               {"skill": "pick_and_pour", "frame": "target"}]
            d["demonstrations"] = []
        elif how == "n_demos":
            prov["n_demos"] = rng.choice([10**12, -4, 99])
        elif how == "created":
            prov["created"] = "9" * 100000
        elif how == "parents_junk":
            prov["parents"] = [{"skill": "../../etc", "frame": 3}] * rng.choice([1, 5000])
        else:
            prov["hyperparameters"] = {"n_reference": 10**8, "fusion_iterations": 10**9}
    elif kind == "recording":
        if not d.get("demonstrations"):
            d["demonstrations"] = []
            return "recording_none", d
        r = rng.choice(d["demonstrations"])
        how = rng.choice(["rate_neg", "rate_str", "no_label", "nan_pose", "huge_pose",
                          "time_back", "quat_zero", "gripper_huge", "one_sample", "objects_dict",
                          "label_long", "size_neg", "drop_all"])
        if how == "rate_neg":
            r["rate"] = -100.0
        elif how == "rate_str":
            r["rate"] = "fast"
        elif how == "no_label" and r.get("objects"):
            r["objects"][0].pop("label")
        elif how == "nan_pose" and r.get("objects"):
            r["objects"][0]["position"] = [math.nan, 0.0, 1e308]
        elif how == "huge_pose" and r.get("objects"):
            r["objects"][-1]["position"] = [1e308, -1e308, 1e300]
        elif how == "time_back":
            r["time"] = list(reversed(r["time"]))
        elif how == "quat_zero":
            r["quaternion"] = [[0.0, 0.0, 0.0, 0.0] for _ in r["quaternion"]]
        elif how == "gripper_huge":
            r["gripper"] = [1e300 for _ in r["gripper"]]
        elif how == "one_sample":
            for k in ("time", "position", "quaternion", "gripper"):
                r[k] = r[k][:1]
        elif how == "objects_dict":
            r["objects"] = {"label": "apple"}
        elif how == "label_long" and r.get("objects"):
            r["objects"][0]["label"] = "a" * 200000
        elif how == "size_neg" and r.get("objects"):
            r["objects"][0]["size"] = [-1.0, math.inf, 0.0]
        else:
            d["demonstrations"] = []
        kind = f"recording_{how}"
    elif kind == "schema":
        s = d["schema"]
        how = rng.choice(["long_explanation", "many_pre", "phase_huge", "order", "role_long"])
        if how == "long_explanation":
            s["explanation"] = "word " * 20000
        elif how == "many_pre":
            s["preconditions"] = ["x"] * 100000
        elif how == "phase_huge":
            s["primitive_skills"][0]["phase"] = 10**30
        elif how == "order":
            s["object_order"] = list(reversed(s["object_order"])) + ["extra"]
        else:
            role = "r" * 5000
            s["parameters"][role] = {"description": "x", "object": "y"}
        kind = f"schema_{how}"
    elif kind == "model_shape":
        how = rng.choice(["mu_row", "s_unsorted", "s_out", "mu_far", "extra_frame", "s_many"])
        if how == "mu_row":
            kmp["mu"][0] = kmp["mu"][0][:5]
        elif how == "s_unsorted":
            kmp["s"] = list(reversed(kmp["s"]))
        elif how == "s_out":
            kmp["s"][-1] = 7.0
        elif how == "mu_far":
            for row in kmp["mu"]:
                row[0] += 7.0
        elif how == "extra_frame":
            d["model"]["locals"]["ghost"] = copy.deepcopy(loc)
        else:
            n = len(kmp["s"])
            kmp["s"] = [i / (20 * n - 1) for i in range(20 * n)]
        kind = f"model_{how}"
    elif kind == "frames":
        d["frames"] = rng.choice([["object"], "object", None, ["a", "b", "c"]])
    else:
        hyper["governance"] = rng.choice([{"phase": [0.0, 1.0], "weights": "all"},
                                          {"phase": [math.nan], "weights": {}},
                                          {"phase": [0, 0.5, 1],
                                           "weights": {n: {"position": [5, -5, 9]}
                                                       for n in d["model"]["frame_names"]}}])
    return kind, d


BOMB = """
bomb0: &a0 ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]
bomb1: &a1 [*a0, *a0, *a0, *a0, *a0, *a0, *a0, *a0, *a0]
bomb2: &a2 [*a1, *a1, *a1, *a1, *a1, *a1, *a1, *a1, *a1]
bomb3: &a3 [*a2, *a2, *a2, *a2, *a2, *a2, *a2, *a2, *a2]
bomb4: &a4 [*a3, *a3, *a3, *a3, *a3, *a3, *a3, *a3, *a3]
bomb5: &a5 [*a4, *a4, *a4, *a4, *a4, *a4, *a4, *a4, *a4]
bomb6: &a6 [*a5, *a5, *a5, *a5, *a5, *a5, *a5, *a5, *a5]
bomb7: &a7 [*a6, *a6, *a6, *a6, *a6, *a6, *a6, *a6, *a6]
bomb8: &a8 [*a7, *a7, *a7, *a7, *a7, *a7, *a7, *a7, *a7]
bomb9: &a9 [*a8, *a8, *a8, *a8, *a8, *a8, *a8, *a8, *a8]
"""


def textual(rng: random.Random, text: bytes, doc: dict) -> tuple[str, bytes]:
    """One mutation of the file's bytes."""
    kind = rng.choice(["truncate", "flip", "line_drop", "line_dup", "bomb", "recursive", "tags",
                       "huge_string", "deep", "unicode", "anchor_plain", "merge"])
    b = bytearray(text)
    if kind == "truncate":
        return kind, bytes(b[: rng.randrange(len(b))])
    if kind == "flip":
        for _ in range(rng.randint(1, 8)):
            i = rng.randrange(len(b))
            b[i] ^= 1 << rng.randrange(8)
        return kind, bytes(b)
    lines = text.split(b"\n")
    if kind == "line_drop":
        del lines[rng.randrange(len(lines))]
        return kind, b"\n".join(lines)
    if kind == "line_dup":
        i = rng.randrange(len(lines))
        lines.insert(i, lines[i])
        return kind, b"\n".join(lines)
    if kind == "bomb":
        where = rng.choice(["provenance", "meta", "top"])
        d = copy.deepcopy(doc)
        if where == "provenance":
            d["provenance"]["parents"] = "__BOMB__"
        elif where == "meta" and d.get("demonstrations"):
            d["demonstrations"][0]["meta"] = "__BOMB__"
        else:
            d["notes"] = "__BOMB__"
        body = _dump(d).decode()
        head = "".join(f"_b{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 9 if i else ['"lol"'] * 9)
                       + "]\n" for i in range(10))
        return f"bomb_{where}", (head + body.replace("__BOMB__", "*a9")).encode()
    if kind == "recursive":
        how = rng.choice(["list", "map"])
        d = copy.deepcopy(doc)
        d["provenance"]["parents"] = "__REC__"
        body = _dump(d).decode()
        rec = "&r [*r]" if how == "list" else "&r {self: *r}"
        return f"recursive_{how}", body.replace("__REC__", rec).encode()
    if kind == "tags":
        tag = rng.choice(["!!python/object/apply:os.system ['touch /tmp/clasp-pwned']",
                          "!!binary aGVsbG8=", "!!set {a, b}", "!!timestamp 2001-12-14",
                          "!!omap [a: 1]", "!<tag:yaml.org,2002:python/name:os.system> ''"])
        d = copy.deepcopy(doc)
        d["provenance"]["created"] = "__TAG__"
        return "tag", _dump(d).decode().replace("'__TAG__'", tag).replace("__TAG__", tag).encode()
    if kind == "huge_string":
        d = copy.deepcopy(doc)
        size = rng.choice([100_000, 5_000_000, 50_000_000])
        where = rng.choice(["name", "explanation", "scene", "label"])
        big = "a" * size
        if where == "name":
            d["name"] = big
        elif where == "explanation":
            d["schema"]["explanation"] = big
        elif where == "scene":
            d["provenance"]["scene"] = big
        elif d.get("demonstrations"):
            d["demonstrations"][0]["objects"][0]["label"] = big
        return f"huge_string_{size // 1_000_000}MB_{where}", _dump(d)
    if kind == "deep":
        d = copy.deepcopy(doc)
        depth = rng.choice([200, 900, 5000])
        d["provenance"]["deep"] = "__DEEP__"
        body = _dump(d).decode()
        return f"deep_{depth}", body.replace("__DEEP__", "[" * depth + "]" * depth).encode()
    if kind == "unicode":
        d = copy.deepcopy(doc)
        how = rng.choice(["bidi_name", "nul", "bidi_label"])
        if how == "bidi_name":
            d["name"] = "pick\u202eecalp"
        elif how == "nul":
            d["schema"]["explanation"] = "pick\x00up"
        elif d.get("demonstrations"):
            d["demonstrations"][0]["objects"][0]["label"] = "app\u202ele"
        return f"unicode_{how}", _dump(d)
    if kind == "anchor_plain":
        d = copy.deepcopy(doc)
        d["provenance"]["parents"] = "__A__"
        d["provenance"]["hyperparameters"] = "__B__"
        body = _dump(d).decode().replace("__A__", "&p []").replace("__B__", "*p")
        return kind, body.encode()
    d = copy.deepcopy(doc)
    d["provenance"] = "__M__"
    body = _dump(d).decode().replace("__M__", "{<<: {scene: merged}, n_demos: 4}")
    return "merge", body.encode()


def fuzz_cases(sources: dict[str, Path], n: int, work: Path, seed: int) -> list[dict]:
    import yaml

    rng = random.Random(seed)
    docs = {k: (p.read_bytes(), yaml.load(p.read_bytes(), Loader=yaml.CSafeLoader))
            for k, p in sources.items()}
    out = []
    weights = {"small": 0.55, "seed": 0.25, "composed": 0.2}
    for i in range(n):
        src = rng.choices(list(weights), list(weights.values()))[0]
        text, doc = docs[src]
        if rng.random() < 0.5:
            kind, data = structural(rng, doc)
            if isinstance(data, dict):
                data = _dump(data)
        else:
            kind, data = textual(rng, text, doc)
        path = work / f"case_{i:03d}.yaml"
        path.write_bytes(data)
        out.append({"id": i, "source": src, "kind": kind, "file": str(path),
                    "name": doc["name"], "size": len(data)})
    out.append({"id": n, "source": "small", "kind": "dev_zero", "file": "/dev/zero",
                "name": "small_place", "size": -1})
    return out


# ============================================================================ worker
def _content_problems(skill) -> list[str]:
    """What a stored skill should not hold (NaN poses, negative rates, huge strings...)."""
    import numpy as np

    bad = []
    for r in skill.recordings:
        if not (isinstance(r.rate, float) and 0 < r.rate <= 10000):
            bad.append(f"rate {r.rate!r}")
        for o in [*r.objects, *r.objects_end]:
            v = np.array([*o["position"], *o["quaternion"], *o["size"]], float)
            if not np.all(np.isfinite(v)) or np.abs(v).max() > 100:
                bad.append("object pose not finite / huge")
            if len(o["label"]) > 64:
                bad.append("long label")
        arrs = np.concatenate([r.time, r.position.ravel(), r.quaternion.ravel(), r.gripper])
        if np.abs(arrs).max() > 1e5:
            bad.append("huge recording value")
        if np.any(np.diff(r.time) < 0):
            bad.append("time goes back")
        if np.abs(np.linalg.norm(r.quaternion, axis=1) - 1).max() > 1e-3:
            bad.append("non-unit quaternion")
    for n in skill.frame_names:
        k = skill.model.kmps[n]
        if np.abs(k.sigma - np.swapaxes(k.sigma, 1, 2)).max() > 1e-9:
            bad.append("asymmetric covariance")
        elif np.linalg.eigvalsh(k.sigma).min() <= 0:
            bad.append("covariance not positive definite")
    if not skill.recordings and "composed_from" not in skill.model.hyper:
        bad.append("a learned model without recordings")
    texts = [*_strings(skill.schema.to_dict()), *_strings(skill.provenance),
             *(o["label"] for r in skill.recordings for o in r.objects)]
    if any(len(t) > 4096 for t in texts):
        bad.append("a string over 4 KB")
    if any(c in t for t in texts for c in CONTROLS):
        bad.append("control or bidirectional characters in a string")
    return bad


CONTROLS = BIDI + "".join(chr(c) for c in range(32) if chr(c) not in "\t\n") + "\x7f"


def _strings(obj):
    stack = [obj]
    while stack:
        o = stack.pop()
        if isinstance(o, str):
            yield o
        elif isinstance(o, dict):
            stack.extend(o.keys())
            stack.extend(o.values())
        elif isinstance(o, list | tuple):
            stack.extend(o)


def _use(skill) -> dict:
    """The app's trajectory at each recording's frames (or nominal frames): ok or why not."""
    import numpy as np

    from core.assistant.frames import skill_recording_frames
    from core.tpkmp import Frame

    roles = {}
    for f, role in zip(skill.frame_names, skill.schema.object_order, strict=False):
        par = skill.schema.parameters.get(role)
        roles[f] = par.object if par is not None else f
    frame_sets = []
    for r in skill.recordings[:2]:
        with contextlib.suppress(KeyError, ValueError):
            frame_sets.append(skill_recording_frames(skill, r.objects, roles))
    if not frame_sets:
        frame_sets.append({f: Frame([0.5, -0.2 + 0.4 * i, 0.05], [0, 0, 0, 1])
                           for i, f in enumerate(skill.frame_names)})
    t0 = time.perf_counter()
    if not 0.5 <= skill.duration <= 120:
        return {"ok": False, "why": f"duration {skill.duration}"}
    T = max(100, int(skill.duration * 50.0))
    worst = 0.0
    for frames in frame_sets:
        traj = skill.model.predict(frames, np.linspace(0.0, 1.0, T))
        arrays = [traj.position, traj.quaternion, traj.gripper, traj.covariance]
        if not all(np.all(np.isfinite(a)) for a in arrays):
            return {"ok": False, "why": "non-finite trajectory"}
        for k, (lo, hi) in enumerate(BOX):
            p = traj.position[:, k]
            if p.min() < lo or p.max() > hi:
                return {"ok": False, "why": f"outside the workspace ({p.min():.2f}..{p.max():.2f})"}
        for r in skill.recordings[:1]:
            worst = max(worst, float(np.abs(traj.position[-1] - r.position[-1]).max()))
    if time.perf_counter() - t0 > 10:
        return {"ok": False, "why": "prediction takes over 10 s"}
    return {"ok": True, "goal_error": worst}


def _hash_tree(root: Path) -> str:
    h = hashlib.sha256()
    for p in sorted(root.rglob("*")):
        if p.is_file():
            h.update(str(p.relative_to(root)).encode())
            h.update(p.read_bytes())
    return h.hexdigest()


def worker_main() -> None:
    """Read one JSON task a line on stdin, answer one JSON line on stdout."""
    import resource
    import traceback
    import warnings

    warnings.simplefilter("ignore")
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY, MEMORY))
    from skill_library import LibraryError, SkillLibrary

    out = sys.stdout
    sys.stdout = sys.stderr
    print(json.dumps({"ready": True}), file=out, flush=True)
    for line in sys.stdin:
        task = json.loads(line)
        res: dict = {"id": task["id"]}
        lib_root = Path(task["lib"])
        try:
            lib = SkillLibrary(lib_root)
            try:
                skill = lib.import_yaml(task["file"], name=task.get("as"))
            except LibraryError as exc:
                msg = str(exc)
                res["outcome"] = "refused"
                res["names_field"] = msg.startswith(f"{task['file']}: field ")
                res["message_len"] = len(msg)
                res["message"] = msg[:300]
            else:
                again = SkillLibrary(lib_root).load(skill.name)
                res["outcome"] = "accepted"
                res["use"] = _use(again)
                res["content"] = _content_problems(again)
        except BaseException as exc:
            res["outcome"] = "traceback"
            res["error"] = f"{type(exc).__name__}: {str(exc)[:300]}"
            res["trace"] = traceback.format_exc()[-1500:]
        print(json.dumps(res), file=out, flush=True)


class Worker:
    """A persistent worker process, restarted after a hang."""

    def __init__(self) -> None:
        self.proc = None

    def start(self) -> None:
        self.proc = subprocess.Popen([sys.executable, __file__, "--worker"], env=env(),
                                     stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                     stderr=subprocess.DEVNULL, text=True, start_new_session=True)
        assert json.loads(self.proc.stdout.readline())["ready"]

    def run(self, task: dict, timeout: float = HANG_S) -> dict | None:
        if self.proc is None or self.proc.poll() is not None:
            self.start()
        self.proc.stdin.write(json.dumps(task) + "\n")
        self.proc.stdin.flush()
        import selectors

        sel = selectors.DefaultSelector()
        sel.register(self.proc.stdout, selectors.EVENT_READ)
        if not sel.select(timeout):
            self.stop()
            return None
        line = self.proc.stdout.readline()
        if not line:  # died (e.g. killed by the memory limit)
            self.stop()
            return {"id": task["id"], "outcome": "traceback", "error": "worker died"}
        return json.loads(line)

    def stop(self) -> None:
        if self.proc is not None:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(self.proc.pid, signal.SIGKILL)
            self.proc.wait()
            self.proc = None


def probe_fuzz(work: Path, n: int, seed: int) -> dict:
    from skill_library import SkillLibrary

    sources = make_sources(work)
    (work / "cases").mkdir()
    cases = fuzz_cases(sources, n, work / "cases", seed)
    base = work / "base_lib"
    SkillLibrary.init(base)  # the two seed skills
    others_hash = _hash_tree(base / "skills")
    worker = Worker()
    counts = {"cases": len(cases), "refused": 0, "refused_without_field": 0, "tracebacks": 0,
              "hangs": 0, "accepted_ok": 0, "accepted_broken": 0, "accepted_bad_content": 0,
              "library_changed": 0, "leftovers": 0, "max_message": 0}
    examples: dict[str, list] = {}
    by_kind: dict[str, dict] = {}
    for case in cases:
        lib = work / "lib"
        if lib.exists():
            shutil.rmtree(lib)
        shutil.copytree(base, lib, symlinks=True)
        # imported under its own name (seed: replace nothing, so a fresh name)
        task = {"id": case["id"], "lib": str(lib), "file": case["file"],
                "as": "probe_case" if case["source"] == "seed" else None}
        t0 = time.perf_counter()
        res = worker.run(task)
        dt = time.perf_counter() - t0
        kinds = by_kind.setdefault(case["kind"], {})
        if res is None:
            key = "hangs"
        elif res["outcome"] == "refused":
            key = "refused" if res["names_field"] else "refused_without_field"
            counts["max_message"] = max(counts["max_message"], res["message_len"])
        elif res["outcome"] == "traceback":
            key = "tracebacks"
        elif not res["use"]["ok"]:
            key = "accepted_broken"
        elif res["content"]:
            key = "accepted_bad_content"
        else:
            key = "accepted_ok"
        counts[key] += 1
        kinds[key] = kinds.get(key, 0) + 1
        if key not in ("refused", "accepted_ok") and len(examples.setdefault(key, [])) < 12:
            examples[key].append({"kind": case["kind"], "source": case["source"],
                                  "seconds": round(dt, 1),
                                  **({k: res.get(k) for k in ("error", "message", "use",
                                                              "content")} if res else {})})
        if _hash_tree(lib / "skills" / "pick_and_place") != _hash_tree(
                base / "skills" / "pick_and_place") or _hash_tree(
                lib / "skills" / "pick_and_pour") != _hash_tree(base / "skills" / "pick_and_pour"):
            counts["library_changed"] += 1
        counts["leftovers"] += sum(1 for p in (lib / "skills").iterdir()
                                   if p.name.startswith(".tmp-"))
    worker.stop()
    assert _hash_tree(base / "skills") == others_hash
    return {"counts": counts, "by_kind": by_kind, "examples": examples}


# ============================================================================ library files
def _clasp(args: list[str], timeout: float = 120.0) -> dict:
    t0 = time.perf_counter()
    try:
        p = subprocess.run([sys.executable, "-m", "clasp_tui.cli", *args], env=env(),
                           capture_output=True, text=True, timeout=timeout,
                           errors="replace")
    except subprocess.TimeoutExpired:
        return {"hang": True, "code": None, "out": "", "err": ""}
    return {"hang": False, "code": p.returncode, "out": p.stdout, "err": p.stderr,
            "seconds": round(time.perf_counter() - t0, 1)}


def _npz(path: Path, header, arrays: dict) -> None:
    import numpy as np

    raw = header if isinstance(header, bytes) else json.dumps(header).encode()
    with open(path, "wb") as f:
        np.savez(f, header=np.frombuffer(raw, dtype=np.uint8), **arrays)


def _zip_bomb(path: Path, gib: float) -> None:
    """An npz whose time / position members inflate to ``gib`` GiB of zeros."""
    import numpy as np

    n = int(gib * 2**30 / 8 / 8)  # position (n, 3) + quaternion (n, 4) + time + gripper
    header = json.dumps({"version": 1, "rate": 100.0, "objects": [], "meta": {}}).encode()
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as z:
        with z.open("header.npy", "w") as f:
            np.lib.format.write_array(f, np.frombuffer(header, dtype=np.uint8))
        for name, cols in (("time", None), ("position", 3), ("quaternion", 4), ("gripper", None)):
            shape = (n,) if cols is None else (n, cols)
            with z.open(f"{name}.npy", "w", force_zip64=True) as f:
                np.lib.format.write_array_header_1_0(
                    f, {"descr": "<f8", "fortran_order": False, "shape": shape})
                chunk = bytes(2**24)
                left = int(np.prod(shape)) * 8
                while left > 0:
                    f.write(chunk[: min(left, len(chunk))])
                    left -= len(chunk)


def library_corruptions(bomb: Path) -> dict:
    """name -> function(lib_root) that damages a copy of a library with two seed skills."""
    import numpy as np

    def demo(root, k=1, skill="pick_and_place"):
        return root / "skills" / skill / "demos" / f"demo_{k:03d}.npz"

    def arrays(root):
        with np.load(demo(root, 0)) as z:
            return {k: z[k] for k in ("time", "position", "quaternion", "gripper")}

    def yaml_of(root, skill="pick_and_place"):
        return root / "skills" / skill / "skill.yaml"

    def edit_header(change):
        def f(root):
            with np.load(demo(root, 0)) as z:
                head = json.loads(z["header"].tobytes())
            _npz(demo(root), change(head), arrays(root))
        return f

    def obj_edit(change):
        def g(h):
            change(h["objects"][0])
            return h
        return edit_header(g)

    def edit_skill(change):
        def f(root):
            import yaml

            p = yaml_of(root)
            doc = yaml.load(p.read_text(), Loader=yaml.CSafeLoader)
            change(doc)
            p.write_bytes(_dump(doc))
        return f

    def text_skill(fn):
        def f(root):
            p = yaml_of(root)
            p.write_bytes(fn(p.read_bytes()))
        return f

    def bomb_skill(root):
        p = yaml_of(root)
        p.write_text(BOMB + p.read_text().replace("parents: []", "parents: *a9"))

    def huge_h(root):
        a = arrays(root)
        n = 3_000_000
        _npz(demo(root), {"version": 1, "rate": 100.0, "objects": [], "meta": {}},
             {"time": np.arange(n) / 100.0, "position": np.zeros((n, 3)),
              "quaternion": np.tile([0, 0, 0, 1.0], (n, 1)), "gripper": np.zeros(n)})
        del a

    def pickled(root):
        a = arrays(root)
        with open(demo(root), "wb") as f:
            np.savez(f, header=np.array([{"version": 1}], dtype=object), **a)

    def fortran(root):
        """A valid recording whose arrays are stored in Fortran order (loads)."""
        a = arrays(root)
        with np.load(demo(root, 0)) as z:
            head = z["header"]
        with open(demo(root), "wb") as f:
            np.savez(f, header=head, **{k: np.asfortranarray(v) for k, v in a.items()})

    def extra_member(root):
        a = arrays(root)
        with open(demo(root), "wb") as f:
            np.savez(f, header=np.frombuffer(b'{"version": 1}', np.uint8),
                     extra=np.zeros((4000, 4000)), **a)

    return {
        "header_list": edit_header(lambda h: [h]),
        "header_string_rate": edit_header(lambda h: {**h, "rate": "100"}),
        "header_negative_rate": edit_header(lambda h: {**h, "rate": -5.0}),
        "header_nan_rate": edit_header(lambda h: {**h, "rate": float("nan")}),
        "object_without_label": obj_edit(lambda o: o.pop("label")),
        "object_nan_pose": obj_edit(lambda o: o.update(position=[float("nan"), 0, 0])),
        "object_huge_pose": obj_edit(lambda o: o.update(position=[1e308, 0, 0])),
        "object_is_list": edit_header(lambda h: {**h, "objects": [[1, 2, 3]]}),
        "objects_not_list": edit_header(lambda h: {**h, "objects": "apple"}),
        "meta_deep": lambda r: _npz(demo(r), b'{"version": 1, "rate": 100.0, "meta": {"x": '
                                    + b"[" * 5000 + b"]" * 5000 + b"}}", arrays(r)),
        "header_not_json": lambda r: _npz(demo(r), b"\xff\xfe{", arrays(r)),
        "header_huge": lambda r: _npz(demo(r), {"version": 1, "meta": {"x": "a" * 60_000_000}},
                                      arrays(r)),
        "zip_bomb_2gib": lambda r: shutil.copy(bomb, demo(r)),
        "huge_consistent_H": huge_h,
        "pickle_header": pickled,
        "extra_member": extra_member,
        "npz_truncated": lambda r: demo(r).write_bytes(demo(r).read_bytes()[:5000]),
        "npz_garbage": lambda r: demo(r).write_bytes(os.urandom(4000)),
        "npz_empty": lambda r: demo(r).write_bytes(b""),
        "npz_is_dir": lambda r: (demo(r).unlink(), demo(r).mkdir()),
        "demo_missing": lambda r: demo(r).unlink(),
        "demos_dir_is_file": lambda r: (shutil.rmtree(demo(r).parent),
                                        demo(r).parent.write_text("x")),
        "skill_yaml_bomb": bomb_skill,
        "skill_yaml_recursive": text_skill(lambda b: b.replace(b"parents: []",
                                                               b"parents: &r [*r]")),
        "skill_yaml_truncated": text_skill(lambda b: b[: len(b) // 3]),
        "skill_yaml_empty": text_skill(lambda b: b""),
        "skill_yaml_latin1": text_skill(lambda b: b.replace(b"Pick up", b"Pick \xe9up")),
        "skill_yaml_is_dir": lambda r: (yaml_of(r).unlink(), yaml_of(r).mkdir()),
        "skill_yaml_huge": text_skill(lambda b: b + b"\nnotes: '" + b"a" * 80_000_000 + b"'\n"),
        "skill_cov_scale_nan": edit_skill(lambda d: d["model"]["locals"]["object"]["kmp"].update(
            cov_scale=float("nan"))),
        "skill_duration_huge": edit_skill(lambda d: d["model"].update(duration=1e9)),
        "skill_fusion_iterations": edit_skill(lambda d: d["model"]["hyper"].update(
            fusion_iterations=10**9)),
        "skill_fake_parents": edit_skill(lambda d: (d["provenance"].update(
            parents=[{"skill": "a", "frame": "object"}, {"skill": "b", "frame": "target"}]),
            d.update(demos=[]))),
        "library_yaml_truncated": lambda r: (r / "library.yaml").write_text("format: clasp-lib"),
        "library_yaml_garbage": lambda r: (r / "library.yaml").write_bytes(b"\x00\xff[[["),
        "library_yaml_missing": lambda r: (r / "library.yaml").unlink(),
        "library_yaml_is_dir": lambda r: ((r / "library.yaml").unlink(),
                                          (r / "library.yaml").mkdir()),
        "skills_is_file": lambda r: (shutil.rmtree(r / "skills"), (r / "skills").write_text("x")),
        "skill_dir_is_file": lambda r: (shutil.rmtree(r / "skills" / "pick_and_place"),
                                        (r / "skills" / "pick_and_place").write_text("x")),
        "odd_dir_name": lambda r: (r / "skills" / "Bad Name").mkdir(),
        "demo_fifo": lambda r: (demo(r).unlink(), os.mkfifo(demo(r))),
        "skill_yaml_fifo": lambda r: (yaml_of(r).unlink(), os.mkfifo(yaml_of(r))),
        "library_yaml_fifo": lambda r: ((r / "library.yaml").unlink(),
                                        os.mkfifo(r / "library.yaml")),
        "demo_fortran_order": fortran,
    }


def probe_library(work: Path) -> dict:
    from skill_library import SkillLibrary

    base = work / "lib_base"
    SkillLibrary.init(base)
    bomb = work / "bomb.npz"
    _zip_bomb(bomb, 2.0)
    scene = work / "scene.yaml"
    scene.write_text(
        "objects:\n"
        "  - {label: apple, position: [0.5, -0.2, 0.04], quaternion: [0, 0, 0, 1], "
        "size: [0.075, 0.075, 0.075]}\n"
        "  - {label: plate, position: [0.5, 0.25, 0.01], quaternion: [0, 0, 0, 1], "
        "size: [0.26, 0.26, 0.02]}\n"
        "  - {label: potted_meat_can, position: [0.45, -0.1, 0.04], quaternion: [0, 0, 0, 1], "
        "size: [0.1, 0.05, 0.08]}\n"
        "  - {label: cracker_box, position: [0.55, 0.2, 0.1], quaternion: [0, 0, 0, 1], "
        "size: [0.16, 0.06, 0.21]}\n")
    script = work / "probe.clasp"
    script.write_text("/skills\ndon't pour the potted meat can into the cracker box\n"
                      "insert the apple into the plate\nno\n")
    counts = {"cases": 0, "tracebacks": 0, "hangs": 0, "library_down": 0, "broken_not_listed": 0,
              "no_repair_hint": 0, "run_error_events": 0}
    details = {}
    for name, damage in library_corruptions(bomb).items():
        root = work / "lib"
        if root.exists():
            shutil.rmtree(root)
        shutil.copytree(base, root)
        damage(root)
        counts["cases"] += 1
        runs = {
            "list": _clasp(["library", "list", "--library", str(root)], 60),
            "show": _clasp(["library", "show", "pick_and_place", "--library", str(root)], 60),
            "check": _clasp(["library", "check", "--library", str(root)], 60),
            "decide": _clasp(["decide", "pour the potted meat can into the cracker box",
                              "--scene", str(scene), "--library", str(root)], 120),
            "run": _clasp(["run", str(script), "--library", str(root), "--json"], 180),
        }
        tb = [k for k, r in runs.items() if "Traceback" in r["err"] or "Traceback" in r["out"]]
        hang = [k for k, r in runs.items() if r["hang"]]
        layout = name.startswith(("library_yaml", "skills_is"))
        pour_ok = "pick_and_pour" in runs["list"]["out"]
        decided = "match" in runs["decide"]["out"] or "pick_and_pour" in runs["decide"]["out"]
        down = not layout and not (pour_ok and decided)
        listed = "broken" in (runs["list"]["out"] + runs["list"]["err"]).lower() or \
            "pick_and_place" in runs["list"]["err"]
        not_listed = not layout and not name.startswith(("odd_", "skill_dir_is_file")) \
            and "pick_and_place" not in runs["list"]["out"] and not listed
        hint = layout and not any("--repair" in r["err"] + r["out"] for r in runs.values())
        counts["tracebacks"] += bool(tb)
        counts["hangs"] += bool(hang)
        counts["library_down"] += down
        counts["broken_not_listed"] += not_listed
        counts["no_repair_hint"] += hint
        counts["run_error_events"] += 0 if layout else runs["run"]["out"].count('"event": "error"')
        details[name] = {"tracebacks": tb, "hangs": hang, "down": down,
                         "seconds": {k: r.get("seconds") for k, r in runs.items()},
                         "list": (runs["list"]["out"] + runs["list"]["err"])[-400:],
                         "first_error": next((r["err"][-300:] for r in runs.values() if r["err"]),
                                             "")}
    return {"counts": counts, "details": details}


# ============================================================================ kill -9
KILL_CHILD = r"""
import os, sys, json, random, numpy as np
from pathlib import Path
from skill_library import SkillLibrary, Skill, make_provenance
from core.robot.recording import Recording
root, src, seed = Path(sys.argv[1]), Path(sys.argv[2]), int(sys.argv[3])
rng = random.Random(seed)
lib = SkillLibrary(root)
base = SkillLibrary(src).load("pick_and_place")
print("ready", flush=True)
k = seed * 1000
while True:
    k += 1
    op = rng.random()
    recs = [Recording(r.time, r.position, r.quaternion, r.gripper, r.objects, r.objects_end,
                      {**r.meta, "v": k}, r.rate) for r in base.recordings[: rng.choice([2, 3, 4])]]
    prov = make_provenance(n_demos=len(recs), frames=base.provenance.get("frames", "centre"),
                           version_tag=k)
    sk = Skill(base.name, base.model, base.schema, recs, prov)
    if op < 0.45:
        lib.add(sk, overwrite=True)
    elif op < 0.65:
        lib.save_recordings("pick_and_place", recs[:1])
    elif op < 0.85:
        other = Skill("copy_" + str(k % 3), base.model,
                      base.schema.__class__.from_dict({**base.schema.to_dict(),
                                                       "skill_name": "copy_" + str(k % 3)}),
                      recs, prov)
        lib.add(other, overwrite=True)
    else:
        lib.import_yaml(str(src / "export.yaml"), overwrite=True)
"""


def _leftovers(root: Path) -> dict:
    from skill_library import SkillLibrary

    tmp_dirs = [p for p in (root / "skills").iterdir() if p.name.startswith(".tmp-")]
    tmp_files = [p for p in root.rglob("*.tmp") if p.is_file()
                 and "trash" not in p.relative_to(root).parts
                 and not any(q.name.startswith(".tmp-") for q in p.parents)]
    lib = SkillLibrary(root)
    orphans = 0
    import yaml

    for name in lib.names():
        doc = yaml.load((root / "skills" / name / "skill.yaml").read_text(),
                        Loader=yaml.CSafeLoader)
        used = set(doc["demos"])
        orphans += sum(1 for p in (root / "skills" / name / "demos").glob("*.npz")
                       if f"demos/{p.name}" not in used)
    return {"tmp_dirs": len(tmp_dirs), "tmp_files": len(tmp_files), "unreferenced_npz": orphans}


def probe_kills(work: Path, kills: int, seed: int) -> dict:
    import numpy as np

    from skill_library import SkillLibrary

    src = work / "kill_src"
    SkillLibrary.init(src).export_yaml("pick_and_place", src / "export.yaml")
    root = work / "kill_lib"
    SkillLibrary.init(root)
    rng = random.Random(seed)
    corruptions, examples = 0, []
    reference = SkillLibrary(src).load("pick_and_place")
    ref_pos = reference.model.predict({"object": _f([0.5, -0.2, 0.04]),
                                       "target": _f([0.5, 0.25, 0.01])}, 50).position
    for i in range(kills):
        p = subprocess.Popen([sys.executable, "-c", KILL_CHILD, str(root), str(src), str(i)],
                             env=env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                             text=True)
        assert p.stdout.readline().strip() == "ready", p.stderr.read()
        time.sleep(rng.uniform(0.05, 2.5))
        if p.poll() is not None:
            examples.append(f"child exited early: {p.stderr.read()[-500:]}")
        p.send_signal(signal.SIGKILL)
        p.wait()
        try:
            lib = SkillLibrary(root)
            for name in lib.names():
                s = lib.load(name)
                if s.frame_names != ["object", "target"]:
                    continue
                pos = s.model.predict({"object": _f([0.5, -0.2, 0.04]),
                                       "target": _f([0.5, 0.25, 0.01])}, 50).position
                tag = s.provenance.get("version_tag")
                tags = {r.meta.get("v") for r in s.recordings}
                if not np.array_equal(pos, ref_pos) or (tag is not None and tags != {tag}):
                    corruptions += 1
                    examples.append(f"kill {i}: {name} mixes versions {tag} / {tags}")
        except Exception as exc:
            corruptions += 1
            examples.append(f"kill {i}: {type(exc).__name__}: {str(exc)[:300]}")
    before = _leftovers(root)
    check = _clasp(["library", "check", "--library", str(root)], 300)
    reported = len([ln for ln in check["out"].splitlines() if ln.strip()])
    repair = _clasp(["library", "check", "--repair", "--library", str(root)], 300)
    after = _leftovers(root)
    ok_after = True
    try:
        lib = SkillLibrary(root)
        for name in lib.names():
            lib.load(name)
    except Exception as exc:
        ok_after = False
        examples.append(f"after repair: {exc}")
    recheck = _clasp(["library", "check", "--library", str(root)], 300)
    return {"counts": {"kills": kills, "corruptions": corruptions, **before,
                       "check_lines": reported, "check_tracebacks": "Traceback" in check["err"],
                       "repair_code": repair["code"],
                       "after_repair": after, "loads_after_repair": ok_after,
                       "check_after_repair_lines": len(recheck["out"].splitlines())},
            "examples": examples[:10], "repair_err": repair["err"][-300:]}


def _f(p):
    from core.tpkmp import Frame

    return Frame(p, [0, 0, 0, 1])


# ============================================================================ command files
def probe_commands(work: Path) -> dict:
    from skill_library import SkillLibrary

    lib = work / "cmd_lib"
    SkillLibrary.init(lib)
    big = "a" * 50_000_000
    files = {
        "binary_garbage": os.urandom(4000),
        "latin1_line": b"/skills\nput the apple on the plate \xe9\n",
        "rtl_override": "/skills\nput the apple on the \u202eetalp\u202c plate\n".encode(),
        "bidi_isolate": "\u2067/skills\u2069\n".encode(),
        "slash_bare": b"/\n",
        "slash_space": b"/ \n",
        "scene_seed_missing": b"/scene tabletop --seed\n",
        "scene_seed_word": b"/scene tabletop --seed many\n",
        "perception_bad": b"/perception vision lots\n",
        "unclosed_quote": b"/scene \"tabletop\n",
        "library_50mb": f"/library {big}\n".encode(),
        "scene_50mb": f"/scene {big}\n".encode(),
        "command_50mb": f"put the {big} on the plate\n".encode(),
        "nul_bytes": b"/skills\x00\x00\n",
        "dev_zero": None,
    }
    counts = {"cases": len(files), "tracebacks": 0, "hangs": 0, "index_errors": 0,
              "bidi_shown": 0, "longest_line": 0, "decode_error_without_line": 0}
    details = {}
    for name, data in files.items():
        path = work / f"{name}.clasp"
        if data is None:
            path = Path("/dev/zero")
        else:
            path.write_bytes(data)
        r = _clasp(["run", str(path), "--library", str(lib)], 120)
        text = r["out"] + r["err"]
        lines = text.splitlines() or [""]
        longest = max(len(ln) for ln in lines)
        tb = "Traceback" in text
        counts["tracebacks"] += tb
        counts["hangs"] += r["hang"]
        counts["index_errors"] += "IndexError" in text
        counts["bidi_shown"] += any(c in text for c in BIDI)
        counts["longest_line"] = max(counts["longest_line"], longest)
        if name in ("binary_garbage", "latin1_line"):
            counts["decode_error_without_line"] += f"{path}: line " not in text
        details[name] = {"code": r["code"], "traceback": tb, "longest_line": longest,
                         "seconds": r.get("seconds"),
                         "tail": "\n".join(ln[:200] for ln in lines[-3:])}
    return {"counts": counts, "details": details}


# ============================================================================ symlinks
def probe_symlinks(work: Path) -> dict:
    from skill_library import SkillLibrary

    counts = {"cases": 0, "writes_outside": 0, "reads_outside": 0, "tracebacks": 0}
    details = {}

    def fresh() -> tuple[Path, Path]:
        root, outside = work / "sym_lib", work / "outside"
        for p in (root, outside):
            if p.exists():
                shutil.rmtree(p)
        SkillLibrary.init(root)
        outside.mkdir()
        return root, outside

    def attempt(name, fn):
        counts["cases"] += 1
        try:
            details[name] = fn()
        except Exception as exc:
            details[name] = f"{type(exc).__name__}: {str(exc)[:200]}"
            counts["tracebacks"] += exc.__class__.__name__ != "LibraryError"

    root, _ = fresh()
    export = work / "sym_export.yaml"
    SkillLibrary(root).export_yaml("pick_and_place", export)

    def skill_dir_link():
        root, outside = fresh()
        skill = root / "skills" / "pick_and_place"
        shutil.rmtree(skill)
        skill.symlink_to(outside, target_is_directory=True)
        r = _clasp(["library", "import", str(export), "--overwrite", "--library", str(root)])
        written = sorted(str(p.relative_to(outside)) for p in outside.rglob("*"))
        counts["writes_outside"] += bool(written)
        return {"code": r["code"], "written_outside": written[:6], "err": r["err"][-200:]}

    def demo_link():
        root, outside = fresh()
        secret = outside / "secret.npz"
        demo = root / "skills" / "pick_and_place" / "demos" / "demo_001.npz"
        shutil.copy(demo, secret)
        demo.unlink()
        demo.symlink_to(secret)
        lib = SkillLibrary(root)
        try:
            lib.load("pick_and_place")
            counts["reads_outside"] += 1
            return "loaded through the link"
        except Exception as exc:
            return f"{type(exc).__name__}: {str(exc)[:200]}"

    def demo_link_passwd():
        root, _ = fresh()
        demo = root / "skills" / "pick_and_place" / "demos" / "demo_001.npz"
        demo.unlink()
        demo.symlink_to("/etc/passwd")
        r = _clasp(["library", "show", "pick_and_place", "--library", str(root)])
        counts["reads_outside"] += "root:" in r["out"] + r["err"]
        counts["tracebacks"] += "Traceback" in r["err"]
        return {"code": r["code"], "err": r["err"][-200:]}

    def demos_dir_link():
        root, outside = fresh()
        demos = root / "skills" / "pick_and_place" / "demos"
        shutil.copytree(demos, outside / "demos")
        shutil.rmtree(demos)
        demos.symlink_to(outside / "demos", target_is_directory=True)
        before = _hash_tree(outside)
        lib = SkillLibrary(root)
        skill = None
        try:
            skill = lib.load("pick_and_place")
            counts["reads_outside"] += 1
        except Exception:
            pass
        try:
            if skill is not None:
                lib.save_recordings("pick_and_place", skill.recordings[:1])
        except Exception:
            pass
        counts["writes_outside"] += _hash_tree(outside) != before
        return "done"

    def trash_link():
        root, outside = fresh()
        (root / "trash").symlink_to(outside, target_is_directory=True)
        r = _clasp(["library", "delete", "pick_and_pour", "--library", str(root)])
        counts["writes_outside"] += any(outside.iterdir())
        return {"code": r["code"], "err": r["err"][-200:]}

    def new_skill_link():
        root, outside = fresh()
        (root / "skills" / "fresh_skill").symlink_to(outside, target_is_directory=True)
        r = _clasp(["library", "import", str(export), "--name", "fresh_skill", "--library",
                    str(root)])
        counts["writes_outside"] += any(outside.iterdir())
        return {"code": r["code"], "err": r["err"][-200:]}

    def export_link():
        root, outside = fresh()
        target = outside / "victim.txt"
        target.write_text("keep")
        link = work / "export_link.yaml"
        if link.is_symlink() or link.exists():
            link.unlink()
        link.symlink_to(target)
        _clasp(["library", "export", "pick_and_place", "-o", str(link), "--library", str(root)])
        counts["writes_outside"] += target.read_text() != "keep"
        return "done"

    for name, fn in [("skill_dir_link", skill_dir_link), ("demo_link", demo_link),
                     ("demo_link_passwd", demo_link_passwd), ("demos_dir_link", demos_dir_link),
                     ("trash_link", trash_link), ("new_skill_link", new_skill_link),
                     ("export_link", export_link)]:
        attempt(name, fn)
    return {"counts": counts, "details": details}


# ============================================================================ main
def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--cases", type=int, default=360)
    p.add_argument("--kills", type=int, default=60)
    p.add_argument("--seed", type=int, default=17)
    p.add_argument("--only", action="append", default=None,
                   choices=["fuzz", "library", "kills", "commands", "symlinks"])
    p.add_argument("--keep", metavar="DIR", help="work here and keep the files")
    p.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    args = p.parse_args(argv)
    if args.worker:
        worker_main()
        return 0
    work = Path(args.keep) if args.keep else Path(tempfile.mkdtemp(prefix="clasp-probe-"))
    work.mkdir(parents=True, exist_ok=True)
    out: dict = {"code": str(CODE)}
    t0 = time.perf_counter()
    try:
        for name, fn in (("fuzz", lambda w: probe_fuzz(w, args.cases, args.seed)),
                         ("library", probe_library),
                         ("kills", lambda w: probe_kills(w, args.kills, args.seed)),
                         ("commands", probe_commands), ("symlinks", probe_symlinks)):
            if args.only and name not in args.only:
                continue
            sub = work / name
            sub.mkdir(exist_ok=True)
            t1 = time.perf_counter()
            out[name] = fn(sub)
            out[name]["seconds"] = round(time.perf_counter() - t1, 1)
            print(f"{name}: {json.dumps(out[name]['counts'])}", file=sys.stderr, flush=True)
    finally:
        if not args.keep:
            shutil.rmtree(work, ignore_errors=True)
    out["seconds"] = round(time.perf_counter() - t0, 1)
    print(json.dumps(out, indent=1, default=str))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
