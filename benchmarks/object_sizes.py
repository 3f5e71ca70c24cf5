"""How large the objects of datasets are in the world, to compare generated scenes with real frames.

An instance's size is the extent of its visible pixels back-projected through the image's depth
and intrinsics: the spread, 2nd to 98th percentile, of the points along their first principal axis
(metres; robust to a few stray depth pixels). Only instances of which at most ``--max-covered`` of
the amodal mask is hidden count (the visible part of a buried object says little of its size), and
only the first ``--images`` images of each dataset. Prints, per dataset, the count and the 10th,
50th and 90th percentiles and the largest, and the same for the square root of the share of the
image each instance covers (how large it looks).

    python -m benchmarks.object_sizes DATASET [DATASET ...] [--images 80] [--max-covered 0.2]
"""
from __future__ import annotations

import argparse

import numpy as np

import manifests
from amodal.grasp.points import back_project

MIN_POINTS = 30  # fewer valid pixels give no size


def extent(depth: np.ndarray, mask: np.ndarray, K: np.ndarray) -> float | None:
    """The extent in metres of the points of ``mask`` (module docstring); None with too few points."""
    ys, xs = np.nonzero(mask & (depth > 0))
    if len(xs) < MIN_POINTS:
        return None
    points = back_project(np.stack([xs, ys]), depth[ys, xs].astype(np.float64), K).T
    points -= points.mean(axis=0)
    along = points @ np.linalg.svd(points, full_matrices=False)[2][0]
    return float(np.percentile(along, 98) - np.percentile(along, 2))


def dataset_sizes(path: str, images: int, max_covered: float) -> tuple[np.ndarray, np.ndarray]:
    """(extents in metres, square roots of image shares) of the counted instances of the dataset at ``path``."""
    extents, shares = [], []
    with manifests.opened(path) as ds:
        for i in range(min(images, len(ds))):
            sample = ds[i]
            depth = np.nan_to_num(np.asarray(sample.depth, dtype=np.float32))
            for mask, covered in zip(sample.visible_masks, sample.occluded_rate):
                size = extent(depth, mask, np.asarray(sample.K)) if covered <= max_covered else None
                if size is not None:
                    extents.append(size)
                    shares.append(np.sqrt(mask.sum() / mask.size))
    return np.array(extents), np.array(shares)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("datasets", nargs="+", metavar="DATASET", help="manifests or dataset folders")
    parser.add_argument("--images", type=int, default=80, help="images read from each dataset (default 80)")
    parser.add_argument("--max-covered", type=float, default=0.2,
                        help="largest hidden share of an instance's amodal mask that still counts (default 0.2)")
    args = parser.parse_args()
    print("| dataset | instances | extent (m): p10 / p50 / p90 / largest | sqrt of image share: p50 / p90 |")
    print("|---|---|---|---|")
    for path in args.datasets:
        extents, shares = dataset_sizes(path, args.images, args.max_covered)
        if not len(extents):
            print(f"| {path} | 0 | - | - |")
            continue
        size = " / ".join(f"{v:.3f}" for v in np.percentile(extents, [10, 50, 90, 100]))
        share = " / ".join(f"{v:.3f}" for v in np.percentile(shares, [50, 90]))
        print(f"| {path} | {len(extents)} | {size} | {share} |")


if __name__ == "__main__":
    main()
