"""What the workcell looks like to its cameras: shades, textures, lights, calibration error, noise.

A world is built with an :class:`Appearance` (``World(appearance="randomized" | "clean")``); every
scene it loads draws a :class:`Rendering` from the scene seed, which fixes

- each object's look (catalogue colour x U(0.8, 1.2) per channel, a procedural texture of its
  kind: :mod:`core.objects.appearance`) and the table's texture and colour;
- the light: direction over the upper hemisphere (elevation 30-85 deg), colour between warm and
  cool white, ambient / diffuse / specular coefficients, shadows on;
- each camera's calibration error: the camera renders from its calibrated pose moved by up to
  :attr:`Appearance.jitter_translation` (3 mm) and turned by up to
  :attr:`Appearance.jitter_rotation_deg` (1 degree) about a random axis, while perception keeps
  using the calibration;

and every frame adds sensor noise (:class:`Sensor`): depth noise of a structured-light camera
(standard deviation growing with the square of the distance, 2 mm at 1 m), dropped depth pixels
beside depth edges, and colour noise. ``clean`` renders flat catalogue colours under PyBullet's
default light from the calibrated poses without noise (the workcell as it was).

The default for new worlds is ``randomized``; the environment variable ``CLASP_APPEARANCE=clean``
(:data:`ENVIRONMENT`) changes it for a whole run, worker processes included.
"""

from __future__ import annotations

import colorsys
import os
import zlib
from dataclasses import dataclass, field, replace

import cv2
import numpy as np
import pybullet as p

from core.objects import model_for
from core.objects.appearance import (
    FLAT_TRAINING_SPREAD,
    SCENE_SPREAD,
    TRAINING_SPREAD,
    Look,
    Spread,
    draw_look,
    noise_field,
)

__all__ = ["APPEARANCES", "ENVIRONMENT", "Appearance", "Lighting", "Rendering", "Sensor",
           "add_depth_noise", "add_rgb_noise", "default_appearance", "table_texture"]

APPEARANCES = ("randomized", "clean")
ENVIRONMENT = "CLASP_APPEARANCE"
"""Environment variable naming the default appearance of new worlds (``randomized`` if unset);
worker processes inherit it, so ``CLASP_APPEARANCE=clean`` turns randomization off everywhere."""


def default_appearance() -> str:
    """The appearance a :class:`~core.robot.world.World` gets when none is given."""
    name = os.environ.get(ENVIRONMENT, "randomized").strip() or "randomized"
    if name not in APPEARANCES:
        raise ValueError(f"{ENVIRONMENT}={name!r}: must be one of {', '.join(APPEARANCES)}")
    return name


@dataclass(frozen=True)
class Lighting:
    """PyBullet's light for ``getCameraImage``.

    Attributes
    ----------
    direction : tuple of float, shape (3,)
        Towards the light (world frame).
    colour : tuple of float, shape (3,)
    distance : float
        Of the light, for the shadow map (m).
    ambient, diffuse, specular : float
        Reflection coefficients.
    shadow : bool
    """

    direction: tuple[float, float, float]
    colour: tuple[float, float, float]
    distance: float = 2.0
    ambient: float = 0.6
    diffuse: float = 0.35
    specular: float = 0.05
    shadow: bool = True

    def kwargs(self) -> dict:
        return dict(lightDirection=list(self.direction), lightColor=list(self.colour),
                    lightDistance=self.distance, lightAmbientCoeff=self.ambient,
                    lightDiffuseCoeff=self.diffuse, lightSpecularCoeff=self.specular,
                    shadow=int(self.shadow))

    @classmethod
    def draw(cls, rng: np.random.Generator) -> Lighting:
        """A random light: direction, warm-to-cool colour, coefficients."""
        az = rng.uniform(0, 2 * np.pi)
        el = np.radians(rng.uniform(30, 85))
        direction = (np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el))
        warm, cool = np.array([1.0, 0.86, 0.70]), np.array([0.80, 0.90, 1.0])
        t = rng.uniform()
        colour = np.clip((1 - t) * warm + t * cool + rng.uniform(-0.04, 0.04, 3), 0, 1)
        return cls(tuple(direction), tuple(colour), rng.uniform(1.5, 3.0),
                   ambient=rng.uniform(0.3, 0.7), diffuse=rng.uniform(0.3, 0.8),
                   specular=rng.uniform(0.0, 0.5), shadow=True)


