"""Image-level training augmentation that makes synthetic RGB-D look like a real Kinect-type frame;
shared by LAC-Net's and the segmenter's trainers. Training only: validation and prediction never call it.

Arrays: ``rgb`` (H, W, 3) uint8, ``depth`` (H, W) float32 metres (0 or non-finite = invalid),
``masks`` (N, H, W) bool, ``box`` ``[x, y, w, h]`` (``w = x_max - x_min``, pixel indices, as
``manifests.sample.mask_boxes``). Every function returns new arrays of the same shapes and dtypes,
or its inputs themselves when its options are all off (0).

Draws: each op has its own generator ``numpy.random.default_rng((seed, epoch, index, op))`` (``op``
= 1 + its place in ``OPS``), so an item's draws depend on (seed, epoch, index) alone (any worker
count, any resume point), an op that is off changes nothing else's draws, and the trainers' own
draws (the visible-mask perturbation, the flip: ``(seed, epoch, index)``) stay as they were.

Geometry (each trainer its own; masks move with the image, targets are made from the moved masks):

- ``box`` (LAC-Net, :func:`jitter_box`, ``crop_jitter`` j): the box's extent ``(w + 1, h + 1)`` is
  scaled by one factor ~ U(1 - j, 1 + j) and its centre moved by U(-j, j) x the extent per axis,
  before ``lacnet.data.crop_window`` takes the x2 window about it: crops like those about an
  imperfect predicted visible mask;
- ``scale`` (segmenter, :func:`scale_crop`, ``scale_jitter`` s): image, depth and masks scaled
  by f ~ U(1 - s, 1 + s) about the top-left corner and shifted by an offset ~ U between 0 and
  (1 - f) x the side, per axis, back to H x W (one ``cv2.warpAffine``: RGB bilinear, depth and
  masks nearest): a crop when f > 1, a border of RGB 0 and depth 0 when f < 1 (invalid depth,
  filled by the models' inpainting like a real frame's unregistered border).

Photometric (:func:`augment_rgbd`, :class:`ImageAugment`; masks untouched), in this order:

- depth, on valid pixels only (invalid ones stay 0, valid ones stay >= 1 mm):
  ``warp`` + a smooth field: N(0, ``depth_warp`` mm) on a grid with a node every ``WARP_CELL`` px,
  bicubically upsampled; ``depth_noise`` + N(0, sigma(z)) per pixel, sigma(z) = a (z / 1 m)^2 with
  a ~ U(``depth_noise`` / 4, ``depth_noise``) mm per item (the quadratic growth of structured-light
  and stereo sensors: 1-4 mm at 1 m for ``depth_noise`` 4); ``holes`` set to 0: filled ellipses
  (semi-axes ~ U(``BLOB_AXES``) px, random angle, centres uniform) numbering Poisson(f H W / mean
  ellipse area) with f ~ U(0, ``depth_holes``), the fraction of the image they cover (before overlaps);
  ``edge_holes`` set to 0: the far side of the input's depth steps (:func:`edge_band`: pixels more
  than ``EDGE_STEP`` behind the nearest valid pixel within ``EDGE_BAND`` px, that near a pixel
  more than ``EDGE_STEP`` behind a neighbour, which a merely steep surface has not) in the cells
  of an ``EDGE_CELL`` px grid drawn with probability ``edge_holes``: stretches of a sensor's edge
  shadow;
- RGB, in float and rounded once at the end: ``colour`` brightness (x b, b ~ U(1 - B, 1 + B)),
  contrast (blend with the image's mean grey, c ~ U(1 - C, 1 + C)), saturation (blend with each
  pixel's grey, s ~ U(1 - S, 1 + S)), hue (shifted by U(-H, H) of a turn, in HSV), clipped to
  0..255 after each (torchvision's ColorJitter factors, in a fixed order; grey = ITU-R 601 luma,
  OpenCV's RGB2GRAY);
  ``grey`` with probability ``grey`` the colour dropped: each pixel set to its grey in all three
  channels (after the jitter, before blur and noise), so that a model cannot rest on hue and
  saturation alone (white, grey and black objects are common in real scenes);
  ``blur`` Gaussian, sigma ~ U(0, ``blur``) px; ``rgb_noise`` + N(0, sigma) per pixel and channel,
  sigma ~ U(0, ``rgb_noise``) 8-bit levels.

Pixel sizes are the image's own (LAC-Net augments its window of the full image before resizing).

The ``cpu-small`` presets of both trainers use :data:`KINECT_LIKE`: colour jitter of UOAIS-Net's
kind (brightness, contrast, saturation 0.2, hue 0.05), blur up to 1 px, RGB noise up to 4 levels,
depth noise 4 (1-4 mm at 1 m), warp 3 mm, blobs over up to 3 % of the image, edge shadows in half of
the cells; LAC-Net adds ``crop_jitter`` 0.1, the segmenter ``scale_jitter`` 0.25 (0.75-1.25).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields

import cv2
import numpy as np

from manifests.errors import ConfigError

OPS = ("box", "scale", "warp", "depth_noise", "holes", "edge_holes", "colour", "blur", "rgb_noise", "grey")
WARP_CELL = 48
BLOB_AXES = (2.0, 12.0)
EDGE_STEP, EDGE_BAND, EDGE_CELL = 0.02, 3, 8
MIN_DEPTH = 1e-3
LIMITS = {"brightness": 1.0, "contrast": 1.0, "saturation": 1.0, "hue": 0.5, "depth_holes": 1.0, "edge_holes": 1.0,
          "grey": 1.0}
JITTER_LIMIT = 0.5

Key = tuple[int, int, int]


@dataclass(kw_only=True)
class ImageAugment:
    """Photometric augmentation options (module docstring), each 0 = off; all off is the identity.
    Keyword-only, so the trainers' schedules take them on as fields of their own."""

    brightness: float = 0.0
    contrast: float = 0.0
    saturation: float = 0.0
    hue: float = 0.0
    blur: float = 0.0
    rgb_noise: float = 0.0
    depth_noise: float = 0.0
    depth_warp: float = 0.0
    depth_holes: float = 0.0
    edge_holes: float = 0.0
    grey: float = 0.0

    @classmethod
    def of(cls, config: object) -> ImageAugment:
        """The options of ``config`` (a training config that has these fields)."""
        return cls(**{f.name: getattr(config, f.name) for f in fields(cls)})

    def check(self) -> None:
        """ConfigError naming the first field out of its range."""
        for f in fields(self):
            value, top = getattr(self, f.name), LIMITS.get(f.name)
            if not value >= 0 or (top is not None and value > top):
                raise ConfigError(f.name, value, f"need 0..{top}" if top is not None else "need >= 0")


