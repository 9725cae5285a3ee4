"""The suites: what to train, which trials to run, how to summarise them.

Each suite is a :class:`Suite` with three steps: ``jobs`` (skills to learn from scripted
demonstrations, run in worker processes), ``prepare`` (main-process work on the trained library:
layouts, compositions, decisions; returns the trial specs and any records decided without
execution) and ``summarize`` (the rows of the report, from the records' physics outcomes only).

Every draw comes from :func:`core.evaluation.splits.derive_seed` of the run's split and base seed,
so ``dev`` and ``test`` never share a demonstration or a layout. Trial layouts cover the
reachable table (:mod:`core.evaluation.workspace`), half of them away from every demonstrated
pose; objects are perceived with vision (one camera) unless a row says otherwise (the ``truth``
rows are ablations, labelled). Experiment constants are module-level data here.
"""

from __future__ import annotations

import hashlib
import math
import shutil
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml

from core.evaluation.compose import compose_skills, finite
from core.evaluation.records import summarize, summarize_gap
from core.evaluation.splits import derive_seed

__all__ = ["SUITES", "Context", "Suite", "code_hash", "run_suite"]

OBJECT_SET = ["apple", "potted_meat_can", "cracker_box", "master_chef_can", "bearing_ring"]
"""The object-generalisation suite: train on each, test on each (paper: YCB objects + ring)."""
COMPOSITION_PICKS = ["apple", "potted_meat_can", "cracker_box", "master_chef_can"]
COMPOSITION_PLACES = ["plate", "potted_meat_can", "cracker_box", "master_chef_can"]
"""The paper's composition matrix: pick each of these x place on each of those."""
COMPOSITION_SKILLS = [(0, 0), (1, 2), (2, 3), (3, 1)]
"""The four trained pick-and-place skills as (pick index, place index): each pick object and each
place object is demonstrated once, never onto itself. Cell (i, j) takes the grasp of the skill
that picks ``COMPOSITION_PICKS[i]`` and the place of the one that places on
``COMPOSITION_PLACES[j]``; a cell whose two objects are the same kind uses a second instance."""
POUR = {"source": "cracker_box", "target": "master_chef_can"}
POSE_MODES = [("vision", 1), ("manual", 1), ("vision", 2)]
INSERT_COMMAND = "Insert the bearing ring into the measurement station"
USER_COMMANDS = {"pick_and_place": "put the apple on the plate",
                 "pick_and_pour": "pour the potted meat can into the cracker box"}
"""The user-path suite's commands, one per shipped seed skill (as a new user types them)."""
USER_SCENES = {"pick_and_place": ["tabletop", "pick_place"],
               "pick_and_pour": ["tabletop", "pick_pour"]}
"""The app's scenes that offer each seed skill's objects."""
GAP_FILE = Path(__file__).with_name("gap_requests.yaml")
DEFAULT_TRIALS = {"object": 25, "pose": 20, "composition": 16, "gap": 40, "insert": 10,
                  "user": 10}
"""Default size per base seed (object: trials over the 25 cells; pose and insert:
configurations, each run in every variant; composition: cells; gap: requests; user: scene seeds
per skill and scene)."""
ABLATION = "truth"
"""The perception of the ablation rows (simulator poses instead of vision)."""
_HASHED = ("core/tpkmp", "core/robot", "core/objects", "core/assistant", "core/vlm",
           "skill_library")


def code_hash() -> str:
    """Digest of the code that records demonstrations and learns skills (every ``.py`` file of
    the packages in ``_HASHED``): part of the training cache key, so a cached skill is always
    the one this code would train."""
    root = Path(__file__).resolve().parents[2]
    h = hashlib.sha256()
    for pkg in _HASHED:
        for f in sorted((root / pkg).rglob("*.py")):
            h.update(str(f.relative_to(root)).encode())
            h.update(f.read_bytes())
    return h.hexdigest()[:12]


