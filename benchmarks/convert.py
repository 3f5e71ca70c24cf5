"""Converter throughput against the floor: ``python -m benchmarks.convert [--images 200]`` from the root.

For UOAIS-Sim and OSD-amodal fixtures (generated, 640x480, 20 instances per image), prints
images/s of: the floor (only read the files and decode them: PNG decode + RLE decode, in this
process), the conversion with 1 and 2 workers (``amodal convert``'s job, shards written), and a
per-image breakdown of one worker's CPU time (strict reading + checks + Sample, shard writing, and
within the latter RGB encoding at the shard codec's Zstd level against level 3, the comparison
that chose level 1: after the left-delta predictor it is both smaller and faster, docs/FORMAT.md).
Targets: conversion <= 1.3x the floor with 1 worker, >= 1.7x speed-up with 2 (docs/FORMAT.md, last
section, gives the figures and why the first is not met).
"""
from __future__ import annotations

import argparse
import functools
import os
import resource
import tempfile
import time
from pathlib import Path

import cv2
import h5py
import numpy as np
from pycocotools import mask as mask_utils

from amodal.testing import source_trees
from converters import CONVERTERS, make_job, osd_amodal, uoais_sim
from manifests import codecs, jobs
from manifests.shard import RGB_LEVEL
from manifests.writer import ShardBuilder

SIZE = (640, 480)
INSTANCES = 20
PREVIOUS_RGB_LEVEL = 3  # the RGB level compared with RGB_LEVEL (1, smaller and faster after the predictor)


def _png(path: Path) -> np.ndarray:
    return cv2.imdecode(np.fromfile(path, np.uint8), cv2.IMREAD_UNCHANGED)


def floor_uoais(root: Path, tasks: list[dict]) -> None:
    """Read and decode what the UOAIS-Sim converter reads: colour, depth, two RLEs per instance."""
    for task in tasks:
        split_dir = root / task["split"]
        _png(split_dir / task["image"]["file_name"])
        _png(split_dir / task["image"]["depth_file_name"])
        rles = [{"size": a[k]["size"], "counts": a[k]["counts"].encode()} for a in task["anns"]
                for k in ("segmentation", "visible_mask")]
        mask_utils.decode(rles)


def floor_osd(root: Path, tasks: list[dict]) -> None:
    """Read and decode what the OSD converter reads: colour, depth, label map, amodal PNGs."""
    for task in tasks:
        name = task["name"]
        for folder in ("image_color", "disparity", "annotation"):
            _png(root / folder / f"{name}.png")
        for v in task["amodal"]:
            _png(root / "amodal_annotation" / f"{name}_{v}.png")


def cpu_seconds() -> float:
    """CPU seconds used so far by this process and its finished child processes (the workers)."""
    children = resource.getrusage(resource.RUSAGE_CHILDREN)
    return time.process_time() + children.ru_utime + children.ru_stime


def timed(fn, *args) -> tuple[object, float, float]:
    """(result, wall seconds, CPU seconds with workers) of ``fn(*args)``; CPU is steady on a busy machine."""
    cpu, start = cpu_seconds(), time.perf_counter()
    result = fn(*args)
    return result, time.perf_counter() - start, cpu_seconds() - cpu


def convert(out: Path, name: str, convert_fn, config, tasks: list[dict], workers: int) -> tuple[float, float]:
    """(wall, CPU) seconds of the whole job (tasks already listed) with ``workers`` processes, at the
    shard size of converter ``name``."""
    job = make_job(out, name=name, producer={"tool": "benchmark"}, tasks=tasks, convert=convert_fn, config=config,
                   shard_size=CONVERTERS.get(name).shard_size)
    return timed(functools.partial(jobs.run, job, workers=workers, show_progress=False))[1:]


