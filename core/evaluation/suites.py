"""The suites: what to train, which trials to run, how to summarise them.

Each suite is a :class:`Suite` with three steps: ``jobs`` (skills to learn from scripted
demonstrations, run in worker processes), ``prepare`` (main-process work on the trained library:
compositions, decisions; returns the trial specs and any records decided without execution) and
``summarize`` (the rows of the report, computed from the records' physics outcomes only).
Experiment constants (objects, yaws, counts) are module-level data here, not buried in code.
"""

from __future__ import annotations

import math
import shutil
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml

from core.evaluation.compose import compose_skills, finite
from core.evaluation.records import summarize, summarize_gap

__all__ = ["SUITES", "Context", "Suite", "run_suite"]

OBJECT_SET = ["apple", "potted_meat_can", "cracker_box", "master_chef_can", "bearing_ring"]
"""The object-generalisation suite: train on each, test on each (paper: YCB objects + ring)."""
COMPOSITION_PICKS = ["apple", "potted_meat_can", "bearing_ring", "cracker_box"]
COMPOSITION_PLACES = ["plate", "ring_box", "measurement_station", "master_chef_can"]
"""Skill ``i`` is demonstrated as pick ``COMPOSITION_PICKS[i]`` -> place ``COMPOSITION_PLACES[i]``;
composition (i, j) takes skill i's pick frame and skill j's place frame."""
POUR = {"source": "cracker_box", "target": "master_chef_can"}
POSE_MODES = [("manual", 1), ("vision", 1), ("vision", 2)]
INSERT_YAWS_DEG = [0.0, 45.0, 90.0, 135.0, 180.0]
INSERT_REGION = (0.45, 0.58, 0.08, 0.24)
"""Station (x_min, x_max, y_min, y_max) for the insertion configurations (m)."""
INSERT_COMMAND = "Insert the bearing ring into the measurement station"
GAP_FILE = Path(__file__).with_name("gap_requests.yaml")
DEFAULT_TRIALS = {"object": 50, "pose": 30, "composition": 16, "gap": 40, "insert": 15}
"""Default size of each suite (object: trials over the 25 cells; pose and insert:
configurations, each run in every variant; composition: pairs; gap: requests)."""


@dataclass
class Context:
    """Where a run keeps its libraries and how it trains.

    Attributes
    ----------
    work : Path
        Working directory: ``train/<job>/`` one library per learned skill, ``library/`` the
        suites' shared library (trial workers load skills from there).
    seed : int
        Base seed: demonstrations and test scenes derive their seeds from it.
    demos : int
        Scripted demonstrations per skill (the paper: 4).
    pour : dict
        The pose suite's pour pair, ``{"source", "target"}`` (default :data:`POUR`).
    trained : dict
        Job key -> result of :func:`core.evaluation.trials.train_skill`.
    """

    work: Path
    seed: int = 0
    demos: int = 4
    pour: dict = field(default_factory=lambda: dict(POUR))
    trained: dict = field(default_factory=dict)
    _reasoner: object = None
    _installed: set = field(default_factory=set)

    @property
    def library_dir(self) -> Path:
        return self.work / "library"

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
            skill_name = self.trained[key]["name"]
            if skill_name is not None and (name, key) not in self._installed:
                lib.add(SkillLibrary(self.work / "train" / key).load(skill_name), overwrite=True)
                self._installed.add((name, key))
        return lib

    @property
    def reasoner(self):
        if self._reasoner is None:
            from core.vlm.reasoner import make_reasoner

            self._reasoner = make_reasoner("embedded")
        return self._reasoner

    def job(self, key: str, task: str, roles: dict, index: int) -> dict:
        return {"key": key, "library": str(self.work / "train" / key), "task": task,
                "roles": roles, "n": self.demos, "seed": self.seed * 10_000 + 100 * index,
                "name": key}

    def failed(self, *keys: str) -> str | None:
        """Why one of these skills could not be trained (None if all were)."""
        for key in keys:
            if self.trained[key].get("error"):
                return f"training {key} failed: {self.trained[key]['error']}"
        return None

    def trial_seed(self, suite_index: int, k: int) -> int:
        return self.seed * 10_000 + 1_000 * (suite_index + 1) + k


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
                                            "bindings", "config")},
                "decision": "none", "success": False, "reason": why}

    def spec(self, ctx: Context, k: int, **fields) -> dict:
        base = {"suite": self.name, "index": k, "seed": ctx.trial_seed(self.index, k),
                "library": str(ctx.library_dir), "perception": "truth", "cameras": 1,
                "symmetric": True, "check": "judge", "scene_kwargs": {}, "config": {}}
        base.update(fields)
        return base


