"""Training cost of the ``paper`` and ``cpu-small`` presets here, and the data loader's alone.

    python -m benchmarks.train [--images 60] [--steps 8] [--paper-batch 4]

On synthetic 640x480 scenes (datagen/toy_scenes.py) it prints
(1) the loader alone: ``InstanceCrops`` + ``ImageGroupedSampler`` through a ``DataLoader`` in
this process (0 workers, so one core), at each preset's crop size, against what training takes;
(2) the cost of a training step (forward, backward, AdamW; channels-last, through
``lacnet.train.Trainer``, timed after two warm-up steps) in ms per crop, float32, with oneDNN free
and limited to AVX2 (``benchmarks.isa``: what an AVX2-only CPU runs), for ``cpu-small`` and for
``cpu-small`` in the shape of the paper's encoders (depth encoder the RGB backbone's, layer4 at
stride 1, 128 px crops: the shape ``cpu-small`` had before its narrow depth encoder), with the
ratio of the two; and the ``paper`` preset, whose batch of 32 takes minutes per step on a CPU,
at a smaller batch (``--paper-batch``; crops/s hardly depends on it on a CPU);
(3) with mixed precision (bf16 autocast where the CPU has native bf16 and oneDNN may use it,
``lacnet.training.amp_settings``; else float32 again) against float32, oneDNN free.
"""
from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

import torch
from torch.utils.data import DataLoader

from benchmarks.isa import WARM_UP, measured, table_head
from datagen.toy_scenes import write_synthetic
from lacnet.data import ImageGroupedSampler, InstanceCrops
from lacnet.presets import PRESETS
from lacnet.train import TrainConfig, Trainer
from lacnet.training import Ranks, amp_settings


def loader_rate(manifest: Path, size: int, batch: int) -> float:
    """Samples/s of one pass over the training crops (augmentation on, 0 workers)."""
    crops = InstanceCrops(manifest, "train", size=size, augment=True)
    sampler = ImageGroupedSampler(crops, batch_size=batch)
    start = time.perf_counter()
    count = sum(len(b["key"]) for b in DataLoader(crops, batch_size=batch, sampler=sampler))
    return count / (time.perf_counter() - start)


def step_seconds(manifest: Path, preset: str, batch: int, steps: int, out: Path, *, amp: bool,
                 **overrides) -> float:
    """Seconds per training step of ``preset`` (with ``overrides``) at global batch ``batch``."""
    config = TrainConfig.from_preset(preset, manifest=str(manifest), out=str(out / f"{preset}-{amp}-{len(overrides)}"),
                                     batch_size=batch, num_workers=0, device="cpu", amp=amp, **overrides)
    trainer = Trainer(config, Ranks.start("cpu"), resume=False)
    batches = iter(DataLoader(trainer.crops, batch_size=batch, sampler=trainer.sampler))
    loaded = [next(batches) for _ in range(steps + WARM_UP)]
    for b in loaded[:WARM_UP]:
        trainer.train_step(iter([b]))
    start = time.perf_counter()
    for b in loaded[WARM_UP:]:
        trainer.train_step(iter([b]))
    return (time.perf_counter() - start) / steps


# cpu-small in the shape of the paper's encoders, at the crop size it had with them
PAPER_SHAPE = {"depth_backbone": "same", "layer4_stride": 1, "size": 128}
PAPER_SHAPE_ROW = "cpu-small, paper's encoders at 128 px"


def child(args: argparse.Namespace) -> None:
    """Measure every row of (2) and (3) in this process and print them as one JSON line."""
    with tempfile.TemporaryDirectory() as tmp:
        manifest = write_synthetic(Path(tmp) / "data", images=args.images, height=480, width=640)
        small = PRESETS["cpu-small"].batch_size
        rows = {"cpu-small": (small, step_seconds(manifest, "cpu-small", small, args.steps, Path(tmp), amp=False)),
                PAPER_SHAPE_ROW: (small, step_seconds(manifest, "cpu-small", small, args.steps,
                                                                    Path(tmp), amp=False, **PAPER_SHAPE)),
                "paper": (args.paper_batch, step_seconds(manifest, "paper", args.paper_batch, 2, Path(tmp), amp=False))}
        mixed = step_seconds(manifest, "cpu-small", small, args.steps, Path(tmp), amp=True)
        dtype = amp_settings(torch.device("cpu"), True)[0]
    print(json.dumps({"ms_per_crop": {k: 1000 * sec / batch for k, (batch, sec) in rows.items()},
                      "amp_ms_per_crop": 1000 * mixed / small, "amp": str(dtype),
                      "isa": torch.backends.cpu.get_cpu_capability()}))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--images", type=int, default=60, help="synthetic 640x480 scenes")
    parser.add_argument("--steps", type=int, default=8, help="timed steps per row")
    parser.add_argument("--paper-batch", type=int, default=4, help="batch for the paper preset")
    parser.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    limits = measured("benchmarks.train", args, child, f"{args.images} synthetic 640x480 scenes")
    if limits is None:
        return
    print("\n" + table_head("float32, ms per crop", limits))
    for row in next(iter(limits.values()))["ms_per_crop"]:
        print(f"| {row} | " + " | ".join(f"{r['ms_per_crop'][row]:.0f}" for r in limits.values()) + " |")
    print("| paper's encoders / cpu-small | " + " | ".join(
        f"{r['ms_per_crop'][PAPER_SHAPE_ROW] / r['ms_per_crop']['cpu-small']:.2f}x"
        for r in limits.values()) + " |")
    free = limits["all"]
    print(f"\ncpu-small with amp ({free['amp']}): {free['amp_ms_per_crop']:.0f} ms per crop, "
          f"{free['ms_per_crop']['cpu-small'] / free['amp_ms_per_crop']:.2f}x float32's speed")
    with tempfile.TemporaryDirectory() as tmp:
        manifest = write_synthetic(Path(tmp) / "data", images=args.images, height=480, width=640)
        for name, preset in PRESETS.items():
            batch = args.paper_batch if name == "paper" else preset.batch_size
            loader = loader_rate(manifest, preset.size, batch)
            train_rate = 1000 / free["ms_per_crop"][name]
            print(f"{name:10s} loader alone {loader:7.1f} crops/s at {preset.size} px, "
                  f"{loader / train_rate:6.1f}x what float32 training takes (target >= 3)")


if __name__ == "__main__":
    main()
