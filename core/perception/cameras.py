"""Static RGB-D cameras rendered with PyBullet's CPU renderer, with known calibration.

Conventions
-----------
Camera frames follow the computer-vision convention: x right, y down, z forward (optical axis).
``Camera.pose`` is the hand-eye calibration, the camera frame expressed in the world frame:
``p_world = R @ p_cam + t``. Pixel ``(u, v)`` is column ``u``, row ``v``. The tiny renderer samples
each pixel off its centre; measured against planes at known distances (exact to ~1 um), its
principal point is ``cx = width / 2``, ``cy = height / 2 - 1`` in these integer pixel indices.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pybullet as p

__all__ = [
    "WORKSPACE_CENTRE",
    "Camera",
    "RGBDImage",
    "back_project",
    "default_cameras",
    "depth_buffer_to_metres",
]

WORKSPACE_CENTRE = (0.52, 0.02, 0.0)
"""Default point the cameras look at: the middle of the table in front of the robot (m)."""


def depth_buffer_to_metres(buffer: np.ndarray, near: float, far: float) -> np.ndarray:
    """Convert an OpenGL depth buffer in [0, 1] to metric depth along the optical axis.

    Parameters
    ----------
    buffer : ndarray, shape (H, W)
        Nonlinear depth buffer as returned by ``getCameraImage``.
    near, far : float
        Clipping planes of the projection (m).

    Returns
    -------
    ndarray, shape (H, W)
        ``z = far * near / (far - (far - near) * buffer)``, metres.
    """
    d = np.asarray(buffer, dtype=np.float64)
    return far * near / (far - (far - near) * d)


@dataclass(frozen=True)
class RGBDImage:
    """One rendered frame and the camera that took it.

    Attributes
    ----------
    rgb : ndarray, shape (H, W, 3), uint8
    depth : ndarray, shape (H, W), float
        Metric depth along the optical axis (m); ``camera.far`` where nothing was hit.
    camera : Camera
    """

    rgb: np.ndarray
    depth: np.ndarray
    camera: Camera

    def points(self, mask: np.ndarray | None = None) -> np.ndarray:
        """World points of the pixels in ``mask`` (all valid pixels if None), shape (N, 3)."""
        return back_project(self.depth, self.camera, mask)[0]


@dataclass(frozen=True)
class Camera:
    """A pinhole RGB-D camera at a fixed pose.

    Attributes
    ----------
    name : str
    eye, target, up : tuple of float, shape (3,)
        Position, a point on the optical axis, and the world direction that appears up.
    width, height : int
        Image size in pixels.
    fov_deg : float
        Vertical field of view.
    near, far : float
        Clipping planes (m).
    depth_noise : float
        Standard deviation of additive Gaussian depth noise at 1 m (m); it grows with the square
        of the depth, as for stereo and structured-light sensors. 0 renders exact depth.
    rgb_noise : float
        Standard deviation of additive Gaussian colour noise (0-255 levels).
    """

    name: str
    eye: tuple[float, float, float]
    target: tuple[float, float, float]
    up: tuple[float, float, float] = (0.0, 0.0, 1.0)
    width: int = 640
    height: int = 480
    fov_deg: float = 55.0
    near: float = 0.05
    far: float = 3.0
    depth_noise: float = 0.0
    rgb_noise: float = 0.0
    _cache: dict = field(default_factory=dict, compare=False, repr=False)

    @property
    def fy(self) -> float:
        return 0.5 * self.height / np.tan(np.radians(self.fov_deg) / 2.0)

    @property
    def intrinsics(self) -> np.ndarray:
        """Camera matrix ``K``, shape (3, 3): ``[[fx, 0, cx], [0, fy, cy], [0, 0, 1]]``."""
        f = self.fy
        return np.array(
            [[f, 0.0, self.width / 2.0], [0.0, f, self.height / 2.0 - 1.0], [0, 0, 1.0]]
        )

    @property
    def pose(self) -> tuple[np.ndarray, np.ndarray]:
        """Camera-to-world transform ``(R (3, 3), t (3,))``, CV axes (x right, y down, z fwd)."""
        eye, target, up = (np.asarray(v, dtype=float) for v in (self.eye, self.target, self.up))
        z = target - eye
        z /= np.linalg.norm(z)
        x = np.cross(z, up)
        x /= np.linalg.norm(x)
        y = np.cross(z, x)
        return np.column_stack([x, y, z]), eye

    def world_to_pixels(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Project world points, shape (N, 3), to pixel coordinates (N, 2) and depths (N,)."""
        R, t = self.pose
        pc = np.einsum("ij,jk->ik", np.asarray(points, dtype=float) - t, R)
        K = self.intrinsics
        z = pc[:, 2]
        uv = np.column_stack([K[0, 0] * pc[:, 0] / z + K[0, 2], K[1, 1] * pc[:, 1] / z + K[1, 2]])
        return uv, z

    def _matrices(self) -> tuple[list, list]:
        if "m" not in self._cache:
            view = p.computeViewMatrix(self.eye, self.target, self.up)
            proj = p.computeProjectionMatrixFOV(
                self.fov_deg, self.width / self.height, self.near, self.far
            )
            self._cache["m"] = (view, proj)
        return self._cache["m"]

    def render(self, client: int, rng: np.random.Generator | None = None) -> RGBDImage:
        """Render RGB and metric depth with ``ER_TINY_RENDERER`` (no shadows, no mask).

        ``rng`` draws the sensor noise (default: seeded 0, so a frame is reproducible).
        """
        view, proj = self._matrices()
        _, _, rgba, depth, _ = p.getCameraImage(
            self.width,
            self.height,
            viewMatrix=view,
            projectionMatrix=proj,
            renderer=p.ER_TINY_RENDERER,
            shadow=0,
            flags=p.ER_NO_SEGMENTATION_MASK,
            physicsClientId=client,
        )
        rgba = np.asarray(rgba, dtype=np.uint8).reshape(self.height, self.width, 4)
        buf = np.asarray(depth, dtype=np.float64).reshape(self.height, self.width)
        metres = depth_buffer_to_metres(buf, self.near, self.far)
        return self.sense(np.ascontiguousarray(rgba[:, :, :3]), metres, rng)

    def sense(self, rgb: np.ndarray, depth: np.ndarray,
              rng: np.random.Generator | None = None) -> RGBDImage:
        """A frame of this camera from a rendered image, with the camera's own noise added.

        Parameters
        ----------
        rgb : ndarray, shape (H, W, 3), uint8
        depth : ndarray, shape (H, W)
            Metric depth (m), ``far`` where nothing was hit.
        rng : numpy Generator, optional
            Draws the noise (default: seeded 0, so a frame is reproducible).
        """
        if self.depth_noise > 0 or self.rgb_noise > 0:
            rng = rng or np.random.default_rng(0)
            hit = depth < 0.99 * self.far
            depth = np.where(hit, depth + rng.normal(0.0, self.depth_noise, depth.shape)
                             * depth**2, depth)
            noisy = rgb + rng.normal(0.0, self.rgb_noise, rgb.shape)
            rgb = np.clip(np.round(noisy), 0, 255).astype(np.uint8)
        return RGBDImage(rgb=rgb, depth=depth, camera=self)


