"""Cost of one replayed grasp trial, against simulating every foam sphere as a rigid body.

The replay rebuilds a generated single-object foam scene without foam bodies (light foam does
not hold the hand or the object back, and the stored top layers would fall into the unstored
bulk) and simulates the arm's descent, closure, lift and hold. The baseline is the same trial
in the same scene with every stored foam sphere a rigid body (``rebuild_world(...,
foam_bodies=True)``): its cost per simulation step, measured over ``--steps`` steps, times the
trial's step count. Both run in this process, on the same images.

    python -m benchmarks.grasp [--manifest M] [--trials 6] [--steps 24]

Without ``--manifest`` it first generates ``--trials`` one-object scenes with 3-5 cm of foam.
"""
from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np
import pybullet as pb

import manifests
from datagen.assets import Library
from datagen.pipeline import GenerateConfig, rebuild_world, run
from lacnet.grasp.kinova import KinovaArm
from lacnet.grasp.replay import ReplayConfig, replay_trial, select_trials


class StepCounter:
    """An observer for ``run_trial`` that counts simulation steps."""

    def __init__(self) -> None:
        self.steps = 0

    def attach(self, client: int, caption: str) -> None:
        self.steps = 0

    def __call__(self) -> None:
        self.steps += 1


def naive_step_seconds(sample: manifests.Sample, library: Library, steps: int) -> tuple[float, int]:
    """Seconds per simulation step with every foam sphere a body, and how many spheres."""
    client = pb.connect(pb.DIRECT)
    try:
        _, world = rebuild_world(sample.meta, client, library, foam=True, foam_bodies=True)
        KinovaArm(client, library.cache_dir)
        start = time.perf_counter()
        for _ in range(steps):
            pb.stepSimulation(physicsClientId=client)
        return (time.perf_counter() - start) / steps, len(world.foam_spheres)
    finally:
        pb.disconnect(client)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--manifest", default=None, help="generated single-object scenes (default: make some)")
    parser.add_argument("--trials", type=int, default=6, help="trials to time (default 6)")
    parser.add_argument("--steps", type=int, default=24, help="baseline steps to time per scene (default 24)")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        manifest = args.manifest
        if manifest is None:
            manifest = run(GenerateConfig(scenes=args.trials, views=1, objects_per_scene=(1, 1),
                                          foam_depth=(0.03, 0.05), seed=1), Path(tmp) / "scenes", workers=1)
        ds = manifests.load(manifest)
        config, library, counter = ReplayConfig(manifest=str(manifest)), Library(), StepCounter()
        ours, naive, spheres = [], [], []
        for i, k in select_trials(ds, "single", args.trials):
            sample = ds[i]
            start = time.perf_counter()
            replay_trial(sample, k, sample.amodal_masks[k], config, library, counter)
            ours.append(time.perf_counter() - start)
            per_step, count = naive_step_seconds(sample, library, args.steps)
            naive.append(per_step * counter.steps)
            spheres.append(count)
    print(f"trials: {len(ours)}, foam spheres per scene: {int(np.mean(spheres))} (mean), "
          f"simulation steps per trial: {counter.steps} (last)")
    print(f"replay (no foam bodies):        {np.mean(ours):8.2f} s/trial")
    print(f"baseline (every sphere a body): {np.mean(naive):8.2f} s/trial (extrapolated from {args.steps} steps)")
    print(f"speed-up: {np.mean(naive) / np.mean(ours):.0f}x")


if __name__ == "__main__":
    main()
