"""The simulated workcell: a headless PyBullet world at 1 kHz with the Panda on a table.

Frames: the world frame is the robot base frame, the table top is the plane z = 0 (see
:mod:`core.robot.scenes`). Between physics steps :meth:`World.step` calls the active controller
(:attr:`World.controller`), by default gravity compensation, so an idle arm stays where it is.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pybullet as p
import pybullet_data

from core.objects import model_for
from core.robot.appearance import Appearance, Rendering, default_appearance
from core.robot.arm import HAND_LINK, Arm
from core.robot.bodies import paint, spawn_object, spawn_particles
from core.robot.control import GravityCompensation
from core.robot.scenes import SceneSpec

__all__ = ["DT", "World"]

DT = 1e-3
"""Physics and control period (s)."""


class World:
    """One PyBullet physics client holding the table, the arm and the scene objects.

    Parameters
    ----------
    seed : int
        Seeds :attr:`rng` (the simulation itself is deterministic).
    gui : bool
        Open the PyBullet GUI instead of DIRECT mode.
    appearance : str or Appearance, optional
        ``randomized`` (shades, textures, lights, camera calibration error and sensor noise
        drawn per scene seed; :mod:`core.robot.appearance`) or ``clean`` (flat colours, default
        light, exact cameras); default ``$CLASP_APPEARANCE`` or ``randomized``.

    Attributes
    ----------
    client : int
        PyBullet physics client id.
    arm : Arm
        The Panda.
    bodies : dict of str to int
        Object label -> body id.
    distractors : dict of str to int
        Bodies that are not catalogue objects (clutter scenes), name -> body id.
    rendering : Rendering
        The current scene's drawn appearance; :meth:`render` renders through it.
    particles : dict of str to list of int
        Container label -> particle body ids spawned in it.
    controller : callable
        ``controller(world)`` applies the arm torques before every physics step.
    time : float
        Simulated seconds since creation.
    """

    def __init__(self, seed: int = 0, gui: bool = False,
                 appearance: str | Appearance | None = None) -> None:
        self.appearance = (appearance if isinstance(appearance, Appearance)
                           else Appearance.named(appearance or default_appearance()))
        self.client = p.connect(p.GUI if gui else p.DIRECT)
        c = self.client
        p.setAdditionalSearchPath(pybullet_data.getDataPath(), physicsClientId=c)
        p.setTimeStep(DT, physicsClientId=c)
        p.setGravity(0, 0, -9.81, physicsClientId=c)
        p.setPhysicsEngineParameter(deterministicOverlappingPairs=1, physicsClientId=c)
        self.table = p.loadURDF("plane.urdf", [0, 0, 0], physicsClientId=c)
        p.changeDynamics(self.table, -1, lateralFriction=0.8, physicsClientId=c)
        self.rng = np.random.default_rng(seed)
        self.arm = Arm(c)
        # The arm links above the wrist never reach the table; skipping their (costly) mesh-plane
        # checks doubles the simulation speed. The hand and fingers keep colliding with it.
        for link in range(-1, HAND_LINK - 1):
            p.setCollisionFilterPair(self.arm.body, self.table, link, -1, 0, physicsClientId=c)
        self.bodies: dict[str, int] = {}
        self.distractors: dict[str, int] = {}
        self.particles: dict[str, list[int]] = {}
        self.scene: SceneSpec | None = None
        self.seed = int(seed)
        self.rendering: Rendering = self.appearance.draw((self.seed, 1, 0))
        self.time = 0.0
        self.controller: Callable[[World], None] = GravityCompensation()
        self._pre_step: list[Callable[[World], None]] = []

    # ------------------------------------------------------------------ scene
    def load_scene(self, spec: SceneSpec, settle: float = 0.3) -> dict[str, int]:
        """Spawn the scene's objects (and particles), let them settle; returns label -> body id."""
        for body in list(self.bodies.values()) + list(self.distractors.values()):
            p.removeBody(body, physicsClientId=self.client)
        for ids in self.particles.values():
            for b in ids:
                p.removeBody(b, physicsClientId=self.client)
        self.bodies, self.particles, self.distractors = {}, {}, {}
        key = (self.seed, 1, 0) if spec.seed is None else (self.seed, 0, int(spec.seed))
        self.rendering = self.appearance.draw(key)
        table = self.rendering.table_texture()
        if table is not None:
            paint(self.client, self.table, -1, table)
        for o in spec.objects:
            self.bodies[o.label] = spawn_object(self.client, o.label, o.position, o.quaternion,
                                                self.rendering.look(o.label))
        for d in getattr(spec, "distractors", ()):  # clutter scenes: not catalogue objects
            self.distractors[d.name] = d.spawn(self.client, self.rendering.look_of(d, d.name))
        if getattr(spec, "arm_q", None) is not None:  # clutter scenes: the arm in view
            self.arm.reset(np.asarray(spec.arm_q, dtype=float))
        for o in spec.objects:
            if o.particles:
                self.particles[o.label] = spawn_particles(self.client, o.position, o.quaternion,
                                                          o.label, o.particles)
        for b in [*self.bodies.values(), *self.distractors.values(),
                  *(b for v in self.particles.values() for b in v)]:
            # resting bodies sleep (cheap) until something touches them
            p.changeDynamics(b, -1, activationState=p.ACTIVATION_STATE_ENABLE_SLEEPING,
                             physicsClientId=self.client)
        self.scene = spec
        self.step(int(settle / DT))
        return dict(self.bodies)

    def object_pose(self, label: str) -> tuple[np.ndarray, np.ndarray]:
        """Position (3,) of the bounding-box centre and quaternion ``[x, y, z, w]`` (4,)."""
        pos, quat = p.getBasePositionAndOrientation(self.bodies[label],
                                                    physicsClientId=self.client)
        return np.array(pos), np.array(quat)

    def objects_truth(self) -> list[dict]:
        """Ground truth of every scene object: ``[{label, position, quaternion, size}]``."""
        out = []
        for label in self.bodies:
            pos, quat = self.object_pose(label)
            out.append({"label": label, "position": pos.tolist(), "quaternion": quat.tolist(),
                        "size": list(model_for(label).size)})
        return out

    def distractors_truth(self) -> list[dict]:
        """Ground truth of the non-catalogue bodies: ``[{name, position, quaternion, size}]``."""
        out = []
        for spec in getattr(self.scene, "distractors", ()):
            pos, quat = p.getBasePositionAndOrientation(self.distractors[spec.name],
                                                        physicsClientId=self.client)
            out.append({"name": spec.name, "position": list(pos), "quaternion": list(quat),
                        "size": list(spec.size)})
        return out

    def render(self, camera, segmentation: bool = False):
        """One frame of a calibrated camera as the scene's sensor sees it (noise, light,
        calibration error): ``(rgb (H, W, 3) uint8, depth (H, W) m)``; see
        :meth:`core.robot.appearance.Rendering.render`."""
        return self.rendering.render(self.client, camera, segmentation)

    def particle_positions(self, label: str) -> np.ndarray:
        """Positions of the particles spawned in ``label``, shape (n, 3)."""
        ids = self.particles.get(label, [])
        return np.array([p.getBasePositionAndOrientation(b, physicsClientId=self.client)[0]
                         for b in ids]).reshape(-1, 3)

    # -------------------------------------------------------------- stepping
    def add_pre_step(self, fn: Callable[[World], None]) -> None:
        """Register ``fn(world)``, called after the controller before every physics step."""
        self._pre_step.append(fn)

    def remove_pre_step(self, fn: Callable[[World], None]) -> None:
        if fn in self._pre_step:
            self._pre_step.remove(fn)

    def step(self, n: int = 1) -> None:
        """Advance ``n`` physics steps of :data:`DT`, running the controller before each."""
        c = self.client
        for _ in range(int(n)):
            self.controller(self)
            for fn in self._pre_step:
                fn(self)
            p.stepSimulation(physicsClientId=c)
            self.time += DT

    def close(self) -> None:
        """Disconnect the physics client (idempotent)."""
        if self.client is not None and p.isConnected(self.client):
            p.disconnect(self.client)
        self.client = None

    def __enter__(self) -> World:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
