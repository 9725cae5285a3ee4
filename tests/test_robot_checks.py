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


def test_placed_on_is_strict_about_footprint_support_tilt_and_settling():
    """The plate is a disc; a box balanced on the station's shaft is not placed; a leaning box is
    not placed; a placement must still hold after the settle."""
    from core.objects import model_for

    spec = SceneSpec("t", [ObjectPlacement("plate", [0.5, 0.15]),
                           ObjectPlacement("measurement_station", [0.5, -0.15])])
    plate_r = model_for("plate").size[0] / 2
    with World() as world:
        world.load_scene(spec)
        c = world.client
        # a potted meat can on the plate's corner region: inside the square, outside the disc
        d = 0.85 * plate_r
        world.bodies["potted_meat_can"] = spawn_object(
            c, "potted_meat_can", [0.5 + d, 0.15 + d, 0.024 + 0.042], [0, 0, 0, 1])
        world.step(300)
        corner = checks.placed_on(world, "potted_meat_can", "plate")
        assert not corner.ok and "outside its footprint" in corner.reason
        # a cracker box standing on the shaft's tip (held there by nothing but balance)
        top = 0.11 + 0.105
        world.bodies["cracker_box"] = spawn_object(c, "cracker_box", [0.5, -0.15, top + 0.001],
                                                   [0, 0, 0, 1])
        world.step(5)
        tip = checks.placed_on(world, "cracker_box", "measurement_station", settle=False)
        assert not tip.ok and "thin feature" in tip.reason


def test_an_upright_placement_holds_and_the_tilt_threshold_decides():
    spec = SceneSpec("t", [ObjectPlacement("plate", [0.5, 0.15])])
    with World() as world:
        world.load_scene(spec)
        world.bodies["potted_meat_can"] = spawn_object(
            world.client, "potted_meat_can", [0.5, 0.16, 0.024 + 0.0415], [0, 0, 0, 1])
        world.step(300)
        ok = checks.placed_on(world, "potted_meat_can", "plate")
        assert ok.ok, ok.reason
        strict = checks.Thresholds(max_tilt_deg=-1.0)
        assert not checks.placed_on(world, "potted_meat_can", "plate", strict, settle=False).ok