@dataclass
class Context:
    """Where a run keeps its libraries and how it trains.

    Attributes
    ----------
    work : Path
        Working directory: ``train/<job>-<hash>/`` one library per learned skill (the cache),
        ``library/`` the suites' shared library (trial workers load skills from there).
    split : str
        ``dev`` or ``test``.
    seed : int
        Base seed.
    demos : int
        Demonstrations per skill (the paper: 4).
    style : str
        The demonstrator's style (``scripted``).
    pour : dict
        The pose suite's pour pair, ``{"source", "target"}`` (default :data:`POUR`).
    ablation : bool
        Also run the truth-perception ablation rows.
    trained : dict
        Job key -> result of :func:`core.evaluation.trials.train_skill`.
    """

    work: Path
    split: str = "dev"
    seed: int = 0
    demos: int = 4
    style: str = "scripted"
    pour: dict = field(default_factory=lambda: dict(POUR))
    ablation: bool = True
    trained: dict = field(default_factory=dict)
    _reasoner: object = None
    _installed: set = field(default_factory=set)
    _hash: str = ""

    @property
    def library_dir(self) -> Path:
        return self.work / "library"

    def draw(self, *path: int) -> int:
        """A seed for one draw of this run (see :func:`derive_seed`)."""
        return derive_seed(self.split, self.seed, *path)

    def library(self, name: str = "library", keys: list[str] | None = None,
                fresh: bool = False):
        """A library at ``work/name`` holding the trained skills of ``keys`` (default all);
        ``fresh`` empties it first."""
        from skill_library.library import SkillLibrary

        if fresh:
            shutil.rmtree(self.work / name, ignore_errors=True)
            self._installed = {k for k in self._installed if k[0] != name}
        lib = SkillLibrary.init(self.work / name, empty=True)
        for key in keys if keys is not None else list(self.trained):
            t = self.trained[key]
            if t["name"] is not None and (name, key) not in self._installed:
                lib.add(SkillLibrary(t["job"]["library"]).load(t["name"]), overwrite=True)
                self._installed.add((name, key))
        return lib

    @property
    def reasoner(self):
        if self._reasoner is None:
            from core.vlm.reasoner import make_reasoner

            self._reasoner = make_reasoner("embedded")
        return self._reasoner

    def job(self, key: str, task: str, roles: dict, index: int) -> dict:
        """A training job; its library directory is keyed by everything that decides the skill:
        the task, objects, number and style of demonstrations, their seed and the code."""
        if not self._hash:
            self._hash = code_hash()
        seed = self.draw(0, index)
        ident = repr((task, sorted(roles.items()), self.demos, self.style, seed, self._hash))
        digest = hashlib.sha256(ident.encode()).hexdigest()[:10]
        return {"key": key, "library": str(self.work / "train" / f"{key}-{digest}"),
                "task": task, "roles": roles, "n": self.demos, "seed": seed, "name": key,
                "style": self.style, "code": self._hash}

    def failed(self, *keys: str) -> str | None:
        """Why one of these skills could not be trained (None if all were)."""
        for key in keys:
            if self.trained[key].get("error"):
                return f"training {key} failed: {self.trained[key]['error']}"
        return None

    def trial_seed(self, suite_index: int, k: int) -> int:
        return self.draw(1 + suite_index, k)

    def demos_of(self, key: str, role: str) -> list:
        """Demonstrated poses of the object bound to ``role`` in the skill of job ``key``."""
        from core.evaluation.workspace import demo_poses
        from skill_library.library import SkillLibrary

        t = self.trained[key]
        if t["name"] is None:
            return []
        skill = SkillLibrary(t["job"]["library"]).load(t["name"])
        label = skill.schema.parameters[role].object
        return demo_poses(skill.recordings).get(label, [])


