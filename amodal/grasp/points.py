"""Top-grasp poses from one instance mask, the depth image and the camera (the paper's grasp point).

Inputs: ``mask`` (H, W) bool, the object's mask (visible, amodal or predicted); ``depth`` (H, W)
float32 metres along the optical axis (z-depth), 0 or non-finite = invalid; ``K`` (3, 3) float64
pinhole intrinsics; ``world_from_camera`` (4, 4) float64 camera-to-world pose. The camera frame is
OpenCV's: x right, y down, z forward along the optical axis. Pixel ``(u, v)`` = (column, row) with
the centre of pixel (0, 0) at (0, 0).

Outputs: the grasp pixel (2,) float64; the closing direction of the gripper, across the mask's
minor axis (the mask's second moments give its principal axes); the 3-D point (3,) metres
back-projected through K from a robust depth (median of the valid depths in a small window); and
the top-grasp pose in the world frame: approach straight down (world -z), fingers closing along a
horizontal direction, yaw = its angle about world +z in (-pi/2, pi/2].
"""
from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from manifests.errors import InputError

METHODS = ("centroid", "innermost")
DEPTH_WINDOW = 5   # side of the square window (pixels) whose valid depths give the median


class GraspPointError(InputError):
    """No grasp point can be computed for a mask (empty mask, no valid depth, degenerate pose)."""


@dataclass
class Axes:
    """Principal axes of a mask: ``centre`` (2,) pixel mean, unit ``major`` and ``minor`` (2,)
    directions in (u, v), ``extent`` (2,) length in pixels of the mask along major and minor
    (from the first to the last pixel centre, plus one pixel)."""

    centre: np.ndarray
    major: np.ndarray
    minor: np.ndarray
    extent: np.ndarray


@dataclass
class GraspPose:
    """A top grasp: ``pixel`` (2,), ``depth`` metres at it, ``point_camera`` / ``point_world`` (3,)
    metres, ``closing`` (3,) unit horizontal world direction the fingers close along, ``yaw`` rad,
    ``width`` metres: the mask's extent across its minor axis at the grasp depth (how far the
    fingers must open)."""

    pixel: np.ndarray
    depth: float
    point_camera: np.ndarray
    point_world: np.ndarray
    closing: np.ndarray
    yaw: float
    width: float

    @property
    def rotation(self) -> np.ndarray:
        """(3, 3) world rotation of the gripper frame: z down (approach), x along ``closing``."""
        z = np.array([0.0, 0.0, -1.0])
        return np.stack([self.closing, np.cross(z, self.closing), z], axis=1)

    @property
    def matrix(self) -> np.ndarray:
        """(4, 4) world pose of the gripper centre at the grasp point."""
        m = np.eye(4)
        m[:3, :3], m[:3, 3] = self.rotation, self.point_world
        return m


def mask_pixels(mask: np.ndarray) -> np.ndarray:
    """(P, 2) float64 (u, v) coordinates of the mask's pixels; GraspPointError when empty."""
    mask = np.asarray(mask, dtype=bool)
    if mask.ndim != 2:
        raise GraspPointError(f"mask: expected (H, W), got shape {mask.shape}")
    v, u = np.nonzero(mask)
    if len(u) == 0:
        raise GraspPointError("mask: empty")
    return np.stack([u, v], axis=1).astype(np.float64)


def principal_axes(mask: np.ndarray) -> Axes:
    """Principal axes of the mask's pixels from their second moments (sign: major u >= 0)."""
    pts = mask_pixels(mask)
    centre = pts.mean(axis=0)
    d = pts - centre
    major = np.linalg.eigh(d.T @ d / len(pts))[1][:, 1]
    if major[0] < 0 or (major[0] == 0 and major[1] < 0):
        major = -major
    minor = np.array([-major[1], major[0]])
    extent = np.ptp(d @ np.stack([major, minor], axis=1), axis=0) + 1.0
    return Axes(centre, major, minor, extent)


def grasp_pixel(mask: np.ndarray, method: str = "centroid") -> np.ndarray:
    """(u, v) grasp pixel: the mask's centroid, or its ``innermost`` pixel (farthest from the
    boundary by the Euclidean distance transform; ties go to the one nearest the centroid)."""
    if method not in METHODS:
        raise InputError(f"grasp point method {method!r}: expected one of {', '.join(METHODS)}")
    pts = mask_pixels(mask)
    centre = pts.mean(axis=0)
    if method == "centroid":
        return centre
    padded = np.pad(np.asarray(mask, dtype=np.uint8), 1)
    dist = cv2.distanceTransform(padded, cv2.DIST_L2, cv2.DIST_MASK_PRECISE)[1:-1, 1:-1]
    v, u = np.nonzero(dist >= dist.max() - 1e-6)
    best = np.argmin((u - centre[0]) ** 2 + (v - centre[1]) ** 2)
    return np.array([u[best], v[best]], dtype=np.float64)


