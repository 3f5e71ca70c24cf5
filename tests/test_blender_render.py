"""The Blender renderer, made from the settled scene description alone (the PyBullet client is
gone by then), against the default one on the same scene (on a room's table, one view low enough
to see its floor and walls): visible masks from the object-index pass (mean IoU >= 0.97), planar
depth within 1 mm, foam hiding what it covers, instanced foam identical to copied foam,
determinism, and visible masks that lie inside PyBullet's silhouettes
of each object drawn alone (which the generator's amodal masks are made of) but for boundary
pixels."""
from __future__ import annotations

import numpy as np
import pybullet as pb
import pytest
from scipy import ndimage

pytest.importorskip("bpy")

from blender_fixtures import connect, make_scene, oblique, skewed  # noqa: E402

from datagen.builder import _icosphere  # noqa: E402
from datagen.render.base import Window  # noqa: E402
from datagen.render.blender_render import BlenderConfig, BlenderRenderer  # noqa: E402
from datagen.render.pybullet_render import PyBulletRenderer  # noqa: E402
from datagen.scene import Scene  # noqa: E402

MIN_VISIBLE_PX = 50
SAMPLES = 2


@pytest.fixture(scope="module")
def rendered(tmp_path_factory):
    """Both renderers' frames of three views (the second with non-square pixels and a moved
    principal point, the third low, past the table's edge onto the room's floor and walls), view
    0 rendered again last, and each object's PyBullet silhouette in view 0.
    Blender gets a copy of the settled scene's description, made after the PyBullet client is gone."""
    client = connect()
    try:
        scene, world, library = make_scene(client, tmp_path_factory.mktemp("cache"), views=3)
        cameras = [scene.cameras[0], skewed(scene.cameras[1]), oblique(scene.cameras[2])]
        reference = PyBulletRenderer(world)
        pybullet = [reference.render(c, light) for c, light in zip(cameras, scene.lights)]
        window = Window.full(cameras[0])
        alone = [reference.silhouette(cameras[0], k, window) for k in range(len(scene.objects))]
    finally:
        pb.disconnect(client)
    described = Scene.from_dict(scene.to_dict())
    described.foam.spheres, described.foam.filler = scene.foam.spheres, scene.foam.filler
    blender = BlenderRenderer(described, library, BlenderConfig(samples=SAMPLES))
    frames = [blender.render(c, light) for c, light in zip(cameras, described.lights)]
    again = blender.render(cameras[0], described.lights[0])
    return {"scene": scene, "cameras": cameras, "pybullet": pybullet, "blender": frames, "again": again,
            "alone": alone}


def _ious(a: np.ndarray, b: np.ndarray, count: int) -> list[float]:
    """IoU of each object's visible mask in label images a and b (objects with enough pixels in a)."""
    out = []
    for k in range(1, count + 1):
        ma, mb = a == k, b == k
        if ma.sum() >= MIN_VISIBLE_PX:
            out.append((ma & mb).sum() / (ma | mb).sum())
    return out


def test_frame_types_and_shapes(rendered):
    cam = rendered["scene"].cameras[0]
    frame = rendered["blender"][0]
    assert frame.rgb.shape == (cam.height, cam.width, 3) and frame.rgb.dtype == np.uint8
    assert frame.depth.shape == (cam.height, cam.width) and frame.depth.dtype == np.float32
    assert frame.labels.shape == (cam.height, cam.width) and frame.labels.dtype == np.int32
    assert frame.rgb.std() > 5  # a lit, textured image, not a blank one
    room = rendered["scene"].setup.room
    assert room is not None  # the oblique view sees its floor and walls past the table's edge
    eye = np.asarray(rendered["cameras"][2].world_from_camera)[:3, 3]
    beyond = np.linalg.norm(eye) + np.hypot(*room.table[:2]) / 2  # farther than any point of the table top
    assert (rendered["blender"][2].depth > beyond).mean() > 0.1


