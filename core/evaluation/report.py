"""Write a run's results: ``<name>.json`` (every trial), ``<name>.md`` (summary table next to the
paper's figures with 95 % intervals, notes) and PNG figures under ``figures/``.

A run is one split over one or more base seeds; the rows pool the trials of every base seed
(each seed trains its own skills from its own demonstrations) and also give each seed's figure.
"""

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
from core.evaluation.splits import wilson
from core.evaluation.suites import ABLATION, OBJECT_SET, SUITES

__all__ = ["machine_info", "novelty", "pool", "results_json", "write_report"]

TITLES = {"object": "Object generalisation (pick, 5 x 5 objects)",
          "pose_vision": "Pose generalisation, vision (1 camera)",
          "pose_manual": "Pose generalisation, manual poses",
          "composition": "Composition (4 pick x 4 place objects)",
          "gap": "Capability-gap detection",
          "insert": "Ring insertion, composed grasp-and-insert"}
ABLATIONS = {"object_truth": ("object", "Object generalisation, simulator poses"),
             "composition_truth": ("composition", "Composition, simulator poses"),
             "insert_truth": ("insert", "Ring insertion, simulator poses"),
             "pose_vision_2cam": ("pose_vision", "Pose generalisation, vision (2 cameras)"),
             "insert_as_perceived": ("insert", "Ring insertion without the symmetric-frame "
                                               "choice")}
"""Rows beyond the paper: key -> (the paper row it varies, title)."""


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


def novelty(record: dict) -> tuple[float | None, float | None]:
    """A trial's distance to the demonstrations: the smallest nearest-demonstration distance
    (mm) of its task objects and the largest yaw difference (deg); None when not recorded."""
    layout = (record.get("config") or {}).get("layout") or {}
    mm = [v["nearest_demo_mm"] for v in layout.values() if v.get("nearest_demo_mm") is not None]
    deg = [v["nearest_demo_deg"] for v in layout.values()
           if v.get("nearest_demo_deg") is not None]
    return (min(mm) if mm else None), (max(deg) if deg else None)


def pool(runs: list[dict], names: list[str]) -> dict:
    """One result from the per-seed results of :func:`core.evaluation.suites.run_suite`: the
    records of every seed (each tagged with its ``base_seed``) summarised together, plus each
    seed's own summary under ``per_seed``."""
    records = {n: [r for run in runs for r in run["records"].get(n, [])] for n in names}
    for n in names:
        for r in records[n]:
            r["nearest_demo_mm"], r["nearest_demo_deg"] = novelty(r)
    summary: dict = {}
    for n in names:
        extras = [run["extra"].get(n, {}) for run in runs]
        extra = dict(extras[0]) if extras else {}
        if n == "insert":
            extra["compatible"] = all(bool(e.get("compatible")) for e in extras)
        summary.update(SUITES[n].summarize(records[n], extra))
    per_seed = {str(run["seed"]): run["summary"] for run in runs}
    return {"summary": summary, "records": records, "per_seed": per_seed,
            "extra": {str(run["seed"]): run["extra"] for run in runs},
            "training": {str(run["seed"]): run["training"] for run in runs}}


def _strip(row: dict) -> dict:
    return {k: v for k, v in row.items() if k != "cells"}


def _row(summary: dict, per_seed: dict, key: str) -> dict:
    row = dict(summary[key])
    row.setdefault("ci95", list(wilson(row.get("successes", 0), row.get("trials", 0))))
    row["per_seed"] = {s: {f: v[key][f] for f in ("successes", "trials") if f in v[key]}
                       for s, v in per_seed.items() if key in v}
    return row


