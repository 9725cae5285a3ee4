"""The sentence-level reader: moods, clauses and their order, roles, relations, negation, typos."""

import pytest

from core.vlm.language import normalise, parse

TABLE = ["apple", "plate", "potted_meat_can", "cracker_box", "master_chef_can"]
RING = ["bearing_ring", "ring_box", "measurement_station"]


def _one(cmd, labels=TABLE):
    r = parse(cmd, labels)
    assert r.mood == "command" and len(r.clauses) == 1, (r.mood, [c.text() for c in r.clauses])
    return r.clauses[0]


def _roles(c):
    return (c.action, c.theme.candidates if c.theme else None,
            c.goal.candidates if c.goal else None, c.relation)


@pytest.mark.parametrize(("cmd", "mood"), [
    ("put the apple on the plate", "command"),
    ("could you put the apple on the plate?", "command"),       # a polite request
    ("would you mind putting the apple on the plate", "command"),
    ("can you tell me what you see?", "question"),
    ("can I put the apple on the plate?", "question"),
    ("is the apple on the plate?", "question"),
    ("what do you see", "question"),
    ("what would happen if you put the apple on the plate?", "hypothetical"),
    ("suppose you poured the can into the box", "hypothetical"),
    ("if the plate is free, put the apple on it", "hypothetical"),
    ("if possible, put the apple on the plate", "command"),     # politeness, not a condition
    ("the apple is on the plate", "statement"),
    ("don't forget to put the apple on the plate", "command"),
])
def test_mood(cmd, mood):
    assert parse(cmd, TABLE).mood == mood


@pytest.mark.parametrize(("cmd", "roles"), [
    ("put the apple on the plate", ("place", ["apple"], ["plate"], "on")),
    ("fill the cracker box with the spam", ("pour", ["potted_meat_can"], ["cracker_box"], "in")),
    ("pour the contents of the spam can into the box",
     ("pour", ["potted_meat_can"], ["cracker_box"], "in")),
    ("transfer the contents of the spam tin into the big can",  # "contents": a pour
     ("pour", ["potted_meat_can"], ["master_chef_can"], "in")),
    ("arrange the apple on the plate", ("place", ["apple"], ["plate"], "on")),
    ("slide the apple onto the plate", ("place", ["apple"], ["plate"], "on")),
    ("hide the apple under the plate", ("place", ["apple"], ["plate"], "under")),
    ("put the apple next to the plate", ("place", ["apple"], ["plate"], "next_to")),
    ("set the apple to the left of the plate", ("place", ["apple"], ["plate"], "left_of")),
    ("put the apple in front of the cracker box",
     ("place", ["apple"], ["cracker_box"], "in_front_of")),
    ("move the apple to the left", ("move left", ["apple"], None, None)),
    ("swap the apple and the plate", ("swap", ["apple"], None, None)),
])
def test_roles_and_relations(cmd, roles):
    assert _roles(_one(cmd)) == roles


@pytest.mark.parametrize("cmd", [
    "put the ring on the station pin", "put the ring on the pin of the station",
    "stick the ring on the station's post", "thread the bearing onto the rod",
    "slide the ring down the station's shaft",
])
def test_the_shafts_other_names_and_a_slide_down_it(cmd):
    c = _one(cmd, RING)
    assert _roles(c)[:3] == ("insert", ["bearing_ring"], ["measurement_station"])
    assert c.goal.part == "shaft"


@pytest.mark.parametrize(("cmd", "implied"), [
    ("apple on the plate", "place"),
    ("the ring on the peg please", "insert"),
    ("ring -> shaft", "insert"),
    ("the ring on the station", "place"),             # the station's flat base
    ("apple next to the plate", "place"),
    ("plonk the apple on the plate", None),           # an unknown verb: a guess, confirmed
    ("the apple", None),                              # no goal
    ("put the apple on the plate", None),             # a verb says it
])
def test_a_verbless_clause_implies_its_action_by_its_structure(cmd, implied):
    assert _one(cmd, RING if "ring" in cmd else TABLE).implied == implied


