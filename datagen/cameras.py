"""Camera sampling and the pinhole model shared by every renderer.

A view looks at a point drawn uniformly over the objects' drop area on the support surface
(:func:`datagen.compose.drop_area`) from a random azimuth, an elevation above the surface in
degrees and a distance in metres drawn uniformly from a :class:`ViewRange`, with a small roll
about its optical axis. Its intrinsics come from a camera spec (:func:`parse_camera`):

- ``d435``: drawn per view around an Intel RealSense D435 colour stream at 640 px wide (fx = fy
  uniform in 600-625 px, principal point within a few pixels of the centre), scaled to the width;
- ``kinect``: fx = fy = 525, cx = 319.5, cy = 239.5 at 640x480 (OSD, OCID), scaled to the image;
- ``"fx,fy,cx,cy"``: fixed, in pixels of the configured width x height image.

Scaling keeps square pixels (the focal lengths scale with the width) and the principal point's
place relative to the image's edges. :func:`view_geometry` reads a view's elevation, azimuth,
distance and height back from its pose. See :mod:`datagen.scene` for the OpenCV convention of
:class:`~datagen.scene.Camera`.
"""
from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from datagen.scene import Camera
from manifests.errors import ConfigError

D435_WIDTH = 640
D435_FOCAL = (600.0, 625.0)
KINECT = (525.0, 525.0, 319.5, 239.5)  # fx, fy, cx, cy at KINECT_SIZE
KINECT_SIZE = (640, 480)
CAMERAS = ("d435", "kinect")
ELEVATION_LIMITS = (0.0, 90.0)  # degrees; LO must lie above the first
DISTANCE_LIMITS = (0.1, 3.5)  # metres, inside the camera's far plane (Camera.far = 4 m)
STRAIGHT_DOWN = 1e-9  # horizontal share of the optical axis below which a view looks straight down


@dataclass
class ViewRange:
    """Where views come from: elevation above the support surface (degrees), distance from the
    look-at point (m), roll (degrees either way) and the intrinsics' camera spec."""

    elevation: tuple[float, float]
    distance: tuple[float, float]
    camera: str = "d435"
    roll: float = 10.0


def _K(fx: float, fy: float, cx: float, cy: float) -> np.ndarray:
    return np.array([[fx, 0.0, cx], [0.0, fy, cy], [0.0, 0.0, 1.0]])


def _d435(rng: np.random.Generator, width: int, height: int) -> np.ndarray:
    s = width / D435_WIDTH
    f = rng.uniform(*D435_FOCAL) * s
    return _K(f, f * rng.uniform(0.998, 1.002), (width - 1) / 2 + rng.normal(0, 2.0) * s,
              (height - 1) / 2 + rng.normal(0, 2.0) * s)


def parse_camera(spec: str, width: int, height: int) -> np.ndarray | None:
    """The fixed 3x3 K that ``spec`` gives a ``width`` x ``height`` image (``kinect`` scaled, or
    explicit ``fx,fy,cx,cy``), or None for ``d435``, whose K is drawn per view.

    Raises ConfigError (field ``camera``) for an unknown name, anything but four positive finite
    numbers, or a principal point outside the image."""
    if spec == "d435":
        return None
    if spec == "kinect":
        fx, fy, cx, cy = KINECT
        s, sy = width / KINECT_SIZE[0], height / KINECT_SIZE[1]
        return _K(fx * s, fy * s, (cx + 0.5) * s - 0.5, (cy + 0.5) * sy - 0.5)
    need = (f"use {' or '.join(CAMERAS)}, or four positive numbers fx,fy,cx,cy in pixels of the "
            f"{width}x{height} image with 0 < cx < {width} and 0 < cy < {height}")
    try:
        values = [float(v) for v in spec.split(",")]
    except ValueError:
        raise ConfigError("camera", spec, need) from None
    if len(values) != 4 or not all(math.isfinite(v) and v > 0 for v in values):
        raise ConfigError("camera", spec, need)
    fx, fy, cx, cy = values
    if cx >= width or cy >= height:
        raise ConfigError("camera", spec, need)
    return _K(fx, fy, cx, cy)


