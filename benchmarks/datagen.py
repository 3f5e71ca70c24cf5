"""Generator throughput: the fast method against the naive one, in the same process.

Scenes: 640x480, 15 objects, foam on (2-6 cm), 5 views per scene, set-up mixed. The fast method
places only the foam that can be seen or touched on a rendered height field and draws each amodal
mask in its object's window; the naive method (:mod:`benchmarks.naive_generate`) pours and
simulates every sphere of the same foam volume and draws each amodal mask over the full image.
The naive pour is stopped after ``--naive-limit`` seconds of wall time, so its figures are lower
bounds on its cost (and the speed-up a lower bound) when the pour did not finish.

Stage times are this process's CPU time (the machine is shared, so wall time is noisy); settle =
the foam's settling pass (foam placement 2, :mod:`datagen.settle`); sensor = the depth noise model
and the colour camera's effects (:mod:`datagen.rgb_effects`); write = encoding and writing
the shards through ``manifests.Writer``. The depth models (``--depth-noise realsense`` and
``d435``) are timed apart, on the fast method's exact depth images: CPU ms per image and the share
of pixels each leaves invalid.

The looks of real captures are timed against the generator's earlier settings, in the same run and
on the same scenes: "plain" is the support plane alone, plain-coloured objects with one material,
views at 55-90 degrees from 0.5-0.8 m, RGB as rendered and exact depth; "real-looking" is every
default on (a room around a finite table, textured objects with varied materials, views at 25-90
degrees from 0.45-1.3 m, random lights, RGB effects) with the D435 depth model, as the demo makes.

    python -m benchmarks.datagen [--scenes 4] [--naive-scenes 1] [--naive-limit 120] [--looks-scenes 4]
"""
from __future__ import annotations

import argparse
import functools
import logging
import tempfile
import time
from collections.abc import Callable, Iterator
from dataclasses import replace

import numpy as np

import manifests
from benchmarks.naive_generate import naive_samples
from datagen.config import GenerateConfig
from datagen.d435 import d435
from datagen.noise import realsense
from datagen.pipeline import Timer, scene_samples, tasks
from manifests.sample import Sample

STAGES = ("physics", "foam", "settle", "render", "masks", "sensor", "write")
DATASET_IMAGES = 50_000
CORES = 2
BUDGET_HOURS = 4.0


Produce = Callable[[dict, Timer], Iterator[tuple[Sample, str]]]


def measure(produce: Produce, scenes: list[dict], out_dir: str) -> tuple[Timer, int, float]:
    """Generate ``scenes`` with ``produce(task, timer)`` (a scene's ``(sample, split)`` pairs) and
    write them; returns the stage timer, image count and wall seconds."""
    timer = Timer(clock=time.process_time)
    images = 0
    start = time.perf_counter()
    with manifests.Writer(out_dir, name="bench", producer={"tool": "benchmarks/datagen.py"}) as writer:
        for task in scenes:
            pairs = list(produce(task, timer))
            with timer("write"):
                for sample, split in pairs:
                    writer.add(sample, split)
            images += len(pairs)
    return timer, images, time.perf_counter() - start


def report(name: str, timer: Timer, images: int, wall: float) -> float:
    """Print one method's figures; returns its CPU seconds per image."""
    cpu = sum(timer.seconds.get(s, 0.0) for s in STAGES)
    per_image = cpu / images
    print(f"{name}: {images} images, {images / cpu:.2f} images/s per core (CPU), {images / wall:.2f} images/s wall")
    print("  split: " + ", ".join(f"{s} {100 * timer.seconds.get(s, 0.0) / cpu:.1f}% "
                                  f"({1000 * timer.seconds.get(s, 0.0) / images:.0f} ms/img)" for s in STAGES))
    return per_image


def depth_models(dataset: str) -> None:
    """Print each depth model's CPU cost per image and invalid share on ``dataset``'s exact depth."""
    frames = [(s.depth, s.K, s.rgb) for s in manifests.load(f"{dataset}/manifest.json")]
    models = {"realsense": lambda depth, K, rgb, rng: realsense(depth, K, rng),
              "d435": lambda depth, K, rgb, rng: d435(depth, K, rng, rgb)}
    for name, model in models.items():
        rng, start = np.random.default_rng(0), time.process_time()
        invalid = [float((model(depth, K, rgb, rng) == 0).mean()) for depth, K, rgb in frames]
        per_image = (time.process_time() - start) / len(frames)
        print(f"depth model {name}: {1000 * per_image:.0f} ms/img (CPU), invalid {100 * np.mean(invalid):.1f} % "
              f"(range {100 * min(invalid):.1f}-{100 * max(invalid):.1f} %)")


def plain(config: GenerateConfig) -> GenerateConfig:
    """``config`` with the generator's earlier look: no room, plain hued objects, steep views, RGB as rendered."""
    return replace(config, room=False, object_textures=0.0, materials=False, rgb_effects=False,
                   elevation=(55.0, 90.0), distance=(0.5, 0.8), depth_noise="none", neutral_objects=0.0)


def looks(config: GenerateConfig, scenes: list[dict]) -> None:
    """Print the plain and the real-looking generator's figures on ``scenes`` and their ratio."""
    with tempfile.TemporaryDirectory() as tmp:
        before = report("plain", *measure(functools.partial(scene_samples, plain(config)), scenes, f"{tmp}/plain"))
        real = replace(config, depth_noise="d435")
        after = report("real-looking", *measure(functools.partial(scene_samples, real), scenes, f"{tmp}/real"))
    print(f"real-looking vs plain: {before / after:.2f}x the images per second (CPU)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenes", type=int, default=4, help="scenes for the fast method (default 4)")
    parser.add_argument("--naive-scenes", type=int, default=1, help="scenes for the naive method (default 1)")
    parser.add_argument("--naive-limit", type=float, default=120.0,
                        help="wall seconds after which the naive pour stops (default 120)")
    parser.add_argument("--looks-scenes", type=int, default=4,
                        help="scenes for the plain against real-looking comparison (default 4; 0 = skip it)")
    parser.add_argument("--seed", type=int, default=0, help="dataset seed (default 0)")
    args = parser.parse_args()
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    config = GenerateConfig(scenes=max(args.scenes, args.naive_scenes, args.looks_scenes), views=5, setup="mixed",
                            objects_per_scene=(15, 15), foam_depth=(0.02, 0.06), seed=args.seed)
    work = tasks(config)
    with tempfile.TemporaryDirectory() as tmp:
        fast = report("fast", *measure(functools.partial(scene_samples, config), work[:args.scenes], f"{tmp}/fast"))
        depth_models(f"{tmp}/fast")
        naive_method = functools.partial(naive_samples, config, wall_limit=args.naive_limit)
        naive = report("naive", *measure(naive_method, work[:args.naive_scenes], f"{tmp}/naive"))
    print(f"speed-up fast vs naive: {naive / fast:.1f}x (naive pour capped at {args.naive_limit:.0f} s: a lower bound)")
    if args.looks_scenes:
        looks(config, work[:args.looks_scenes])
    hours = DATASET_IMAGES * fast / CORES / 3600
    print(f"{DATASET_IMAGES} images on {CORES} cores: {hours:.2f} h at {fast:.3f} CPU s/image "
          f"({'fits' if hours <= BUDGET_HOURS else 'does not fit'} in {BUDGET_HOURS:.0f} h)")


if __name__ == "__main__":
    main()