@pytest.mark.parametrize(("cmd", "roles", "text"), [
    ("give the cracker box a pour into the coffee can",
     ("pour", ["cracker_box"], ["master_chef_can"], "in"),
     "pour the cracker box into the coffee can"),
    ("give the apple a little push", ("push", ["apple"], None, None), "push the apple"),
    ("give me the apple", ("hand over", ["apple"], None, None), "give me the apple"),
])
def test_give_it_a_pour_is_a_pour(cmd, roles, text):
    c = _one(cmd)
    assert (_roles(c), c.text()) == (roles, text)
    assert parse("give me a hand", TABLE).clauses[0].verb == "give"  # an idiom, not an action


def test_the_shaft_of_the_station_is_an_insertion_target():
    c = _one("put the bearing ring onto the shaft of the station", RING)
    assert _roles(c) == ("insert", ["bearing_ring"], ["measurement_station"], "on")
    assert c.goal.part == "shaft"
    # the station itself (its flat base) is a place target
    assert _roles(_one("place the ring on the measurement station", RING))[0] == "place"


def test_compound_commands_in_execution_order():
    r = parse("put the apple on the plate and then push it gently", TABLE)
    assert [(c.action, c.theme.candidates) for c in r.clauses] == [
        ("place", ["apple"]), ("push", ["apple"])]          # "it" is the apple
    assert r.clauses[1].text() == "push the apple gently"
    r = parse("before pouring the meat can into the box, put the apple on the plate", TABLE)
    assert [c.action for c in r.clauses] == ["place", "pour"]
    r = parse("pour the can into the box after putting the apple on the plate", TABLE)
    assert [c.action for c in r.clauses] == ["place", "pour"]
    r = parse("first pour the meat can into the cracker box, then put it on the plate", TABLE)
    assert [(c.action, c.theme.candidates, c.goal.candidates) for c in r.clauses] == [
        ("pour", ["potted_meat_can"], ["cracker_box"]),
        ("place", ["potted_meat_can"], ["plate"])]


def test_grasp_then_goal_is_one_action():
    r = parse("pick up the spam and pour it into the box", TABLE)
    assert [_roles(c) for c in r.clauses] == [("pour", ["potted_meat_can"], ["cracker_box"],
                                               "in")]
    r = parse("grab the apple and drop it onto the plate", TABLE)
    assert [_roles(c) for c in r.clauses] == [("place", ["apple"], ["plate"], "on")]


def test_coordinated_and_elliptical_objects_become_steps():
    r = parse("put the apple and the meat can on the plate", TABLE)
    assert [_roles(c) for c in r.clauses] == [("place", ["apple"], ["plate"], "on"),
                                              ("place", ["potted_meat_can"], ["plate"], "on")]
    r = parse("put the apple on the plate and the meat can in the cracker box", TABLE)
    assert [_roles(c) for c in r.clauses] == [
        ("place", ["apple"], ["plate"], "on"),
        ("place", ["potted_meat_can"], ["cracker_box"], "in")]
    # "and" between two objects of one verb that acts on both stays one clause
    assert len(parse("swap the apple and the plate", TABLE).clauses) == 1


def test_negation_of_a_clause_and_of_an_object():
    r = parse("don't put the apple on the plate", TABLE)
    assert r.clauses == [] and len(r.negated) == 1
    r = parse("don't pour the meat can, put it on the plate", TABLE)
    assert [_roles(c) for c in r.clauses] == [("place", ["potted_meat_can"], ["plate"], "on")]
    c = _one("put the apple on the plate, not in the cracker box")
    assert _roles(c) == ("place", ["apple"], ["plate"], "on")
    assert [o.text for o in c.objects if o.negated] == ["cracker box"]
    c = _one("put the meat can on the plate instead of the cracker box")
    assert _roles(c)[2] == ["plate"]


