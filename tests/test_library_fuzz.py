"""Fuzzed skill files: every mutation is refused naming the field, or loads as a usable skill.

A seeded generator mutates an exported skill and an in-library ``skill.yaml`` (truncation, byte
flips, wrong types, NaN / inf / huge values, non-SPD covariances, bad quaternions, alias bombs,
explicit tags, oversized strings and files, faked provenance, broken demonstrations). Each case
is imported (the export) or loaded (the ``skill.yaml``) under a time limit and must be either

- refused with a :class:`LibraryError` whose message names the file and a field, or
- accepted, and then predict a finite trajectory inside the workspace, at its demonstrations'
  frames and at frames it never saw;

never a hang, never another exception, and the library's other skill unchanged by hash.
"""

from __future__ import annotations

import copy
import hashlib
import math
import random
import re
import shutil
import signal
import time
from pathlib import Path

import numpy as np
import pytest
import yaml
from library_support import make_schema, make_skill, single_blas_thread, unseen_frames

from core.assistant.frames import skill_recording_frames
from core.tpkmp import compose
from skill_library import LibraryError, Skill, SkillLibrary, make_provenance
from skill_library.library import load_skill_dir
from skill_library.yaml_io import dump_yaml

CASES = 75
"""Cases per source document; four sources (export and skill.yaml of a learned and of a
composed skill): 300 cases in the default run, 2000 in the slow one."""
TIME_LIMIT = 5.0
"""Seconds one case may take (import or load, then the checks)."""
WORKSPACE = ((-1.5, 1.5), (-1.5, 1.5), (-0.5, 2.0))
"""Where a predicted TCP must stay (m, robot base frame)."""


@pytest.fixture(scope="module", autouse=True)
def _one_blas_thread():
    with single_blas_thread():
        yield


# ---------------------------------------------------------------------------- generator
NUMBERS = [math.nan, math.inf, -math.inf, 1e308, -1e308, 0.0, -1.0, 1e9, 2**70, 1e-320]
OTHERS = ["x", None, [], {}, True, [1.0], {"a": 1}, "1.0"]


