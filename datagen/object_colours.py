"""The basic colour name the generator records for each scene object (``SceneObject.color_name``),
and how it is read back from any provenance, also provenance made before it was recorded.

A recoloured object (parametric meshes, blobs) is named from its RGBA ``color``
(:func:`datagen.colour_names.colour_name`, at composition), also one with a print texture: the
print is multiplied by the colour and is mostly a near-white ground (:mod:`datagen.object_textures`),
so its albedo nearly always keeps that name (measured in docs/DATAGEN.md). An asset with its own colours
(``color`` None: the pybullet_data duck, teddy and mug, user meshes with their materials or
textures) is named from its albedo as the PyBullet renderer draws it: the object alone, seen
from straight above its bounding box by an ``ALBEDO_SIZE`` px square camera, lit by ambient
light only (ambient 1, no diffuse, no highlight, no shadow), so each pixel is the material colour
times its texture, untouched by shading; its name is :func:`pixels_colour_name` of those pixels
(a texture of several colours gets its dominant one). That draw happens before the scene's views
are rendered and shows one body at a time, as the amodal silhouettes do; the images and masks
do not change.

Reading back (:func:`recorded_colour_name`): the recorded ``color_name``, else the name of the
recorded ``color``, else None (an asset with its own colours in old provenance: name it from its
pixels in an image instead).
"""
from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from datagen.cameras import look_at
from datagen.colour_names import colour_name, pixels_colour_name
from datagen.scene import Camera, Scene

if TYPE_CHECKING:
    from datagen.render.pybullet_render import PyBulletRenderer

ALBEDO_SIZE = 64
ALBEDO_STANDOFF = 0.3  # m from the top of the box to the camera
ALBEDO_LIGHT = dict(lightDirection=[0.0, 0.0, 1.0], lightColor=[1.0, 1.0, 1.0], lightAmbientCoeff=1.0,
                    lightDiffuseCoeff=0.0, lightSpecularCoeff=0.0, shadow=0)


def albedo_camera(bounds: np.ndarray) -> Camera:
    """A camera looking straight down at a world box ``bounds`` (2, 3) whose top face fills
    most of its ``ALBEDO_SIZE`` px square image."""
    low, high = np.asarray(bounds, dtype=np.float64)
    centre = (low + high) / 2
    radius = max(float(np.linalg.norm(high[:2] - low[:2])) / 2, 1e-3)
    distance = high[2] - centre[2] + ALBEDO_STANDOFF
    c = (ALBEDO_SIZE - 1) / 2
    focal = 0.9 * c * ALBEDO_STANDOFF / radius
    eye = centre + [0.0, 0.0, distance]
    return Camera(K=[[focal, 0.0, c], [0.0, focal, c], [0.0, 0.0, 1.0]], width=ALBEDO_SIZE, height=ALBEDO_SIZE,
                  world_from_camera=look_at(eye, centre, (1.0, 0.0, 0.0)).tolist(),
                  near=0.05, far=float(distance + 1.0))


def albedo_colour_name(renderer: PyBulletRenderer, index: int) -> str | None:
    """The colour name of object ``index`` of ``renderer``'s world from its albedo (module
    docstring); None when no pixel of it is drawn."""
    body = renderer.world.objects[index]
    shot = renderer.view.draw(albedo_camera(renderer.bounds(index)), only=[body], lighting=ALBEDO_LIGHT)
    return pixels_colour_name(shot.rgba[..., :3], shot.bodies == body, gain=1.0)


def name_own_colours(scene: Scene, renderer: PyBulletRenderer) -> None:
    """Set ``color_name`` of every object of ``scene`` (built in ``renderer``'s world) that has no
    name yet: from its ``color``, or, for an asset with its own colours, from its albedo."""
    for k, obj in enumerate(scene.objects):
        if obj.color_name is None:
            obj.color_name = colour_name(obj.color) if obj.color is not None else albedo_colour_name(renderer, k)


def recorded_colour_name(placed: dict) -> str | None:
    """The colour name of a scene object of provenance (``meta["scene"]["objects"][j]``): its
    ``color_name``, else that of its ``color``, else None (module docstring)."""
    if placed.get("color_name"):
        return str(placed["color_name"])
    color = placed.get("color")
    return colour_name(color) if color is not None else None