class Suite:
    """Base: ``name``, ``index`` (for seeds); subclasses fill the three steps."""

    name = ""
    index = 0

    def jobs(self, ctx: Context, n: int) -> dict[str, dict]:
        return {}

    def prepare(self, ctx: Context, n: int) -> tuple[list[dict], list[dict], dict]:
        """(trial specs to execute, records decided without execution, extra report data)."""
        raise NotImplementedError

    def summarize(self, records: list[dict], extra: dict) -> dict[str, dict]:
        """Report rows: key -> ``{"successes", "trials", ...}``."""
        raise NotImplementedError

    def unrun(self, spec: dict, why: str) -> dict:
        """The record of a trial that cannot run (its skill could not be trained): a failure."""
        return {**{k: spec.get(k) for k in ("suite", "group", "index", "seed", "skill",
                                            "bindings", "config", "perception")},
                "decision": "none", "success": False, "reason": why}

    def spec(self, ctx: Context, k: int, **fields) -> dict:
        base = {"suite": self.name, "index": k, "seed": ctx.trial_seed(self.index, k),
                "base_seed": ctx.seed, "split": ctx.split,
                "library": str(ctx.library_dir), "perception": "vision", "cameras": 1,
                "symmetric": True, "scene_kwargs": {}, "config": {}}
        base.update(fields)
        return base

    def variants(self, ctx: Context, spec: dict, start: int) -> list[dict]:
        """The spec as run (vision) and, with the ablation on, the same trial on truth."""
        out = [{**spec, "index": start}]
        if ctx.ablation:
            out.append({**spec, "index": start + 1, "group": f"{spec['group']}|{ABLATION}",
                        "perception": ABLATION})
        return out


def _layout(ctx: Context, suite: Suite, k: int, demos: dict, novel: bool,
            labels: list[str]):
    """The trial layout of configuration ``k`` and whether the arm can reach every object."""
    from core.evaluation.workspace import arm_can_reach, sample_layout

    rng = np.random.default_rng(ctx.draw(1 + suite.index, k, 7))
    lay = sample_layout(rng, labels, demos, novel)
    reach = {lb: arm_can_reach(lb, pose) for lb, pose in lay.poses.items()}
    return lay, all(reach.values())


def _pins(lay) -> dict:
    return {lb: [round(x, 4), round(y, 4), round(yaw, 5)] for lb, (x, y, yaw) in lay.poses.items()}


def _second(label: str, taken: str) -> str:
    """``label``, or its second instance if ``taken`` is already that object."""
    return f"{label}_2" if label == taken else label


class ObjectSuite(Suite):
    """Pick skills trained on each object, tested on every object (5 x 5), anywhere on the
    table."""

    name, index = "object", 0

    def cells(self, n: int) -> list[tuple[str, str]]:
        order = sorted(((a, b) for a in range(5) for b in range(5)),
                       key=lambda ab: ((ab[1] - ab[0]) % 5, ab[0]))
        return [(OBJECT_SET[a], OBJECT_SET[b]) for a, b in (order[k % 25] for k in range(n))]

    def jobs(self, ctx, n):
        need = {train for train, _ in self.cells(n)}
        return {f"pick_{o}": ctx.job(f"pick_{o}", "pick", {"pick": o}, i)
                for i, o in enumerate(OBJECT_SET) if o in need}

    def prepare(self, ctx, n):
        specs, decided = [], []
        for k, (train, test) in enumerate(self.cells(n)):
            key = f"pick_{train}"
            t = ctx.trained[key]
            role = (t["frames"] or ["object"])[0]
            demos = {test: ctx.demos_of(key, role) if t["name"] else []}
            lay, reach = _layout(ctx, self, k, demos, novel=k % 2 == 0, labels=[test])
            spec = self.spec(ctx, 2 * k, group=f"{train}->{test}", skill=t["name"],
                             scene="pick", scene_kwargs={"pick": test, **_pins(lay)},
                             bindings={role: test}, reachable=reach,
                             config={"trained_on": train, "tested_on": test, "novel": lay.novel,
                                     "layout": lay.config()})
            why = ctx.failed(key)
            for v in self.variants(ctx, spec, 2 * k):
                (decided.append(self.unrun(v, why)) if why else specs.append(v))
        return specs, decided, {}

    def summarize(self, records, extra):
        main = [r for r in records if r.get("perception") != ABLATION]
        cells = summarize(main)
        total = summarize(main, key="suite").get(self.name, _empty())
        matrix = [[cells.get(f"{a}->{b}", {}).get("rate") for b in OBJECT_SET]
                  for a in OBJECT_SET]
        return {"object": {**total, "objects": OBJECT_SET, "matrix_rate": matrix,
                           "cells": cells},
                "object_truth": summarize([r for r in records
                                           if r.get("perception") == ABLATION],
                                          key="suite").get(self.name, _empty())}


