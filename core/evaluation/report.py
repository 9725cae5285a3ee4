"""Write a run's results: ``<name>.json`` (every trial), ``<name>.md`` (summary table next to the
paper's figures, notes) and PNG figures under ``figures/``."""

from __future__ import annotations

import datetime as _dt
import json
import os
import platform
import subprocess
from pathlib import Path

import numpy as np

from core.evaluation import figures
from core.evaluation.records import PAPER, rate
from core.evaluation.suites import INSERT_COMMAND, OBJECT_SET

__all__ = ["machine_info", "results_json", "write_report"]

TITLES = {"object": "Object generalisation (pick, 5 x 5 objects)",
          "pose_vision": "Pose generalisation, vision (1 camera)",
          "pose_manual": "Pose generalisation, manual poses",
          "composition": "Composition (4 grasp x 4 place)",
          "gap": "Capability-gap detection",
          "insert": "Ring insertion, composed grasp-and-insert"}


def machine_info() -> dict:
    """Date (UTC), commit (``git rev-parse HEAD``, marked if files outside ``docs/`` have
    uncommitted changes: the reports themselves do not count) and machine."""
    root = Path(__file__).resolve().parents[2]
    try:
        commit = subprocess.run(["git", "rev-parse", "HEAD"], cwd=root, capture_output=True,
                                text=True, check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--", ":(exclude)docs"],
                               cwd=root, capture_output=True, text=True, check=True).stdout.strip()
        commit += " (+ uncommitted changes)" if dirty else ""
    except (OSError, subprocess.CalledProcessError):
        commit = "unknown"
    return {"date": _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%d %H:%M UTC"), "commit": commit,
            "platform": platform.platform(), "python": platform.python_version(),
            "cpu_count": os.cpu_count(), "processor": platform.processor() or platform.machine()}


def _strip(rows: dict) -> dict:
    return {k: v for k, v in rows.items() if k != "cells"}


def results_json(result: dict) -> dict:
    """The JSON document: one top-level key per paper experiment present in the run, each with
    ``successes``, ``trials``, its records and any beyond-the-paper variant."""
    s, recs, extra = result["summary"], result["records"], result["extra"]
    out: dict = {}
    if "object" in s:
        out["object"] = {**s["object"], "records": recs["object"]}
    if "pose_vision" in s:
        pose = recs["pose"]
        out["pose_vision"] = {**s["pose_vision"],
                              "records": [r for r in pose if r["group"] == "vision_1cam"],
                              "two_cameras": {**s["pose_vision_2cam"], "records": [
                                  r for r in pose if r["group"] == "vision_2cam"]}}
        out["pose_manual"] = {**s["pose_manual"],
                              "records": [r for r in pose if r["group"] == "manual"]}
    if "composition" in s:
        out["composition"] = {**s["composition"], "records": recs["composition"],
                              "compatibility": extra["composition"]["compatibility"]}
    if "gap" in s:
        out["gap"] = {**s["gap"], "records": recs["gap"]}
    if "insert" in s:
        ins = recs["insert"]
        out["insert"] = {**s["insert"], "flow": extra["insert"]["flow"],
                         "composed_skill": extra["insert"]["composed_skill"],
                         "composition": extra["insert"].get("report"),
                         "records": [r for r in ins if r["group"] == "symmetric"],
                         "without_symmetry": {**s["insert_as_perceived"], "records": [
                             r for r in ins if r["group"] == "as_perceived"]}}
    return out


def _cell(row: dict | None) -> str:
    if not row or not row.get("trials"):
        return "not run"
    return f"{row['rate']:.1f}% ({row['successes']}/{row['trials']})"


def _paper(key: str) -> str:
    k, n, _ = PAPER[key]
    return f"{rate(k, n):.1f}% ({k}/{n})"


def _refused(row: dict) -> list[str]:
    """The groups whose composition the compatibility check refused."""
    return [g for g, info in (row.get("compatibility") or {}).items()
            if isinstance(info, dict) and info.get("compatible") is False]


def _failures(row: dict) -> str:
    f = row.get("failures") or {}
    return "; ".join(f"{v} x {k}" for k, v in sorted(f.items(), key=lambda kv: -kv[1])) or "none"