def test_typos_are_corrected_only_when_unambiguous():
    toks, fixes = normalise("plcae the appel on the craker box", TABLE)
    assert toks == ["place", "the", "apple", "on", "the", "cracker", "box"]
    assert fixes == [("plcae", "place"), ("appel", "apple"), ("craker", "cracker")]
    # real words are never "corrected", and a 4-letter word is not changed by substitution
    assert normalise("bake a cake", TABLE)[0] == ["bake", "a", "cake"]
    assert normalise("put the banana on the plate", TABLE)[1] == []


def test_ambiguous_and_unknown_objects_are_kept_as_phrases():
    c = _one("pour the can into the cracker box")
    assert c.theme.candidates == ["potted_meat_can", "master_chef_can"]
    c = _one("put the banana on the plate")
    assert (c.theme.text, c.theme.known, c.theme.candidates) == ("banana", False, [])


def test_a_homophone_where_a_verb_must_stand_is_the_verb():
    r = parse("could you poor the spam into the box", TABLE)
    assert r.corrections == [("poor", "pour")] and r.clauses[0].action == "pour"
    r = parse("put the poor apple on the plate", TABLE)  # an adjective: left as it is
    assert r.corrections == [] and r.clauses[0].action == "place"


@pytest.mark.parametrize(("cmd", "roles", "text"), [
    ("put the apple on the box, no, the plate", ("place", ["apple"], ["plate"], "on"),
     "put the apple on the plate"),
    ("put the apple, sorry, the spam on the plate",
     ("place", ["potted_meat_can"], ["plate"], "on"), "put the spam on the plate"),
    ("put the apple on the box, no wait, next to the plate",
     ("place", ["apple"], ["plate"], "next_to"), "put the apple next to the plate"),
    ("put the apple on the plate, not the box", ("place", ["apple"], ["plate"], "on"),
     "put the apple on the plate not the box"),                  # a negation, not a repair
    ("put the apple on the plate, then the spam in the box",     # two steps, not a repair
     ("place", ["apple"], ["plate"], "on"), "put the apple on the plate"),
])
def test_a_spoken_repair_replaces_the_phrase_it_takes_back(cmd, roles, text):
    c = parse(cmd, TABLE).clauses[0]
    assert (_roles(c), c.text()) == (roles, text)


def test_an_arrow_reads_as_to():
    c = _one("apple -> plate")
    assert (c.relation, c.implied) == ("to", "place")


@pytest.mark.parametrize(("cmd", "where", "direction", "goal"), [
    ("put the left can on the plate", "left", None, "plate"),     # an adjective, no direction
    ("pour the can on the right into the box", "right", None, "box"),
    ("put the can in front on the plate", "front", None, "plate"),
    ("put the apple on the left", None, "left", None),             # at the end: a direction
    ("put the can on the left of the plate", None, None, "plate"),  # a relation
])
def test_where_words_modify_the_phrase_they_follow_or_precede(cmd, where, direction, goal):
    c = parse(cmd, TABLE).clauses[0]
    assert (c.theme.where, c.direction, c.goal.text if c.goal else None) == \
        (where, direction, goal)


@pytest.mark.parametrize(("cmd", "goal", "locator"), [
    ("put the can next to the apple on the plate", "plate", "apple"),
    ("pour the can beside the plate into the box", "box", "plate"),
    ("pour the can that is next to the apple into the box", "box", "apple"),
    ("put the apple on the plate next to the box", "plate", None),   # the box places the plate
    ("put the apple next to the plate behind the box", "plate", None),
])
def test_a_phrase_after_the_theme_locates_it_when_a_destination_follows(cmd, goal, locator):
    c = parse(cmd, TABLE).clauses[0]
    assert (c.goal.text, c.locator.text if c.locator else None) == (goal, locator)


def test_the_table_as_a_source_has_no_role():
    c = _one("transfer the apple from the table to the plate")
    assert (c.theme.text, c.goal.text, c.source, c.extra) == ("apple", "plate", None, [])