class PoseSuite(Suite):
    """Pick-and-pour across the table, perceived with one camera, two, or given by hand."""

    name, index = "pose", 1

    def jobs(self, ctx, n):
        return {_pour_key(ctx): ctx.job(_pour_key(ctx), "pick_and_pour", dict(ctx.pour), 10)}

    def prepare(self, ctx, n):
        key = _pour_key(ctx)
        t = ctx.trained[key]
        why = ctx.failed(key)
        roles = t["frames"] or ["source", "target"]
        bindings = dict(zip(roles, [ctx.pour["source"], ctx.pour["target"]], strict=True))
        demos = {lb: ctx.demos_of(key, r) if t["name"] else [] for r, lb in bindings.items()}
        specs = []
        for c in range(n):
            lay, reach = _layout(ctx, self, c, demos, novel=c % 2 == 0,
                                 labels=list(bindings.values()))
            seed = ctx.trial_seed(self.index, c)
            config = {"configuration": c, "novel": lay.novel, "layout": lay.config()}
            for mode, cams in POSE_MODES:
                group = mode if mode == "manual" else f"vision_{cams}cam"
                specs.append(self.spec(ctx, len(specs), seed=seed, group=group, skill=t["name"],
                                       scene="pick_pour",
                                       scene_kwargs={**ctx.pour, **_pins(lay)},
                                       bindings=bindings, perception=mode, cameras=cams,
                                       reachable=reach, config=config))
        if why:
            return [], [self.unrun(sp, why) for sp in specs], {}
        return specs, [], {}

    def summarize(self, records, extra):
        g = summarize(records)
        return {"pose_vision": g.get("vision_1cam", _empty()),
                "pose_manual": g.get("manual", _empty()),
                "pose_vision_2cam": g.get("vision_2cam", _empty())}