def results_json(result: dict, meta: dict) -> dict:
    """The JSON document: ``split``, ``seeds``, ``demo_style``, ``thresholds``, then one key per
    experiment present, each with ``successes``, ``trials``, ``ci95``, ``per_seed`` and its
    records (every record carries ``nearest_demo_mm`` / ``nearest_demo_deg``)."""
    from core.robot.checks import THRESHOLDS

    s, recs, per = result["summary"], result["records"], result["per_seed"]
    out: dict = {"split": meta["split"], "seeds": meta["seeds"],
                 "demo_style": meta["demo_style"], "thresholds": THRESHOLDS.to_dict()}

    def rows(suite: str, group):
        return [r for r in recs.get(suite, []) if group(r)]

    if "object" in s:
        out["object"] = {**_row(s, per, "object"),
                         "records": rows("object", lambda r: r.get("perception") != ABLATION),
                         "truth": {**_strip(s["object_truth"]), "records": rows(
                             "object", lambda r: r.get("perception") == ABLATION)}}
    if "pose_vision" in s:
        out["pose_vision"] = {**_row(s, per, "pose_vision"),
                              "records": rows("pose", lambda r: r["group"] == "vision_1cam"),
                              "two_cameras": {**_row(s, per, "pose_vision_2cam"), "records": rows(
                                  "pose", lambda r: r["group"] == "vision_2cam")}}
        out["pose_manual"] = {**_row(s, per, "pose_manual"),
                              "records": rows("pose", lambda r: r["group"] == "manual")}
    if "composition" in s:
        out["composition"] = {**_row(s, per, "composition"),
                              "records": rows("composition",
                                              lambda r: r.get("perception") != ABLATION),
                              "compatibility": {seed: e["composition"]["compatibility"]
                                                for seed, e in result["extra"].items()
                                                if "composition" in e},
                              "truth": {**_strip(s["composition_truth"]), "records": rows(
                                  "composition", lambda r: r.get("perception") == ABLATION)}}
    if "gap" in s:
        out["gap"] = {**_row(s, per, "gap"), "records": recs["gap"]}
    if "insert" in s:
        ins = recs["insert"]
        flows = {seed: {k: e["insert"].get(k) for k in ("flow", "composed_skill", "report",
                                                         "eq1_literal", "compatible")}
                 for seed, e in result["extra"].items() if "insert" in e}
        out["insert"] = {**_row(s, per, "insert"), "flows": flows,
                         "records": [r for r in ins if r["group"] == "symmetric"],
                         "without_symmetry": {**_row(s, per, "insert_as_perceived"), "records": [
                             r for r in ins if r["group"] == "as_perceived"]},
                         "truth": {**_row(s, per, "insert_truth"), "records": [
                             r for r in ins if r["group"] == f"symmetric|{ABLATION}"]}}
    if "user" in s:
        out["user"] = {**_row(s, per, "user"), "cells": s["user"]["cells"],
                       "skills": s["user"]["skills"], "records": recs["user"]}
    return out


def write_report(result: dict, name: str, out: str | Path, meta: dict,
                 partial: str = "", run: dict | None = None) -> dict:
    """Write ``<name>.json``, ``<name>.md``, ``<name>.meta.json`` and the figures into ``out``;
    returns the JSON document.

    ``result`` is :func:`pool` of the per-seed runs; ``meta`` has ``split``, ``seeds``,
    ``demonstrations``, ``demo_style`` and ``pour_pair``; ``run`` is :func:`machine_info` taken
    when the trials started.
    """
    out = Path(out)
    fig_dir = out / "figures"
    out.mkdir(parents=True, exist_ok=True)
    doc = results_json(result, meta)
    meta = {**machine_info(), "suite": name, **meta, "partial": partial or None,
            "trials_started": run,
            "training": {seed: {k: {"skill": v["name"], "frames": v["frames"],
                                    "objects": v["objects"], "wall_time": v["wall_time"],
                                    "cached": bool(v.get("cached")),
                                    "error": v.get("error")}
                                for k, v in t.items()}
                         for seed, t in result["training"].items()}}
    figs = _figures(result, doc, name, fig_dir)
    (out / f"{name}.json").write_text(json.dumps(doc, indent=1, default=_plain) + "\n",
                                      encoding="utf-8")
    (out / f"{name}.meta.json").write_text(json.dumps(meta, indent=1, default=_plain) + "\n",
                                           encoding="utf-8")
    (out / f"{name}.md").write_text(_markdown(doc, meta, figs, name), encoding="utf-8")
    return doc


def _plain(x):
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, np.ndarray):
        return x.tolist()
    raise TypeError(f"not JSON-serialisable: {type(x).__name__}")