def rgb_only(samples: list, level: int) -> None:
    """Store only the samples' RGB as the shards do (left delta + Zstd ``level``), in memory."""
    with h5py.File("rgb.h5", "w", driver="core", backing_store=False) as f:
        for i, s in enumerate(samples):
            f.create_dataset(str(i), data=codecs.delta_encode(s.rgb), chunks=s.rgb.shape, **codecs.zstd(level))


def breakdown(out: Path, convert_fn, config, tasks: list[dict]) -> dict[str, float]:
    """CPU seconds per image: producing Samples, writing them to a shard, RGB Zstd at the shards' and old level."""
    samples, _, produce = timed(lambda: [convert_fn(config, t) for t in tasks])
    builder = ShardBuilder(out, 0)
    write = timed(lambda: [builder.add(s) for s in samples])[2]
    builder.abort()
    rgb = {level: timed(rgb_only, samples, level)[2] for level in (RGB_LEVEL, PREVIOUS_RGB_LEVEL)}
    n = len(samples)
    return {"produce": produce / n, "write": write / n, f"rgb zstd{RGB_LEVEL} (shards)": rgb[RGB_LEVEL] / n,
            f"rgb zstd{PREVIOUS_RGB_LEVEL} (before)": rgb[PREVIOUS_RGB_LEVEL] / n}


def report(label: str, n: int, floor: tuple, one: tuple, two: tuple, parts: dict[str, float]) -> None:
    """Print the figures; ``floor``, ``one``, ``two``: (wall, CPU) seconds; ``parts``: CPU s/image."""
    print(f"{label}: {n} images {SIZE[0]}x{SIZE[1]}, {INSTANCES} instances each "
          f"(load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} CPUs)")
    print(f"  floor (read + PNG/RLE decode)  {n / floor[0]:6.1f} images/s   CPU {floor[1] / n * 1e3:6.1f} ms/image")
    print(f"  convert, 1 worker              {n / one[0]:6.1f} images/s   CPU {one[1] / n * 1e3:6.1f} ms/image   "
          f"{one[0] / floor[0]:.2f}x the floor by wall, {one[1] / floor[1]:.2f}x by CPU (target <= 1.3x)")
    print(f"  convert, 2 workers             {n / two[0]:6.1f} images/s   CPU {two[1] / n * 1e3:6.1f} ms/image   "
          f"speed-up {one[0] / two[0]:.2f}x by wall (target >= 1.7x; needs 2 idle CPUs)")
    print("  CPU per image, 1 worker: " + ", ".join(f"{k} {v * 1e3:.1f} ms" for k, v in parts.items()))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--images", type=int, default=200, help="images per fixture (default 200)")
    parser.add_argument("--sample", type=int, default=16, help="images in the per-image breakdown")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        uoais_root, osd_root = tmp / "UOAIS-Sim", tmp / "OSD"
        source_trees.write_uoais_sim(uoais_root, {"train": args.images}, SIZE, INSTANCES)
        half = args.images // 2
        source_trees.write_osd(osd_root, tuple(f"learn{i}" for i in range(half)) +
                                   tuple(f"test{i}" for i in range(args.images - half)), SIZE, INSTANCES)
        cases = [("UOAIS-Sim", "uoais-sim", uoais_sim, uoais_sim.UoaisSimConfig(str(uoais_root)), floor_uoais,
                  uoais_root),
                 ("OSD-amodal", "osd-amodal", osd_amodal, osd_amodal.OsdConfig(str(osd_root)), floor_osd, osd_root)]
        for label, name, module, config, floor_fn, root in cases:
            tasks, *listing = timed(module.build_tasks, config)
            floor = timed(floor_fn, root, tasks)[1:]
            one, two = [[a + b for a, b in zip(listing, convert(tmp / f"{label}-{workers}", name,
                                                                module.convert_image, config, tasks, workers))]
                        for workers in (1, 2)]
            parts = breakdown(tmp / f"{label}-b", module.convert_image, config, tasks[:args.sample])
            report(label, len(tasks), floor, one, two, {"listing": listing[1] / len(tasks), **parts})


if __name__ == "__main__":
    main()