def back_project(
    depth: np.ndarray, camera: Camera, mask: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Lift depth pixels to world points with the camera's intrinsics and extrinsics.

    Parameters
    ----------
    depth : ndarray, shape (H, W)
        Metric depth along the optical axis (m).
    camera : Camera
    mask : ndarray of bool, shape (H, W), optional
        Pixels to lift; default every pixel closer than ``0.99 * far``.

    Returns
    -------
    points : ndarray, shape (N, 3)
        World coordinates (m).
    pixels : ndarray of int, shape (N, 2)
        ``(v, u)`` (row, column) of each point.
    """
    valid = depth < 0.99 * camera.far
    if mask is not None:
        valid &= mask
    v, u = np.nonzero(valid)
    z = depth[v, u]
    K = camera.intrinsics
    pc = np.column_stack([(u - K[0, 2]) * z / K[0, 0], (v - K[1, 2]) * z / K[1, 1], z])
    R, t = camera.pose
    # einsum: a BLAS matmul with an inner size of 3 is ~20x slower here on 300k points
    return np.einsum("ij,kj->ik", pc, R) + t, np.column_stack([v, u])


def default_cameras(
    count: int = 1,
    centre: tuple[float, float, float] = WORKSPACE_CENTRE,
    depth_noise: float = 0.0,
    rgb_noise: float = 0.0,
) -> list[Camera]:
    """The workcell's calibrated cameras: one at the side of the table, a second facing the robot.

    Parameters
    ----------
    count : int
        1 or 2.
    centre : tuple of float, shape (3,)
        Point on the table the cameras look at (m).
    depth_noise, rgb_noise : float
        Sensor noise, see :class:`Camera`.
    """
    if count not in (1, 2):
        raise ValueError(f"cameras must be 1 or 2, got {count!r}")
    cx, cy, cz = centre
    noise = {"depth_noise": depth_noise, "rgb_noise": rgb_noise, "fov_deg": 50.0}
    side = Camera("side", eye=(cx + 0.02, cy - 0.62, cz + 0.78), target=(cx, cy, cz), **noise)
    front = Camera("front", eye=(cx + 0.66, cy + 0.10, cz + 0.80), target=(cx, cy, cz), **noise)
    return [side, front][:count]
