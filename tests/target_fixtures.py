"""A scene of several cartons for the text-target tests, made with the real generator parts.

``cartons_sample``: the 15 x 5 x 5 cm carton of :mod:`grasp_fixtures`, three times on a table
in a row along y (red, blue, red by default, all of class ``box``), dropped by
``datagen.physics``, seen from 0.6 m above by a 320x240 camera, rendered by the PyBullet
renderer, each object's colour name recorded as the generator does
(:func:`datagen.object_colours.name_own_colours`), with the provenance ``amodal generate``
records so the replay can rebuild it.
"""
from __future__ import annotations

from dataclasses import asdict
from pathlib import Path

import numpy as np
import pybullet as pb
from grasp_fixtures import CARTON, K, library

import manifests
from datagen.builder import build_world
from datagen.cameras import look_at
from datagen.object_colours import name_own_colours
from datagen.physics import drop
from datagen.render.pybullet_render import PyBulletRenderer
from datagen.scene import Camera, Light, Scene, SceneObject, Setup

RED, BLUE = [0.85, 0.1, 0.1, 1.0], [0.1, 0.25, 0.85, 1.0]
ROW = ((0.05, -0.08), (0.05, 0.04), (0.05, 0.16))
CENTRE = (0.05, 0.04)


def cartons_sample(root: Path, colors=(RED, BLUE, RED), categories=("box", "box", "box"),
                   key: str = "cartons") -> manifests.Sample:
    """The cartons at ``ROW`` (m, long side along x) in ``colors`` and ``categories``, seen from
    above (meshes under ``root``)."""
    lib = library(root)
    camera = Camera(K=K, width=320, height=240,
                    world_from_camera=look_at((*CENTRE, 0.6), (*CENTRE, 0.0), (1.0, 0.0, 0.0)).tolist())
    light = Light(direction=[0.2, 0.1, 1.0], color=[1.0, 1.0, 1.0], irradiance=1.2, sky_irradiance=1.8, angle=30.0)
    objects = [SceneObject(mesh_id=CARTON, category=c, scale=[1.0, 1.0, 1.0], color=list(rgba),
                           position=[x, y, 0.0], orientation=[0.0, 0.0, 0.0, 1.0])
               for (x, y), rgba, c in zip(ROW, colors, categories)]
    scene = Scene(setup=Setup(kind="tabletop", texture="wood/000", plane_color=[1.0, 1.0, 1.0, 1.0]),
                  objects=objects, cameras=[camera], lights=[light])
    client = pb.connect(pb.DIRECT)
    try:
        world = build_world(scene, client, lib, foam=False)
        drop(world, scene.objects)
        renderer = PyBulletRenderer(world)
        name_own_colours(scene, renderer)
        frame = renderer.render(camera, light)
    finally:
        pb.disconnect(client)
    n = len(objects)
    visible = frame.labels[None] == np.arange(1, n + 1)[:, None, None]
    meta = {"generator": "amodal generate", "scene": scene.to_dict(), "camera": asdict(camera),
            "instance_objects": list(range(n))}
    return manifests.Sample(rgb=frame.rgb, depth=frame.depth, K=np.array(K), visible_masks=visible,
                            amodal_masks=visible.copy(), categories=list(categories), meta=meta, key=key)
