"""A smoke run of every evaluation suite on real trials (in the default run: a broken suite or a
broken seed skill fails CI).

Every trial here trains real skills from scripted demonstrations (two per skill, to keep it
short), builds its own PyBullet world, perceives it with vision and is judged by the physics
checks. The user's path runs the shipped seed library exactly as a new user meets it.
"""

import json

import pytest

from core.evaluation.cli import eval_main
from core.evaluation.records import summarize
from core.evaluation.report import pool, results_json, write_report
from core.evaluation.suites import ABLATION, OBJECT_SET, SUITES, Context, run_suite

FIELDS = {"suite", "group", "index", "seed", "base_seed", "split", "config", "decision",
          "success", "reason"}
SIZES = {"object": 1, "pose": 1, "composition": 1, "gap": 2, "insert": 1, "user": 0, "demos": 1}
META = {"split": "dev", "seeds": [0], "demonstrations": 2, "demo_style": "human",
        "pour_pair": {"source": "cracker_box", "target": "master_chef_can"}}


@pytest.fixture(scope="module")
def ctx(tmp_path_factory):
    return Context(work=tmp_path_factory.mktemp("eval_work"), split="dev", seed=0, demos=2,
                   curve=(2, 3))


@pytest.fixture(scope="module")
def smoke(ctx):
    res = run_suite(list(SUITES), ctx, SIZES, workers=2)
    res["seed"] = ctx.seed
    return res


def test_every_suite_produces_physics_judged_records(smoke):
    recs = smoke["records"]
    assert set(recs) == set(SUITES)
    for suite in ("object", "pose", "composition", "insert", "user"):
        assert recs[suite], suite
        for r in recs[suite]:
            assert set(r) >= FIELDS, (suite, set(FIELDS) - set(r))
            assert isinstance(r["success"], bool)
            assert r["split"] == "dev" and r["base_seed"] == 0
    # vision by default, the truth rows labelled as the ablation
    obj = recs["object"]
    assert [r["perception"] for r in obj] == ["vision", ABLATION]
    assert obj[0]["config"]["layout"]["apple"]["nearest_demo_mm"] is not None
    assert {r["group"] for r in recs["pose"]} == {"vision_1cam", "manual", "vision_2cam"}
    comp = recs["composition"][0]
    assert comp["bindings"] == {"object": "apple", "target": "plate"}
    assert comp["config"]["eq1_literal"]["compatible"] in (True, False)
    assert "compatible" in comp["config"]
    assert {r["group"] for r in recs["insert"]} >= {"fig1_flow", "symmetric", "as_perceived"}
    run = [r for s in ("object", "pose", "insert") for r in recs[s] if "execution" in r]
    assert run
    for r in run:  # how the plan was settled, the palm's load, and the pins to replay it
        assert r["plan"]["kind"] in {"clean", "pushed", "outside", "fallback"}
        assert r["execution"]["palm_force_max"] >= 0.0
        assert "scene_kwargs" in r
    assert all(r["scene_kwargs"] for r in recs["pose"])


def test_the_first_configuration_is_novel_and_far_from_the_demonstrations(smoke):
    for suite in ("pose", "composition", "insert"):
        trial = next(r for r in smoke["records"][suite] if r["group"] != "fig1_flow")
        assert trial["config"]["novel"] is True
        for label, pose in trial["config"]["layout"].items():
            if pose["nearest_demo_mm"] is not None:
                assert pose["nearest_demo_mm"] >= 100.0, (suite, label)


def test_the_users_path_with_the_shipped_seeds_succeeds(smoke):
    """The nominal layouts the app opens: each seed skill, typed as a user types it, in each
    scene that has its objects, perceived with vision; and the Fig. 1 flow."""
    cells = smoke["summary"]["user"]["cells"]
    assert set(cells) == {"pick_and_place@tabletop", "pick_and_place@pick_place",
                          "pick_and_pour@tabletop", "pick_and_pour@pick_pour",
                          "fig1@ring_station"}
    failed = {g: r.get("reason") for g, c in cells.items() if c["successes"] != c["trials"]
              for r in smoke["records"]["user"] if r["group"] == g}
    assert not failed, failed


