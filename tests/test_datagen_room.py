"""The room around the table (datagen.room) and its surface textures: drawn rooms are
deterministic and survive provenance; the table top lies at z = 0 and covers the foam region,
which stays free of room geometry (also in the foam's own height map); foam is the same with or
without a room; an oblique PyBullet view sees past the table's edge onto floor and walls, with
depth everywhere; a set-up without a room still shows the 3 x 3 m plane; the new texture kinds
are deterministic, distinct and tile, and the old kinds' images are unchanged."""
from __future__ import annotations

import copy
import hashlib
import json

import numpy as np
import pybullet as pb
import pytest
from datagen_fixtures import LIGHT, cache_dir, camera, connect  # noqa: F401 (cache_dir: fixture)

from datagen.assets import Library
from datagen.builder import PLANE_HALF, build_world
from datagen.compose import TABLE_MOUND_HALF, SceneRanges, compose
from datagen.foam import height_map
from datagen.pipeline import Timer, make_world
from datagen.pybullet_view import view_of
from datagen.render.pybullet_render import PyBulletRenderer
from datagen.room import Clearance, room_parts
from datagen.scene import Scene
from datagen.textures import ROOM_KINDS, SIZE, TEXTURE_VERSION, _image, texture_path, texture_span
from manifests.errors import InputError

CLASSES = ("box", "mug", "bowl")
OLD_IMAGES = {  # sha256 of the RGB bytes of old provenance's textures, before rooms
    "wood/00": "a8c45b277ec3d5d5f851c1308f6384512382941e9f6e98e0e1881e4b2affeb28",
    "wood/01": "202731148d2b07f7023c6bea99add0a8e0b3d12be62e6262e8505b44bbd94653",
}


def _ranges(setup: str = "tabletop", **overrides) -> SceneRanges:
    values = dict(setup=setup, objects=(2, 2), classes=CLASSES, foam_depth=(0.0, 0.0), width=96, height=72, views=1)
    return SceneRanges(**{**values, **overrides})


def _world_points(cam, depth: np.ndarray) -> np.ndarray:
    """(H, W, 3) world points of a planar depth image."""
    K = np.asarray(cam.K)
    v, u = np.mgrid[0:cam.height, 0:cam.width]
    rays = np.stack([(u - K[0, 2]) / K[0, 0], (v - K[1, 2]) / K[1, 1], np.ones(u.shape)], axis=-1)
    pose = np.asarray(cam.world_from_camera)
    return (rays * depth[..., None]) @ pose[:3, :3].T + pose[:3, 3]


def _oblique(elevation: float = 30.0, distance: float = 1.0, azimuth: float = 0.6):
    e = np.radians(elevation)
    eye = distance * np.array([np.cos(e) * np.cos(azimuth), np.cos(e) * np.sin(azimuth), np.sin(e)])
    return camera(eye, [0.0, 0.0, 0.0], up=(0.0, 0.0, 1.0))


def test_rooms_are_deterministic_and_survive_provenance(tmp_path):
    library = Library(cache_dir=tmp_path)
    a, b = (compose(7, _ranges("mixed"), library) for _ in range(2))
    assert a.setup.room is not None and a.setup.room == b.setup.room
    again = Scene.from_dict(json.loads(json.dumps(a.to_dict())))
    assert again.setup.room == a.setup.room
    assert compose(8, _ranges("mixed"), library).setup.room != a.setup.room
    assert compose(7, _ranges("mixed", room=False), library).setup.room is None
    assert Scene.from_dict({**a.to_dict(), "setup": {k: v for k, v in a.to_dict()["setup"].items()
                                                     if k != "room"}}).setup.room is None  # old provenance


@pytest.mark.parametrize("setup", ["tabletop", "bin"])
def test_table_top_at_zero_covers_the_foam_region_and_keeps_it_clear(tmp_path, setup):
    library = Library(cache_dir=tmp_path)
    clearance = Clearance(TABLE_MOUND_HALF, (25.0, 90.0), (0.45, 1.3))
    for seed in range(12):
        scene = compose(seed, _ranges(setup), library)
        room, (bin_half, _) = scene.setup.room, scene.setup.bin_boxes()
        clear = max([TABLE_MOUND_HALF, *(bin_half[0][:2] if bin_half else [])])
        parts = room_parts(room)
        table = parts[0]
        assert table.name == "table" and table.vertices[:, 2].max() == 0.0
        assert np.abs(table.vertices[:, :2]).max(axis=0).min() >= clear + 0.05
        for part in parts[1:]:  # below the top, or its footprint's bounds or circle outside the clear square
            low, high = part.vertices[:, :2].min(axis=0), part.vertices[:, :2].max(axis=0)
            radius = np.linalg.norm(part.vertices[:, :2] - (low + high) / 2, axis=1).max()
            apart = ((low >= clear) | (high <= -clear)).any() or \
                np.hypot(*np.maximum(np.abs((low + high) / 2) - clear, 0.0)) > radius
            assert part.vertices[:, 2].max() <= 0.0 or apart, (seed, part.name)
            assert np.allclose(np.linalg.norm(part.normals, axis=1), 1.0) and part.uvs.shape == (len(part.vertices), 2)
        top = table.normals[:, 2] > 0.5  # metres-true UVs: the top's UV extent is its size over the span
        extent = np.ptp(table.uvs[top], axis=0) * texture_span(room.table_texture)
        assert np.allclose(sorted(extent), sorted(room.table[:2]))
        assert min(room.walls) >= clearance.reach and max(room.walls) <= clearance.farthest_wall(room.table[3])


