"""Pictures of samples for people: overlays of masks on RGB, colour-mapped depth, panels.

Uses OpenCV, imported when a picture is drawn (the format itself needs only numpy, h5py and
pycocotools).
"""
from __future__ import annotations

import os

import numpy as np

from manifests import atomic
from manifests.sample import Sample


def palette(n: int) -> np.ndarray:
    """(n, 3) uint8 distinct RGB colours (golden-angle hues, fixed for a given n; none for n = 0)."""
    import cv2
    if n == 0:
        return np.zeros((0, 3), np.uint8)
    hues = (np.arange(n) * 137.508 % 360 / 2).astype(np.uint8)
    hsv = np.stack([hues, np.full(n, 200, np.uint8), np.full(n, 255, np.uint8)], axis=1)
    return cv2.cvtColor(hsv[None], cv2.COLOR_HSV2RGB)[0]


def depth_range(depth: np.ndarray) -> tuple[float, float] | None:
    """The 2nd and 98th percentiles (metres) of the valid depth that :func:`depth_image` maps to
    its colours (near red, far blue); None when no pixel is valid."""
    valid = depth > 0
    if not valid.any():
        return None
    lo, hi = np.percentile(depth[valid], [2, 98])
    return float(lo), float(hi)


def depth_image(depth: np.ndarray, span: tuple[float, float] | None = None) -> np.ndarray:
    """(H, W, 3) uint8 RGB colour map of metric depth over ``span`` (default its
    :func:`depth_range`); invalid black."""
    import cv2
    valid = depth > 0
    if not valid.any():
        return np.zeros(depth.shape + (3,), np.uint8)
    lo, hi = span or depth_range(depth)
    scaled = np.clip((depth - lo) / max(hi - lo, 1e-6), 0, 1)
    rgb = cv2.applyColorMap((255 * (1 - scaled)).astype(np.uint8), cv2.COLORMAP_TURBO)[:, :, ::-1]
    return np.where(valid[..., None], rgb, 0).astype(np.uint8)


def overlay(rgb: np.ndarray, masks: np.ndarray, labels: list[str] | None = None,
            alpha: float = 0.5) -> np.ndarray:
    """RGB with each (N, H, W) mask tinted in its colour and outlined; ``labels`` drawn at centroids."""
    import cv2
    out = rgb.astype(np.float32)
    colours = palette(len(masks))
    for mask, colour in zip(masks, colours):
        out[mask] = (1 - alpha) * out[mask] + alpha * colour
    out = out.astype(np.uint8)
    for k, (mask, colour) in enumerate(zip(masks, colours)):
        contours, _ = cv2.findContours(mask.astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
        cv2.drawContours(out, contours, -1, tuple(int(c) for c in colour), 1)
        if labels is not None and mask.any():
            ys, xs = np.nonzero(mask)
            org = (int(xs.mean()) - 6, int(ys.mean()) + 4)
            cv2.putText(out, labels[k], org, cv2.FONT_HERSHEY_SIMPLEX, 0.4, (0, 0, 0), 3, cv2.LINE_AA)
            cv2.putText(out, labels[k], org, cv2.FONT_HERSHEY_SIMPLEX, 0.4, (255, 255, 255), 1, cv2.LINE_AA)
    return out


def titled(image: np.ndarray, title: str) -> np.ndarray:
    """``image`` with a black title bar above it."""
    import cv2
    bar = np.zeros((22, image.shape[1], 3), np.uint8)
    cv2.putText(bar, title, (6, 16), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (255, 255, 255), 1, cv2.LINE_AA)
    return np.concatenate([bar, image], axis=0)


def panel(sample: Sample) -> np.ndarray:
    """RGB | depth | visible overlay | amodal overlay, side by side, instance ids drawn."""
    ids = [str(i) for i in sample.instance_ids]
    tiles = [titled(sample.rgb, f"RGB {sample.key or ''}"),
             titled(depth_image(sample.depth), "depth"),
             titled(overlay(sample.rgb, sample.visible_masks, ids), "visible"),
             titled(overlay(sample.rgb, sample.amodal_masks, ids), "amodal")]
    return np.concatenate(tiles, axis=1)


def write_png(path: str | os.PathLike, rgb: np.ndarray) -> None:
    """Write an RGB uint8 image as PNG, atomically."""
    import cv2
    ok, data = cv2.imencode(".png", np.ascontiguousarray(rgb[:, :, ::-1]))
    if not ok:
        raise ValueError(f"{path}: PNG encoding failed")
    atomic.write_bytes(path, data.tobytes())
