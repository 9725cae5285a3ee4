"""Workcell scenes as data and the bodies built from them."""

import numpy as np
import pytest

from core.objects import model_for
from core.robot.control import quat_to_rot
from core.robot.scenes import SCENES, make_scene, scene_from_objects
from core.robot.world import World


def _footprints_clear(spec):
    objs = spec.objects
    for i, a in enumerate(objs):
        for b in objs[i + 1:]:
            ra = 0.5 * np.hypot(*model_for(a.label).size[:2])
            rb = 0.5 * np.hypot(*model_for(b.label).size[:2])
            if np.linalg.norm(a.position[:2] - b.position[:2]) < ra + rb:
                return False
    return True


@pytest.mark.parametrize("name", sorted(SCENES))
def test_scenes_nominal_and_seeded_are_valid(name):
    nominal = make_scene(name)
    assert nominal.seed is None and _footprints_clear(nominal)
    layouts = [make_scene(name, seed=s) for s in range(8)]
    for spec in layouts:
        assert _footprints_clear(spec)
        for o in spec.objects:
            assert 0.30 <= o.position[0] <= 0.70 and abs(o.position[1]) <= 0.33
            assert o.position[2] == pytest.approx(model_for(o.label).size[2] / 2)
    assert make_scene(name, seed=3).objects[0].position.tolist() == \
        layouts[3].objects[0].position.tolist()  # deterministic for a seed
    xs = [s.objects[0].position[0] for s in layouts]
    assert np.std(xs) > 0.01  # and actually random


def test_task_scene_roles_and_particles():
    spec = make_scene("pick_place", seed=1, pick="potted_meat_can", place="plate")
    assert spec.labels() == ["potted_meat_can", "plate"]
    pour = make_scene("pick_pour")
    assert pour.get("potted_meat_can").particles == 10 and pour.get("cracker_box").particles == 0
    with pytest.raises(TypeError):
        make_scene("pick_place", bogus="apple")
    with pytest.raises(KeyError):
        make_scene("no_such_scene")


def test_scene_from_objects_round_trip():
    spec = make_scene("tabletop", seed=2)
    with World() as world:
        world.load_scene(spec)
        truth = world.objects_truth()
        again = scene_from_objects(truth)
        for a, b in zip(spec.objects, again.objects, strict=True):
            assert a.label == b.label
            assert np.linalg.norm(a.position - b.position) < 2e-3  # resting, as placed
            assert abs(np.angle(np.exp(1j * (a.yaw - b.yaw)))) < 1e-2


def test_ring_slides_on_station_shaft_with_clearance():
    """A ring dropped onto the shaft comes to rest on the base, centred within ~1 mm."""
    with World() as world:
        from core.robot.scenes import ObjectPlacement, SceneSpec
        st = model_for("measurement_station")
        spec = SceneSpec("t", [ObjectPlacement("measurement_station", [0.5, 0.1], 0.3)])
        world.load_scene(spec)
        from core.robot.bodies import spawn_object
        top = st.size[2]
        world.bodies["bearing_ring"] = spawn_object(world.client, "bearing_ring",
                                                    [0.5015, 0.1, top + 0.015], [0, 0, 0, 1])
        world.step(1500)
        from core.robot import checks
        res = checks.inserted(world, "bearing_ring", "measurement_station")
        assert res.ok, res.reason
        # the clearance is real: the ring is off-centre by at most ~1 mm
        pos, _ = world.object_pose("bearing_ring")
        assert np.hypot(pos[0] - 0.5, pos[1] - 0.1) < 1.4e-3


def test_containers_hold_particles():
    with World() as world:
        world.load_scene(make_scene("pick_pour"))
        pts = world.particle_positions("potted_meat_can")
        pos, quat = world.object_pose("potted_meat_can")
        local = (pts - pos) @ quat_to_rot(quat)
        assert len(pts) == 10
        assert np.all(np.abs(local[:, :2]).max(axis=0) < [0.021, 0.0445])  # inside the walls
        assert np.all(local[:, 2] < 0)  # resting on the can's bottom


def test_every_seed_of_every_scene_lays_out_without_overlap():
    """A seed is a user's `/scene NAME --seed N`: none may fail (26 and 87 of `tabletop` did,
    2.6 % of its seeds, before the sequential fallback)."""
    from core.robot.scenes import _footprint, scene_names

    for name in scene_names():
        for seed in [26, 87, *range(1000, 1150)]:
            spec = make_scene(name, seed=seed)
            xy = [(o.label, o.position[:2]) for o in spec.objects]
            for i, (a, pa) in enumerate(xy):
                for b, pb in xy[i + 1:]:
                    assert np.hypot(*(np.asarray(pa) - pb)) > _footprint(a) + _footprint(b)


@pytest.mark.parametrize("label", ["master_chef_can", "cracker_box", "potted_meat_can",
                                   "bearing_ring", "ring_box"])
def test_walls_are_closed_all_round(label):
    """Rays from the middle of a container (or the ring's hole) out to every direction hit its
    wall: PyBullet drops the children of a compound shape beyond 16, and the master chef can
    (a bottom disc and 16 wall segments) had lost one, a 22 deg hole at its side."""
    import pybullet as p

    from core.robot.bodies import spawn_object

    with World(appearance="clean") as world:
        body = spawn_object(world.client, label, [0.5, 0.0, 0.5], [0, 0, 0, 1])
        angles = np.radians(np.arange(0.0, 360.0, 0.5))
        h = model_for(label).size[2]
        for z in 0.5 + np.array([-0.3, 0.0, 0.3]) * h:
            start = [[0.5, 0.0, z]] * len(angles)
            end = [[0.5 + 0.3 * np.cos(a), 0.3 * np.sin(a), z] for a in angles]
            hits = p.rayTestBatch(start, end, physicsClientId=world.client)
            missed = [round(float(np.degrees(a)), 1) for a, h in zip(angles, hits, strict=True)
                      if h[0] != body]
            assert not missed, f"{label}: no wall at {missed[:3]}...{missed[-3:]} deg"


def test_particles_thrown_into_the_can_stay_in():
    """A particle falling into the master chef can at up to 2 m/s, from any direction, stays in."""
    import pybullet as p

    from core.robot.bodies import PARTICLE_RADIUS, spawn_object

    with World(appearance="clean") as world:
        c = world.client
        centre = np.array([0.5, 0.1, 0.0])
        spawn_object(c, "master_chef_can", centre + [0, 0, 0.0695], [0, 0, 0, 1])
        world.step(100)
        ball = p.createCollisionShape(p.GEOM_SPHERE, radius=PARTICLE_RADIUS, physicsClientId=c)
        escaped = []
        for speed in (0.5, 1.0, 2.0):
            for a in np.radians(np.arange(0.0, 360.0, 22.5) + 11.0):
                b = p.createMultiBody(0.002, ball, -1, (centre + [0, 0, 0.16]).tolist(),
                                      useMaximalCoordinates=True, physicsClientId=c)
                p.resetBaseVelocity(b, [speed * np.cos(a), speed * np.sin(a), -1.5],
                                    physicsClientId=c)
                for _ in range(500):
                    p.stepSimulation(physicsClientId=c)
                q = np.asarray(p.getBasePositionAndOrientation(b, physicsClientId=c)[0])
                if np.hypot(*(q - centre)[:2]) > 0.051:
                    escaped.append((speed, round(float(np.degrees(a)))))
                p.removeBody(b, physicsClientId=c)
        assert not escaped