@dataclass(frozen=True)
class Sensor:
    """Sensor noise of an RGB-D camera.

    Attributes
    ----------
    depth_std_at_1m : float
        Depth noise standard deviation at 1 m (m); it grows with the depth squared.
    edge_jump : float
        Relative depth step (step / depth) across a 3x3 neighbourhood that makes a depth edge.
    edge_drop : float
        Probability that a pixel at a depth edge returns no depth.
    rgb_std : float
        Colour noise standard deviation (0-255 levels).
    """

    depth_std_at_1m: float = 0.002
    edge_jump: float = 0.02
    edge_drop: float = 0.6
    rgb_std: float = 3.0

    @property
    def silent(self) -> bool:
        return self.depth_std_at_1m == 0 and self.edge_drop == 0 and self.rgb_std == 0


NO_NOISE = Sensor(0.0, 0.0, 0.0, 0.0)


def add_depth_noise(depth: np.ndarray, far: float, sensor: Sensor,
                    rng: np.random.Generator) -> np.ndarray:
    """Structured-light depth noise on a metric depth image, shape (H, W) -> (H, W).

    Gaussian noise of standard deviation ``depth_std_at_1m * z^2``; pixels beside a depth edge
    (the 3x3 depth range above ``edge_jump * z``) are dropped with probability ``edge_drop``, as
    are pixels with no surface; dropped pixels read ``far``.
    """
    hit = depth < 0.99 * far
    kernel = np.ones((3, 3), np.uint8)
    d32 = np.where(hit, depth, far).astype(np.float32)
    spread = cv2.dilate(d32, kernel) - cv2.erode(d32, kernel)
    edge = spread > sensor.edge_jump * d32
    drop = edge & (rng.random(depth.shape, dtype=np.float32) < sensor.edge_drop)
    noise = rng.standard_normal(depth.shape, dtype=np.float32)
    noisy = depth + noise * sensor.depth_std_at_1m * depth**2
    return np.where(hit & ~drop, noisy, far)


def add_rgb_noise(rgb: np.ndarray, sensor: Sensor, rng: np.random.Generator) -> np.ndarray:
    """Gaussian colour noise, (H, W, 3) uint8 -> (H, W, 3) uint8."""
    noisy = rgb + np.float32(sensor.rgb_std) * rng.standard_normal(rgb.shape, dtype=np.float32)
    return np.clip(np.rint(noisy), 0, 255).astype(np.uint8)


def table_texture(rng: np.random.Generator, size: int = 256) -> np.ndarray:
    """A table top: a random laminate or wood colour with grain and blotches, (size, size, 3)."""
    hue = rng.choice([0.07, 0.09, 0.11, 0.55, 0.6, 0.0]) + rng.uniform(-0.03, 0.03)
    sat = rng.uniform(0.0, 0.5)
    val = rng.uniform(0.35, 0.95)
    base = np.array(colorsys.hsv_to_rgb(hue % 1.0, sat, val))
    grain = noise_field(rng, (size, size), (2, 48), octaves=3)
    blotch = noise_field(rng, (size, size), (4, 4), octaves=2)
    img = base * (1 + 0.12 * grain[..., None] * rng.uniform(0.2, 1.0)
                  + 0.08 * blotch[..., None])
    return np.clip(np.round(255 * img), 0, 255).astype(np.uint8)


