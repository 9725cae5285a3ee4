"""Aggregation of evaluation records: rates come from the physics outcome field only."""

from core.evaluation.records import PAPER, rate, summarize, summarize_gap


def _rec(group, success, reason="ok"):
    return {"suite": "object", "group": group, "index": 0, "success": success, "reason": reason}


def test_only_true_physics_outcomes_count_as_successes():
    recs = [_rec("a", True), _rec("a", False, "apple: bottom 0.0 mm above the table, touching "
                                             "0 finger(s)"),
            _rec("a", None, "error: RuntimeError: boom"), {"suite": "object", "group": "a"},
            _rec("b", "yes")]  # a truthy non-bool is not a physics success
    s = summarize(recs)
    assert s["a"]["successes"] == 1 and s["a"]["trials"] == 4
    assert s["a"]["rate"] == 25.0
    assert s["b"]["successes"] == 0 and s["b"]["trials"] == 1
    assert s["a"]["failures"]["not grasped and lifted"] == 1
    assert s["a"]["failures"]["error"] == 1


def test_failure_classes_name_the_safety_stop():
    reason = ("execution stopped: safety stop at t = 4.77 s: contact force 79.8 N between "
              "panda_hand and cracker_box exceeds 70 N")
    s = summarize([_rec("x", False, reason), _rec("x", False, "3 of 12 particles (25%) inside "
                                                              "master_chef_can; need 80%")])
    assert s["x"]["failures"] == {"safety stop (contact force)": 1, "pour missed the target": 1}


def test_gap_detection_and_false_alarms():
    recs = ([{"needs_demo": True, "decision": "request_demo", "success": True}] * 19
            + [{"needs_demo": True, "decision": "match", "success": False}]
            + [{"needs_demo": False, "decision": "match", "success": True}] * 18
            + [{"needs_demo": False, "decision": "request_demo", "success": False},
               {"needs_demo": False, "decision": "compose", "success": True}])
    g = summarize_gap(recs)
    assert (g["successes"], g["trials"], g["rate"]) == (19, 20, 95.0)
    assert (g["false_alarms"], g["served_requests"], g["served_correctly"]) == (1, 20, 19)


def test_paper_figures_match_the_paper():
    assert round(rate(*PAPER["object"][:2]), 1) == 90.9
    assert round(rate(*PAPER["pose_vision"][:2]), 1) == 79.3
    assert round(rate(*PAPER["insert"][:2]), 1) == 73.3
    assert rate(0, 0) == 0.0


def test_a_refused_composition_counts_against_the_paper_the_way_a_user_meets_it():
    from core.evaluation.report import _markdown

    recs = [{"group": f"p{k}", "success": True, "config": {"compatible": k >= 2}}
            for k in range(16)]
    row = {"successes": 16, "trials": 16, "rate": 100.0, "ci95": [80.6, 100.0], "failures": {},
           "compatible": 14, "eq1_literal_compatible": 3, "successes_when_compatible": 14,
           "compatibility": {}, "records": recs}
    meta = {"date": "d", "commit": "c", "platform": "p", "cpu_count": 2, "processor": "x",
            "python": "3.11", "pour_pair": {"source": "s", "target": "t"}, "seeds": [0, 1, 2],
            "split": "test", "demonstrations": 4, "demo_style": "scripted", "partial": ""}
    text = _markdown({"composition": row}, meta, {}, "paper")
    assert "refused p0, p1" in text
    assert "the literal Eq. 1 for 3/16" in text
    assert "95% CI 81-100" in text
    below = text.split("## Where CLASP is below the paper")[1]
    assert "87.5% (14/16) vs the paper's 100.0% (16/16)" in below
    assert "Nowhere" not in below
    for r in recs:
        r["config"]["compatible"] = True
    row.update(compatible=16, successes_when_compatible=16)
    assert "Nowhere" in _markdown({"composition": row}, meta, {}, "paper")


def test_unreachable_trials_are_not_counted_but_reported():
    recs = [_rec("a", True), _rec("a", False), {**_rec("a", False, "unreachable: IK"),
                                                "unreachable": True}]
    s = summarize(recs)["a"]
    assert (s["successes"], s["trials"], s["unreachable"]) == (1, 2, 1)
    assert s["ci95"] == [9.5, 90.5]
