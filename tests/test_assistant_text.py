"""Command files and chat lines that cannot break the runner: undecodable bytes named by file
and line, bidirectional controls removed before parsing and shown, slash-command usage errors,
bounded quotes of what the user typed."""

from __future__ import annotations

import io
import json

import pytest

from clasp_tui.headless import run_file
from core.assistant.runner import read_command_lines
from core.assistant.session import Assistant
from core.assistant.text import MAX_LINE, QUOTE_LIMIT, clean_line, quote
from skill_library import SkillLibrary


@pytest.fixture
def library(tmp_path):
    return str(SkillLibrary.init(tmp_path / "lib", empty=True).root)


def _run(tmp_path, library, data: bytes, capsys, as_json: bool = False):
    path = tmp_path / "cmds.clasp"
    path.write_bytes(data)
    out = io.StringIO()
    code = run_file(str(path), library=library, out=out, as_json=as_json)
    return code, out.getvalue(), capsys.readouterr().err, path


def test_clean_line_removes_bidi_and_says_so():
    clean, note = clean_line("put the apple on the \u202eetalp\u202c plate")
    assert clean == "put the apple on the etalp plate"
    assert note == "removed 2 bidirectional control characters (U+202C, U+202E)"
    assert clean_line("put the apple on the plate") == ("put the apple on the plate", "")
    assert clean_line("caf\u00e9 \u2014 ok") == ("caf\u00e9 \u2014 ok", "")  # not controls
    clean, note = clean_line("/skills\x00\x1b[2J")
    assert clean == "/skills[2J" and "2 invisible or control characters" in note


def test_quote_is_bounded():
    assert quote("short") == "'short'"
    q = quote("a" * 10_000)
    assert len(q) < QUOTE_LIMIT + 40 and q.endswith("... (10000 characters)")


@pytest.mark.parametrize("data, line, column", [
    (b"\xff\xfe\x00garbage", 1, 1),
    (b"/skills\nput the apple on the plate \xe9\n", 2, 28),
])
def test_undecodable_file_names_file_and_line_and_runs_nothing(tmp_path, library, capsys, data,
                                                               line, column):
    code, out, err, path = _run(tmp_path, library, data, capsys)
    assert code == 2 and out == ""
    assert err.strip() == (f"clasp run: {path}: line {line}, column {column}: not UTF-8 text "
                           f"(byte 0x{data.splitlines()[line - 1][column - 1]:02x}); nothing was "
                           "run")
    with pytest.raises(ValueError, match=f"line {line}, column {column}"):
        read_command_lines(path)


def test_bidi_controls_are_removed_before_parsing_and_shown(tmp_path, library, capsys):
    code, out, _, path = _run(tmp_path, library, "/sk\u202eills\n".encode(), capsys)
    lines = out.splitlines()
    assert code == 0
    assert lines[0].split(None, 1) == ["info", f"{path}:1: removed 1 bidirectional control "
                                       "character (U+202E); the command read is '/skills'"]
    assert lines[1].split() == [">", "/skills"]  # what is shown is what runs
    assert lines[2].split(None, 1)[1].startswith("skills: none.")
    assert not any(c in out for c in "\u202a\u202b\u202c\u202d\u202e\u2066\u2067\u2068\u2069")


def test_a_50_mb_line_is_refused_with_a_short_message(tmp_path, library, capsys):
    code, out, _, path = _run(tmp_path, library, b"/library " + b"a" * 50_000_000 + b"\n/skills\n",
                              capsys, as_json=True)
    events = [json.loads(x) for x in out.splitlines()]
    assert code == 1 and [e["event"] for e in events] == ["error", "reply", "summary"]
    assert events[0]["message"].startswith(f"{path}:1: a command of 50000009 characters; at "
                                           f"most {MAX_LINE}: '/library aaaa")
    assert events[2]["data"]["failures"] == 1
    assert max(len(x) for x in out.splitlines()) < 800


@pytest.mark.parametrize("line, expected", [
    ("/", "usage: /COMMAND [ARGS], one of /scene NAME [--seed N]"),
    ("/ ", "usage: /COMMAND [ARGS]"),
    ("/scene tabletop --seed", "usage: /scene NAME [--seed N] (--seed needs a number)"),
    ("/scene tabletop --seed x", "usage: /scene NAME [--seed N] (the seed 'x' is not an integer)"),
    ("/scene", "usage: /scene NAME [--seed N]"),
    ("/scene a b", "usage: /scene NAME [--seed N]"),
    ('/scene "tabletop', "cannot read '/scene \"tabletop' (No closing quotation); try /help"),
    ("/perception", "usage: /perception vision [CAMERAS]|manual [SCENE_FILE]|truth"),
    ("/perception vision many", "(cameras: a number from 1 to 8, not 'many')"),
    ("/library", "usage: /library DIR"),
    ("/library " + "d" * 2000, "a path of at most 1024 characters"),
    ("/" + "z" * 2000, "unknown command '/zzzz"),
    ("/skills " + "x" * 5000, "a command of 5008 characters (at most 4096)"),
], ids=lambda v: v[:30] if isinstance(v, str) else None)
def test_slash_command_errors_say_the_usage(library, line, expected):
    a = Assistant(library=library)
    (ev,) = a.handle(line)
    assert ev.kind == "error" and expected in ev.message, ev.message
    assert "IndexError" not in ev.message and len(ev.message) < 400