def test_the_foam_height_map_sees_the_table_top_alone(tmp_path):
    """What the foam reads (the top surface over its region, every body drawn) is z = 0."""
    library = Library(cache_dir=tmp_path)
    scene = compose(3, _ranges(objects=(0, 0)), library)
    assert scene.setup.room.backdrops  # there is something beyond the region
    client = connect()
    try:
        world = build_world(scene, client, library)
        h = TABLE_MOUND_HALF
        top = height_map(view_of(world), [-h, -h, h, h], from_above=True, objects_only=False, step=0.01)
    finally:
        pb.disconnect(client)
    assert np.abs(top).max() < 1e-4


def test_foam_is_the_same_with_or_without_a_room(tmp_path):
    library = Library(cache_dir=tmp_path)
    scene = compose(5, _ranges(foam_depth=(0.02, 0.03)), library)
    bare = copy.deepcopy(scene)
    bare.setup.room = None
    for s in (scene, bare):
        client = connect()
        try:
            make_world(s, client, library, Timer())
        finally:
            pb.disconnect(client)
    assert len(scene.foam.spheres) > 100
    assert scene.foam.sphere_digest() == bare.foam.sphere_digest()
    assert [o.position for o in scene.objects] == [o.position for o in bare.objects]


def _render(scene: Scene, library: Library, cam):
    client = connect()
    try:
        world = build_world(scene, client, library)
        return PyBulletRenderer(world).render(cam, LIGHT), world.support
    finally:
        pb.disconnect(client)


def test_an_oblique_view_sees_past_the_table_edge(tmp_path):
    library = Library(cache_dir=tmp_path)
    scene = compose(2, _ranges(objects=(0, 0)), library)
    length, width, thick, _ = scene.setup.room.table
    cam = _oblique()
    frame, _ = _render(scene, library, cam)
    assert (frame.depth > 0).all()  # no empty background
    points = _world_points(cam, frame.depth)
    on_table = (np.abs(points[..., 2]) < 1e-3) & (np.abs(points[..., 0]) <= length / 2 + 1e-3) & \
        (np.abs(points[..., 1]) <= width / 2 + 1e-3)
    beyond = (np.abs(points[..., 0]) > length / 2 + 0.01) | (np.abs(points[..., 1]) > width / 2 + 0.01)
    h, w = cam.height // 2, cam.width // 2
    assert on_table[h - 10:h + 10, w - 20:w + 20].all()  # the middle of the view sees the table top
    assert beyond[:10].mean() > 0.9 and (points[:10, :, 2] < -thick).any()  # the top rows: floor and walls
    columns = on_table.any(axis=0)
    assert columns.sum() > cam.width / 2
    farthest_table = np.where(on_table, frame.depth, 0.0).max(axis=0)
    assert (frame.depth[0, columns] > farthest_table[columns]).all()  # farther than the table's far edge


def test_without_a_room_the_plane_shows_as_before(tmp_path):
    """The 3 x 3 m plane alone: every pixel with depth lies on z = 0 within the plane, and the
    oblique view's far rows, beyond its edge, are empty."""
    library = Library(cache_dir=tmp_path)
    scene = compose(2, _ranges(objects=(0, 0), room=False), library)
    cam = _oblique(azimuth=0.0)
    frame, support = _render(scene, library, cam)
    assert len(support) == 1
    hit = frame.depth > 0
    points = _world_points(cam, frame.depth)[hit]
    assert np.abs(points[:, 2]).max() < 2e-3 and np.abs(points[:, :2]).max() <= PLANE_HALF + 0.02
    assert not hit[0].any() and hit[-1].all()
    pose = np.asarray(cam.world_from_camera)
    v, u = np.nonzero(hit)
    K = np.asarray(cam.K)
    rays = np.stack([(u - K[0, 2]) / K[0, 0], (v - K[1, 2]) / K[1, 1], np.ones(len(u))], axis=-1) @ pose[:3, :3].T
    expected = -pose[2, 3] / rays[:, 2]  # planar depth of the ray's hit on z = 0
    assert np.abs(frame.depth[hit] - expected).max() < 2e-3 * expected.max()


def test_room_textures_are_deterministic_distinct_and_tile(cache_dir):  # noqa: F811
    images = {}
    for kind in ROOM_KINDS:
        first, again = (np.asarray(_image(kind, np.random.default_rng(5)), dtype=np.float64) for _ in range(2))
        assert first.shape == (SIZE, SIZE, 3) and np.array_equal(first, again)
        assert not np.array_equal(first, _image(kind, np.random.default_rng(6)))
        # the seams (last column to the first, last row to the first) are no sharper than any inside
        for axis in (1, 0):
            steps = np.abs(np.diff(first, axis=axis)).mean(axis=(0, 2) if axis == 1 else (1, 2))
            seam = np.abs(np.take(first, -1, axis=axis) - np.take(first, 0, axis=axis)).mean()
            assert seam <= steps.max() + 1, (kind, axis, seam, steps.max())
        images[kind] = first
        assert texture_path(f"{kind}/03", cache_dir).exists() and 0.4 <= texture_span(f"{kind}/03") <= 2.0
    kinds = list(images)
    for i, a in enumerate(kinds):
        for b in kinds[i + 1:]:
            assert np.abs(images[a] - images[b]).mean() > 3, (a, b)


def test_old_texture_names_give_the_same_images(cache_dir):  # noqa: F811
    for name, digest in OLD_IMAGES.items():
        seed = hashlib.sha256(f"{TEXTURE_VERSION}/{name}".encode()).digest()
        rgb = _image(name.split("/")[0], np.random.default_rng(int.from_bytes(seed[:8], "little")))
        assert hashlib.sha256(rgb.tobytes()).hexdigest() == digest
    with pytest.raises(InputError, match="carpets/01"):
        texture_path("carpets/01", cache_dir)
