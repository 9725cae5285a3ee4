"""Sentences about the skill library read as the slash commands they ask for."""

import pytest

from core.assistant.intents import library_intent

GOALS = {"pick_and_place": "place", "pick_and_pour": "pour"}


@pytest.mark.parametrize(("line", "slash"), [
    ("add a demonstration to pick_and_place", "/demo add pick_and_place"),
    ("I want to record a new demo for pick and pour", "/demo add pick_and_pour"),
    ("let me show you another demonstration of pouring", "/demo add pick_and_pour"),  # its goal
    ("give pick_and_place one more demonstration", "/demo add pick_and_place"),
    ("undo the last change to pick_and_place", "/undo pick_and_place"),
    ("roll back the pour skill", "/undo pick_and_pour"),
    ("go back to the previous version of pick_and_pour", "/undo pick_and_pour"),
])
def test_a_sentence_naming_a_skill_is_its_command(line, slash):
    assert library_intent(line, GOALS).slash == slash


@pytest.mark.parametrize("line", [
    "put the apple on the plate", "pour the spam into the box",         # tasks
    "show me a demonstration of pouring",                               # the robot to show
    "how many demonstrations does pick_and_pour have?",                 # a question
    "don't add a demonstration",
])
def test_tasks_questions_and_negations_are_not_library_commands(line):
    assert library_intent(line, GOALS, last="pick_and_pour") is None


def test_an_unnamed_skill_is_the_last_one_else_a_question_with_the_commands():
    assert library_intent("one more demo please", GOALS, last="pick_and_pour").slash == \
        "/demo add pick_and_pour"
    asked = library_intent("undo that", GOALS)
    assert asked.slash is None
    assert "`/undo pick_and_place` or `/undo pick_and_pour`" in asked.question
    assert library_intent("undo", {"pick_and_place": "place"}).slash == "/undo pick_and_place"
    assert "no skill" in library_intent("add a demo", {}).question