def robust_depth(depth: np.ndarray, pixel: np.ndarray, window: int = DEPTH_WINDOW) -> float:
    """Median of the valid (finite, > 0) depths in the ``window`` x ``window`` square around
    ``pixel``; GraspPointError when there are none."""
    depth = np.asarray(depth)
    u, v = int(round(pixel[0])), int(round(pixel[1]))
    h = window // 2
    patch = depth[max(v - h, 0):v + h + 1, max(u - h, 0):u + h + 1]
    valid = patch[np.isfinite(patch) & (patch > 0)]
    if len(valid) == 0:
        raise GraspPointError(f"no valid depth within {window}x{window} px of pixel ({u}, {v})")
    return float(np.median(valid))


def back_project(pixel: np.ndarray, z: float | np.ndarray, K: np.ndarray) -> np.ndarray:
    """(3,) camera-frame point at z-depth ``z`` seen at ``pixel`` (u, v) through intrinsics ``K``;
    for (2, N) pixels and (N,) depths the (3, N) points."""
    pixel = np.asarray(pixel, dtype=np.float64)
    ray = np.linalg.solve(np.asarray(K, dtype=np.float64), np.concatenate([pixel, np.ones((1,) + pixel.shape[1:])]))
    return ray / ray[2] * z


def project(point_world: np.ndarray, K: np.ndarray, world_from_camera: np.ndarray) -> np.ndarray:
    """(u, v) pixel where the world point (3,) is seen (inverse of :func:`back_project`)."""
    camera_from_world = np.linalg.inv(np.asarray(world_from_camera, dtype=np.float64))
    p = camera_from_world[:3, :3] @ np.asarray(point_world, dtype=np.float64) + camera_from_world[:3, 3]
    uvw = np.asarray(K, dtype=np.float64) @ p
    return uvw[:2] / uvw[2]


def closing_direction(axes: Axes, pixel: np.ndarray, z: float, K: np.ndarray,
                      world_from_camera: np.ndarray) -> np.ndarray:
    """(3,) unit horizontal world direction of the mask's minor axis at ``pixel``, depth ``z``.

    The minor axis is mapped to the world by back-projecting two pixels along it at the same
    depth; when it looks (almost) vertical from the camera, the horizontal normal of the major
    axis is used instead.
    """
    rotation = np.asarray(world_from_camera, dtype=np.float64)[:3, :3]
    for direction, turn in ((axes.minor, False), (axes.major, True)):
        step = rotation @ (back_project(pixel + direction, z, K) - back_project(pixel - direction, z, K))
        flat = np.array([-step[1], step[0], 0.0]) if turn else np.array([step[0], step[1], 0.0])
        norm = np.linalg.norm(flat)
        if norm > 0.2 * np.linalg.norm(step):
            return flat / norm
    raise GraspPointError("mask axes are both seen edge-on from this camera: no top-grasp yaw")


def yaw_of(direction: np.ndarray) -> float:
    """Angle (rad) of a horizontal direction about world +z, folded into (-pi/2, pi/2]."""
    yaw = float(np.arctan2(direction[1], direction[0]))
    if yaw <= -np.pi / 2:
        yaw += np.pi
    elif yaw > np.pi / 2:
        yaw -= np.pi
    return yaw


def top_grasp(mask: np.ndarray, depth: np.ndarray, K: np.ndarray, world_from_camera: np.ndarray,
              *, method: str = "centroid", window: int = DEPTH_WINDOW) -> GraspPose:
    """The top grasp of one mask (see the module docstring); GraspPointError when impossible."""
    pixel = grasp_pixel(mask, method)
    z = robust_depth(depth, pixel, window)
    pose = np.asarray(world_from_camera, dtype=np.float64)
    if pose.shape != (4, 4):
        raise InputError(f"world_from_camera: expected (4, 4), got {pose.shape}")
    point_camera = back_project(pixel, z, K)
    point_world = pose[:3, :3] @ point_camera + pose[:3, 3]
    axes = principal_axes(mask)
    yaw = yaw_of(closing_direction(axes, pixel, z, K, pose))
    closing = np.array([np.cos(yaw), np.sin(yaw), 0.0])
    width = float(np.linalg.norm(back_project(pixel + axes.minor * axes.extent[1] / 2, z, K)
                                 - back_project(pixel - axes.minor * axes.extent[1] / 2, z, K)))
    return GraspPose(pixel, z, point_camera, point_world, closing, yaw, width)