# The ranges the cpu-small presets train with (module docstring).
KINECT_LIKE = ImageAugment(brightness=0.2, contrast=0.2, saturation=0.2, hue=0.05, blur=1.0, rgb_noise=4.0,
                           depth_noise=4.0, depth_warp=3.0, depth_holes=0.03, edge_holes=0.5)


def check_jitter(name: str, value: float) -> None:
    """ConfigError unless the geometric jitter ``value`` of field ``name`` is in 0..0.5."""
    if not 0 <= value <= JITTER_LIMIT:
        raise ConfigError(name, value, f"need 0..{JITTER_LIMIT}")


def op_rng(key: Key, op: str) -> np.random.Generator:
    """The generator of op ``op`` for item ``key`` = (seed, epoch, index) (module docstring)."""
    return np.random.default_rng((*key, 1 + OPS.index(op)))


def jitter_box(box: np.ndarray, jitter: float, key: Key) -> np.ndarray:
    """``box`` ``[x, y, w, h]`` rescaled and moved by up to ``jitter`` of its extent (float64)."""
    box = np.asarray(box, dtype=np.float64)
    if not jitter:
        return box
    rng = op_rng(key, "box")
    factor, shift = 1 + jitter * rng.uniform(-1, 1), jitter * rng.uniform(-1, 1, 2)
    extent = box[2:] + 1
    centre = box[:2] + extent / 2 + shift * extent
    return np.concatenate([centre - extent * factor / 2, extent * factor - 1])