def _pose_config(scene) -> dict:
    return {o.label: {"x": round(float(o.position[0]), 4), "y": round(float(o.position[1]), 4),
                      "yaw_deg": round(math.degrees(o.yaw), 1)} for o in scene.objects}


class ObjectSuite(Suite):
    """Pick skills trained on each object, tested on every object (5 x 5)."""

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
        from core.robot.scenes import make_scene

        specs, decided = [], []
        for k, (train, test) in enumerate(self.cells(n)):
            t = ctx.trained[f"pick_{train}"]
            seed = ctx.trial_seed(self.index, k)
            spec = self.spec(ctx, k, group=f"{train}->{test}", skill=t["name"],
                             scene="pick", scene_kwargs={"pick": test},
                             bindings={(t["frames"] or ["object"])[0]: test},
                             config={"trained_on": train, "tested_on": test,
                                     **_pose_config(make_scene("pick", seed, pick=test))})
            why = ctx.failed(f"pick_{train}")
            if why:
                decided.append(self.unrun(spec, why))
            else:
                specs.append(spec)
        return specs, decided, {}

    def summarize(self, records, extra):
        cells = summarize(records)
        total = summarize(records, key="suite")[self.name] if records else {
            "successes": 0, "trials": 0, "rate": 0.0, "failures": {}}
        matrix = [[cells.get(f"{a}->{b}", {}).get("rate") for b in OBJECT_SET]
                  for a in OBJECT_SET]
        return {"object": {**total, "objects": OBJECT_SET, "matrix_rate": matrix,
                           "cells": cells}}


class PoseSuite(Suite):
    """Pick-and-pour across randomised configurations with manual and vision poses."""

    name, index = "pose", 1

    def jobs(self, ctx, n):
        return {_pour_key(ctx): ctx.job(_pour_key(ctx), "pick_and_pour", dict(ctx.pour), 10)}

    def prepare(self, ctx, n):
        from core.robot.scenes import make_scene

        t = ctx.trained[_pour_key(ctx)]
        why = ctx.failed(_pour_key(ctx))
        bindings = dict(zip(t["frames"] or ["source", "target"],
                            [ctx.pour["source"], ctx.pour["target"]], strict=True))
        specs = []
        for c in range(n):
            seed = ctx.trial_seed(self.index, c)
            config = {"configuration": c, **_pose_config(make_scene("pick_pour", seed, **ctx.pour))}
            for mode, cams in POSE_MODES:
                group = mode if mode == "manual" else f"vision_{cams}cam"
                specs.append(self.spec(ctx, len(specs), seed=seed, group=group, skill=t["name"],
                                       scene="pick_pour", scene_kwargs=dict(ctx.pour),
                                       bindings=bindings, perception=mode, cameras=cams,
                                       config=config))
        if why:
            return [], [self.unrun(sp, why) for sp in specs], {}
        return specs, [], {}

    def summarize(self, records, extra):
        g = summarize(records)
        empty = {"successes": 0, "trials": 0, "rate": 0.0, "failures": {}}
        return {"pose_vision": g.get("vision_1cam", empty), "pose_manual": g.get("manual", empty),
                "pose_vision_2cam": g.get("vision_2cam", empty)}


