"""The paper's Fig. 1 flow, headless through ``clasp run``: no insert skill -> demonstration
request -> "yes" -> four scripted insertions -> insert skill learned -> the same command composes
pick_and_place's grasp with the insert skill, the compatibility constraint holds, the composed
skill runs in the simulated arm and physics says the ring is seated."""

from __future__ import annotations

import io
import json
from pathlib import Path

import pytest

from clasp_tui.headless import run_file

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def fig1(tmp_path_factory):
    """``clasp run examples/fig1.clasp --json`` once: (exit code, events, library path)."""
    tmp_path = tmp_path_factory.mktemp("fig1")
    out = io.StringIO()
    code = run_file(str(ROOT / "examples" / "fig1.clasp"), library=str(tmp_path / "lib"),
                    as_json=True, out=out)
    return code, [json.loads(line) for line in out.getvalue().splitlines()], tmp_path


def test_fig1_flow_through_clasp_run(fig1):
    code, events, tmp_path = fig1
    kinds = [e["event"] for e in events]
    assert code == 0, [e for e in events if e["event"] == "error"]
    decisions = [e["data"] for e in events if e["event"] == "decision"]
    assert decisions[0]["decision"] == "request_demo"
    assert decisions[0]["missing"] == "insert"
    request = next(e for e in events if e["event"] == "demo_request")
    assert "I don't have a skill for inserting" in request["message"]
    assert kinds.count("demo_recorded") == 4
    trained = next(e["data"] for e in events if e["event"] == "skill_trained")
    assert trained["skill"] == "insert" and trained["frames"] == ["station"]
    final = decisions[-1]
    assert final["decision"] == "compose"
    assert final["composition"]["parts"] == [{"skill": "pick_and_place", "frame": "object"},
                                             {"skill": "insert", "frame": "station"}]
    assert final["composition"]["compatible"] is True
    assert final["bindings"] == {"object": "bearing_ring", "station": "measurement_station"}
    outcome = [e["data"] for e in events if e["event"] == "outcome"]
    assert len(outcome) == 1 and outcome[0]["success"] is True, outcome
    assert outcome[0]["goal"] == "insert"
    # the composed skill and the raw insert demonstrations are in the library
    lib = tmp_path / "lib" / "skills"
    assert (lib / "grasp_and_insert" / "skill.yaml").is_file()
    assert len(list((lib / "insert" / "demos").glob("*.npz"))) == 4
    # the run ends with its summary: every command ended without an error or a failure
    assert events[-1]["event"] == "summary"
    assert {k: events[-1]["data"][k] for k in ("commands", "successes", "failures")} == \
        {"commands": 3, "successes": 1, "failures": 0}


def test_inserting_a_ring_that_is_already_seated_is_refused_not_tried(fig1, tmp_path):
    """With the learned skills, in a workcell where the ring already sits on the shaft (the
    state Fig. 1 ends in): a clear precondition message, no motion, exit status 1."""
    _code, _events, lib_dir = fig1
    script = tmp_path / "again.clasp"
    script.write_text("Insert the bearing ring into the measurement station\n")
    out = io.StringIO()
    code = run_file(str(script), library=str(lib_dir / "lib"), as_json=True, out=out,
                    scene=str(ROOT / "examples" / "scenes" / "ring_seated.yaml"))
    events = [json.loads(line) for line in out.getvalue().splitlines()]
    assert code == 1
    assert "execution" not in [e["event"] for e in events]
    outcome = next(e for e in events if e["event"] == "outcome")
    assert outcome["data"]["executed"] is False
    assert outcome["message"].startswith("**not started**: the `bearing_ring` is already "
                                         "seated on the `measurement_station`")
    assert events[-1]["data"]["failures"] == 1