class CompositionSuite(Suite):
    """The grasp of one pick-and-place skill with the place of another: the paper's 4 x 4."""

    name, index = "composition", 2

    def pairs(self, n: int) -> list[tuple[int, int]]:
        order = sorted(((i, j) for i in range(4) for j in range(4)),
                       key=lambda ij: ((ij[1] - ij[0]) % 4, ij[0]))
        return [order[k % 16] for k in range(n)]

    @staticmethod
    def _key(s: int) -> str:
        return f"place_{s}"

    def jobs(self, ctx, n):
        need = {s for i, j in self.pairs(n) for s in self._skills(i, j)}
        return {self._key(s): ctx.job(self._key(s), "pick_and_place",
                                      {"pick": COMPOSITION_PICKS[i],
                                       "place": COMPOSITION_PLACES[j]}, 20 + s)
                for s, (i, j) in enumerate(COMPOSITION_SKILLS) if s in need}

    @staticmethod
    def _skills(i: int, j: int) -> tuple[int, int]:
        """The trained skills of cell (i, j): the one picking pick i, the one placing on j."""
        by_pick = {a: s for s, (a, _) in enumerate(COMPOSITION_SKILLS)}
        by_place = {b: s for s, (_, b) in enumerate(COMPOSITION_SKILLS)}
        return by_pick[i], by_place[j]

    def prepare(self, ctx, n):
        from core.vlm.reasoner import CompositionPart, CompositionProposal
        from skill_library.library import renamed

        lib = ctx.library()
        specs, decided, reports = [], [], {}
        for k, (i, j) in enumerate(self.pairs(n)):
            ka, kb = (self._key(s) for s in self._skills(i, j))
            a, b = ctx.trained[ka], ctx.trained[kb]
            pick = COMPOSITION_PICKS[i]
            place = _second(COMPOSITION_PLACES[j], pick)
            group = f"{pick}->{COMPOSITION_PLACES[j]}"
            why = ctx.failed(ka, kb)
            if why:
                decided.append(self.unrun({"suite": self.name, "group": group, "index": 2 * k,
                                           "seed": ctx.trial_seed(self.index, k),
                                           "config": {"pick": pick, "place": place,
                                                      "compatible": False}}, why))
                continue
            proposal = CompositionProposal(
                [CompositionPart(a["name"], a["frames"][0], "object"),
                 CompositionPart(b["name"], b["frames"][-1], "target")],
                {"object": pick, "target": place})
            ok, info, skill, report = compose_skills(proposal, lib)
            demos = {pick: ctx.demos_of(ka, a["frames"][0]),
                     place: ctx.demos_of(kb, b["frames"][-1])}
            lay, reach = _layout(ctx, self, k, demos, novel=k % 2 == 0, labels=[pick, place])
            config = {"grasp_from": a["name"], "place_from": b["name"], "pick": pick,
                      "place": place, "compatible": ok, "eq1_literal": info["eq1_literal"],
                      "worst_margin": finite(report.worst_margin), "novel": lay.novel,
                      "layout": lay.config()}
            reports[group] = info
            name = f"composed_{pick}_{COMPOSITION_PLACES[j]}"
            lib.add(renamed(skill, name), overwrite=True)
            spec = self.spec(ctx, 2 * k, group=group, skill=name, scene="pick_place",
                             scene_kwargs={"pick": pick, "place": place, **_pins(lay)},
                             bindings={"object": pick, "target": place}, reachable=reach,
                             decision="compose" if ok else "compose (incompatible)",
                             config=config)
            specs += self.variants(ctx, spec, 2 * k)
        return specs, decided, {"compatibility": reports}

    def summarize(self, records, extra):
        main = [r for r in records if r.get("perception") != ABLATION]
        total = summarize(main, key="suite").get(self.name, _empty())
        compatible = sum(bool(r["config"].get("compatible")) for r in main)
        literal = sum(bool((r["config"].get("eq1_literal") or {}).get("compatible"))
                      for r in main)
        return {"composition": {**total, "compatible": compatible,
                                "eq1_literal_compatible": literal,
                                "cells": summarize(main),
                                "successes_when_compatible": sum(
                                    r["success"] is True for r in main
                                    if r["config"].get("compatible"))},
                "composition_truth": summarize([r for r in records
                                                if r.get("perception") == ABLATION],
                                               key="suite").get(self.name, _empty())}


class GapSuite(Suite):
    """Requests needing a skill the library lacks, mixed with requests it can serve."""

    name, index = "gap", 3

    def jobs(self, ctx, n):
        return {"place_0": CompositionSuite().jobs(ctx, 1)["place_0"],
                "pour": ctx.job("pour", "pick_and_pour", dict(POUR), 10)}

    def prepare(self, ctx, n):
        from core.assistant.decision import decide

        requests = yaml.safe_load(GAP_FILE.read_text(encoding="utf-8"))["requests"][:n]
        lib = ctx.library("gap_library", ["place_0", "pour"])
        names = {"pick_and_place": ctx.trained["place_0"]["name"],
                 "pick_and_pour": ctx.trained["pour"]["name"]}
        observations: dict[str, object] = {}
        records = []
        for k, req in enumerate(requests):
            obs = observations.get(req["scene"])
            if obs is None:
                obs = observations[req["scene"]] = _observe_scene(req["scene"],
                                                                  ctx.draw(4, k))
            d = decide(req["command"], obs, lib, ctx.reasoner)
            expected = names.get(req.get("skill", ""))
            if req["needs_demo"]:
                ok = d.decision == "request_demo"
            else:
                ok = d.decision == "compose" or (d.decision == "match" and d.skill == expected)
            records.append({"suite": self.name, "group": "gap" if req["needs_demo"] else "served",
                            "index": k, "seed": None, "config": {"command": req["command"],
                                                                 "scene": req["scene"]},
                            "needs_demo": bool(req["needs_demo"]), "expected_skill": expected,
                            "decision": d.decision, "skill": d.skill, "bindings": d.bindings,
                            "missing": d.missing, "success": bool(ok),
                            "reason": (d.reason or d.message)[:300]})
        return [], records, {}

    def summarize(self, records, extra):
        return {"gap": summarize_gap(records)}