class CompositionSuite(Suite):
    """The grasp phase of one pick-and-place skill with the place phase of another (4 x 4)."""

    name, index = "composition", 2

    def pairs(self, n: int) -> list[tuple[int, int]]:
        order = sorted(((i, j) for i in range(4) for j in range(4)),
                       key=lambda ij: ((ij[1] - ij[0]) % 4, ij[0]))
        return [order[k % 16] for k in range(n)]

    def jobs(self, ctx, n):
        need = {x for ij in self.pairs(n) for x in ij}
        return {f"place_{i}": ctx.job(f"place_{i}", "pick_and_place",
                                      {"pick": COMPOSITION_PICKS[i],
                                       "place": COMPOSITION_PLACES[i]}, 20 + i)
                for i in range(4) if i in need}

    def prepare(self, ctx, n):
        from core.robot.scenes import make_scene
        from core.vlm.reasoner import CompositionPart, CompositionProposal
        from skill_library.library import renamed

        lib = ctx.library()
        specs, decided, reports = [], [], {}
        for k, (i, j) in enumerate(self.pairs(n)):
            a, b = ctx.trained[f"place_{i}"], ctx.trained[f"place_{j}"]
            pick, place = COMPOSITION_PICKS[i], COMPOSITION_PLACES[j]
            why = ctx.failed(f"place_{i}", f"place_{j}")
            if why:
                decided.append(self.unrun({"suite": self.name, "group": f"{pick}->{place}",
                                           "index": k, "seed": ctx.trial_seed(self.index, k),
                                           "config": {"pick": pick, "place": place,
                                                      "compatible": False}}, why))
                continue
            proposal = CompositionProposal(
                [CompositionPart(a["name"], a["frames"][0], "object"),
                 CompositionPart(b["name"], b["frames"][-1], "target")],
                {"object": pick, "target": place})
            ok, info, skill, report = compose_skills(proposal, lib)
            seed = ctx.trial_seed(self.index, k)
            group = f"{pick}->{place}"
            config = {"grasp_from": a["name"], "place_from": b["name"], "pick": pick,
                      "place": place, "compatible": ok,
                      "worst_margin": finite(report.worst_margin),
                      **_pose_config(make_scene("pick_place", seed, pick=pick, place=place))}
            reports[group] = info
            name = f"composed_{pick}_{place}"
            lib.add(renamed(skill, name), overwrite=True)
            specs.append(self.spec(ctx, k, group=group, skill=name, scene="pick_place",
                                   scene_kwargs={"pick": pick, "place": place},
                                   bindings={"object": pick, "target": place},
                                   decision="compose" if ok else "compose (incompatible)",
                                   check="placed", config=config))
        return specs, decided, {"compatibility": reports}

    def summarize(self, records, extra):
        total = summarize(records, key="suite").get(self.name, {"successes": 0, "trials": 0})
        compatible = sum(r["config"]["compatible"] for r in records)
        return {"composition": {**total, "compatible": compatible,
                                "cells": summarize(records),
                                "successes_when_compatible": sum(
                                    r["success"] is True for r in records
                                    if r["config"]["compatible"])}}


