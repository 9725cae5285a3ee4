"""The object catalogue's affordances follow from geometry; unknown objects offer nothing."""

import pytest

from core.objects import OBJECTS, affordances, has_affordance


def test_affordances_follow_the_geometry():
    assert has_affordance("cracker_box", "container")
    assert has_affordance("master_chef_can", "container")
    assert not has_affordance("plate", "container")
    assert has_affordance("plate", "flat_top")
    assert not has_affordance("apple", "flat_top")  # a sphere carries nothing
    assert has_affordance("measurement_station", "shaft")
    assert not any(has_affordance(lb, "shaft") for lb in OBJECTS if lb != "measurement_station")
    assert has_affordance("bearing_ring", "ring")
    assert not has_affordance("plate", "graspable")
    assert has_affordance("apple_2", "graspable")  # instance suffixes resolve


def test_unknown_objects_offer_nothing_and_unknown_affordances_are_refused():
    assert affordances("banana") == frozenset()
    with pytest.raises(ValueError, match="unknown affordance"):
        has_affordance("apple", "edible")
