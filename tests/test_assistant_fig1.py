"""The paper's Fig. 1 flow, headless through ``clasp run``: no insert skill -> demonstration
request -> "yes" -> four scripted insertions -> insert skill learned -> the same command composes
pick_and_place's grasp with the insert skill, the compatibility constraint holds, the composed
skill runs in the simulated arm and physics says the ring is seated."""

from __future__ import annotations

import io
import json
from pathlib import Path

from core.assistant.runner import run_file

ROOT = Path(__file__).resolve().parents[1]


def test_fig1_flow_through_clasp_run(tmp_path):
    out = io.StringIO()
    code = run_file(str(ROOT / "examples" / "fig1.clasp"), library=str(tmp_path / "lib"),
                    as_json=True, out=out)
    events = [json.loads(line) for line in out.getvalue().splitlines()]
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