def _rotation(axis_angle: np.ndarray) -> np.ndarray:
    R, _ = cv2.Rodrigues(np.asarray(axis_angle, dtype=np.float64).reshape(3, 1))
    return R


def _unit(rng: np.random.Generator) -> np.ndarray:
    v = rng.standard_normal(3)
    return v / np.linalg.norm(v)


@dataclass(frozen=True)
class Appearance:
    """How a world's scenes are drawn and sensed (the option of :class:`~core.robot.world.World`).

    Attributes
    ----------
    name : str
        ``randomized`` or ``clean`` (or a custom name).
    spread : Spread or None
        Object shades and textures; None for the flat catalogue colours.
    lights : bool
        Draw a random light per scene (else PyBullet's default light, no shadows).
    table : bool
        Texture the table with a random colour and grain.
    jitter_translation : float
        Largest camera position error against the calibration (m).
    jitter_rotation_deg : float
        Largest camera rotation error against the calibration (degrees).
    sensor : Sensor
        Per-frame noise.
    plain_scenes : float
        Probability that a scene is rendered as ``clean`` is: PyBullet's default light, no
        sensor noise, flat looks (training data: clean renders are in the classifier's
        distribution too).
    plain_spread : Spread or None
        The looks of a plain scene: None for the flat catalogue colours, else drawn from it
        (training data: flat looks in any colour).
    tinted_light : float
        Probability that the light has a strong random colour (training data).
    """

    name: str = "randomized"
    spread: Spread | None = SCENE_SPREAD
    lights: bool = True
    table: bool = True
    jitter_translation: float = 0.003
    jitter_rotation_deg: float = 1.0
    sensor: Sensor = field(default_factory=Sensor)
    plain_scenes: float = 0.0
    plain_spread: Spread | None = None
    tinted_light: float = 0.0

    @classmethod
    def named(cls, name: str) -> Appearance:
        """``randomized`` (the default) or ``clean``."""
        if name == "randomized":
            return cls()
        if name == "clean":
            return cls("clean", None, False, False, 0.0, 0.0, NO_NOISE)
        raise ValueError(f"appearance must be one of {', '.join(APPEARANCES)}; got {name!r}")

    @classmethod
    def training(cls) -> Appearance:
        """Wider than ``randomized``: the synthetic data of the perception classifier."""
        return cls("training", TRAINING_SPREAD, True, True, 0.004, 1.5,
                   Sensor(0.0025, 0.02, 0.6, 4.0), plain_scenes=0.25,
                   plain_spread=FLAT_TRAINING_SPREAD, tinted_light=0.2)

    def draw(self, seed) -> Rendering:
        """The rendering of one scene; ``seed`` is an int or a sequence of ints."""
        seq = (int(seed),) if np.isscalar(seed) else tuple(int(s) for s in seed)
        return Rendering(self, seq)


def _name_key(name: str) -> int:
    return zlib.crc32(name.encode())


