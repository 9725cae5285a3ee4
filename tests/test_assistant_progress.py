"""Progress of long work as events (perception, deciding, each scripted demonstration and within
it, training, execution with the time left) and cancellation of the scripted demonstrations,
with the real demonstrator in the simulator."""

from __future__ import annotations

import pytest

from core.assistant.session import Assistant, CancelledError
from skill_library.library import SkillLibrary

INSERT = "Insert the bearing ring into the measurement station"


def _assistant(tmp_path, events):
    return Assistant(library=SkillLibrary.init(tmp_path / "lib"), scene="ring_station",
                     emit=events.append)


def test_scripted_demonstrations_report_progress_as_they_run(tmp_path):
    events = []
    a = _assistant(tmp_path, events)
    try:
        a.observe()
        skill = a.teach_scripted("insert", INSERT, n=2)
    finally:
        a.close()
    assert skill.name in a.library.names()
    perception = [e.data["phase"] for e in events if e.kind == "progress"
                  and e.data["task"] == "perception"]
    assert perception == ["start", "end"]
    demo = [e for e in events if e.kind == "progress" and e.data["task"] == "demonstrations"]
    fractions = [e.data["fraction"] for e in demo]
    assert fractions == sorted(fractions) and fractions[0] == 0.0 and fractions[-1] == 1.0
    # the bar moves within the first demonstration, long before it ends
    first = [e.data["within"] for e in demo if e.data.get("index") == 1
             and e.data.get("within") is not None and e.data["within"] < 1.0]
    assert len(first) > 20 and first[0] < 0.05 and max(first) > 0.3
    # each demonstration is announced when it ends, between the progress of the two
    kinds = [(e.kind, e.data.get("index")) for e in events]
    assert kinds.index(("demo_recorded", 1)) < kinds.index(("progress", 2))
    # the time left is estimated once a little is done, and falls
    left = [e.data["remaining"] for e in demo if e.data.get("remaining") is not None]
    assert len(left) > 10 and left[-1] < left[len(left) // 4]
    assert any("s left" in e.message for e in demo)
    training = [e.data["phase"] for e in events if e.kind == "progress"
                and e.data["task"] == "training"]
    assert training == ["start", "end"]
    assert [e.kind for e in events].index("skill_trained") > \
        max(i for i, e in enumerate(events) if e.kind == "demo_recorded")


def test_cancelling_the_scripted_demonstrations_stops_them_and_learns_nothing(tmp_path):
    events = []
    a = _assistant(tmp_path, events)

    def stop() -> bool:  # F8 once the first demonstration is a fifth done
        return any(e.kind == "progress" and (e.data.get("within") or 0) > 0.2 for e in events)

    try:
        a.observe()
        with pytest.raises(CancelledError, match="demonstrations cancelled"):
            a.teach_scripted("insert", INSERT, n=4, should_stop=stop)
        assert a.library.names() == ["pick_and_place", "pick_and_pour"]
        assert not any(e.kind == "demo_recorded" for e in events)
        end = [e for e in events if e.kind == "progress" and e.data["phase"] == "end"
               and e.data["task"] == "demonstrations"]
        assert end[-1].message == "0 of 4 demonstrations recorded"
        # through the chat entry point a cancellation is a plain note, not an error
        a.handle(INSERT)
        assert a.pending is not None
        out = a.handle("yes", should_stop=lambda: True)
        assert [e.kind for e in out if e.kind in ("info", "error")][-1] == "info"
        assert out[-1].data.get("cancelled") is True
    finally:
        a.close()