class InsertSuite(Suite):
    """The Fig. 1 flow, then the composed grasp-and-insert skill across the table.

    The flow is typed into :class:`core.assistant.session.Assistant` with the shipped seed
    library: the request, "yes", the scripted insertion demonstrations (the ring already in the
    hand), learning, the retry (a composition) and its execution. The skill it composed is then
    run on every configuration (ring and station anywhere on the table, the station at any yaw),
    with and without the symmetric-frame choice.
    """

    name, index = "insert", 4

    def prepare(self, ctx, n):
        from core.evaluation.trials import run_trial
        from core.vlm.reasoner import CompositionPart, CompositionProposal
        from skill_library.library import SkillLibrary, renamed

        root = ctx.work / "flow_library"
        shutil.rmtree(root, ignore_errors=True)
        flow_lib = SkillLibrary.init(root)
        seeds = set(flow_lib.names())
        chat = run_trial(self.spec(ctx, 0, kind="flow", group="fig1_flow", scene="ring_station",
                                   seed=None, demo_seed=ctx.draw(1 + self.index, 9999),
                                   library=str(root), lines=[INSERT_COMMAND, "yes"],
                                   decision="assistant",
                                   config={"lines": [INSERT_COMMAND, "yes"]}))
        flow = [{"step": e["kind"], "text": e["message"]} for e in chat.get("events", [])
                if e["kind"] in ("decision", "demo_request", "skill_added", "compatibility",
                                 "outcome", "error")]
        flow_lib = SkillLibrary(root)
        new = [flow_lib.load(nm) for nm in flow_lib.names() if nm not in seeds]
        composed = [sk for sk in new if sk.provenance.get("parents")]
        learned = [sk for sk in new if not sk.provenance.get("parents")]
        eq1 = None
        if composed:
            skill, ok = composed[-1], True
            info = {"source": "the Fig. 1 flow's composition",
                    "parents": composed[-1].provenance["parents"]}
        elif learned and "pick_and_place" in flow_lib:
            ins = learned[-1]
            proposal = CompositionProposal(
                [CompositionPart("pick_and_place", "object", "ring"),
                 CompositionPart(ins.name, ins.schema.object_order[-1], "station")],
                {"ring": "bearing_ring", "station": "measurement_station"})
            ok, info, skill, _ = compose_skills(proposal, flow_lib)
            info["source"] = "built by the suite (the flow did not compose)"
        else:
            why = "the Fig. 1 flow learned no insertion skill: " + chat["reason"]
            unrun = [self.unrun({"suite": self.name, "group": g, "index": 1 + 2 * c + k,
                                 "seed": ctx.trial_seed(self.index, c), "config": {}}, why)
                     for c in range(n) for k, g in enumerate(("symmetric", "as_perceived"))]
            return [], [chat, *unrun], {"flow": flow, "composed_skill": None,
                                        "compatible": False, "report": {}}
        if eq1 is None:
            eq1 = _eq1_of(skill)
        name = "composed_grasp_and_insert"
        ctx.library().add(renamed(skill, name), overwrite=True)
        roles = skill.schema.object_order
        bindings = dict(zip(roles, ["bearing_ring", "measurement_station"], strict=True))
        demos = _composed_demos(flow_lib, skill, bindings)
        decision = "compose" if ok else "compose (incompatible)"
        specs = []
        for c in range(n):
            lay, reach = _layout(ctx, self, c, demos, novel=c % 2 == 0,
                                 labels=list(bindings.values()))
            seed = ctx.trial_seed(self.index, c)
            yaw = lay.poses["measurement_station"][2]
            config = {"configuration": c, "novel": lay.novel, "layout": lay.config(),
                      "station_yaw_deg": round(math.degrees(yaw) % 90.0, 1)}
            for group, symmetric, perception in (("symmetric", True, "vision"),
                                                 ("as_perceived", False, "vision"),
                                                 (f"symmetric|{ABLATION}", True, ABLATION)):
                if perception == ABLATION and not ctx.ablation:
                    continue
                specs.append(self.spec(ctx, 1 + len(specs), seed=seed, skill=name, group=group,
                                       scene="insert", decision=decision,
                                       scene_kwargs=_pins(lay), bindings=bindings,
                                       perception=perception, symmetric=symmetric,
                                       reachable=reach, config=config))
        return specs, [chat], {"flow": flow, "composed_skill": name, "compatible": ok,
                               "report": info, "eq1_literal": eq1}

    def summarize(self, records, extra):
        g = summarize(records)
        flow = [r for r in records if r["group"] == "fig1_flow"]
        return {"insert": {**g.get("symmetric", _empty()),
                           "compatible": bool(extra.get("compatible")),
                           "eq1_literal": extra.get("eq1_literal"),
                           "fig1_flow": {k: flow[0].get(k) for k in ("success", "reason",
                                                                     "kinds", "decisions")}
                           if flow else None},
                "insert_as_perceived": g.get("as_perceived", _empty()),
                "insert_truth": g.get(f"symmetric|{ABLATION}", _empty())}