@dataclass
class Rendering:
    """One scene's drawn appearance: looks, light, table, camera errors (deterministic in seed).

    Attributes
    ----------
    appearance : Appearance
    seed : tuple of int
    lighting : Lighting or None
    frames : int
        Frames rendered so far (each draws its own noise).
    plain : bool
        This scene is rendered as ``clean`` is: default light, no noise, flat looks
        (:attr:`Appearance.plain_scenes`).
    """

    appearance: Appearance
    seed: tuple
    lighting: Lighting | None = None
    frames: int = 0
    plain: bool = False

    def __post_init__(self) -> None:
        a = self.appearance
        rng = self._rng("scene")
        self.plain = bool(rng.uniform() < a.plain_scenes)
        if a.lights and not self.plain:
            self.lighting = Lighting.draw(self._rng("light"))
            if rng.uniform() < a.tinted_light:
                tint = rng.uniform(0.5, 1.0, 3)
                self.lighting = replace(self.lighting, colour=tuple(tint / tint.max()))

    def _rng(self, *keys) -> np.random.Generator:
        return np.random.default_rng([*self.seed, *(_name_key(str(k)) for k in keys)])

    @property
    def spread(self) -> Spread | None:
        """Where this scene's looks are drawn from; None for the flat catalogue colours."""
        return self.appearance.plain_spread if self.plain else self.appearance.spread

    def look(self, label: str) -> Look | None:
        """The look of one object (by its label, instance suffix included); None when clean."""
        return self.look_of(model_for(label), label)

    def look_of(self, model, key: str) -> Look | None:
        """The look of any model with ``label``, ``rgba`` and ``texture`` (distractors)."""
        spread = self.spread
        return None if spread is None else draw_look(model, self._rng("look", key), spread)

    def table_texture(self) -> np.ndarray | None:
        return table_texture(self._rng("table")) if self.appearance.table else None

    def camera_error(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        """Rotation (3, 3) and offset (3,) of the camera ``name``'s true pose from its
        calibration: ``R_true = dR @ R_cal``, ``eye_true = eye_cal + dt``."""
        a = self.appearance
        rng = self._rng("camera", name)
        angle = np.radians(a.jitter_rotation_deg) * rng.uniform()
        dR = _rotation(_unit(rng) * angle)
        dt = _unit(rng) * a.jitter_translation * rng.uniform()
        return dR, dt

    def render(self, client: int, camera, segmentation: bool = False):
        """Render one frame of a calibrated camera as this scene's sensor sees it.

        Parameters
        ----------
        client : int
        camera : object
            With ``name``, ``eye``, ``target``, ``up``, ``width``, ``height``, ``fov_deg``,
            ``near``, ``far`` (:class:`core.perception.cameras.Camera`).
        segmentation : bool
            Also return PyBullet's segmentation mask (for labelling training data only).

        Returns
        -------
        rgb : ndarray, shape (H, W, 3), uint8
        depth : ndarray, shape (H, W)
            Metric depth along the optical axis (m), ``far`` where there is none.
        seg : ndarray of int, shape (H, W)
            Only with ``segmentation``: body id + (link + 1) << 24 per pixel, -1 for none.
        """
        eye = np.asarray(camera.eye, dtype=float)
        fwd = np.asarray(camera.target, dtype=float) - eye
        up = np.asarray(camera.up, dtype=float)
        dR, dt = self.camera_error(camera.name)
        eye, fwd, up = eye + dt, dR @ fwd, dR @ up
        view = p.computeViewMatrix(eye.tolist(), (eye + fwd).tolist(), up.tolist())
        proj = p.computeProjectionMatrixFOV(camera.fov_deg, camera.width / camera.height,
                                            camera.near, camera.far)
        light = self.lighting.kwargs() if self.lighting is not None else {"shadow": 0}
        flags = (p.ER_SEGMENTATION_MASK_OBJECT_AND_LINKINDEX if segmentation
                 else p.ER_NO_SEGMENTATION_MASK)
        _, _, rgba, buf, seg = p.getCameraImage(
            camera.width, camera.height, viewMatrix=view, projectionMatrix=proj,
            renderer=p.ER_TINY_RENDERER, flags=flags, physicsClientId=client, **light)
        h, w = camera.height, camera.width
        rgb = np.ascontiguousarray(np.asarray(rgba, dtype=np.uint8).reshape(h, w, 4)[:, :, :3])
        d = np.asarray(buf, dtype=np.float64).reshape(h, w)
        near, far = camera.near, camera.far
        depth = far * near / (far - (far - near) * d)
        sensor = NO_NOISE if self.plain else self.appearance.sensor
        if not sensor.silent:
            rng = self._rng("frame", camera.name, self.frames)
            self.frames += 1
            depth = add_depth_noise(depth, far, sensor, rng)
            rgb = add_rgb_noise(rgb, sensor, rng)
        if segmentation:
            return rgb, depth, np.asarray(seg, dtype=np.int64).reshape(h, w)
        return rgb, depth