def write_report(result: dict, name: str, out: str | Path, ctx, partial: str = "",
                 run: dict | None = None) -> dict:
    """Write ``<name>.json``, ``<name>.md`` and the figures into ``out``; returns the JSON doc.

    ``run`` is :func:`machine_info` taken when the trials started (a resumed run's report says
    when and on which commit its trials ran).
    """
    out = Path(out)
    fig_dir = out / "figures"
    out.mkdir(parents=True, exist_ok=True)
    doc = results_json(result)
    meta = {**machine_info(), "suite": name, "seed": ctx.seed, "demonstrations": ctx.demos,
            "pour_pair": ctx.pour,
            "partial": partial or None, "trials_started": run,
            "training": {k: {"skill": v["name"], "frames": v["frames"], "objects": v["objects"],
                             "wall_time": v["wall_time"]} for k, v in result["training"].items()}}
    figs = _figures(result, name, fig_dir, ctx)
    (out / f"{name}.json").write_text(json.dumps(doc, indent=1, default=_plain) + "\n",
                                      encoding="utf-8")
    (out / f"{name}.meta.json").write_text(json.dumps(meta, indent=1) + "\n", encoding="utf-8")
    (out / f"{name}.md").write_text(_markdown(doc, meta, figs, name), encoding="utf-8")
    return doc


def _dedupe(kinds: list[str]) -> list[str]:
    """Collapse runs of the same event kind."""
    return [k for i, k in enumerate(kinds) if i == 0 or kinds[i - 1] != k]


def _plain(x):
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, np.ndarray):
        return x.tolist()
    raise TypeError(f"not JSON-serialisable: {type(x).__name__}")


def _figures(result: dict, name: str, fig_dir: Path, ctx) -> dict[str, Path]:
    s, recs = result["summary"], result["records"]
    figs: dict[str, Path] = {}
    if "object" in s:
        cells = s["object"]["cells"]
        counts = [[(f"{cells[f'{a}->{b}']['successes']}/{cells[f'{a}->{b}']['trials']}"
                    if f"{a}->{b}" in cells else "-") for b in OBJECT_SET] for a in OBJECT_SET]
        figs["object"] = figures.object_heatmap(OBJECT_SET, s["object"]["matrix_rate"], counts,
                                                fig_dir / f"{name}_object_heatmap.png")
    if "pose_vision" in s:
        groups = {"manual poses": "manual", "vision, 1 camera": "vision_1cam",
                  "vision, 2 cameras": "vision_2cam"}
        figs["pose"] = figures.pose_scatter(
            {t: [r for r in recs["pose"] if r["group"] == g] for t, g in groups.items()},
            ctx.pour["source"], fig_dir / f"{name}_pose_scatter.png", other=ctx.pour["target"])
    if "insert" in s and result["extra"].get("insert", {}).get("composed_skill"):
        figs.update(_insert_figures(result["extra"]["insert"], name, fig_dir, ctx))
    return figs


def _insert_figures(extra: dict, name: str, fig_dir: Path, ctx) -> dict[str, Path]:
    from core.assistant.frames import skill_frames
    from core.evaluation.suites import _observe_scene
    from core.tpkmp import compatibility

    skill = ctx.library().load(extra["composed_skill"])
    model = skill.model
    if len(model.frame_names) != 2:
        return {}
    a, b = model.frame_names
    rep = compatibility(model.local(a), model.local(b))
    verdict = ("compatible" if rep.compatible else "not compatible") + f": {rep.reason}"
    labels = (f"{a} (grasp)", f"{b} (insert)")
    out = {"compatibility": figures.compatibility_plot(
        rep.phase, rep.std_a, rep.std_b, rep.owner, rep.tau, labels, verdict[:110],
        fig_dir / f"{name}_insert_compatibility.png")}
    bindings = {a: "bearing_ring", b: "measurement_station"}
    traj = model.predict(skill_frames(skill, _observe_scene("ring_station"), bindings), rep.phase)
    std = np.sqrt(np.stack([np.diag(c)[:3] for c in traj.covariance]))
    out["fused"] = figures.fused_trajectory_plot(rep.phase, traj.position, traj.gripper, std,
                                                 rep.owner, labels,
                                                 fig_dir / f"{name}_insert_fused.png")
    return out


