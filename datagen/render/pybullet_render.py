"""PyBullet's CPU renderer (``ER_TINY_RENDERER``) behind :class:`datagen.render.base.Renderer`.

Camera model: the OpenGL projection is built from K so that pixel (u, v) of the output samples
the pinhole ray of OpenCV pixel centre (u, v) exactly (the TinyRenderer rasterises at integer
screen coordinates and flips rows, hence ``cy + 1``). Metric depth is recovered exactly from
the depth buffer d in 0..1: ``z = far * near / (far - (far - near) * d)``. Visible labels come
from the segmentation buffer (body unique ids).

Silhouettes: every other body is made invisible (alpha 0, which the TinyRenderer skips at no
cost) and only the requested window is rasterised, with K shifted by the window's corner so the
pixel grid is the same as the full image's.
"""
from __future__ import annotations

import numpy as np
import pybullet as pb

from datagen.builder import World
from datagen.render.base import Frame, Window
from datagen.scene import Camera, Light

LIGHT_DISTANCE = 2.0


def projection_matrix(K: np.ndarray, width: int, height: int, near: float, far: float) -> list[float]:
    """Column-major OpenGL projection for PyBullet from pinhole ``K`` (see the module docstring)."""
    fx, fy, cx, cy = K[0, 0], K[1, 1], K[0, 2], K[1, 2]
    P = np.zeros((4, 4))
    P[0, 0], P[0, 2] = 2 * fx / width, 1 - 2 * cx / width
    P[1, 1], P[1, 2] = 2 * fy / height, 2 * (cy + 1) / height - 1
    P[2, 2], P[2, 3] = -(far + near) / (far - near), -2 * far * near / (far - near)
    P[3, 2] = -1.0
    return P.T.reshape(-1).tolist()


def view_matrix(world_from_camera: np.ndarray) -> list[float]:
    """Column-major OpenGL view matrix of an OpenCV-convention camera pose."""
    gl_from_cv = np.diag([1.0, -1.0, -1.0, 1.0])
    return (gl_from_cv @ np.linalg.inv(world_from_camera)).T.reshape(-1).tolist()


def metric_depth(buffer: np.ndarray, near: float, far: float) -> np.ndarray:
    """Depth along the optical axis (m) from the 0..1 depth buffer."""
    return (far * near / (far - (far - near) * buffer.astype(np.float64))).astype(np.float32)


class PyBulletRenderer:
    """Renders a :class:`~datagen.builder.World` with the TinyRenderer (no GPU, no window)."""

    def __init__(self, world: World):
        self.world = world
        self.client = world.client
        self._bodies = world.objects + world.support + world.foam + world.foam_spheres
        self._colors = {b: [(s[1], s[7]) for s in pb.getVisualShapeData(b, physicsClientId=self.client)]
                        for b in self._bodies}
        top = max(self._bodies) + 1 if self._bodies else 1
        self._labels = np.zeros(top + 1, dtype=np.int32)
        for k, body in enumerate(world.objects):
            self._labels[body + 1] = k + 1
        self._alone = False

    def _show(self, body: int, visible: bool) -> None:
        for link, rgba in self._colors[body]:
            color = list(rgba[:3]) + [rgba[3] if visible else 0.0]
            pb.changeVisualShape(body, link, rgbaColor=color, physicsClientId=self.client)

    def _set_alone(self, alone: bool) -> None:
        if alone != self._alone:
            for body in self._bodies:
                self._show(body, not alone)
            self._alone = alone

    def _draw(self, camera: Camera, window: Window, light: Light | None = None) -> tuple:
        K = np.array(camera.K, dtype=np.float64)
        K[0, 2] -= window.x0
        K[1, 2] -= window.y0
        kwargs = {"shadow": 0}
        if light is not None:
            kwargs = dict(lightDirection=light.direction, lightColor=light.color, lightDistance=LIGHT_DISTANCE,
                          shadow=int(light.shadow), lightAmbientCoeff=light.ambient,
                          lightDiffuseCoeff=light.diffuse, lightSpecularCoeff=light.specular)
        _, _, rgba, depth, seg = pb.getCameraImage(
            window.width, window.height, view_matrix(np.asarray(camera.world_from_camera)),
            projection_matrix(K, window.width, window.height, camera.near, camera.far),
            renderer=pb.ER_TINY_RENDERER, physicsClientId=self.client, **kwargs)
        shape = (window.height, window.width)
        return (np.asarray(rgba, dtype=np.uint8).reshape(*shape, 4), np.asarray(depth).reshape(shape),
                np.asarray(seg, dtype=np.int64).reshape(shape))

    def render(self, camera: Camera, light: Light, objects_only: bool = False) -> Frame:
        """The whole scene (or the objects alone): RGB, metric depth (0 = nothing), object labels."""
        self._set_alone(objects_only)
        for body in self.world.objects if objects_only else []:
            self._show(body, True)
        try:
            rgba, buffer, seg = self._draw(camera, Window.full(camera), light)
        finally:
            self._set_alone(False)
        depth = metric_depth(buffer, camera.near, camera.far)
        depth[seg < 0] = 0.0
        labels = self._labels[np.clip(seg, -1, len(self._labels) - 2) + 1]
        return Frame(rgb=np.ascontiguousarray(rgba[..., :3]), depth=depth, labels=labels)

    def silhouette(self, camera: Camera, index: int, window: Window) -> np.ndarray:
        """Pixels of ``window`` covered by object ``index`` drawn alone."""
        self._set_alone(True)
        body = self.world.objects[index]
        self._show(body, True)
        try:
            _, _, seg = self._draw(camera, window)
        finally:
            self._show(body, False)
        return seg == body

    def bounds(self, index: int) -> np.ndarray:
        """The object's world AABB (its collision shape, which contains its mesh for OBJ assets)."""
        body = self.world.objects[index]
        links = range(-1, pb.getNumJoints(body, physicsClientId=self.client))
        boxes = np.array([pb.getAABB(body, link, physicsClientId=self.client) for link in links])
        return np.stack([boxes[:, 0].min(axis=0), boxes[:, 1].max(axis=0)])
