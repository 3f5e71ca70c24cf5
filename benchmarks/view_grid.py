"""A grid of generated views, optionally beside real frames at the same size, to judge by eye how
close the generator's images come to a real camera's.

Rows of ``--columns`` tiles, each ``--size`` pixels (RGB above its depth, the depth shaded on one
shared 0.3-2.0 m scale so near and far read the same in every tile): first the real frames of a
folder of ``<key>_rgb.png`` / ``<key>_depth.png`` files (``--real DIR``, depth in millimetres),
then the first images of each generated DATASET. Real frames are read in place and only drawn
into the picture that is written, so a picture that holds them carries their licence: the
documentation's copy is made without ``--real``.

    python -m benchmarks.view_grid DATASET [DATASET ...] --out grid.png [--real DIR] [--count 5]
"""
from __future__ import annotations

import argparse
from pathlib import Path

import cv2
import numpy as np

import manifests
from manifests import draw
from manifests.frame import read_image

DEPTH_SPAN = (0.3, 2.0)


def tile(rgb: np.ndarray, depth: np.ndarray, size: tuple[int, int], title: str) -> np.ndarray:
    """RGB over its shaded depth, each resized to ``size`` (width, height), with a title."""
    shaded = draw.depth_image(depth, DEPTH_SPAN)
    both = [cv2.resize(np.ascontiguousarray(image), size, interpolation=cv2.INTER_AREA) for image in (rgb, shaded)]
    return draw.titled(np.concatenate(both, axis=0), title)


def real_tiles(folder: Path, size: tuple[int, int], count: int) -> list[np.ndarray]:
    """Tiles of the first ``count`` real frames of ``folder`` (sorted by key)."""
    out = []
    for rgb_path in sorted(folder.glob("*_rgb.png"))[:count]:
        key = rgb_path.name.removesuffix("_rgb.png")
        rgb = cv2.cvtColor(read_image(rgb_path, what="colour", flags=cv2.IMREAD_COLOR), cv2.COLOR_BGR2RGB)
        depth = read_image(folder / f"{key}_depth.png", what="depth", flags=cv2.IMREAD_UNCHANGED) / 1000.0
        out.append(tile(rgb, depth.astype(np.float32), size, f"real {key}"))
    return out


def generated_tiles(dataset: str, size: tuple[int, int], count: int) -> list[np.ndarray]:
    """Tiles of the first ``count`` images of ``dataset``."""
    images = manifests.load(dataset)
    return [tile(images[i].rgb, images[i].depth, size, f"{Path(dataset).name} {images[i].key}")
            for i in range(min(count, len(images)))]


def grid(tiles: list[np.ndarray], columns: int) -> np.ndarray:
    """``tiles`` (all one shape) in rows of ``columns``, the last row padded with black."""
    blank = np.zeros_like(tiles[0])
    rows = [tiles[i:i + columns] + [blank] * (columns - len(tiles[i:i + columns]))
            for i in range(0, len(tiles), columns)]
    return np.concatenate([np.concatenate(row, axis=1) for row in rows], axis=0)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("datasets", nargs="+", metavar="DATASET", help="generated datasets (folder or manifest)")
    parser.add_argument("--out", required=True, help="PNG to write")
    parser.add_argument("--real", default=None, metavar="DIR", help="folder of real <key>_rgb.png/<key>_depth.png")
    parser.add_argument("--count", type=int, default=5, help="images per dataset (and real frames; default 5)")
    parser.add_argument("--columns", type=int, default=5, help="tiles per row (default 5)")
    parser.add_argument("--size", default="256x192", help="tile size WxH (default 256x192)")
    args = parser.parse_args()
    size = tuple(int(v) for v in args.size.split("x"))
    tiles = real_tiles(Path(args.real), size, args.count) if args.real else []
    for dataset in args.datasets:
        tiles += generated_tiles(dataset, size, args.count)
    draw.write_png(args.out, grid(tiles, args.columns))
    print(f"wrote {args.out}: {len(tiles)} tiles")


if __name__ == "__main__":
    main()