def _paths(doc, path=()):
    """(path, value) of every leaf, and of every container, depth first."""
    yield path, doc
    if isinstance(doc, dict):
        for k, v in doc.items():
            yield from _paths(v, (*path, k))
    elif isinstance(doc, list):
        idx = range(len(doc)) if len(doc) <= 12 else (0, len(doc) // 2, len(doc) - 1)
        for i in idx:
            yield from _paths(doc[i], (*path, i))


def _set(doc, path, value):
    for k in path[:-1]:
        doc = doc[k]
    doc[path[-1]] = value


def _kmps(doc):
    return [loc["kmp"] for loc in doc["model"]["locals"].values()]


def _bomb(doc: dict, where: tuple) -> str:
    """Billion laughs: ten anchored lists of nine aliases each, referenced at ``where``."""
    d = copy.deepcopy(doc)
    _set(d, where, "__BOMB__")
    head = "".join(f"_b{i}: &a{i} [" + ", ".join([f"*a{i - 1}" if i else '"lol"'] * 9) + "]\n"
                   for i in range(10))
    return head + dump_yaml(d).replace("__BOMB__", "*a9")


def mutate(rng: random.Random, doc: dict, text: str) -> tuple[str, bytes]:
    """One mutation of a skill document (parsed ``doc``, serialised ``text``)."""
    kind = rng.choice(["truncate", "flip", "number", "type", "sigma", "quaternion", "scalar",
                       "duration", "hyper", "bomb", "tag", "string", "provenance",
                       "recording", "drop"])
    d = copy.deepcopy(doc)
    kmp = rng.choice(_kmps(d))
    if kind == "truncate":
        data = text.encode()
        return kind, data[: rng.randrange(len(data))]
    if kind == "flip":
        data = bytearray(text.encode())
        for _ in range(rng.randint(1, 6)):
            data[rng.randrange(len(data))] ^= 1 << rng.randrange(8)
        return kind, bytes(data)
    if kind == "number":
        leaves = [p for p, v in _paths(d) if isinstance(v, int | float)
                  and not isinstance(v, bool) and p]
        _set(d, rng.choice(leaves), rng.choice(NUMBERS))
    elif kind == "type":
        _set(d, rng.choice([p for p, _ in _paths(d) if p]), copy.deepcopy(rng.choice(OTHERS)))
    elif kind == "sigma":
        i = rng.randrange(len(kmp["sigma"]))
        m = kmp["sigma"][i]
        how = rng.randrange(4)
        if how == 0:
            kmp["sigma"][i] = [[-v for v in row] for row in m]
        elif how == 1:
            m[0][1] += 0.25  # asymmetric
        elif how == 2:
            kmp["sigma"][i] = [[1.0] * len(m) for _ in m]  # rank one
        else:
            m[5][5] = -abs(m[5][5])
    elif kind == "quaternion":
        loc = rng.choice(list(d["model"]["locals"].values()))
        loc["aux_quaternion"] = rng.choice([[0, 0, 0, 0], [2, 0, 0, 0], [0.5, 0.5, 0.5, 0.6]])
    elif kind == "scalar":
        key = rng.choice(["cov_scale", "length_scale", "lambda_mean", "lambda_cov"])
        kmp[key] = rng.choice([-1.0, 0.0, math.nan, 1e300, "auto"])
    elif kind == "duration":
        d["model"]["duration"] = rng.choice([1e9, 3600.0, 0.0, -5.0, math.nan, 0.1])
    elif kind == "hyper":
        key, value = rng.choice([("fusion_iterations", 10**9), ("fusion_iterations", 0),
                                 ("fusion_floor", [math.nan, math.nan]),
                                 ("fusion_floor", [-1.0, 0.02]), ("n_reference", 10**7),
                                 ("governance", {"phase": [0, 1], "weights": "all"})])
        d["model"].setdefault("hyper", {})[key] = value
    elif kind == "bomb":
        return kind, _bomb(doc, rng.choice([("provenance", "parents"), ("schema", "verbs"),
                                            ("provenance", "extra")])).encode()
    elif kind == "tag":
        d["provenance"]["created"] = "__TAG__"
        tag = rng.choice(["!!python/object/apply:os.system ['true']", "!!binary aGk=",
                          "!!set {a, b}", "!!timestamp 2001-12-14"])
        return kind, dump_yaml(d).replace("'__TAG__'", tag).replace("__TAG__", tag).encode()
    elif kind == "string":
        where = rng.choice(["name", "explanation", "scene", "file"])
        if where == "file":  # over the file size cap: refused before it is parsed
            return "file_size", (text + "\n#" + "x" * (17 * 2**20) + "\n").encode()
        big = "a" * rng.choice([65, 5000, 300_000])
        if where == "name":
            d["name"] = big
        elif where == "explanation":
            d["schema"]["explanation"] = big
        else:
            d["provenance"]["scene"] = big
    elif kind == "provenance":
        how = rng.randrange(3)
        if how == 0:  # a learned skill claims parents and drops its recordings
            d["provenance"]["parents"] = [{"skill": "a", "frame": "apple"},
                                          {"skill": "b", "frame": "plate"}]
            d["demonstrations" if "demonstrations" in d else "demos"] = []
        elif how == 1:
            d["provenance"]["n_demos"] = rng.choice([10**12, -4])
        else:
            d["provenance"]["parents"] = [{"skill": "../../etc", "frame": 3}]
    elif kind == "recording" and "demonstrations" in d and d["demonstrations"]:
        r = rng.choice(d["demonstrations"])
        how = rng.randrange(5)
        if how == 0:
            r["rate"] = rng.choice([-100.0, "fast", 0.0])
        elif how == 1:
            r["objects"][0].pop("label")
        elif how == 2:
            r["objects"][0]["position"] = [math.nan, 0.0, 1e308]
        elif how == 3:
            r["time"] = list(reversed(r["time"]))
        else:
            r["quaternion"] = [[0.0] * 4 for _ in r["quaternion"]]
    elif kind == "drop":
        containers = [(p, v) for p, v in _paths(d) if isinstance(v, dict) and v]
        _, c = rng.choice(containers)
        c.pop(rng.choice(list(c)))
    return kind, dump_yaml(d).encode()


# ---------------------------------------------------------------------------- checks
def _tree_hash(root: Path) -> str:
    h = hashlib.sha256()
    for p in sorted(root.rglob("*")):
        if p.is_file():
            h.update(p.relative_to(root).as_posix().encode() + p.read_bytes())
    return h.hexdigest()


class _TimeoutError(Exception):
    pass


def _alarm(signum, frame):
    raise _TimeoutError


def _assert_usable(skill: Skill) -> None:
    """A finite trajectory inside the workspace at each demonstration's frames (found as the
    app finds them) and at unseen frames, over the skill's own duration."""
    assert 0.5 <= skill.duration <= 120.0
    roles = {f: skill.schema.parameters[r].object
             for f, r in zip(skill.frame_names, skill.schema.object_order, strict=True)}
    frame_sets = [skill_recording_frames(skill, r.objects, roles) for r in skill.recordings[:2]]
    if skill.frame_names == ["apple", "plate"]:
        frame_sets.append(unseen_frames())
    if not frame_sets:
        frame_sets.append({f: unseen_frames()[k] for f, k in zip(skill.frame_names,
                                                                 ["apple", "plate"],
                                                                 strict=False)})
    phase = np.linspace(0.0, 1.0, max(100, int(skill.duration * 50)))
    for frames in frame_sets:
        traj = skill.model.predict(frames, phase)
        for key in ("position", "quaternion", "gripper", "covariance"):
            assert np.all(np.isfinite(getattr(traj, key))), key
        for k, (lo, hi) in enumerate(WORKSPACE):
            assert lo <= traj.position[:, k].min() and traj.position[:, k].max() <= hi


def _field_named(message: str, file: Path) -> bool:
    m = re.match(re.escape(str(file)) + r": field (\S.*?): ", message)
    return m is not None


# ---------------------------------------------------------------------------- the test
@pytest.fixture(scope="module")
def sources(tmp_path_factory):
    """Export and skill.yaml texts of a learned skill and of a composed one."""
    work = tmp_path_factory.mktemp("fuzz_sources")
    learned = make_skill("pick_and_place")
    model = compose([(learned.model, "apple"), (learned.model, "plate")])
    composed = Skill("composed_place", model, make_schema("composed_place"), [],
                     make_provenance(parents=[{"skill": "pick_and_place", "frame": "apple"},
                                              {"skill": "pick_and_place", "frame": "plate"}]))
    lib = SkillLibrary(work / "lib")
    out = {}
    for s in (learned, composed):
        lib.add(s)
        out[f"{s.name}.export"] = lib.export_yaml(s.name)
        out[f"{s.name}.skill"] = (lib.path(s.name) / "skill.yaml").read_text()
    return lib, out


@pytest.mark.parametrize("cases, seed", [
    pytest.param(CASES, 20260917, id="default"),
    pytest.param(500, 7, id="large", marks=pytest.mark.slow),
])
def test_fuzzed_skill_files_are_refused_by_field_or_usable(tmp_path, sources, cases, seed):
    source_lib, texts = sources
    base = SkillLibrary(tmp_path / "base")
    base.add(make_skill("other_skill", model=source_lib.load("pick_and_place").model))
    other = _tree_hash(base.path("other_skill"))
    rng = random.Random(seed)
    outcomes: dict[str, int] = {}
    slowest = 0.0
    old = signal.signal(signal.SIGALRM, _alarm)
    try:
        for key, text in texts.items():
            doc = yaml.safe_load(text)
            name, kind_of_file = key.split(".")
            for i in range(cases):
                kind, data = mutate(rng, doc, text)
                root = tmp_path / "lib"
                if root.exists():
                    shutil.rmtree(root)
                shutil.copytree(base.root, root)
                lib = SkillLibrary(root)
                if kind_of_file == "export":
                    file = tmp_path / f"case_{i}.yaml"
                    file.write_bytes(data)
                else:  # the skill.yaml of a skill in the library (its recordings beside it)
                    shutil.copytree(source_lib.path(name), lib.path(name))
                    file = lib.path(name) / "skill.yaml"
                    file.write_bytes(data)
                t0 = time.perf_counter()
                signal.setitimer(signal.ITIMER_REAL, TIME_LIMIT)
                try:
                    try:
                        if kind_of_file == "export":
                            skill = lib.import_yaml(file, name="imported")
                            skill = SkillLibrary(root).load("imported")
                        else:
                            skill = SkillLibrary(root).load(name)
                    except LibraryError as exc:
                        assert _field_named(str(exc), file), (kind, str(exc)[:300])
                        assert len(str(exc)) < 3000, (kind, len(str(exc)))
                        outcome = "refused"
                    else:
                        _assert_usable(skill)
                        outcome = "accepted"
                except _TimeoutError:
                    pytest.fail(f"case {key}/{i} ({kind}) took over {TIME_LIMIT} s")
                finally:
                    signal.setitimer(signal.ITIMER_REAL, 0)
                slowest = max(slowest, time.perf_counter() - t0)
                outcomes[outcome] = outcomes.get(outcome, 0) + 1
                assert _tree_hash(root / "skills" / "other_skill") == other, (key, i, kind)
                assert not [p for p in (root / "skills").iterdir() if p.name.startswith(".")]
    finally:
        signal.signal(signal.SIGALRM, old)
    total = sum(outcomes.values())
    assert total == 4 * cases >= 200
    # both outcomes occur: the generator makes harmless mutations too (a changed digit)
    assert outcomes.get("refused", 0) > total / 2 and outcomes.get("accepted", 0) > total / 50, \
        outcomes
    assert slowest < TIME_LIMIT


def test_unmutated_sources_load_and_predict(sources):
    source_lib, _ = sources
    for name in ("pick_and_place", "composed_place"):
        skill = load_skill_dir(source_lib.path(name), name, confine=True)
        _assert_usable(skill)