def scale_crop(rgb: np.ndarray, depth: np.ndarray, masks: np.ndarray, jitter: float,
               key: Key) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``rgb``, ``depth`` and ``masks`` scaled by f ~ U(1 - ``jitter``, 1 + ``jitter``), cropped or
    padded back to their size (module docstring)."""
    if not jitter:
        return rgb, depth, masks
    rng = op_rng(key, "scale")
    h, w = depth.shape
    f = 1 + jitter * rng.uniform(-1, 1)
    tx, ty = rng.uniform(0, 1, 2) * ((1 - f) * w, (1 - f) * h)
    matrix = np.array([[f, 0, tx], [0, f, ty]], dtype=np.float64)

    def warp(image: np.ndarray, interpolation: int) -> np.ndarray:
        return cv2.warpAffine(image, matrix, (w, h), flags=interpolation, borderMode=cv2.BORDER_CONSTANT,
                              borderValue=0)
    moved = np.stack([warp(m.astype(np.uint8), cv2.INTER_NEAREST) for m in masks]).astype(bool) \
        if len(masks) else np.zeros_like(masks, dtype=bool)
    depth = np.nan_to_num(np.asarray(depth, dtype=np.float32), nan=0.0, posinf=0.0, neginf=0.0)
    return warp(rgb, cv2.INTER_LINEAR), warp(depth, cv2.INTER_NEAREST), moved


def augment_rgbd(rgb: np.ndarray, depth: np.ndarray, options: ImageAugment,
                 key: Key) -> tuple[np.ndarray, np.ndarray]:
    """``rgb`` and ``depth`` with the photometric ops of ``options`` applied (module docstring)."""
    return augment_rgb(rgb, options, key), augment_depth(depth, options, key)


def augment_depth(depth: np.ndarray, o: ImageAugment, key: Key) -> np.ndarray:
    """``depth`` warped, noised and holed (module docstring)."""
    if not (o.depth_warp or o.depth_noise or o.depth_holes or o.edge_holes):
        return depth
    depth = np.nan_to_num(np.asarray(depth, dtype=np.float32), nan=0.0, posinf=0.0, neginf=0.0)
    valid = depth > 0
    out = depth.copy()
    h, w = depth.shape
    if o.depth_warp:
        grid = op_rng(key, "warp").normal(0.0, o.depth_warp / 1000, (math.ceil(h / WARP_CELL) + 1,
                                                                      math.ceil(w / WARP_CELL) + 1))
        out += cv2.resize(grid.astype(np.float32), (w, h), interpolation=cv2.INTER_CUBIC)
    if o.depth_noise:
        rng = op_rng(key, "depth_noise")
        sigma_1m = rng.uniform(o.depth_noise / 4, o.depth_noise) / 1000
        out += rng.standard_normal((h, w), dtype=np.float32) * np.float32(sigma_1m) * depth ** 2
    out = np.where(valid, np.maximum(out, MIN_DEPTH), 0).astype(np.float32)
    if o.depth_holes:
        out[blob_holes(h, w, o.depth_holes, op_rng(key, "holes"))] = 0
    if o.edge_holes:
        out[edge_band(depth) & cell_draws(h, w, o.edge_holes, op_rng(key, "edge_holes"))] = 0
    return out


def blob_holes(h: int, w: int, most: float, rng: np.random.Generator) -> np.ndarray:
    """(h, w) bool: random filled ellipses covering about U(0, ``most``) of the image."""
    mean_area = math.pi * (sum(BLOB_AXES) / 2) ** 2
    count = int(rng.poisson(rng.uniform(0, most) * h * w / mean_area))
    centres = rng.uniform(0, 1, (count, 2)) * (w, h)
    axes, angles = rng.uniform(*BLOB_AXES, (count, 2)), rng.uniform(0, 180, count)
    holes = np.zeros((h, w), dtype=np.uint8)
    for (cx, cy), (ax, ay), angle in zip(centres, axes, angles):
        cv2.ellipse(holes, (round(cx), round(cy)), (round(ax), round(ay)), float(angle), 0, 360, 1, thickness=-1)
    return holes.astype(bool)


def edge_band(depth: np.ndarray) -> np.ndarray:
    """(H, W) bool: valid pixels more than ``EDGE_STEP`` behind the nearest valid one within ``EDGE_BAND`` px
    and that close to a step, a neighbour more than ``EDGE_STEP`` nearer (a steep surface has none)."""
    valid = depth > 0
    far = np.where(valid, depth, np.float32(np.inf)).astype(np.float32)

    def behind(side: int) -> np.ndarray:
        return valid & (depth - cv2.erode(far, np.ones((side, side), np.uint8)) > EDGE_STEP)
    side = 2 * EDGE_BAND + 1
    steps = cv2.dilate(behind(3).astype(np.uint8), np.ones((side, side), np.uint8)) > 0
    return behind(side) & steps


def cell_draws(h: int, w: int, p: float, rng: np.random.Generator) -> np.ndarray:
    """(h, w) bool: each cell of an ``EDGE_CELL`` px grid True with probability ``p``."""
    cells = rng.random((math.ceil(h / EDGE_CELL), math.ceil(w / EDGE_CELL))) < p
    return np.repeat(np.repeat(cells, EDGE_CELL, axis=0), EDGE_CELL, axis=1)[:h, :w]


def augment_rgb(rgb: np.ndarray, o: ImageAugment, key: Key) -> np.ndarray:
    """``rgb`` colour-jittered, its colour dropped (grey), blurred and noised (module docstring)."""
    if not (o.brightness or o.contrast or o.saturation or o.hue or o.blur or o.rgb_noise or o.grey):
        return rgb
    out = rgb.astype(np.float32)
    if o.brightness or o.contrast or o.saturation or o.hue:
        out = colour_jitter(out, o, op_rng(key, "colour"))
    if o.grey and op_rng(key, "grey").random() < o.grey:
        out = cv2.cvtColor(cv2.cvtColor(out, cv2.COLOR_RGB2GRAY), cv2.COLOR_GRAY2RGB)
    if o.blur:
        sigma = op_rng(key, "blur").uniform(0, o.blur)
        if sigma > 0:
            out = cv2.GaussianBlur(out, (0, 0), sigma)
    if o.rgb_noise:
        rng = op_rng(key, "rgb_noise")
        out += rng.standard_normal(out.shape, dtype=np.float32) * np.float32(rng.uniform(0, o.rgb_noise))
    return np.clip(np.rint(out, out=out), 0, 255, out=out).astype(np.uint8)


def colour_jitter(rgb: np.ndarray, o: ImageAugment, rng: np.random.Generator) -> np.ndarray:
    """(H, W, 3) float32 0..255: brightness, contrast, saturation, hue (module docstring); the four
    factors are drawn together, so setting one range leaves the others' draws as they were."""
    u = rng.uniform(-1, 1, 4)
    b, c, s, hue = 1 + o.brightness * u[0], 1 + o.contrast * u[1], 1 + o.saturation * u[2], o.hue * u[3]
    out = rgb.copy()
    if o.brightness:
        np.clip(out * np.float32(b), 0, 255, out=out)
    if o.contrast:
        mean = np.float32(cv2.cvtColor(out, cv2.COLOR_RGB2GRAY).mean())
        np.clip((out - mean) * np.float32(c) + mean, 0, 255, out=out)
    if o.saturation:
        grey = cv2.cvtColor(cv2.cvtColor(out, cv2.COLOR_RGB2GRAY), cv2.COLOR_GRAY2RGB)
        np.clip(cv2.addWeighted(out, s, grey, 1 - s, 0), 0, 255, out=out)
    if o.hue:
        hsv = cv2.cvtColor(out * np.float32(1 / 255), cv2.COLOR_RGB2HSV)
        hsv[..., 0] = (hsv[..., 0] + np.float32(360 * hue)) % 360
        np.clip(cv2.cvtColor(hsv, cv2.COLOR_HSV2RGB) * np.float32(255), 0, 255, out=out)
    return out