class UserSuite(Suite):
    """The user's own path: the shipped seed library, typed commands, the app's scenes.

    Each shipped seed skill is commanded as a new user types it (:data:`USER_COMMANDS`) through
    :class:`core.assistant.session.Assistant`, perceiving with vision as the app does, in every
    scene the app offers with its objects (:data:`USER_SCENES`): the nominal layout the app opens
    and ``n`` seeded layouts each. The Fig. 1 flow (request, yes, learn, compose, seat) runs once.
    Success is the final outcome event, as the user sees it.
    """

    name, index = "user", 5

    def prepare(self, ctx, n):
        specs = []  # each trial in a new copy of the shipped seed library, as a new user gets it
        for skill, command in USER_COMMANDS.items():
            for scene in USER_SCENES[skill]:
                for k in range(n + 1):
                    seed = None if k == 0 else ctx.draw(1 + self.index, len(specs))
                    specs.append(self.spec(ctx, len(specs), kind="flow", group=f"{skill}@{scene}",
                                           scene=scene, seed=seed, library="",
                                           lines=[command], decision="assistant",
                                           fresh_library=True,
                                           config={"skill": skill, "scene": scene,
                                                   "scene_seed": seed, "command": command}))
        specs.append(self.spec(ctx, len(specs), kind="flow", group="fig1@ring_station",
                               scene="ring_station", seed=None, library="",
                               demo_seed=ctx.draw(1 + self.index, 9999),
                               lines=[INSERT_COMMAND, "yes"], decision="assistant",
                               fresh_library=True,
                               config={"skill": "fig1", "scene": "ring_station",
                                       "scene_seed": None,
                                       "command": f"{INSERT_COMMAND} / yes"}))
        return specs, [], {}

    def summarize(self, records, extra):
        cells = summarize(records)
        per_skill = summarize(records, key=lambda r: r["config"]["skill"])
        return {"user": {**summarize(records, key="suite").get(self.name, _empty()),
                         "cells": cells, "skills": per_skill}}


def _empty() -> dict:
    return {"successes": 0, "trials": 0, "rate": 0.0, "failures": {}}


def _eq1_of(skill) -> dict | None:
    """The literal Eq. 1 verdict of a two-frame composed skill's local KMPs."""
    from core.tpkmp.compatibility import eq1_literal

    names = skill.model.frame_names
    if len(names) != 2:
        return None
    return eq1_literal(skill.model.local(names[0]), skill.model.local(names[1])).to_dict()


def _composed_demos(library, skill, bindings: dict[str, str]) -> dict:
    """Demonstrated poses per bound label of a composed skill: each part's frame in the
    recordings of the skill it came from."""
    from core.evaluation.workspace import demo_poses

    out: dict = {}
    for role, parent in zip(skill.model.frame_names, skill.provenance.get("parents", []),
                            strict=False):
        src = library.load(parent["skill"])
        label = src.schema.parameters[parent["frame"]].object
        out[bindings[role]] = demo_poses(src.recordings).get(label, [])
    return out


