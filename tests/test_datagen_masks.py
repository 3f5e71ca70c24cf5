"""Amodal masks: equal to the visible mask for an object nothing occludes (every class, several
views), identical between the windowed method and the naive generator's full-image one, and
containing the visible mask of every instance of a cluttered foam scene."""
from __future__ import annotations

import numpy as np
import pybullet as pb
import pytest
from datagen_fixtures import LIGHT, cache_dir, camera, connect, iou, library, single_object_scene, tiny_config  # noqa: F401

from benchmarks.naive_generate import full_image_masks
from datagen import shapes
from datagen.assets import PYBULLET_CLASSES
from datagen.builder import build_world
from datagen.compose import compose
from datagen.masks import amodal_masks
from datagen.physics import drop
from datagen.pipeline import Timer, make_world
from datagen.render.pybullet_render import PyBulletRenderer

CLASSES = list(shapes.CLASSES) + list(PYBULLET_CLASSES)
VIEWS = [((0.0, 0.0, 0.5), (0.0, 0.0, 0.0)), ((0.3, -0.2, 0.35), (0.0, 0.0, 0.02))]


@pytest.mark.parametrize("category", CLASSES)
def test_amodal_equals_visible_for_an_unoccluded_object(category, cache_dir):
    lib = library(cache_dir)
    rng = np.random.default_rng(CLASSES.index(category))
    asset = lib.sample(category, rng)
    q = rng.normal(size=4)
    scene = single_object_scene(asset.mesh_id, category, orientation=q / np.linalg.norm(q))
    client = connect()
    try:
        world = build_world(scene, client, lib)
        drop(world, scene.objects)
        renderer = PyBulletRenderer(world)
        for eye, target in VIEWS:
            cam = camera(eye, target, up=(0.0, 0.0, 1.0) if eye[0] else (0.0, 1.0, 0.0))
            visible = renderer.render(cam, LIGHT).labels == 1
            amodal = amodal_masks(renderer, cam, [0])[0]
            assert visible.sum() >= 50, f"{category}: too small in view to test ({visible.sum()} px)"
            assert iou(visible, amodal) >= 0.99, f"{category}: IoU {iou(visible, amodal):.4f}"
    finally:
        pb.disconnect(client)


@pytest.fixture(scope="module")
def clutter(cache_dir):
    """A settled bin scene with foam, its renderer and first view."""
    config = tiny_config(cache_dir, setup="bin", objects_per_scene=(12, 12), width=160, height=120)
    lib = config.library()
    scene = compose(123, config.ranges(lib), lib)
    client = connect()
    world = make_world(scene, client, lib, Timer())
    yield scene, PyBulletRenderer(world)
    pb.disconnect(client)


def test_windowed_masks_equal_full_image_masks(clutter):
    scene, renderer = clutter
    indices = list(range(len(scene.objects)))
    for cam in scene.cameras:
        fast = amodal_masks(renderer, cam, indices)
        naive = full_image_masks(renderer, cam, indices)
        assert np.array_equal(fast, naive)


def test_amodal_contains_visible_in_clutter(clutter):
    scene, renderer = clutter
    cam, light = scene.cameras[0], scene.lights[0]
    labels = renderer.render(cam, light).labels
    indices = [k for k in range(len(scene.objects)) if (labels == k + 1).any()]
    amodal = amodal_masks(renderer, cam, indices)
    occluded = 0
    for n, k in enumerate(indices):
        visible = labels == k + 1
        assert not (visible & ~amodal[n]).any(), f"object {k}: visible pixels outside its amodal mask"
        occluded += (amodal[n] & ~visible).sum() > 0
    assert occluded >= 2, "a 12-object bin with foam should occlude several objects"