def _figures(result: dict, doc: dict, name: str, fig_dir: Path) -> dict[str, Path]:
    s, recs = result["summary"], result["records"]
    figs: dict[str, Path] = {}
    if "object" in s:
        cells = s["object"]["cells"]
        counts = [[(f"{cells[f'{a}->{b}']['successes']}/{cells[f'{a}->{b}']['trials']}"
                    if f"{a}->{b}" in cells else "-") for b in OBJECT_SET] for a in OBJECT_SET]
        figs["object"] = figures.object_heatmap(OBJECT_SET, s["object"]["matrix_rate"], counts,
                                                fig_dir / f"{name}_object_heatmap.png")
    if "pose_vision" in s:
        groups = {"vision, 1 camera": "vision_1cam", "manual poses": "manual",
                  "vision, 2 cameras": "vision_2cam"}
        pose = recs["pose"]
        if pose and pose[0].get("bindings"):
            src, tgt = list(pose[0]["bindings"].values())
            figs["pose"] = figures.pose_scatter(
                {t: [r for r in pose if r["group"] == g] for t, g in groups.items()},
                src, fig_dir / f"{name}_pose_scatter.png", other=tgt)
    series = {}
    for suite, group, label in (("pose", "vision_1cam", "pose (pour), vision"),
                                ("composition", None, "composition, vision"),
                                ("insert", "symmetric", "insert, vision"),
                                ("object", None, "object (pick), vision")):
        rs = [r for r in recs.get(suite, []) if not r.get("unreachable")
              and r.get("nearest_demo_mm") is not None
              and (r["group"] == group if group else r.get("perception") != ABLATION)]
        if rs:
            series[label] = [(r["nearest_demo_mm"], r.get("success") is True) for r in rs]
    if series:
        figs["generalisation"] = figures.generalisation_curve(
            series, fig_dir / f"{name}_generalisation.png")
    return figs


def _cell(row: dict | None) -> str:
    if not row or not row.get("trials"):
        return "not run"
    lo, hi = row.get("ci95") or wilson(row["successes"], row["trials"])
    return f"{row['rate']:.1f}% ({row['successes']}/{row['trials']}; 95% CI {lo:.0f}-{hi:.0f})"


def _paper(key: str) -> str:
    k, n, _ = PAPER[key]
    return f"{rate(k, n):.1f}% ({k}/{n})"


def _failures(row: dict) -> str:
    f = row.get("failures") or {}
    return "; ".join(f"{v} x {k}" for k, v in sorted(f.items(), key=lambda kv: -kv[1])) or "none"


def _seeds(row: dict) -> str:
    per = row.get("per_seed") or {}
    return ", ".join(f"{s}: {v['successes']}/{v['trials']}" for s, v in per.items()) or "-"