def _markdown(doc: dict, meta: dict, figs: dict[str, Path], name: str) -> str:
    lines = [f"# CLASP evaluation: `{name}`", ""]
    if meta["partial"]:
        lines += [f"> **Partial results**: {meta['partial']}", ""]
    started = meta.get("trials_started") or {}
    if started and started.get("commit") != meta["commit"]:
        lines += [f"- trials started: {started['date']} on commit `{started['commit']}`; "
                  "the report was regenerated from their records later"]
    lines += [f"- date: {meta['date']}", f"- commit: `{meta['commit']}`",
              f"- machine: {meta['platform']}, {meta['cpu_count']} CPUs ({meta['processor']}), "
              f"Python {meta['python']}",
              f"- pose suite's pour pair: {meta['pour_pair']['source']} -> "
              f"{meta['pour_pair']['target']}",
              f"- seed {meta['seed']}, {meta['demonstrations']} scripted demonstrations per skill; "
              "success judged only by the physics checks (`core.robot.checks`)", "",
              "## Summary next to the paper (real robot)", "",
              "| Experiment | Paper | CLASP (simulation) | Failures (CLASP) |",
              "|---|---|---|---|"]
    for key, title in TITLES.items():
        if key not in doc:
            continue
        row = doc[key]
        fails = (f"{row['false_alarms']} false alarm(s) in {row['served_requests']} servable "
                 f"requests; {row['served_requests'] - row['served_correctly']} servable "
                 "request(s) not served by the right skill" if key == "gap" else _failures(row))
        if key in ("composition", "insert") and "compatible" in row:
            fails += f"; compatibility check held for {row['compatible']}/{row['trials']}"
            refused = _refused(row)
            if refused:
                fails += (f" ({row.get('successes_when_compatible', '?')} of those succeeded; "
                          f"refused: {', '.join(refused)})")
        lines.append(f"| {title} | {_paper(key)} | {_cell(row)} | {fails} |")
    extra = []
    if "pose_vision" in doc:
        two = doc["pose_vision"]["two_cameras"]
        extra.append(f"| Pose, vision with **two cameras** | {_cell(doc['pose_vision'])} "
                     f"(one camera) | {_cell(two)} | {_failures(two)} |")
    if "insert" in doc:
        wo = doc["insert"]["without_symmetry"]
        extra.append(f"| Insertion **without** the symmetric-frame choice | "
                     f"{_cell(doc['insert'])} (with it) | {_cell(wo)} | {_failures(wo)} |")
    if extra:
        lines += ["", "## Beyond the paper", "",
                  "| Measure | Baseline | With / without the measure | Failures |",
                  "|---|---|---|---|", *extra]
    if "insert" in doc:
        lines += ["", "Insertion by station yaw (successes/trials):", "",
                  "| yaw (deg) | symmetric frame | as perceived |", "|---|---|---|"]
        sym, raw = doc["insert"]["by_yaw"], doc["insert"]["without_symmetry"]["by_yaw"]
        for yaw in sym:
            lines.append(f"| {yaw} | {sym[yaw]['successes']}/{sym[yaw]['trials']} | "
                         f"{raw[yaw]['successes']}/{raw[yaw]['trials']} |")
        lines += ["", "Fig. 1 flow (decisions of the embedded reasoner):", ""]
        for step in doc["insert"]["flow"]:
            what = step.get("decision") or step.get("text") or (
                "compatible" if step.get("compatible") else
                "not compatible: " + step.get("report", {}).get("reason", ""))
            lines.append(f"- {step['step']}: {what}"
                         + (f" ({step.get('skill')})" if step.get("skill") else ""))
        flow = doc["insert"].get("fig1_flow")
        if flow:
            lines += ["", f"Fig. 1 flow typed into `core.assistant.session.Assistant` "
                      f"(\"{INSERT_COMMAND}\", then \"yes\"), events: "
                      + " -> ".join(_dedupe(flow["kinds"])) +
                      f"; outcome: **{'success' if flow['success'] else 'failure'}** "
                      f"({flow['reason']})"]
    if figs:
        lines += ["", "## Figures", ""]
        for key, path in figs.items():
            lines += [f"![{key}](figures/{path.name})", ""]
    lines += ["", "## Where CLASP is below the paper, and why", ""]
    below = [k for k in TITLES if k in doc and doc[k].get("trials")
             and doc[k]["rate"] < rate(*PAPER[k][:2]) - 1e-9]
    refusals = {k: _refused(doc[k]) for k in ("composition", "insert") if k in doc}
    if not below and not any(refusals.values()):
        lines.append("Nowhere: every experiment run is at or above the paper's figure.")
    for k, refused in refusals.items():
        row = doc[k]
        if refused and row.get("trials"):
            ok = row.get("successes_when_compatible", 0)
            lines.append(
                f"- **{TITLES[k]}**, counted the way a user meets it (a refused composition is "
                f"not executed): {100 * ok / row['trials']:.1f}% ({ok}/{row['trials']}) vs the "
                f"paper's {_paper(k)}. The compatibility check refused {', '.join(refused)}; "
                f"run anyway, the physics judged {row['successes']}/{row['trials']} successful.")
    for k in below:
        row = doc[k]
        why = (f"{row['trials'] - row['successes']} missed gap(s)" if k == "gap"
               else _failures(row))
        lines.append(f"- **{TITLES[k]}**: {_cell(row)} vs the paper's {_paper(k)}. "
                     f"Failure classes: {why}. Paper's own causes: {PAPER[k][2]}.")
    lines += ["", f"Every trial (seed, configuration, decision, outcome, reason) is in "
              f"`{name}.json`; training details in `{name}.meta.json`.", ""]
    return "\n".join(lines)