def test_success_rates_come_from_the_physics_outcomes(smoke):
    recs = smoke["records"]["object"]
    row = smoke["summary"]["object"]
    main = [r for r in recs if r["perception"] != ABLATION]
    assert row["trials"] == 1 and row["successes"] == sum(r["success"] is True for r in main)
    flipped = [dict(r, success=False, decision="match") for r in recs]
    assert summarize(flipped, key="suite")["object"]["successes"] == 0
    matrix = row["matrix_rate"]
    assert len(matrix) == len(OBJECT_SET) and all(len(m) == 5 for m in matrix)
    assert matrix[0][1] is None  # apple -> potted meat can was not run
    gap = smoke["summary"]["gap"]
    assert gap["trials"] == 1 and gap["served_requests"] == 1


def test_report_files_and_shape(smoke, tmp_path):
    doc = write_report(pool([smoke], list(SUITES)), "smoke", tmp_path, META, partial="CI")
    saved = json.loads((tmp_path / "smoke.json").read_text())
    assert saved["split"] == "dev" and saved["seeds"] == [0]
    assert {"object", "pose_vision", "pose_manual", "composition", "gap", "insert",
            "user", "demo_curve"} <= set(saved) == set(doc)
    assert set(saved["demo_curve"]) == {"2", "3"}
    assert all(v["trials"] == 1 for v in saved["demo_curve"].values())
    for key in ("object", "pose_vision", "composition", "insert", "user"):
        assert {"successes", "trials", "ci95", "records"} <= set(saved[key]), key
        lo, hi = saved[key]["ci95"]
        assert 0.0 <= lo <= saved[key]["rate"] <= hi <= 100.0
    for r in saved["pose_vision"]["records"]:
        assert "nearest_demo_mm" in r and "nearest_demo_deg" in r
    assert saved["thresholds"]["max_tilt_deg"] == 10.0
    md = (tmp_path / "smoke.md").read_text()
    assert "Partial results" in md and "| Experiment | Paper | CLASP" in md
    assert "90.9% (40/44)" in md and "literal Eq. 1" in md and "max_tilt_deg" in md
    for png in ("smoke_object_heatmap.png", "smoke_generalisation.png", "smoke_demo_curve.png"):
        assert (tmp_path / "figures" / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    meta = json.loads((tmp_path / "smoke.meta.json").read_text())
    assert meta["training"]["0"]["pick_apple"]["frames"] == ["object"]


def test_cli_reuses_trained_skills_and_prints_json(smoke, ctx, tmp_path, capsys):
    work = ctx.work.parent / "cli"
    args = ["object", "--trials", "1", "--workers", "1", "--out", str(tmp_path), "--work",
            str(work), "--demos", "2", "--no-ablation"]
    assert eval_main(args) == 0
    first = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert first["summary"]["object"]["trials"] == 1
    assert eval_main(args) == 0  # the second run takes the cached skill
    meta = json.loads((tmp_path / "object.meta.json").read_text())
    assert meta["training"]["0"]["pick_apple"]["cached"] is True
    assert (tmp_path / "object.json").exists() and (tmp_path / "object.md").exists()


def test_the_training_cache_key_follows_the_demonstrations_and_the_code(ctx):
    a = ctx.job("k", "pick", {"pick": "apple"}, 3)
    assert a == ctx.job("k", "pick", {"pick": "apple"}, 3)
    assert a["library"] != ctx.job("k", "pick", {"pick": "apple"}, 4)["library"]  # other seed
    test = Context(work=ctx.work, split="test", seed=0, demos=2)
    assert a["library"] != test.job("k", "pick", {"pick": "apple"}, 3)["library"]
    other_code = Context(work=ctx.work, split="dev", seed=0, demos=2, _hash="0" * 12)
    assert a["library"] != other_code.job("k", "pick", {"pick": "apple"}, 3)["library"]


def test_results_json_pools_base_seeds(smoke):
    second = dict(smoke, seed=1)
    pooled = pool([smoke, second], list(SUITES))
    doc = results_json(pooled, {**META, "seeds": [0, 1]})
    assert doc["object"]["trials"] == 2 * smoke["summary"]["object"]["trials"]
    assert set(doc["object"]["per_seed"]) == {"0", "1"}
