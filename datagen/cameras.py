"""Camera sampling and the pinhole model shared by every renderer.

Views look down at a target from a random azimuth, an elevation above the horizon and a
distance, with a small roll. Intrinsics are drawn around an Intel RealSense D435 colour stream
at 640x480 (fx = fy ~ 615 px, principal point near the centre) and scaled to the image size.
See :mod:`datagen.scene` for the OpenCV convention of :class:`~datagen.scene.Camera`.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from datagen.scene import Camera

D435_WIDTH = 640
D435_FOCAL = (600.0, 625.0)


@dataclass
class ViewRange:
    """Where views come from: elevation (degrees above the horizon), distance (m), roll (degrees)."""

    elevation: tuple[float, float] = (55.0, 90.0)
    distance: tuple[float, float] = (0.5, 0.8)
    roll: float = 10.0
    target_jitter: float = 0.02


def intrinsics(rng: np.random.Generator, width: int, height: int) -> np.ndarray:
    """3x3 K around a D435 colour camera, scaled to ``width`` (square pixels)."""
    s = width / D435_WIDTH
    f = rng.uniform(*D435_FOCAL) * s
    return np.array([[f, 0.0, (width - 1) / 2 + rng.normal(0, 2.0) * s],
                     [0.0, f * rng.uniform(0.998, 1.002), (height - 1) / 2 + rng.normal(0, 2.0) * s],
                     [0.0, 0.0, 1.0]])


def look_at(eye, target, up) -> np.ndarray:
    """4x4 world_from_camera (OpenCV axes) of a camera at ``eye`` looking at ``target``."""
    eye, target, up = (np.asarray(a, dtype=np.float64) for a in (eye, target, up))
    z = target - eye
    z /= np.linalg.norm(z)
    x = np.cross(z, up)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    pose = np.eye(4)
    pose[:3, 0], pose[:3, 1], pose[:3, 2], pose[:3, 3] = x, y, z, eye
    return pose


def sample_camera(rng: np.random.Generator, target, width: int, height: int, views: ViewRange) -> Camera:
    """One random view of ``target`` (world point)."""
    az = rng.uniform(0, 2 * np.pi)
    el = np.radians(rng.uniform(*views.elevation))
    dist = rng.uniform(*views.distance)
    tgt = np.asarray(target, dtype=np.float64) + np.r_[rng.normal(0, views.target_jitter, 2), 0.0]
    away = np.array([np.cos(az), np.sin(az), 0.0])
    eye = tgt + dist * (np.cos(el) * away + np.array([0.0, 0.0, np.sin(el)]))
    roll = np.radians(rng.uniform(-views.roll, views.roll))
    up = np.sin(el) * -away + np.cos(el) * np.array([0.0, 0.0, 1.0])
    forward = (tgt - eye) / dist
    up = np.cos(roll) * up + np.sin(roll) * np.cross(forward, up)
    return Camera(K=intrinsics(rng, width, height).tolist(), width=width, height=height,
                  world_from_camera=look_at(eye, tgt, up).tolist())


def project(camera: Camera, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Pixel coordinates (N, 2) and depths (N,) of world ``points`` (N, 3)."""
    pose = np.asarray(camera.world_from_camera)
    cam = (np.asarray(points, dtype=np.float64) - pose[:3, 3]) @ pose[:3, :3]
    z = cam[:, 2]
    K = np.asarray(camera.K)
    with np.errstate(divide="ignore", invalid="ignore"):
        uv = (cam[:, :2] / z[:, None]) * [K[0, 0], K[1, 1]] + [K[0, 2], K[1, 2]]
    return uv, z
