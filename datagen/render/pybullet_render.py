"""PyBullet's CPU renderer (``ER_TINY_RENDERER``) behind :class:`datagen.render.base.Renderer`,
and the silhouettes every generated image's amodal masks are drawn with.

It draws the PyBullet world the shared scene builder made from the scene description, through
the world's one :class:`~datagen.pybullet_view.PyBulletView` (camera model and depth there).
Visible labels come from the segmentation buffer (body unique ids).

Light: the TinyRenderer shades a surface's 8-bit colour by ``ambient + (diffuse * max(n . l, 0)
+ highlight) * light colour``. The scene's physical :class:`~datagen.scene.Light` maps onto it as
``ambient = sky_irradiance / REFERENCE_IRRADIANCE``, ``diffuse = irradiance /
REFERENCE_IRRADIANCE`` and light colour = ``color`` (from its colour temperature): the sun or
lamp is coloured, the sky's ambient light white (the TinyRenderer's ambient term has no colour),
and both scale the 8-bit values directly, so a warm lamp tints a little more strongly than in
Blender's linear light. The highlight strength is a property of surfaces, not of light, and the
TinyRenderer applies one to all of them, so it is fixed (``SPECULAR``). Its shadow map draws only
hard shadows: it is used for a small sun (``angle`` up to ``HARD_SHADOW_ANGLE``), whose shadows
are sharp, and left out for a broad one, whose soft shadows it cannot draw.
"""
from __future__ import annotations

import numpy as np
import pybullet as pb

from datagen.builder import World
from datagen.pybullet_view import view_of
from datagen.render.base import Frame, Window
from datagen.scene import REFERENCE_IRRADIANCE, Camera, Light

LIGHT_DISTANCE = 2.0
SPECULAR = 0.12
HARD_SHADOW_ANGLE = 10.0


def lighting(light: Light) -> dict:
    """The TinyRenderer's light arguments for ``light`` (see the module docstring)."""
    return dict(lightDirection=light.direction, lightColor=light.color, lightDistance=LIGHT_DISTANCE,
                shadow=int(light.angle <= HARD_SHADOW_ANGLE),
                lightAmbientCoeff=light.sky_irradiance / REFERENCE_IRRADIANCE,
                lightDiffuseCoeff=light.irradiance / REFERENCE_IRRADIANCE, lightSpecularCoeff=SPECULAR)


class PyBulletRenderer:
    """Renders a :class:`~datagen.builder.World` with the TinyRenderer (no GPU, no window)."""

    def __init__(self, world: World):
        self.world = world
        self.view = view_of(world)
        top = max(self.view.bodies(), default=0) + 1
        self._labels = np.zeros(top + 1, dtype=np.int32)
        for k, body in enumerate(world.objects):
            self._labels[body + 1] = k + 1

    def render(self, camera: Camera, light: Light) -> Frame:
        """The whole scene: RGB, metric depth (0 = nothing), object labels."""
        shot = self.view.draw(camera, lighting=lighting(light))
        labels = self._labels[np.clip(shot.bodies, -1, len(self._labels) - 2) + 1]
        return Frame(rgb=np.ascontiguousarray(shot.rgba[..., :3]), depth=shot.depth, labels=labels)

    def silhouette(self, camera: Camera, index: int, window: Window) -> np.ndarray:
        """Pixels of ``window`` covered by object ``index`` drawn alone."""
        body = self.world.objects[index]
        return self.view.draw(camera, window, only=[body]).bodies == body

    def bounds(self, index: int) -> np.ndarray:
        """The object's world AABB (its collision shape, which contains its mesh for OBJ assets)."""
        body = self.world.objects[index]
        links = range(-1, pb.getNumJoints(body, physicsClientId=self.world.client))
        boxes = np.array([pb.getAABB(body, link, physicsClientId=self.world.client) for link in links])
        return np.stack([boxes[:, 0].min(axis=0), boxes[:, 1].max(axis=0)])
