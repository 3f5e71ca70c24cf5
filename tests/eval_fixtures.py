"""Masks and tiny manifests for the metric and evaluation tests, all generated from shapes."""
from __future__ import annotations

from pathlib import Path

import numpy as np

import manifests


def rect(shape: tuple[int, int], rows: tuple[int, int], cols: tuple[int, int]) -> np.ndarray:
    """(H, W) bool mask of the rectangle rows[0]..rows[1], cols[0]..cols[1] (inclusive)."""
    mask = np.zeros(shape, dtype=bool)
    mask[rows[0]:rows[1] + 1, cols[0]:cols[1] + 1] = True
    return mask


def stack(*masks: np.ndarray, shape: tuple[int, int] = (20, 20)) -> np.ndarray:
    """(N, H, W) bool stack of the given masks (an empty (0, H, W) stack for none)."""
    return np.stack(masks) if masks else np.zeros((0,) + shape, dtype=bool)


def make_sample(visible: np.ndarray, amodal: np.ndarray, *, key: str,
                categories: list[str] | None = None, seed: int = 0) -> manifests.Sample:
    """A Sample with the given masks and random colour and depth."""
    rng = np.random.default_rng(seed)
    h, w = amodal.shape[1:]
    return manifests.Sample(rgb=rng.integers(0, 256, (h, w, 3), dtype=np.uint8),
                            depth=rng.uniform(0.5, 1.5, (h, w)).astype(np.float32),
                            visible_masks=visible, amodal_masks=amodal, categories=categories,
                            instance_ids=np.arange(1, len(amodal) + 1) * 10, key=key)


def hand_sample() -> manifests.Sample:
    """20x20 image: A (5x5 at rows/cols 5..9) is 60 % hidden behind B (5x5 at rows 5..9, cols 7..11).

    A's visible part is rows 5..9, cols 5..6 (10 px, occluded rate 0.6); B is fully visible.
    """
    a = rect((20, 20), (5, 9), (5, 9))
    b = rect((20, 20), (5, 9), (7, 11))
    return make_sample(stack(a & ~b, b), stack(a, b), key="hand", categories=["box", "can"])


def random_sample(seed: int, *, n: int = 5, h: int = 48, w: int = 64) -> manifests.Sample:
    """Random ellipses and rectangles stacked front to back: instance k hides those after it."""
    rng = np.random.default_rng(seed)
    yy, xx = np.mgrid[:h, :w]
    amodal = np.zeros((n, h, w), dtype=bool)
    for k in range(n):
        cy, cx = rng.uniform(0, h), rng.uniform(0, w)
        ry, rx = rng.uniform(4, h / 3), rng.uniform(4, w / 3)
        if k % 2:
            amodal[k] = (abs(yy - cy) <= ry) & (abs(xx - cx) <= rx)
        else:
            amodal[k] = ((yy - cy) / ry) ** 2 + ((xx - cx) / rx) ** 2 <= 1
    in_front = np.cumsum(amodal, axis=0) - amodal > 0
    return make_sample(amodal & ~in_front, amodal, key=f"img{seed:03d}", seed=seed,
                       categories=[("mug", "box")[k % 2] for k in range(n)])


def write_manifest(out_dir: Path, splits: dict[str, list[manifests.Sample]]) -> Path:
    """Write the samples of each split with manifests.Writer; returns manifest.json's path."""
    with manifests.Writer(out_dir, name="evaltest", producer={"tool": "tests", "seed": 0}) as writer:
        for split, samples in splits.items():
            for sample in samples:
                writer.add(sample, split=split)
    return Path(out_dir) / "manifest.json"
