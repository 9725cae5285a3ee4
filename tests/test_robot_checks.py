"""Task checks judged by physics, on hand-made situations (fast, no arm motion)."""

from core.robot import checks
from core.robot.bodies import spawn_object
from core.robot.scenes import ObjectPlacement, SceneSpec, make_scene
from core.robot.world import World


def test_placed_on_plate_inside_container_and_on_table():
    spec = SceneSpec("t", [ObjectPlacement("plate", [0.5, 0.15]),
                           ObjectPlacement("ring_box", [0.5, -0.15]),
                           ObjectPlacement("apple", [0.4, 0.0])])
    with World() as world:
        world.load_scene(spec)
        on_table = checks.placed_on(world, "apple", "plate")
        assert not on_table.ok and "table" in on_table.reason
        c = world.client
        world.bodies["apple_2"] = spawn_object(c, "apple", [0.5, 0.15, 0.07], [0, 0, 0, 1])
        world.bodies["apple_3"] = spawn_object(c, "apple", [0.5, -0.15, 0.08], [0, 0, 0, 1])
        world.step(800)
        res = checks.placed_on(world, "apple_2", "plate")
        assert res.ok, res.reason
        inside = checks.placed_on(world, "apple_3", "ring_box")
        assert inside.ok, inside.reason
        assert not checks.grasped(world, "apple_2").ok


def test_poured_and_safe_at_rest():
    with World() as world:
        world.load_scene(make_scene("pick_pour"))
        res = checks.poured(world, "potted_meat_can", "cracker_box")
        assert not res.ok and res.reason.startswith("0 of 10 particles (0%)")
        assert checks.safe(world).ok
        assert not checks.poured(world, "cracker_box", "potted_meat_can").ok  # no particles