def check_views(elevation: tuple[float, float], distance: tuple[float, float], camera: str,
                width: int, height: int) -> None:
    """Raise ConfigError for view ranges or a camera spec no view can be drawn from (a range
    given as HI:LO is named as such)."""
    order = "given as HI:LO; need LO:HI with LO <= HI"
    (e0, e1), (d0, d1) = elevation, distance
    checks = [(ELEVATION_LIMITS[0] < e0 and e1 <= ELEVATION_LIMITS[1], "elevation", elevation,
               "need 0 < LO <= HI <= 90 degrees"),
              (e0 <= e1, "elevation", elevation, order),
              (DISTANCE_LIMITS[0] <= d0 and d1 <= DISTANCE_LIMITS[1], "distance", distance,
               f"need {DISTANCE_LIMITS[0]:g} <= LO <= HI <= {DISTANCE_LIMITS[1]:g} m (the camera's far plane "
               f"is at {Camera.far:g} m)"),
              (d0 <= d1, "distance", distance, order)]
    for ok, name, value, need in checks:
        if not ok:
            raise ConfigError(name, value, need)
    parse_camera(camera, width, height)


def intrinsics(rng: np.random.Generator, width: int, height: int, camera: str = "d435") -> np.ndarray:
    """3x3 K of one view of a ``width`` x ``height`` image from the camera spec ``camera``
    (drawn from ``rng`` for ``d435``, fixed otherwise)."""
    K = parse_camera(camera, width, height)
    return _d435(rng, width, height) if K is None else K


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


def sample_camera(rng: np.random.Generator, area: Sequence[float], surface: float, width: int, height: int,
                  views: ViewRange) -> Camera:
    """One random view of a point drawn uniformly over ``area`` ``[x0, y0, x1, y1]`` at height
    ``surface`` (the support's, m)."""
    az = rng.uniform(0, 2 * np.pi)
    el = np.radians(rng.uniform(*views.elevation))
    dist = rng.uniform(*views.distance)
    x0, y0, x1, y1 = area
    tgt = np.array([rng.uniform(x0, x1), rng.uniform(y0, y1), surface])
    away = np.array([np.cos(az), np.sin(az), 0.0])
    eye = tgt + dist * (np.cos(el) * away + np.array([0.0, 0.0, np.sin(el)]))
    roll = np.radians(rng.uniform(-views.roll, views.roll))
    up = np.sin(el) * -away + np.cos(el) * np.array([0.0, 0.0, 1.0])
    forward = (tgt - eye) / dist
    up = np.cos(roll) * up + np.sin(roll) * np.cross(forward, up)
    return Camera(K=intrinsics(rng, width, height, views.camera).tolist(), width=width, height=height,
                  world_from_camera=look_at(eye, tgt, up).tolist())


def view_geometry(camera: Camera, surface: float) -> dict[str, float]:
    """Where ``camera`` looks from, read from its pose: ``elevation_deg`` of its optical axis below
    the horizon, ``azimuth_deg`` (0..360, about z from +x) of the direction from the look-at point
    (where the axis meets the plane z = ``surface``) to the camera, ``distance_m`` between them and
    ``height_m`` of the camera above that plane, for a camera above it looking down. Straight
    down, the azimuth is that of the image's downward axis (the view's roll included)."""
    pose = np.asarray(camera.world_from_camera, dtype=np.float64)
    eye, axis = pose[:3, 3], pose[:3, 2]
    height = float(eye[2] - surface)
    level = -axis[:2] if np.hypot(*axis[:2]) > STRAIGHT_DOWN else pose[:2, 1]
    return {"elevation_deg": float(np.degrees(np.arcsin(min(-axis[2], 1.0)))),
            "azimuth_deg": float(np.degrees(np.arctan2(level[1], level[0])) % 360.0),
            "distance_m": height / float(-axis[2]), "height_m": height}


def project(camera: Camera, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Pixel coordinates (N, 2) and depths (N,) of world ``points`` (N, 3)."""
    pose = np.asarray(camera.world_from_camera)
    cam = (np.asarray(points, dtype=np.float64) - pose[:3, 3]) @ pose[:3, :3]
    z = cam[:, 2]
    K = np.asarray(camera.K)
    with np.errstate(divide="ignore", invalid="ignore"):
        uv = (cam[:, :2] / z[:, None]) * [K[0, 0], K[1, 1]] + [K[0, 2], K[1, 2]]
    return uv, z
