"""Metric depth and the camera model against known geometry: a box of known size at a known
distance, the table plane under a tilted camera with an off-centre principal point, projected
corners against the rendered mask; and the RealSense noise model."""
from __future__ import annotations

import numpy as np
import pybullet as pb
import pytest
from datagen_fixtures import BOX_SIZE, LIGHT, box_dir, cache_dir, camera, connect, library, single_object_scene  # noqa: F401

from datagen.builder import build_world
from datagen.cameras import project
from datagen.noise import DEPTH_UNIT, realsense
from datagen.render.pybullet_render import PyBulletRenderer

HEIGHT = 0.6


@pytest.fixture(scope="module")
def box_world(cache_dir, box_dir):
    """The known box resting on the table, axis-aligned, and a renderer of it."""
    lib = library(cache_dir, box_dir)
    scene = single_object_scene("user/known_box.obj", "known_box", z=BOX_SIZE[2] / 2)
    client = connect()
    world = build_world(scene, client, lib)
    yield PyBulletRenderer(world)
    pb.disconnect(client)


def _plane_depth(cam, width, height):
    """Depth along the optical axis of the plane z = 0 at every pixel centre."""
    K = np.asarray(cam.K)
    pose = np.asarray(cam.world_from_camera)
    u, v = np.meshgrid(np.arange(width), np.arange(height))
    rays = np.stack([(u - K[0, 2]) / K[0, 0], (v - K[1, 2]) / K[1, 1], np.ones_like(u, dtype=float)], -1)
    world_dirs = rays @ pose[:3, :3].T
    return -pose[2, 3] / world_dirs[..., 2]


def test_box_top_and_table_at_known_distances(box_world):
    cam = camera((0.0, 0.0, HEIGHT), (0.0, 0.0, 0.0))
    frame = box_world.render(cam, LIGHT)
    on_box = frame.labels == 1
    assert on_box.sum() > 500
    np.testing.assert_allclose(frame.depth[on_box], HEIGHT - BOX_SIZE[2], atol=1e-5)
    np.testing.assert_allclose(frame.depth[~on_box], HEIGHT, atol=1e-5)


def test_table_depth_under_a_tilted_off_centre_camera(box_world):
    cam = camera((0.35, -0.25, 0.4), (0.05, 0.02, 0.0), up=(0.0, 0.0, 1.0), cx=70.3, cy=66.8, focal=140.0)
    frame = box_world.render(cam, LIGHT)
    table = (frame.labels == 0) & (frame.depth > 0)
    expected = _plane_depth(cam, cam.width, cam.height)
    assert table.mean() > 0.5
    np.testing.assert_allclose(frame.depth[table], expected[table], rtol=1e-5)


def test_projected_corners_bound_the_rendered_box(box_world):
    cam = camera((0.2, 0.15, 0.5), (0.0, 0.0, 0.0), up=(0.0, 0.0, 1.0), cx=83.1, cy=55.4)
    mask = box_world.render(cam, LIGHT).labels == 1
    h = np.asarray(BOX_SIZE) / 2
    corners = np.array([[x, y, z] for x in (-h[0], h[0]) for y in (-h[1], h[1]) for z in (0.0, BOX_SIZE[2])])
    uv, _ = project(cam, corners)
    ys, xs = np.nonzero(mask)
    assert abs(xs.min() - uv[:, 0].min()) <= 1 and abs(xs.max() - uv[:, 0].max()) <= 1
    assert abs(ys.min() - uv[:, 1].min()) <= 1 and abs(ys.max() - uv[:, 1].max()) <= 1


def test_realsense_noise_share_steps_and_determinism(box_world):
    cam = camera((0.2, 0.15, 0.5), (0.0, 0.0, 0.0), up=(0.0, 0.0, 1.0))
    clean = box_world.render(cam, LIGHT).depth
    K = np.asarray(cam.K)
    noisy = realsense(clean, K, np.random.default_rng(5))
    assert np.array_equal(noisy, realsense(clean, K, np.random.default_rng(5)))
    invalid = (noisy == 0).mean()
    assert 0.2 <= invalid <= 0.3 + 0.02
    valid = noisy > 0
    steps = noisy[valid] / DEPTH_UNIT
    np.testing.assert_allclose(steps, np.round(steps), atol=1e-3)
    assert np.median(np.abs(noisy[valid] - clean[valid])) < 0.003
    assert not np.array_equal(noisy, realsense(clean, K, np.random.default_rng(6)))
