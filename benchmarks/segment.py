"""Segmenter cost: training ms per image and inference ms per 640x480 frame, per preset.

    python -m benchmarks.segment [--images 8] [--steps 10] [--frames 4] [--cpu-resnet50]

On synthetic 640x480 scenes (datagen/toy_scenes.py) it prints, for each preset practical on
the device, (1) the cost of ``amodal.segment.train.Trainer`` steps (forward, backward, AdamW; float32)
per training image, timed after two warm-up steps with the batches already loaded, at the
preset's batch size (resnet50-fpn on the CPU: ``--resnet50-batch``), and (2) inference ms per
frame of ``amodal.segment.predict.Segmenter`` (the model resizes each frame to the preset's
``min_size`` / ``max_size`` and pastes masks back at 640x480). On the CPU, ``cpu-small`` runs
with oneDNN free and limited to AVX2 (``benchmarks.isa``: what an AVX2-only CPU runs), beside
``cpu-small`` in a narrower shape (a ResNet-10 backbone at 144x192, which costs F@.75:
docs/EXPERIMENTS.md), with the ratio of the two; resnet50-fpn only with ``--cpu-resnet50``
(minutes per step); on CUDA, when available, both presets run. Beside other jobs on a 2-core
machine, compare with ``OMP_NUM_THREADS=1``: two OpenMP threads on busy cores are several times
slower than one.
"""
from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

import torch
from torch.utils.data import DataLoader

import manifests
from amodal.segment.data import collate
from amodal.segment.predict import Segmenter
from amodal.segment.presets import PRESETS
from amodal.segment.train import TrainConfig, Trainer
from benchmarks.isa import WARM_UP, measured, table_head
from datagen.toy_scenes import write_synthetic


def train_rate(manifest: Path, preset: str, batch: int, steps: int, out: Path, device: str,
               **overrides) -> tuple[float, Trainer]:
    """Images/s of ``steps`` training steps of ``preset`` (with ``overrides``), ``batch`` images a step."""
    config = TrainConfig.from_preset(preset, manifest=str(manifest),
                                     out=str(out / f"{preset}-{device}-{len(overrides)}"),
                                     batch_size=batch, num_workers=0, device=device, **overrides)
    trainer = Trainer(config, resume=False)
    loaded = list(DataLoader(trainer.data, batch_sampler=trainer.batches, collate_fn=collate))
    for i in range(WARM_UP):
        trainer.train_step(iter([loaded[i % len(loaded)]]))
    sync(device)
    start = time.perf_counter()
    for i in range(steps):
        trainer.train_step(iter([loaded[(i + WARM_UP) % len(loaded)]]))
    sync(device)
    return steps * batch / (time.perf_counter() - start), trainer


def inference_ms(trainer: Trainer, manifest: Path, frames: int, device: str) -> float:
    """Mean ms per frame of the trained model run as a Segmenter (threshold 0.5), after a warm-up."""
    segmenter = Segmenter(trainer.model, classes=trainer.data.classes, input=trainer.config.input, device=device)
    samples = [s for _, s in zip(range(frames + 1), iter_samples(manifest))]
    segmenter(samples[0])
    sync(device)
    start = time.perf_counter()
    for sample in samples[1:]:
        segmenter(sample)
    sync(device)
    return 1000 * (time.perf_counter() - start) / (len(samples) - 1)


def iter_samples(manifest: Path):
    ds = manifests.load(manifest)
    for i in range(len(ds)):
        yield ds[i]


def sync(device: str) -> None:
    if device == "cuda":
        torch.cuda.synchronize()


# cpu-small in a narrower shape (module docstring)
NARROW_SHAPE = {"backbone": "resnet10", "min_size": 144, "max_size": 192}


def costs(manifest: Path, name: str, batch: int, args: argparse.Namespace, out: Path, device: str,
          **overrides) -> tuple[float, float]:
    """(training ms per image, inference ms per frame) of preset ``name`` with ``overrides``."""
    rate, trainer = train_rate(manifest, name, batch, args.steps, out, device, **overrides)
    return 1000 / rate, inference_ms(trainer, manifest, args.frames, device)


def child(args: argparse.Namespace) -> None:
    """``cpu-small`` and its narrower shape on the CPU in this process, printed as one JSON line."""
    with tempfile.TemporaryDirectory() as tmp:
        manifest = write_synthetic(Path(tmp) / "data", images=args.images, height=480, width=640)
        batch = min(PRESETS["cpu-small"].batch_size, args.images)
        rows = {"cpu-small": costs(manifest, "cpu-small", batch, args, Path(tmp), "cpu"),
                "cpu-small, ResNet-10 at 144x192": costs(manifest, "cpu-small", batch, args, Path(tmp), "cpu",
                                                         **NARROW_SHAPE)}
    print(json.dumps({"rows": rows, "isa": torch.backends.cpu.get_cpu_capability()}))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--images", type=int, default=8, help="synthetic 640x480 scenes")
    parser.add_argument("--steps", type=int, default=10, help="timed training steps per preset")
    parser.add_argument("--frames", type=int, default=4, help="timed inference frames per preset")
    parser.add_argument("--resnet50-batch", type=int, default=2, help="resnet50-fpn's batch on the CPU")
    parser.add_argument("--cpu-resnet50", action="store_true", help="also time resnet50-fpn on the CPU")
    parser.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    limits = measured("benchmarks.segment", args, child, f"{args.images} synthetic 640x480 scenes")
    if limits is None:
        return
    print("\n" + table_head("float32 on the CPU", limits))
    for row in next(iter(limits.values()))["rows"]:
        print(f"| {row}: training ms per image / inference ms per frame | " + " | ".join(
            f"{r['rows'][row][0]:.0f} / {r['rows'][row][1]:.0f}" for r in limits.values()) + " |")
    print("| cpu-small / ResNet-10 at 144x192, training | " + " | ".join(
        f"{r['rows']['cpu-small'][0] / r['rows']['cpu-small, ResNet-10 at 144x192'][0]:.2f}x"
        for r in limits.values()) + " |")
    devices = ["cuda"] if torch.cuda.is_available() else []
    with tempfile.TemporaryDirectory() as tmp:
        manifest = write_synthetic(Path(tmp) / "data", images=args.images, height=480, width=640)
        for device in devices + (["cpu"] if args.cpu_resnet50 else []):
            for name, preset in PRESETS.items():
                if device == "cpu" and name != "resnet50-fpn":
                    continue
                batch = args.resnet50_batch if device == "cpu" else preset.batch_size
                train_ms, ms = costs(manifest, name, min(batch, args.images), args, Path(tmp), device)
                print(f"{device:4s} {name:12s} {preset.backbone} {preset.min_size}:{preset.max_size}px batch "
                      f"{batch:2d}: train {train_ms:6.0f} ms per image, inference {ms:7.1f} ms per 640x480 frame")


if __name__ == "__main__":
    main()
