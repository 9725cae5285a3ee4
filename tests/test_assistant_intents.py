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


@pytest.mark.parametrize(("line", "move"), [
    ("move the arm up 5 cm", (0, 0, 0.05)),
    ("lower the hand a bit", (0, 0, -0.025)),                  # half the default step
    ("nudge the gripper slightly to the right", (0, -0.025, 0)),
    ("move the arm forward 2.5 cm and up 1 cm", (0.025, 0, 0.01)),
    ("move the hand 3cm down", (0, 0, -0.03)),
    ("raise the arm by 10 mm", (0, 0, 0.01)),
])
def test_a_jog_of_the_arm_is_a_move_from_where_the_hand_is(line, move):
    got = library_intent(line, GOALS).move
    assert got == pytest.approx(move, abs=1e-12)


def test_a_jog_too_far_or_without_a_direction_is_asked_not_run():
    for line in ("move the arm up 50 cm", "move the arm", "move the arm back to the start"):
        intent = library_intent(line, GOALS)
        assert intent.move is None and "`/move X Y Z`" in intent.question
    assert library_intent("move the apple up", GOALS) is None  # an object: a task
    assert library_intent("lift the apple with the robot arm", GOALS) is None


@pytest.mark.parametrize(("line", "explain"), [
    ("why did it fail?", True), ("what went wrong", True), ("did it work?", True),
    ("why is it not working", True), ("why is the apple red?", False),
])
def test_a_question_about_the_last_run_is_told_its_outcome(line, explain):
    intent = library_intent(line, GOALS)
    assert (intent is not None and intent.explain) == explain
