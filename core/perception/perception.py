"""The single entry point: :class:`Perception` turns a world, a scene file or object dicts into an
:class:`~core.perception.types.Observation`."""

from __future__ import annotations

import os

import numpy as np

from core.objects import model_for
from core.perception.annotate import annotate, save_png
from core.perception.cameras import Camera, RGBDImage, default_cameras
from core.perception.fitting import canonical_quaternion
from core.perception.manual import load_scene_file, objects_from_dicts
from core.perception.selffilter import arm_model
from core.perception.types import CONFIDENCE_THRESHOLD, DetectedObject, Observation
from core.perception.vision import detect

__all__ = ["MODES", "Perception", "canonical_quaternion"]

MODES = ("vision", "manual", "truth")


class Perception:
    """Objects of the workcell with 6-D poses, from cameras, from data or from the simulator.

    Parameters
    ----------
    mode : str
        ``vision`` (RGB-D images and calibration only), ``manual`` (a scene file or dicts) or
        ``truth`` (the simulator's poses; for tests and for measuring vision error).
    cameras : int or list of Camera
        1 or 2 default cameras (:func:`~core.perception.cameras.default_cameras`), or a list.
    threshold : float
        Vision detections below this confidence are dropped.
    image_path : str or PathLike, optional
        Where to write the annotated workspace image (PNG) whenever a world is observed.
    canonical_truth : bool
        In truth mode, report symmetric objects with the canonical orientation vision uses.

    Attributes
    ----------
    last_images : list of RGBDImage
        The frames of the latest observation of a world.
    """

    def __init__(
        self,
        mode: str = "vision",
        cameras: int | list[Camera] = 1,
        threshold: float = CONFIDENCE_THRESHOLD,
        image_path: str | os.PathLike | None = None,
        canonical_truth: bool = True,
    ) -> None:
        if mode not in MODES:
            raise ValueError(f"perception mode must be one of {', '.join(MODES)}; got {mode!r}")
        self.mode = mode
        self.cameras = default_cameras(cameras) if isinstance(cameras, int) else list(cameras)
        self.threshold = float(threshold)
        self.image_path = None if image_path is None else os.fspath(image_path)
        self.canonical_truth = canonical_truth
        self.last_images: list[RGBDImage] = []

    def render(self, world) -> list[RGBDImage]:
        """One RGB-D frame per camera of a world.

        A :class:`~core.robot.world.World` renders through its appearance (lights, calibration
        error, sensor noise: ``world.render(camera)``); anything else with a PyBullet ``client``
        is rendered exactly. A camera's own noise settings are added on top.
        """
        images = []
        for cam in self.cameras:
            if hasattr(world, "render"):
                rgb, depth = world.render(cam)
                images.append(cam.sense(rgb, depth))
            else:
                images.append(cam.render(world.client))
        self.last_images = images
        return images

    def observe(
        self, world=None, scene_file: str | os.PathLike | None = None, objects: list | None = None
    ) -> Observation:
        """Perceive the scene.

        Parameters
        ----------
        world : core.robot.world.World, optional
            Needed by ``vision`` and ``truth``; in ``manual`` mode only used for the image.
        scene_file : path, optional
            ``manual``: a YAML scene file.
        objects : list of dict, optional
            ``manual``: object dicts instead of a file.

        Returns
        -------
        Observation
            ``image_path`` is set when an image path was configured and a world was given.
        """
        if self.mode == "manual":
            if (scene_file is None) == (objects is None):
                raise ValueError("manual perception needs exactly one of scene_file= or objects=")
            found = (load_scene_file(scene_file) if scene_file is not None
                     else objects_from_dicts(objects))
        elif world is None:
            raise ValueError(f"{self.mode} perception needs a world")
        elif self.mode == "truth":
            found = self._truth(world)
        else:
            found = detect(self.render(world), threshold=self.threshold, arm=arm_model(world))
        obs = Observation(objects=found)
        if self.image_path is not None and world is not None:
            obs.image_path = self.save_image(world, found)
        return obs

    def _truth(self, world) -> list[DetectedObject]:
        out = []
        for d in world.objects_truth():
            q = np.asarray(d["quaternion"], dtype=float)
            if self.canonical_truth:
                q = canonical_quaternion(q, model_for(d["label"]).symmetry)
            out.append(DetectedObject(d["label"], d["position"], q, d["size"], 1.0, "truth"))
        return out

    def save_image(self, world, objects: list[DetectedObject]) -> str:
        """Write the annotated frame(s) (side by side for two cameras) to :attr:`image_path`."""
        if self.image_path is None:
            raise ValueError("no image_path configured")
        images = self.last_images if self.mode == "vision" and self.last_images else (
            self.render(world))
        panels = [annotate(im, objects) for im in images]
        return os.fspath(save_png(self.image_path, np.hstack(panels)))
