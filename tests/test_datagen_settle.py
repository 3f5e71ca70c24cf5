"""Settling the foam (placement 2): spheres over nothing fall into place, spheres over an edge
topple off, a sphere that lands in another's place is dropped, the rest stay exactly; old
provenance keeps placement 1, and a settled scene rebuilds bit for bit."""
from __future__ import annotations

import numpy as np
import pybullet as pb
from datagen_fixtures import cache_dir, connect, library, single_object_scene, tiny_config  # noqa: F401

import manifests
from datagen.builder import build_world
from datagen.physics import drop
from datagen.pipeline import rebuild_world, run
from datagen.scene import FOAM_PLACEMENT, Foam, Scene
from datagen.settle import settle_foam

R = 0.00275


def _box_scene(lib):
    """A box dropped on the table and its extent, (3,) low and high corners (m), from ray tests."""
    scene = single_object_scene("parametric/box/001", "box", z=0.05)
    client = connect()
    try:
        world = build_world(scene, client, lib, foam=False)
        drop(world, scene.objects)
        lo, hi = (np.array(v) for v in pb.getAABB(world.objects[0], physicsClientId=client))
        centre = (lo + hi) / 2
        top = pb.rayTest([*centre[:2], 1.0], [*centre[:2], 0.0], physicsClientId=client)[0][3][2]
        x0 = pb.rayTest([-1.0, *centre[1:]], [1.0, *centre[1:]], physicsClientId=client)[0][3][0]
        x1 = pb.rayTest([1.0, *centre[1:]], [-1.0, *centre[1:]], physicsClientId=client)[0][3][0]
    finally:
        pb.disconnect(client)
    return scene, np.array([x0, lo[1], 0.0]), np.array([x1, hi[1], top])


def test_spheres_over_nothing_or_an_edge_settle_and_others_stay(cache_dir):
    lib = library(cache_dir)
    scene, lo, hi = _box_scene(lib)
    centre = (lo + hi) / 2
    spheres = np.array([
        [centre[0], centre[1], hi[2] + R, R],              # on the box top: simulated, stays
        [hi[0] + 0.05, centre[1], 0.02, R],                # 2 cm over the floor: falls onto it
        [hi[0] + 0.001, centre[1], hi[2] + 0.0005, R],     # over the box's edge: topples off
        [lo[0] - 0.05, centre[1], R, R],                   # on the floor: stays as it is
        [lo[0] - 0.05, centre[1], 0.03, R],                # over that one: lands in its place, dropped
    ])
    scene.foam = Foam(depth=0.01, seed=0, region=[-0.3, -0.3, 0.3, 0.3], floor=0.0, walls=False,
                      color=[1, 1, 1, 1], spheres=spheres.copy())
    assert scene.foam.placement == FOAM_PLACEMENT == 2
    moved = settle_foam(scene, lib)
    out = scene.foam.spheres
    assert moved == 3 and len(out) == 4, "three moved, one of them dropped"
    np.testing.assert_allclose(out[0], spheres[0], atol=1e-4, err_msg="resting on the box: simulated, stays")
    np.testing.assert_array_equal(out[3], spheres[3], err_msg="on the floor: not simulated")
    assert abs(out[1, 2] - R) < 0.0005, "fell onto the floor"
    assert out[2, 2] < hi[2] - 0.01 and out[2, 0] > hi[0], "toppled off the edge"
    again = Foam(depth=0.01, seed=0, region=[-0.3, -0.3, 0.3, 0.3], floor=0.0, walls=False, color=[1, 1, 1, 1],
                 spheres=spheres.copy())
    scene.foam = again
    settle_foam(scene, lib)
    np.testing.assert_array_equal(again.spheres, out)
    scene.foam = Foam(depth=0.01, seed=0, region=[-0.3, -0.3, 0.3, 0.3], floor=0.0, walls=False,
                      color=[1, 1, 1, 1], placement=1, spheres=spheres.copy())
    assert settle_foam(scene, lib) == 0 and np.array_equal(scene.foam.spheres, spheres)


def test_old_provenance_is_placement_1_and_settled_scenes_rebuild(cache_dir, tmp_path):
    old = Scene.from_dict({"setup": {"kind": "tabletop", "texture": "wood/01", "plane_color": [1, 1, 1, 1]},
                           "objects": [], "foam": {"depth": 0.02, "seed": 1, "region": [0, 0, 1, 1], "floor": 0.0,
                                                   "walls": False, "color": [1, 1, 1, 1]}})
    assert old.foam.placement == 1
    for settle in (True, False):
        path = run(tiny_config(cache_dir, scenes=1, views=1, foam_settle=settle), tmp_path / str(settle), workers=1,
                   show_progress=False)
        meta = manifests.load(path)[0].meta
        assert meta["scene"]["foam"]["placement"] == (2 if settle else 1)
        client = connect()
        try:
            scene, _ = rebuild_world(meta, client, library(cache_dir), foam_visuals=False)
        finally:
            pb.disconnect(client)
        assert scene.foam.sphere_digest() == meta["scene"]["foam"]["sphere_sha256"]
