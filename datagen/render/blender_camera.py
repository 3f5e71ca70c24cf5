"""A :class:`datagen.scene.Camera` (OpenCV pinhole) as Blender camera settings; pure numpy.

Blender cameras look down their local -z with y up, so ``matrix_world = world_from_camera @
diag(1, -1, -1, 1)``. The intrinsics map to a horizontally fitted sensor: ``lens / sensor_width
= fx / width``; ``fy != fx`` becomes a pixel aspect ratio (``pixel_aspect_x / pixel_aspect_y =
fy / fx``, both >= 1 as Blender requires); the principal point becomes a lens shift in units of
the image width. Blender's raster puts the centre of pixel ``i`` at ``i + 0.5`` and counts rows
from the bottom, OpenCV puts it at ``i`` and counts from the top, hence the half pixels below.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from datagen.scene import Camera

SENSOR_WIDTH = 36.0  # mm; any value works, only lens / sensor_width matters
BLENDER_FROM_CV = np.diag([1.0, -1.0, -1.0, 1.0])


@dataclass(frozen=True)
class BlenderCamera:
    """What to set on ``bpy`` camera data, render settings and the camera object."""

    lens: float
    sensor_width: float
    shift_x: float
    shift_y: float
    pixel_aspect_x: float
    pixel_aspect_y: float
    clip_start: float
    clip_end: float
    matrix_world: np.ndarray


def blender_camera(camera: Camera) -> BlenderCamera:
    """The Blender settings that reproduce ``camera``'s pinhole rays (see the module docstring)."""
    K = np.asarray(camera.K, dtype=np.float64)
    fx, fy, cx, cy = K[0, 0], K[1, 1], K[0, 2], K[1, 2]
    w, h = camera.width, camera.height
    aspect_x, aspect_y = (fy / fx, 1.0) if fy >= fx else (1.0, fx / fy)
    return BlenderCamera(
        lens=fx * SENSOR_WIDTH / w, sensor_width=SENSOR_WIDTH,
        shift_x=(w / 2 - 0.5 - cx) / w, shift_y=(fx / fy) * (cy + 0.5 - h / 2) / w,
        pixel_aspect_x=aspect_x, pixel_aspect_y=aspect_y, clip_start=camera.near, clip_end=camera.far,
        matrix_world=np.asarray(camera.world_from_camera, dtype=np.float64) @ BLENDER_FROM_CV)