def test_visible_masks_agree_with_pybullet(rendered):
    count = len(rendered["scene"].objects)
    ious = [iou for a, b in zip(rendered["pybullet"], rendered["blender"]) for iou in _ious(a.labels, b.labels, count)]
    assert len(ious) >= 4
    assert np.mean(ious) >= 0.97, ious


def _depth_edges(depth: np.ndarray) -> np.ndarray:
    """Pixels whose 3x3 neighbourhood spans more than 5 mm of depth (an object's own occluding
    contours, where a pixel centre may fall on either side of the edge in either renderer)."""
    return ndimage.maximum_filter(depth, size=3) - ndimage.minimum_filter(depth, size=3) > 0.005


def test_depth_agrees_within_a_millimetre(rendered):
    for a, b in zip(rendered["pybullet"], rendered["blender"]):
        same = (a.labels == b.labels) & (a.labels > 0)
        error = np.abs(a.depth - b.depth)
        assert same.sum() > 1000
        assert error[same & ~_depth_edges(a.depth)].max() < 1e-3
        assert (error[same] < 1e-3).mean() > 0.998
        assert (b.depth > 0).all()  # the table fills every view


def test_foam_hides_objects_in_the_label_pass(rendered, tmp_path):
    """Without foam the same objects show more pixels; the pixels foam covers are label 0."""
    client = connect()
    try:
        scene, world, library = make_scene(client, tmp_path / "cache", foam=False)
        bare = BlenderRenderer(scene, library, BlenderConfig(samples=1)).render(scene.cameras[0], scene.lights[0])
    finally:
        pb.disconnect(client)
    buried = rendered["blender"][0]
    hidden = (bare.labels > 0) & (buried.labels == 0)
    assert hidden.sum() > 200
    assert (buried.depth[hidden] < bare.depth[hidden]).all()  # something (foam) lies in front


def test_rendering_is_deterministic(rendered):
    first, again = rendered["blender"][0], rendered["again"]
    assert np.array_equal(first.rgb, again.rgb)
    assert np.array_equal(first.labels, again.labels) and np.array_equal(first.depth, again.depth)


def test_visible_masks_lie_inside_the_silhouettes(rendered):
    """Blender's visible mask (object-index pass) lies inside PyBullet's silhouette of the object
    drawn alone, but for pixels on that silhouette's outline (the generator adds those to the
    amodal mask); the silhouettes hide more than that: the foam buries parts of the objects."""
    labels = rendered["blender"][0].labels
    hidden = 0
    for k, alone in enumerate(rendered["alone"]):
        visible = labels == k + 1
        assert not (visible & ~ndimage.binary_dilation(alone)).any(), f"object {k}: visible off its silhouette"
        hidden += int((alone & ~visible).sum())
    assert hidden > 500


def _foam_geometry() -> tuple[int, int]:
    """(instances, mesh vertices) of the evaluated foam object in the current Blender file."""
    import bpy
    depsgraph = bpy.context.evaluated_depsgraph_get()
    foam = bpy.data.objects["foam"].evaluated_get(depsgraph)
    instances = sum(1 for i in depsgraph.object_instances if i.is_instance and i.parent.original.name == "foam")
    return instances, len(foam.data.vertices)


def test_instanced_foam_is_one_mesh_and_renders_like_copies(tmp_path):
    client = connect()
    try:
        scene, world, library = make_scene(client, tmp_path / "cache", views=1)
        count, sphere_vertices = len(scene.foam.spheres), len(_icosphere()[0])
        frames = []
        for instanced in (True, False):
            renderer = BlenderRenderer(scene, library, BlenderConfig(samples=1, instance_foam=instanced))
            assert _foam_geometry() == ((count, 0) if instanced else (0, count * sphere_vertices))
            frames.append(renderer.render(scene.cameras[0], scene.lights[0]))
    finally:
        pb.disconnect(client)
    assert np.array_equal(frames[0].labels, frames[1].labels)
    assert np.abs(frames[0].depth - frames[1].depth).max() < 1e-5
