"""Tool-call parsing on documented real-model output formats, malformed ones included."""

import pytest

from core.vlm.toolcall import parse_arguments, parse_tool_calls

ARGS = {"object": "apple", "target": "plate"}


@pytest.mark.parametrize(("text", "names"), [
    # Hermes / Qwen2.5 / Qwen3
    ('<tool_call>\n{"name": "pick_and_place", "arguments": {"object": "apple", '
     '"target": "plate"}}\n</tool_call>', ["pick_and_place"]),
    # Qwen3 thinking block first
    ('<think>\nThe user wants the apple on the plate.\n</think>\n\n<tool_call>\n{"name": '
     '"pick_and_place", "arguments": {"object": "apple", "target": "plate"}}\n</tool_call>',
     ["pick_and_place"]),
    # missing closing brace
    ('<tool_call>\n{"name": "pick_and_place", "arguments": {"object": "apple", '
     '"target": "plate"}\n</tool_call>', ["pick_and_place"]),
    # truncated: no closing tag
    ('<tool_call>\n{"name": "pick_and_place", "arguments": {"object": "apple", '
     '"target": "plate"}}', ["pick_and_place"]),
    # single quotes (a Python dict)
    ("<tool_call>{'name': 'pick_and_place', 'arguments': {'object': 'apple', "
     "'target': 'plate'}}</tool_call>", ["pick_and_place"]),
    # Llama 3.1 JSON with "parameters"
    ('<|python_tag|>{"name": "pick_and_place", "parameters": {"object": "apple", '
     '"target": "plate"}}', ["pick_and_place"]),
    # Mistral
    ('[TOOL_CALLS] [{"name": "pick_and_place", "arguments": {"object": "apple", '
     '"target": "plate"}}]', ["pick_and_place"]),
    # arguments as a JSON string (OpenAI style)
    ('{"name": "pick_and_place", "arguments": "{\\"object\\": \\"apple\\", \\"target\\": '
     '\\"plate\\"}"}', ["pick_and_place"]),
])
def test_one_call_in_each_format(text, names):
    out = parse_tool_calls(text)
    assert [c.name for c in out.calls] == names and out.errors == []
    assert out.calls[0].arguments == ARGS


def test_call_inside_content_with_extra_text():
    out = parse_tool_calls('Sure! I will do that now. {"name": "pick_and_place", "arguments": '
                           '{"object": "apple", "target": "plate"}} Let me know if you need more.')
    assert [c.name for c in out.calls] == ["pick_and_place"]
    assert out.calls[0].arguments == ARGS
    assert out.content.startswith("Sure!") and out.content.endswith("need more.")


def test_extra_text_around_tags_is_the_content():
    out = parse_tool_calls('Okay.\n<tool_call>\n{"name": "reply", "arguments": {"text": "hi"}}\n'
                           '</tool_call>\nDone.')
    assert out.calls[0].arguments == {"text": "hi"}
    assert out.content == "Okay.\n\nDone."


def test_two_calls_are_both_reported():
    text = ('<tool_call>\n{"name": "pick_and_place", "arguments": {"object": "apple", "target": '
            '"plate"}}\n</tool_call>\n<tool_call>\n{"name": "pick_and_pour", "arguments": '
            '{"source": "potted_meat_can", "target": "cracker_box"}}\n</tool_call>')
    out = parse_tool_calls(text)
    assert [c.name for c in out.calls] == ["pick_and_place", "pick_and_pour"]
    assert out.calls[1].arguments["source"] == "potted_meat_can"


def test_no_tool_call_at_all():
    out = parse_tool_calls("I am not able to help with that request.")
    assert out.calls == [] and out.errors == []
    assert out.content == "I am not able to help with that request."
    assert parse_tool_calls("").calls == []


def test_unrepairable_call_is_an_error_not_a_guess():
    out = parse_tool_calls("<tool_call>\npick_and_place(object=apple)\n</tool_call>")
    assert out.calls == [] and "malformed" in out.errors[0]
    out = parse_tool_calls('<tool_call>{"arguments": {"object": "apple"}}</tool_call>')
    assert out.calls == [] and "without a name" in out.errors[0]


def test_parse_arguments():
    assert parse_arguments('{"a": "b"}') == {"a": "b"}
    assert parse_arguments("") == {}
    with pytest.raises(ValueError):
        parse_arguments("object=apple")
    with pytest.raises(ValueError):
        parse_arguments('["apple"]')
