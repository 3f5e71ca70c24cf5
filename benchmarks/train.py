"""Training throughput of the ``paper`` and ``cpu-small`` presets here, and the data loader's alone.

    python -m benchmarks.train [--images 24] [--steps 3] [--paper-batch 4]

On synthetic 640x480 scenes (tests/lacnet_fixtures.py) it prints samples/s of
(1) the loader alone: ``InstanceCrops`` + ``ImageGroupedSampler`` through a ``DataLoader`` in
this process (0 workers, so one core), at each preset's crop size, and
(2) training steps (forward, backward, AdamW; channels-last) through ``lacnet.train.Trainer``,
timed after one warm-up step, in float32 and with mixed precision (bf16 autocast where the CPU
has native bf16, ``lacnet.train.amp_settings``; else the two rows are both float32), with the
ratio of the two, and the ratio loader / step, which should be at least 3. The paper preset's
batch of 32 takes minutes per step on a CPU, so it is measured with a smaller batch
(``--paper-batch``); samples/s hardly depends on it on a CPU.
"""
from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

import torch
from torch.utils.data import DataLoader

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from lacnet_fixtures import write_synthetic  # noqa: E402

from lacnet.data import ImageGroupedSampler, InstanceCrops  # noqa: E402
from lacnet.presets import PRESETS  # noqa: E402
from lacnet.train import Ranks, TrainConfig, Trainer, amp_settings  # noqa: E402


def loader_rate(manifest: Path, size: int, batch: int) -> float:
    """Samples/s of one pass over the training crops (augmentation on, 0 workers)."""
    crops = InstanceCrops(manifest, "train", size=size, augment=True)
    sampler = ImageGroupedSampler(crops, batch_size=batch)
    start = time.perf_counter()
    count = sum(len(b["key"]) for b in DataLoader(crops, batch_size=batch, sampler=sampler))
    return count / (time.perf_counter() - start)


def step_rate(manifest: Path, preset: str, batch: int, steps: int, out: Path, *, amp: bool) -> float:
    """Samples/s of ``steps`` training steps of ``preset`` with global batch ``batch``."""
    config = TrainConfig.from_preset(preset, manifest=str(manifest), out=str(out / f"{preset}-{amp}"),
                                     batch_size=batch, num_workers=0, device="cpu", amp=amp)
    trainer = Trainer(config, Ranks.start("cpu"), resume=False)
    batches = iter(DataLoader(trainer.crops, batch_size=batch, sampler=trainer.sampler))
    loaded = [next(batches) for _ in range(steps + 1)]
    trainer.train_step(iter(loaded[:1]))
    start = time.perf_counter()
    for b in loaded[1:]:
        trainer.train_step(iter([b]))
    return steps * batch / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--images", type=int, default=24, help="synthetic 640x480 scenes")
    parser.add_argument("--steps", type=int, default=3, help="timed steps per preset")
    parser.add_argument("--paper-batch", type=int, default=4, help="batch for the paper preset")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        manifest = write_synthetic(Path(tmp) / "data", images=args.images, height=480, width=640)
        print(f"torch {torch.__version__}, {torch.get_num_threads()} threads, "
              f"{args.images} synthetic 640x480 scenes, load average {os.getloadavg()[0]:.1f} "
              "(other jobs on the machine slow every figure)")
        for name, preset in PRESETS.items():
            batch = args.paper_batch if name == "paper" else preset.batch_size
            loader = loader_rate(manifest, preset.size, batch)
            fp32 = step_rate(manifest, name, batch, args.steps, Path(tmp), amp=False)
            mixed = step_rate(manifest, name, batch, args.steps, Path(tmp), amp=True)
            dtype = amp_settings(torch.device("cpu"), True)[0] or torch.float32
            print(f"{name:10s} {preset.backbone} {preset.size}px batch {batch:2d}: "
                  f"train {fp32:7.2f} samples/s float32, {mixed:7.2f} with amp ({dtype}), "
                  f"{mixed / fp32:4.2f}x; loader alone {loader:7.1f} samples/s, "
                  f"loader / train {loader / max(fp32, mixed):6.1f}x (target >= 3)")


if __name__ == "__main__":
    main()
