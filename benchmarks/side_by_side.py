"""The demo's two trainers one after the other with every core's threads, against side by side
with half the threads each (what ``amodal demo`` runs in its training stage).

    python -m benchmarks.side_by_side [--images 24] [--lacnet-steps 40]

On synthetic scenes at the demo's 320x240 (datagen/toy_scenes.py) it trains LAC-Net's
``cpu-small`` preset at the demo's crop size and batch and the segmenter's ``cpu-small`` preset,
the segmenter for as many steps per LAC-Net step as the demo gives it (2,060 to 600), each run in
a fresh process: (1) one after the other with ``shared_threads(1)`` threads, (2) both at once with
``shared_threads(2)`` each. It prints each training's seconds (timed in its process, set-up
included) and the two ways' totals, the sum against the longer, with their ratio: what the
demo's training stage gains by the second. Short runs weigh the set-up more than the demo does.
"""
from __future__ import annotations

import argparse
import functools
import json
import os
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from amodal.demo.plan import FULL, FULL_CHAIN, segmenter_steps
from amodal.runtime import in_background_process, shared_threads, with_threads
from datagen.toy_scenes import write_synthetic


def timed(fn: Callable[..., None], *args: Any, **kwargs: Any) -> float:
    """Seconds ``fn(*args, **kwargs)`` takes."""
    start = time.perf_counter()
    fn(*args, **kwargs)
    return time.perf_counter() - start


def train_lacnet(manifest: Path, out: Path, steps: int) -> None:
    """LAC-Net's ``cpu-small`` training as the demo sizes it, ``steps`` steps, no validation."""
    from lacnet.train import TrainConfig, train
    train(TrainConfig.from_preset("cpu-small", manifest=str(manifest), out=str(out), steps=steps, size=FULL.size,
                                  batch_size=FULL.batch_size, val_every=10 * steps, checkpoint_every=10 * steps))


def train_segmenter(manifest: Path, out: Path, steps: int) -> None:
    """The segmenter's ``cpu-small`` training, ``steps`` steps, no validation."""
    from amodal.segment.train import TrainConfig, train
    train(TrainConfig.from_preset("cpu-small", manifest=str(manifest), out=str(out), steps=steps, split=None,
                                  val_every=10 * steps, checkpoint_every=10 * steps))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--images", type=int, default=24, help="synthetic training scenes (default 24)")
    parser.add_argument("--lacnet-steps", type=int, default=40,
                        help="LAC-Net steps (default 40); the segmenter's in the demo's proportion")
    args = parser.parse_args()
    steps = {"lacnet": args.lacnet_steps,
             "segmenter": round(args.lacnet_steps * segmenter_steps(FULL_CHAIN) / FULL.steps)}
    print(f"{os.cpu_count()} cores, load average {os.getloadavg()[0]:.1f} (other jobs slow every figure); "
          f"{args.images} synthetic {FULL.width}x{FULL.height} scenes; steps {steps}")
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        manifest = write_synthetic(root / "data", images=args.images, height=FULL.height, width=FULL.width)
        trainers = {"lacnet": train_lacnet, "segmenter": train_segmenter}

        def started(name: str, mode: str, threads: int):
            job = functools.partial(trainers[name], manifest, root / f"{mode}-{name}", steps[name])
            return in_background_process(functools.partial(with_threads, threads, timed, job))

        seconds: dict[str, dict[str, float]] = {"one after the other": {}, "side by side": {}}
        for name in trainers:
            with started(name, "alone", shared_threads(1)) as run:
                seconds["one after the other"][name] = run.result()
        runs = {name: started(name, "beside", shared_threads(2)) for name in trainers}
        for name, run in runs.items():
            with run:
                seconds["side by side"][name] = run.result()
    one_after, beside = sum(seconds["one after the other"].values()), max(seconds["side by side"].values())
    print(f"| training | steps | s one after the other ({shared_threads(1)} threads) | s side by side "
          f"({shared_threads(2)} each) |\n|---|---|---|---|")
    for name in trainers:
        print(f"| {name} | {steps[name]} | {seconds['one after the other'][name]:.1f} | "
              f"{seconds['side by side'][name]:.1f} |")
    print(f"both: one after the other {one_after:.1f} s, side by side {beside:.1f} s: {one_after / beside:.2f}x")
    print(json.dumps({"steps": steps, "seconds": seconds, "one_after": one_after, "side_by_side": beside}))


if __name__ == "__main__":
    main()
