"""OpenCV intrinsics -> Blender camera: Blender's own projection of the converted camera puts
every point on the pixel that K predicts (square and non-square pixels, off-centre principal
points), and the pose conversion turns OpenCV axes into Blender's -z-forward, y-up axes."""
from __future__ import annotations

import numpy as np
import pytest

from datagen.cameras import look_at
from datagen.render.blender_camera import blender_camera
from datagen.scene import Camera

CASES = [((615.0, 615.0), (319.5, 239.5), (640, 480)),
         ((150.0, 151.2), (81.3, 57.9), (160, 120)),
         ((400.0, 380.0), (300.0, 260.0), (640, 480)),
         ((500.0, 540.0), (250.0, 300.0), (480, 640))]


def _camera(f, c, size) -> Camera:
    K = [[f[0], 0.0, c[0]], [0.0, f[1], c[1]], [0.0, 0.0, 1.0]]
    pose = look_at([0.3, -0.2, 0.6], [0.0, 0.0, 0.0], [0.0, 0.0, 1.0])
    return Camera(K=K, width=size[0], height=size[1], world_from_camera=pose.tolist())


def test_pose_maps_opencv_axes_to_blender_axes():
    cam = _camera((615.0, 615.0), (319.5, 239.5), (640, 480))
    pose, world = np.asarray(cam.world_from_camera), blender_camera(cam).matrix_world
    np.testing.assert_allclose(world[:3, 0], pose[:3, 0])   # x right
    np.testing.assert_allclose(world[:3, 1], -pose[:3, 1])  # Blender y up = OpenCV -y (down)
    np.testing.assert_allclose(world[:3, 2], -pose[:3, 2])  # Blender looks down -z
    np.testing.assert_allclose(world[:3, 3], pose[:3, 3])


@pytest.mark.parametrize("f,c,size", CASES)
def test_blender_projection_matches_K(f, c, size):
    bpy = pytest.importorskip("bpy")
    cam = _camera(f, c, size)
    settings = blender_camera(cam)
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    data = bpy.data.cameras.new("cam")
    data.sensor_fit, data.sensor_width, data.lens = "HORIZONTAL", settings.sensor_width, settings.lens
    data.shift_x, data.shift_y = settings.shift_x, settings.shift_y
    obj = bpy.data.objects.new("cam", data)
    scene.collection.objects.link(obj)
    projection = np.array(obj.calc_matrix_camera(bpy.context.evaluated_depsgraph_get(), x=size[0], y=size[1],
                                                 scale_x=settings.pixel_aspect_x, scale_y=settings.pixel_aspect_y))
    rng = np.random.default_rng(0)
    K = np.asarray(cam.K)
    uv = rng.uniform([0, 0], size, (50, 2))
    z = rng.uniform(0.3, 2.0, 50)
    points_cv = np.c_[(uv - K[:2, 2]) / [K[0, 0], K[1, 1]] * z[:, None], z]      # OpenCV camera frame
    clip = np.c_[points_cv * [1.0, -1.0, -1.0], np.ones(50)] @ projection.T      # Blender camera frame
    ndc = clip[:, :2] / clip[:, 3:4]
    raster = (ndc + 1) / 2 * size                                                 # Blender raster, y up
    got = np.c_[raster[:, 0] - 0.5, size[1] - raster[:, 1] - 0.5]               # OpenCV pixel centres
    np.testing.assert_allclose(got, uv, atol=1e-3)