def _markdown(doc: dict, meta: dict, figs: dict[str, Path], name: str) -> str:
    from core.robot.checks import THRESHOLDS

    lines = [f"# CLASP evaluation: `{name}`, split `{meta['split']}`", ""]
    if meta["partial"]:
        lines += [f"> **Partial results**: {meta['partial']}", ""]
    started = meta.get("trials_started") or {}
    if started and started.get("commit") != meta["commit"]:
        lines += [f"- trials started: {started['date']} on commit `{started['commit']}`; "
                  "the report was regenerated from their records later"]
    lines += [f"- date: {meta['date']}", f"- commit: `{meta['commit']}`",
              f"- machine: {meta['platform']}, {meta['cpu_count']} CPUs ({meta['processor']}), "
              f"Python {meta['python']}",
              f"- split **{meta['split']}**, base seeds {meta['seeds']} (each trains its own "
              f"skills from its own {meta['demonstrations']} {meta['demo_style']} "
              "demonstrations per skill, from scratch unless marked cached in the meta file)",
              f"- pose suite's pour pair: {meta['pour_pair']['source']} -> "
              f"{meta['pour_pair']['target']}",
              "- trials: task objects anywhere on the reachable table, half of the "
              "configurations at least 10 cm from every demonstrated pose; objects perceived "
              "with vision (one camera) unless the row says otherwise; success judged only by "
              "the physics checks (`core.robot.checks`); a layout no arm posture reaches (IK) is "
              "not counted and is listed as unreachable", "",
              "## Summary next to the paper (real robot)", "",
              "| Experiment | Paper | CLASP (simulation, 95% Wilson CI) | per base seed | "
              "Failures (CLASP) |", "|---|---|---|---|---|"]
    for key, title in TITLES.items():
        if key not in doc:
            continue
        row = doc[key]
        if key == "gap":
            fails = (f"{row['false_alarms']} false alarm(s) in {row['served_requests']} servable "
                     f"requests; {row['served_requests'] - row['served_correctly']} servable "
                     "request(s) not served by the right skill")
        else:
            fails = _failures(row)
            unreach = row.get("unreachable") or 0
            if unreach:
                fails += f"; {unreach} unreachable layout(s) not counted"
        if key == "composition":
            fails += (f"; CLASP's compatibility rule held for {row['compatible']}/{row['trials']}"
                      f", the literal Eq. 1 for {row['eq1_literal_compatible']}/{row['trials']}")
        lines.append(f"| {title} | {_paper(key)} | {_cell(row)} | {_seeds(row)} | {fails} |")
    if "user" in doc:
        u = doc["user"]
        lines += ["", "## The user's path (seed library, typed commands, vision, the app's scenes)",
                  "", f"All: {_cell(u)}", "", "| seed skill @ scene | success |", "|---|---|"]
        for cell, row in sorted(u["cells"].items()):
            lines.append(f"| {cell} | {_cell(row)} |")
        fails = [r for r in u["records"] if r.get("success") is not True]
        if fails:
            lines += ["", "Failures:", ""]
            lines += [f"- {r['group']} (scene seed {r['config']['scene_seed']}, base seed "
                      f"{r.get('base_seed')}): {r.get('reason', '')[:200]}" for r in fails]
    extra = []
    for key, (base, title) in ABLATIONS.items():
        src = {"object_truth": ("object", "truth"), "composition_truth": ("composition", "truth"),
               "insert_truth": ("insert", "truth"),
               "pose_vision_2cam": ("pose_vision", "two_cameras"),
               "insert_as_perceived": ("insert", "without_symmetry")}[key]
        row = doc.get(src[0], {}).get(src[1])
        if row:
            extra.append(f"| {title} | {_cell(doc[base])} | {_cell(row)} | {_failures(row)} |")
    if extra:
        lines += ["", "## Ablations and beyond the paper", "",
                  "| Measure | As reported above | This variant | Failures |",
                  "|---|---|---|---|", *extra]
    if "composition" in doc:
        lines += ["", "Compositions, CLASP's rule next to the literal Eq. 1 (first base seed):",
                  "", "| pick -> place | CLASP's rule | literal Eq. 1 |", "|---|---|---|"]
        comp = next(iter(doc["composition"]["compatibility"].values()), {})
        for group, info in comp.items():
            lit = info.get("eq1_literal") or {}
            lines.append(f"| {group} | {'holds' if info.get('compatible') else 'fails'} | "
                         f"{'holds' if lit.get('compatible') else 'fails'}: "
                         f"{lit.get('reason', '')} |")
    if "insert" in doc:
        for seed, f in doc["insert"]["flows"].items():
            lit = f.get("eq1_literal") or {}
            lines += ["", f"Fig. 1 flow, base seed {seed}: "
                      + "; ".join(f"{st['step']}: {st['text'][:90]}" for st in (f["flow"] or []))
                      + f". Composed skill's literal Eq. 1: "
                      f"{'holds' if lit.get('compatible') else 'fails'} ({lit.get('reason', '-')})"]
    lines += ["", "## Success checks (thresholds, `core.robot.checks.THRESHOLDS`)", ""]
    lines += [f"- `{k}` = {v}" for k, v in THRESHOLDS.to_dict().items()]
    if figs:
        lines += ["", "## Figures", ""]
        for key, path in figs.items():
            lines += [f"![{key}](figures/{path.name})", ""]
    lines += ["", "## Where CLASP is below the paper, and why", ""]
    below = [k for k in TITLES if k in doc and doc[k].get("trials")
             and doc[k]["rate"] < rate(*PAPER[k][:2]) - 1e-9]
    comp = doc.get("composition")
    refused = [] if not comp else sorted({r["group"] for r in comp.get("records", [])
                                          if not r["config"].get("compatible")})
    if comp and refused and comp.get("trials"):
        ok = comp.get("successes_when_compatible", 0)
        lines.append(f"- **{TITLES['composition']}**, counted the way a user meets it (a refused "
                     f"composition is not executed): {100 * ok / comp['trials']:.1f}% "
                     f"({ok}/{comp['trials']}) vs the paper's {_paper('composition')}. CLASP's "
                     f"compatibility rule refused {', '.join(refused)}; run anyway, the physics "
                     f"judged {comp['successes']}/{comp['trials']} successful.")
    if not below and not refused:
        lines.append("Nowhere on this split: every experiment run is at or above the paper's "
                     "figure.")
    for k in below:
        row = doc[k]
        why = (f"{row['trials'] - row['successes']} missed gap(s)" if k == "gap"
               else _failures(row))
        lines.append(f"- **{TITLES[k]}**: {_cell(row)} vs the paper's {_paper(k)}. "
                     f"Failure classes: {why}. Paper's own causes: {PAPER[k][2]}.")
    lines += ["", f"Every trial (seeds, layout, distance to the demonstrations, decision, "
              f"outcome, reason) is in `{name}.json`; training details in `{name}.meta.json`.",
              ""]
    return "\n".join(lines)
