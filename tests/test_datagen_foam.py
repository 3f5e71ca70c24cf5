"""Foam: a heaped, drifting surface (not a uniform layer) within the angle of repose, and
non-overlapping 5-6 mm spheres that rest on or under the objects, never inside them."""
from __future__ import annotations

import numpy as np
import pybullet as pb
import pytest
from datagen_fixtures import cache_dir, connect, library, single_object_scene  # noqa: F401
from scipy import ndimage
from scipy.spatial import cKDTree

from datagen.builder import add_foam, build_world
from datagen.foam import HEIGHT_STEP, PROFILE_STEP, height_maps, place_foam
from datagen.foam_surface import burying_profile, grid, profile, sample_grid
from datagen.pybullet_view import view_of
from datagen.scene import Foam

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
        place_foam(scene.foam, world)
        top, bottom = height_maps(view_of(world), REGION)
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
    over = sample_grid(top, hxs, hys, spheres[:, :2], 0)
    beside = sample_grid(ndimage.maximum_filter(top, footprint=cross), hxs, hys, spheres[:, :2], 0)
    under = sample_grid(ndimage.minimum_filter(bottom, footprint=cross), hxs, hys, spheres[:, :2], 0)
    z, r = spheres[:, 2], spheres[:, 3]
    resting = (z - r >= over - 1e-6) & (z >= beside + 0.42 * r - 1e-6)
    assert (resting | (z + r <= under + 1e-6)).all()
    assert (~resting).sum() > 10, "foam fills the room under the bowl hovering on its side"
    assert (z - r >= -1e-9).all()
    again = _foam(4, depth=0.04)
    client = connect()
    try:
        world = build_world(scene, client, lib, foam=False)
        place_foam(again, world)
    finally:
        pb.disconnect(client)
    assert again.sphere_digest() == scene.foam.sphere_digest()


def test_foam_as_rigid_bodies_for_interaction(cache_dir):
    scene = single_object_scene("parametric/box/001", "box", z=0.03)
    scene.foam = _foam(2, depth=0.01)
    client = connect()
    try:
        world = build_world(scene, client, library(cache_dir), foam=False)
        place_foam(scene.foam, world)
        add_foam(world, scene.foam, bodies=True)
        assert len(world.foam_spheres) == len(scene.foam.spheres) > 100
        pos = np.array([pb.getBasePositionAndOrientation(b, physicsClientId=client)[0] for b in world.foam_spheres])
        np.testing.assert_allclose(pos, scene.foam.spheres[:, :3], atol=1e-9)
    finally:
        pb.disconnect(client)


def _box_top(angle: float, length: float = 0.14, width: float = 0.05, height: float = 0.04):
    """Grid and objects-only top of a flat-topped box lying at ``angle`` (rad) near the centre."""
    xs, ys = grid(REGION, PROFILE_STEP)
    X, Y = np.meshgrid(xs, ys)
    u = (X - 0.02) * np.cos(angle) + (Y + 0.01) * np.sin(angle)
    v = -(X - 0.02) * np.sin(angle) + (Y + 0.01) * np.cos(angle)
    return xs, ys, u, np.where((np.abs(u) < length / 2) & (np.abs(v) < width / 2), height, 0.0)


@pytest.mark.parametrize("cover", [0.3, 0.5, 0.7])
def test_burying_mound_buries_the_asked_share_from_one_end(cover):
    limit = np.tan(np.radians(36)) * PROFILE_STEP + 1e-12
    for seed in range(4):
        xs, ys, u, top = _box_top(angle=0.4 + seed)
        foam = Foam(depth=0.02, seed=seed, region=REGION, floor=0.0, walls=False, color=[1, 1, 1, 1], cover=cover)
        F = burying_profile(foam, xs, ys, top)
        on = top > 0
        buried = on & (F >= top)
        assert abs(buried.sum() / on.sum() - cover) < 0.05, f"seed {seed}: buried {buried.sum() / on.sum():.2f}"
        ends = np.sort(u[buried]), np.sort(u[on & ~buried])
        assert ends[0][0] > ends[1][-1] - 0.02 or ends[0][-1] < ends[1][0] + 0.02, "buried from one end"
        assert F[buried].max() <= top.max() + foam.depth + 0.005
        assert np.abs(np.diff(F, axis=0)).max() <= limit and np.abs(np.diff(F, axis=1)).max() <= limit


def test_burying_mound_without_objects_is_the_heaped_profile():
    xs, ys = grid(REGION, PROFILE_STEP)
    foam = Foam(depth=0.03, seed=2, region=REGION, floor=0.0, walls=False, color=[1, 1, 1, 1], cover=0.5)
    assert np.array_equal(burying_profile(foam, xs, ys, np.zeros((len(ys), len(xs)))), profile(foam, xs, ys))
