"""The evaluation suites on real trials (short CI versions: a few trials, fixed seeds).

Every trial here trains real skills from scripted demonstrations, builds its own PyBullet world
and is judged by the physics checks; the long suites (pour, insertion, gap) are marked slow.
"""

import json

import pytest

from core.evaluation.cli import eval_main
from core.evaluation.records import summarize
from core.evaluation.report import results_json, write_report
from core.evaluation.suites import OBJECT_SET, Context, run_suite

FIELDS = {"suite", "group", "index", "seed", "config", "decision", "success", "reason"}


@pytest.fixture(scope="module")
def ctx(tmp_path_factory):
    return Context(work=tmp_path_factory.mktemp("eval_work"), seed=0, demos=4)


@pytest.fixture(scope="module")
def short(ctx):
    """Object (2 trials: apple and potted meat can, each trained on itself) and composition
    (1 pair: apple grasp + plate place), run in 2 worker processes."""
    return run_suite(["object", "composition"], ctx, {"object": 2, "composition": 1}, workers=2)


def test_records_carry_seed_configuration_decision_and_physics_outcome(short):
    recs = short["records"]["object"] + short["records"]["composition"]
    assert len(recs) == 3
    for r in recs:
        assert set(r) >= FIELDS
        assert isinstance(r["success"], bool)
        assert isinstance(r["seed"], int)
    obj = {r["group"]: r for r in short["records"]["object"]}
    assert set(obj) == {"apple->apple", "potted_meat_can->potted_meat_can"}
    # the pick check's own numbers are in the reason: two fingers on a lifted object
    for r in obj.values():
        if r["success"]:
            assert "touching 2 finger(s)" in r["reason"]
        assert r["config"]["tested_on"] in r["config"]  # the object's pose is recorded
    comp = short["records"]["composition"][0]
    assert comp["decision"] == "compose" and comp["config"]["compatible"] is True
    assert comp["bindings"] == {"object": "apple", "target": "plate"}


def test_success_rates_come_from_the_physics_outcomes(short):
    recs = short["records"]["object"]
    row = short["summary"]["object"]
    assert row["trials"] == 2
    assert row["successes"] == sum(r["success"] is True for r in recs)
    assert row["successes"] >= 1  # picking the demonstrated object works
    # a trial whose check failed counts as a failure, whatever else the record says
    flipped = [dict(r, success=False, decision="match") for r in recs]
    assert summarize(flipped, key="suite")["object"]["successes"] == 0
    matrix = row["matrix_rate"]
    assert len(matrix) == len(OBJECT_SET) and all(len(m) == 5 for m in matrix)
    assert matrix[0][1] is None  # apple -> potted meat can was not run
    assert matrix[0][0] in (0.0, 100.0)


def test_report_files_and_shape(short, ctx, tmp_path):
    doc = write_report(short, "short", tmp_path, ctx, partial="CI subset")
    saved = json.loads((tmp_path / "short.json").read_text())
    assert set(saved) == {"object", "composition"} == set(doc)
    for key in saved:
        assert {"successes", "trials", "records"} <= set(saved[key])
    assert saved["composition"]["compatibility"]
    md = (tmp_path / "short.md").read_text()
    assert "Partial results" in md and "| Experiment | Paper | CLASP" in md
    assert "90.9% (40/44)" in md and "100.0% (16/16)" in md
    assert "commit:" in md and "machine:" in md
    png = tmp_path / "figures" / "short_object_heatmap.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    meta = json.loads((tmp_path / "short.meta.json").read_text())
    assert meta["training"]["pick_apple"]["frames"] == ["object"]


def test_cli_reuses_trained_skills_and_prints_json(short, ctx, tmp_path, capsys):
    code = eval_main(["object", "--trials", "1", "--workers", "1", "--out", str(tmp_path),
                      "--work", str(ctx.work.parent / "cli")])
    out = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert code == 0
    assert out["summary"]["object"]["trials"] == 1
    assert (tmp_path / "object.json").exists() and (tmp_path / "object.md").exists()


@pytest.mark.slow
def test_gap_insert_and_pose_suites_run_end_to_end(ctx, tmp_path):
    res = run_suite(["gap", "insert", "pose"], ctx, {"gap": 4, "insert": 1, "pose": 1},
                    workers=2)
    gap = res["summary"]["gap"]
    assert gap["trials"] == 2 and gap["served_requests"] == 2
    assert gap["successes"] == sum(r["decision"] == "request_demo"
                                   for r in res["records"]["gap"] if r["needs_demo"])
    steps = [f["step"] for f in res["extra"]["insert"]["flow"]]
    assert steps[0] == "decision" and "demo_request" in steps
    ins = res["records"]["insert"]
    assert {r["group"] for r in ins} == {"symmetric", "as_perceived", "fig1_flow"}
    assert all(r["config"]["station_yaw_deg"] == 0.0 for r in ins if r["group"] != "fig1_flow")
    chat = next(r for r in ins if r["group"] == "fig1_flow")
    assert chat["kinds"].index("demo_request") < chat["kinds"].index("skill_added")
    assert ("outcome" in chat["kinds"]) or not chat["success"]
    assert res["summary"]["insert"]["fig1_flow"]["success"] == chat["success"]
    assert len(res["records"]["pose"]) == 3
    doc = results_json(res)
    assert {"gap", "insert", "pose_vision", "pose_manual"} <= set(doc)
    assert doc["pose_vision"]["two_cameras"]["trials"] == 1
    assert doc["insert"]["without_symmetry"]["trials"] == 1


def test_a_skill_that_cannot_be_demonstrated_makes_failed_trials(ctx):
    from core.evaluation.suites import ObjectSuite
    from core.evaluation.trials import train_skill

    key = "pick_master_chef_can"  # 102 mm wide: the 80 mm gripper cannot take it
    res = train_skill(ctx.job(key, "pick", {"pick": "master_chef_can"}, 3))
    if res["name"] is not None:
        pytest.skip("the demonstrator grasped the master chef can")
    assert res["error"]
    ctx.trained[key] = res
    suite = ObjectSuite()
    why = ctx.failed(key)
    rec = suite.unrun(suite.spec(ctx, 0, group="master_chef_can->apple", config={}), why)
    assert rec["success"] is False and rec["reason"].startswith(f"training {key} failed")
    assert summarize([rec])["master_chef_can->apple"]["successes"] == 0
    del ctx.trained[key]