def _pour_key(ctx: Context) -> str:
    """Training job of the pour skill: ``pour`` for the paper's pair, else named by the pair."""
    return "pour" if ctx.pour == POUR else f"pour_{ctx.pour['source']}_{ctx.pour['target']}"


def _observe_scene(name: str, seed: int | None = None):
    """Vision observation of a scene (seeded layout; nominal with ``seed=None``)."""
    from core.perception import Perception
    from core.robot.scenes import make_scene
    from core.robot.world import World

    with World(seed=0 if seed is None else seed) as world:
        world.load_scene(make_scene(name, seed))
        return Perception(mode="vision").observe(world=world)


SUITES: dict[str, Suite] = {s.name: s for s in (ObjectSuite(), PoseSuite(), CompositionSuite(),
                                                GapSuite(), InsertSuite(), UserSuite())}
"""Suite name -> suite (``paper`` runs them all)."""


def run_suite(names: list[str], ctx: Context, trials: dict[str, int] | None = None,
              workers: int = 1, stream=None, done: list[dict] | None = None,
              on_record=None, execute: bool = True) -> dict:
    """Train, prepare and run the named suites for one base seed; returns every record and the
    summaries.

    Parameters
    ----------
    names : list of str
        Suite names (keys of :data:`SUITES`).
    ctx : Context
        Work directory, split, base seed, demonstrations per skill.
    trials : dict of str to int, optional
        Suite size per name (default :data:`DEFAULT_TRIALS`).
    workers : int
        Processes for training and trials (1: in this process).
    done : list of dict, optional
        Records of an interrupted run of the same suites: their trials are not run again.
    on_record : callable, optional
        ``on_record(record)`` for every executed trial as it finishes (a checkpoint).
    execute : bool
        False runs no new trial (only ``done`` ones are reported: a partial report).

    Returns
    -------
    dict
        ``{"summary": {key: row}, "records": {suite: [record]}, "extra": {suite: {...}},
        "training": {job: result}}``.
    """
    from core.evaluation.parallel import run_parallel
    from core.evaluation.trials import run_trial, train_skill

    sizes = {n: (trials or {}).get(n, DEFAULT_TRIALS[n]) for n in names}
    jobs: dict[str, dict] = {}
    for n in names:
        jobs.update(SUITES[n].jobs(ctx, sizes[n]))
    todo = [j for k, j in jobs.items() if k not in ctx.trained]
    for res in run_parallel(train_skill, todo, workers, "train", stream=stream,
                            ok=lambda r: r.get("name") is not None):
        ctx.trained[res["job"]["key"]] = res
    ctx.library()
    specs, records, extra = [], {n: [] for n in names}, {}
    for n in names:
        s, decided, extra[n] = SUITES[n].prepare(ctx, sizes[n])
        specs += [(k / len(s), sp) for k, sp in enumerate(s)]
        records[n] += decided
    # interleave the suites, so that a run cut short has a share of every suite
    specs = [sp for _, sp in sorted(specs, key=lambda fs: fs[0])]
    finished = {(r["suite"], r["index"]) for r in done or []}
    by_id = {(sp["suite"], sp["index"]): sp for sp in specs}
    for r in done or []:
        sp = by_id.get((r["suite"], r["index"]))
        if sp is not None:  # the finished trial, with this run's view of its configuration
            records[r["suite"]].append({**r, "config": sp["config"],
                                        "decision": sp.get("decision", r.get("decision"))})
    specs = [s for s in specs if (s["suite"], s["index"]) not in finished and execute]
    for rec in run_parallel(run_trial, specs, workers, "+".join(names), stream=stream,
                            ok=lambda r: r.get("success") is True):
        records[rec["suite"]].append(rec)
        if on_record is not None:
            on_record(rec)
    summary = {}
    for n in names:
        records[n].sort(key=lambda r: r["index"])
        summary.update(SUITES[n].summarize(records[n], extra[n]))
    return {"summary": summary, "records": records, "extra": extra, "training": ctx.trained}
