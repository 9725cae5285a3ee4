"""Camera model: depth-buffer conversion, intrinsics and back-projection against closed forms."""

from __future__ import annotations

import numpy as np
import pybullet as p
import pytest

from core.perception.cameras import Camera, back_project, default_cameras, depth_buffer_to_metres


@pytest.fixture()
def client():
    c = p.connect(p.DIRECT)
    yield c
    p.disconnect(c)


def _slab(client: int, centre, half) -> int:
    vis = p.createVisualShape(p.GEOM_BOX, halfExtents=half, rgbaColor=[0.6, 0.5, 0.4, 1],
                              physicsClientId=client)
    return p.createMultiBody(0, -1, vis, basePosition=centre, physicsClientId=client)


def test_depth_buffer_conversion_matches_the_projection_closed_form():
    near, far = 0.05, 3.0
    z = np.array([0.05, 0.3, 1.0, 2.5, 3.0])
    # OpenGL: z_ndc = (f + n) / (f - n) - 2 f n / ((f - n) z); buffer = (z_ndc + 1) / 2
    buffer = 0.5 * ((far + near) / (far - near) - 2 * far * near / ((far - near) * z) + 1)
    np.testing.assert_allclose(depth_buffer_to_metres(buffer, near, far), z, rtol=1e-12)


def test_fronto_parallel_plane_renders_at_its_distance(client):
    # a wall x = 1.2 seen by a camera at the origin looking along +x: depth = 1.2 everywhere
    _slab(client, [1.21, 0, 0], [0.01, 3, 3])
    cam = Camera("t", eye=(0, 0, 0), target=(1, 0, 0), width=160, height=120)
    im = cam.render(client)
    assert im.rgb.shape == (120, 160, 3) and im.depth.shape == (120, 160)
    np.testing.assert_allclose(im.depth, 1.2, atol=2e-5)
    pts = im.points()
    assert len(pts) == 160 * 120
    np.testing.assert_allclose(pts[:, 0], 1.2, atol=2e-5)
    # the image spans the field of view: y extent = 2 * 1.2 * tan(hfov / 2)
    half_width = 1.2 * (cam.width / 2) / cam.intrinsics[0, 0]
    assert np.ptp(pts[:, 1]) == pytest.approx(2 * half_width, rel=0.02)


def test_oblique_table_plane_back_projects_flat_and_round_trips(client):
    _slab(client, [0.5, 0, -0.01], [1.5, 1.5, 0.01])
    cam = default_cameras(1)[0]
    im = cam.render(client)
    pts, pix = back_project(im.depth, cam)
    assert len(pts) > 0.9 * cam.width * cam.height
    # every pixel of an oblique view of the plane z = 0 lifts onto it (closed form: z = 0)
    assert np.max(np.abs(pts[:, 2])) < 1e-4
    uv, z = cam.world_to_pixels(pts[::97])
    np.testing.assert_allclose(uv[:, 0], pix[::97, 1], atol=1e-6)
    np.testing.assert_allclose(uv[:, 1], pix[::97, 0], atol=1e-6)
    np.testing.assert_allclose(z, im.depth[pix[::97, 0], pix[::97, 1]], atol=1e-9)


def test_extrinsics_are_a_proper_rotation_looking_at_the_target():
    for cam in default_cameras(2):
        R, t = cam.pose
        np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
        assert np.linalg.det(R) == pytest.approx(1.0)
        axis = np.asarray(cam.target) - np.asarray(cam.eye)
        np.testing.assert_allclose(R[:, 2], axis / np.linalg.norm(axis), atol=1e-12)
        assert R[2, 1] < 0  # image rows run downwards in the world
        np.testing.assert_allclose(t, cam.eye)
    with pytest.raises(ValueError, match="1 or 2"):
        default_cameras(3)
