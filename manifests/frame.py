"""One RGB-D frame from image files, as a :class:`manifests.Sample` without instances: what the
raw-frame commands (``amodal predict``, ``amodal segment predict``) start from.

Files: an 8-bit colour image (PNG/JPEG, read as RGB), a single-channel depth image (16-bit or
8-bit PNG; metres = value x ``depth_scale``, 0 = invalid) of the same size, and optionally a
visible mask (any image; channel 0 > 0 is inside). The frame's key is the colour file's stem.
"""
from __future__ import annotations

import os
import re
from pathlib import Path

import cv2
import numpy as np

from manifests.errors import ConfigError, InputError
from manifests.sample import Sample


def read_image(path: str | os.PathLike, *, what: str, flags: int) -> np.ndarray:
    """An image file decoded by OpenCV; InputError naming ``path`` when missing or unreadable."""
    data = np.fromfile(path, dtype=np.uint8) if os.path.isfile(path) else None
    image = None if data is None else cv2.imdecode(data, flags)
    if image is None:
        raise InputError(f"{path}: cannot read the {what} image")
    return image


def frame_key(rgb_path: str | os.PathLike) -> str:
    """The image key of a frame: the colour file's stem, each character outside
    ``A-Z a-z 0-9 _ . -`` replaced by ``_``."""
    return re.sub(r"[^A-Za-z0-9_.\-]", "_", Path(rgb_path).stem) or "frame"


def _same_size(path: str | os.PathLike, image: np.ndarray, rgb_path: str | os.PathLike, rgb: np.ndarray) -> None:
    if image.shape[:2] != rgb.shape[:2]:
        raise InputError(f"{path}: image is {image.shape[1]}x{image.shape[0]}, the RGB image "
                         f"{rgb_path} is {rgb.shape[1]}x{rgb.shape[0]}")


def read_frame(rgb_path: str | os.PathLike, depth_path: str | os.PathLike, depth_scale: float) -> Sample:
    """The frame of a colour and a depth file (module docstring), with no instance."""
    if not depth_scale > 0:
        raise ConfigError("depth_scale", depth_scale, "need > 0")
    rgb = read_image(rgb_path, what="RGB", flags=cv2.IMREAD_COLOR)[:, :, ::-1]
    depth = read_image(depth_path, what="depth", flags=cv2.IMREAD_UNCHANGED)
    if depth.ndim != 2:
        raise InputError(f"{depth_path}: depth image has {depth.shape[2]} channels, expected 1")
    _same_size(depth_path, depth, rgb_path, rgb)
    none = np.zeros((0,) + depth.shape, dtype=bool)
    return Sample(rgb=np.ascontiguousarray(rgb), depth=(depth.astype(np.float64) * depth_scale).astype(np.float32),
                  visible_masks=none, amodal_masks=none, key=frame_key(rgb_path))


def read_visible_mask(path: str | os.PathLike, frame: Sample, rgb_path: str | os.PathLike) -> np.ndarray:
    """(H, W) bool: a visible-mask image of ``frame`` (channel 0 > 0 inside); InputError when it
    has another size or no pixel inside."""
    mask = read_image(path, what="visible-mask", flags=cv2.IMREAD_UNCHANGED)
    visible = (mask if mask.ndim == 2 else mask[:, :, 0]) > 0
    _same_size(path, visible, rgb_path, frame.rgb)
    if not visible.any():
        raise InputError(f"{path}: the visible mask has no pixels inside")
    return visible