class GapSuite(Suite):
    """Requests needing a skill the library lacks, mixed with requests it can serve."""

    name, index = "gap", 3

    def jobs(self, ctx, n):
        place = CompositionSuite().jobs(ctx, 1)
        return {**place, "pour": ctx.job("pour", "pick_and_pour", dict(POUR), 10)}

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
                obs = observations[req["scene"]] = _observe_scene(req["scene"])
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
    """The Fig. 1 flow, then the composed grasp-and-insert skill across station poses.

    The flow is typed into :class:`core.assistant.session.Assistant` with the shipped seed
    library: the request, "yes", the scripted insertion demonstrations (the ring already in the
    hand), learning, the retry (a composition) and its execution. The skill it composed is then
    run on every configuration, with and without the symmetric-frame choice.
    """

    name, index = "insert", 4

    def jobs(self, ctx, n):
        return {}

    def prepare(self, ctx, n):
        from core.evaluation.trials import run_trial
        from core.vlm.reasoner import CompositionPart, CompositionProposal
        from skill_library.library import SkillLibrary, renamed

        root = ctx.work / "flow_library"
        shutil.rmtree(root, ignore_errors=True)
        flow_lib = SkillLibrary.init(root)
        seeds = set(flow_lib.names())
        chat = run_trial(self.spec(ctx, 0, kind="flow", group="fig1_flow", scene="ring_station",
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
        if composed:
            skill, ok, info = composed[-1], True, {"source": "the Fig. 1 flow's composition",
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
                                 "seed": ctx.trial_seed(self.index, c),
                                 "config": {"station_yaw_deg": INSERT_YAWS_DEG[c % 5]}}, why)
                     for c in range(n) for k, g in enumerate(("symmetric", "as_perceived"))]
            return [], [chat, *unrun], {"flow": flow, "composed_skill": None,
                                        "compatible": False, "report": {}}
        name = "composed_grasp_and_insert"
        ctx.library().add(renamed(skill, name), overwrite=True)
        roles = skill.schema.object_order
        bindings = dict(zip(roles, ["bearing_ring", "measurement_station"], strict=True))
        decision = "compose" if ok else "compose (incompatible)"
        rng = np.random.default_rng(ctx.seed * 10_000 + 4_321)
        specs = []
        for c in range(n):
            x0, x1, y0, y1 = INSERT_REGION
            x, y = float(rng.uniform(x0, x1)), float(rng.uniform(y0, y1))
            yaw_deg = INSERT_YAWS_DEG[c % len(INSERT_YAWS_DEG)]
            pinned = [round(x, 4), round(y, 4), math.radians(yaw_deg)]
            seed = ctx.trial_seed(self.index, c)
            config = {"configuration": c, "station_x": round(x, 4), "station_y": round(y, 4),
                      "station_yaw_deg": yaw_deg}
            for symmetric in (True, False):
                specs.append(self.spec(ctx, 1 + len(specs), seed=seed, skill=name,
                                       group="symmetric" if symmetric else "as_perceived",
                                       scene="ring_station", decision=decision,
                                       scene_kwargs={"measurement_station": pinned},
                                       bindings=bindings, perception="truth_raw",
                                       symmetric=symmetric, config=config))
        return specs, [chat], {"flow": flow, "composed_skill": name, "compatible": ok,
                               "report": info}

    def summarize(self, records, extra):
        g = summarize(records)
        empty = {"successes": 0, "trials": 0, "rate": 0.0, "failures": {}}
        by_yaw = {}
        for group in ("symmetric", "as_perceived"):
            rs = [r for r in records if r["group"] == group]
            by_yaw[group] = {str(int(y)): summarize(
                [r for r in rs if r["config"]["station_yaw_deg"] == y], key="group").get(
                    group, empty) for y in INSERT_YAWS_DEG}
        compatible = sum(bool(extra.get("compatible")) for r in records
                         if r["group"] == "symmetric")
        flow = [r for r in records if r["group"] == "fig1_flow"]
        return {"insert": {**g.get("symmetric", empty), "by_yaw": by_yaw["symmetric"],
                           "compatible": compatible,
                           "fig1_flow": {k: flow[0].get(k) for k in ("success", "reason",
                                                                     "kinds", "decisions")}
                           if flow else None},
                "insert_as_perceived": {**g.get("as_perceived", empty),
                                        "by_yaw": by_yaw["as_perceived"]}}


def _pour_key(ctx: Context) -> str:
    """Training job of the pour skill: ``pour`` for the paper's pair, else named by the pair."""
    return "pour" if ctx.pour == POUR else f"pour_{ctx.pour['source']}_{ctx.pour['target']}"


def _observe_scene(name: str):
    """Ground-truth observation of a scene's nominal layout."""
    from core.perception import Perception
    from core.robot.scenes import make_scene
    from core.robot.world import World

    with World(seed=0) as world:
        world.load_scene(make_scene(name))
        return Perception(mode="truth").observe(world=world)


SUITES: dict[str, Suite] = {s.name: s for s in (ObjectSuite(), PoseSuite(), CompositionSuite(),
                                                GapSuite(), InsertSuite())}
"""Suite name -> suite (``paper`` runs them all)."""


def run_suite(names: list[str], ctx: Context, trials: dict[str, int] | None = None,
              workers: int = 1, stream=None, done: list[dict] | None = None,
              on_record=None, execute: bool = True) -> dict:
    """Train, prepare and run the named suites; returns every record and the summaries.

    Parameters
    ----------
    names : list of str
        Suite names (keys of :data:`SUITES`).
    ctx : Context
        Work directory, seed, demonstrations per skill.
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
                            ok=lambda r: True):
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
