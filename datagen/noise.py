"""Depth-sensor noise of an active stereo camera (``--depth-noise realsense``).

Input and output: (H, W) float32 depth in metres, 0 = invalid. The model, after an Intel
RealSense D435 (50 mm baseline, 1 mm depth unit):

- stereo shadows: pixels the second imager cannot see (left of foreground edges) are invalid;
- depth edges: the far-side pixel of a jump of more than ``EDGE_JUMP`` (relative) is invalid,
  widened at random to a 1-2 px band on images of 320 px and more;
- axial noise growing with the square of the distance (about 1.5 mm at 0.6 m), plus a smooth
  low-frequency wobble, then quantisation to 1 mm;
- blob-shaped holes (texture-less or shiny patches) and isolated dropouts, sized so that the
  invalid share of the image is drawn uniformly in ``INVALID_SHARE`` (real RGB-D frames have
  20-30 % invalid pixels).
"""
from __future__ import annotations

import cv2
import numpy as np

BASELINE = 0.05
EDGE_JUMP = 0.02
INVALID_SHARE = (0.2, 0.3)
DEPTH_UNIT = 0.001


def stereo_shadow(depth: np.ndarray, fx: float, baseline: float = BASELINE) -> np.ndarray:
    """(H, W) bool: pixels hidden from an imager ``baseline`` m to the right."""
    valid = depth > 0
    disparity = np.where(valid, fx * baseline / np.where(valid, depth, 1.0), 0.0)
    shifted = np.arange(depth.shape[1])[None, :] - disparity
    right_min = np.minimum.accumulate(shifted[:, ::-1], axis=1)[:, ::-1]
    ahead = np.concatenate([right_min[:, 1:], np.full((depth.shape[0], 1), np.inf)], axis=1)
    return valid & (ahead < shifted - 0.5)


def depth_edges(depth: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """(H, W) bool: the far side of relative depth jumps above ``EDGE_JUMP``, widened at random
    by one pixel on images at least 320 px wide."""
    z = np.where(depth > 0, depth, np.inf)
    jump = np.zeros(depth.shape, dtype=bool)
    for axis in (0, 1):
        a, b = (z[:-1], z[1:]) if axis == 0 else (z[:, :-1], z[:, 1:])
        with np.errstate(invalid="ignore"):
            rel = np.abs(a - b) / np.minimum(a, b)
        far_a, far_b = (rel > EDGE_JUMP) & (a > b), (rel > EDGE_JUMP) & (b > a)
        if axis == 0:
            jump[:-1] |= far_a
            jump[1:] |= far_b
        else:
            jump[:, :-1] |= far_a
            jump[:, 1:] |= far_b
    if depth.shape[1] < 320:
        return jump
    wide = cv2.dilate(jump.astype(np.uint8), np.ones((3, 3), np.uint8)).astype(bool)
    return jump | (wide & (rng.random(depth.shape) < 0.5))


def _smooth_field(rng: np.random.Generator, shape: tuple[int, int], cell: int) -> np.ndarray:
    small = rng.standard_normal((max(2, shape[0] // cell), max(2, shape[1] // cell))).astype(np.float32)
    return cv2.resize(small, (shape[1], shape[0]), interpolation=cv2.INTER_CUBIC)


def realsense(depth: np.ndarray, K: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Noisy depth with missing pixels (see the module docstring)."""
    h, w = depth.shape
    scale = w / 640
    invalid = (depth <= 0) | stereo_shadow(depth, K[0, 0]) | depth_edges(depth, rng)
    sigma = 0.0015 * (depth / 0.6) ** 2
    wobble = _smooth_field(rng, (h, w), max(4, int(40 * scale)))
    noisy = depth + sigma * (rng.standard_normal(depth.shape) + 0.5 * wobble)
    noisy = np.round(noisy / DEPTH_UNIT) * DEPTH_UNIT
    invalid |= rng.random(depth.shape) < 0.01
    target = rng.uniform(*INVALID_SHARE)
    missing = target * depth.size - invalid.sum()
    if missing > 0:
        field = _smooth_field(rng, (h, w), max(4, int(24 * scale)))
        field[invalid] = -np.inf
        threshold = np.partition(field.ravel(), -int(missing))[-int(missing)]
        invalid |= field >= threshold
    return np.where(invalid, 0.0, noisy).astype(np.float32)
