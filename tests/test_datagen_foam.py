"""Foam: a heaped, drifting surface (not a uniform layer) within the angle of repose, and
non-overlapping 5-6 mm spheres that rest on or under the objects, never inside them."""
from __future__ import annotations

import numpy as np
import pybullet as pb
from scipy import ndimage
from scipy.spatial import cKDTree

from datagen.builder import add_foam, build_world
from datagen.foam import HEIGHT_STEP, PROFILE_STEP, _sample, grid, height_maps, place_foam, profile
from datagen.render.pybullet_render import PyBulletRenderer
from datagen.scene import Foam
from datagen_fixtures import cache_dir, connect, library, single_object_scene  # noqa: F401

REGION = [-0.2, -0.2, 0.2, 0.2]


def _foam(seed: int, depth: float = 0.03, walls: bool = False) -> Foam:
    return Foam(depth=depth, seed=seed, region=REGION, floor=0.0, walls=walls, color=[1, 1, 1, 1])


def test_surface_is_heaped_not_a_layer():
    xs, ys = grid(REGION, PROFILE_STEP)
    shift = int(round(0.1 / PROFILE_STEP))
    for seed in range(10):
        foam = _foam(seed)
        F = profile(foam, xs, ys)
        lying = F[F > 0]
        assert abs(lying.mean() - foam.depth) < 0.25 * foam.depth
        assert lying.std() > 0.3 * lying.mean(), f"seed {seed}: too uniform"
        across = np.abs(F[:, shift:] - F[:, :-shift])
        assert np.percentile(across, 90) > 0.5 * foam.depth, f"seed {seed}: no drift over 10 cm"


def test_slopes_stay_within_the_angle_of_repose():
    xs, ys = grid(REGION, PROFILE_STEP)
    limit = np.tan(np.radians(36)) * (xs[1] - xs[0]) + 1e-12
    for seed in range(10):
        F = profile(_foam(seed, depth=0.06), xs, ys)
        assert np.abs(np.diff(F, axis=0)).max() <= limit and np.abs(np.diff(F, axis=1)).max() <= limit
        assert max(F[0].max(), F[-1].max(), F[:, 0].max(), F[:, -1].max()) <= limit, "tabletop foam slopes out"
    walled = profile(_foam(0, depth=0.06, walls=True), xs, ys)
    assert walled[0].max() > limit, "a bin's walls hold the foam at its border"


def test_spheres_do_not_overlap_and_rest_on_or_under_objects(cache_dir):
    lib = library(cache_dir)
    scene = single_object_scene("parametric/bowl/003", "bowl", orientation=(0.7071068, 0.0, 0.0, 0.7071068), z=0.1)
    scene.foam = _foam(4, depth=0.04)
    client = connect()
    try:
        world = build_world(scene, client, lib, foam=False)
        renderer = PyBulletRenderer(world)
        place_foam(scene.foam, renderer)
        top, bottom = height_maps(renderer, REGION)
    finally:
        pb.disconnect(client)
    spheres = scene.foam.spheres
    assert len(spheres) > 1000
    assert 0.005 <= 2 * spheres[:, 3].min() and 2 * spheres[:, 3].max() <= 0.006
    tree = cKDTree(spheres[:, :3])
    for i, j in tree.query_pairs(0.006):
        assert np.linalg.norm(spheres[i, :3] - spheres[j, :3]) >= spheres[i, 3] + spheres[j, 3] - 1e-9
    hxs, hys = grid(REGION, HEIGHT_STEP)
    cross = ndimage.generate_binary_structure(2, 1)
    over = _sample(top, hxs, hys, spheres[:, :2], 0)
    beside = _sample(ndimage.maximum_filter(top, footprint=cross), hxs, hys, spheres[:, :2], 0)
    under = _sample(ndimage.minimum_filter(bottom, footprint=cross), hxs, hys, spheres[:, :2], 0)
    z, r = spheres[:, 2], spheres[:, 3]
    resting = (z - r >= over - 1e-6) & (z >= beside + 0.42 * r - 1e-6)
    assert (resting | (z + r <= under + 1e-6)).all()
    assert (~resting).sum() > 10, "foam fills the room under the bowl hovering on its side"
    assert (z - r >= -1e-9).all()
    again = _foam(4, depth=0.04)
    client = connect()
    try:
        world = build_world(scene, client, lib, foam=False)
        place_foam(again, PyBulletRenderer(world))
    finally:
        pb.disconnect(client)
    assert again.sphere_digest() == scene.foam.sphere_digest()


def test_foam_as_rigid_bodies_for_interaction(cache_dir):
    scene = single_object_scene("parametric/box/001", "box", z=0.03)
    scene.foam = _foam(2, depth=0.01)
    client = connect()
    try:
        world = build_world(scene, client, library(cache_dir), foam=False)
        place_foam(scene.foam, PyBulletRenderer(world))
        add_foam(world, scene.foam, bodies=True)
        assert len(world.foam_spheres) == len(scene.foam.spheres) > 100
        pos = np.array([pb.getBasePositionAndOrientation(b, physicsClientId=client)[0] for b in world.foam_spheres])
        np.testing.assert_allclose(pos, scene.foam.spheres[:, :3], atol=1e-9)
    finally:
        pb.disconnect(client)
