"""Cost of one replayed grasp trial, with the foam near the grasp in the physics and without, against
simulating every foam sphere as a rigid body.

The replay rebuilds a generated single-object foam scene and simulates the arm's descent,
closure, lift and hold, with ``--foam-physics local`` (the default: the stored spheres near the
hand made rigid bodies as it comes near, the heap below a granular drag, :mod:`amodal.grasp.foam_contact`)
and ``off`` (no foam in the physics). The baseline is the same trial in the same scene with every
stored foam sphere a rigid body (``rebuild_world(..., foam_bodies=True)``) and PyBullet's default
contact settings: its cost per simulation step, measured over ``--steps`` steps, times the trial's
step count. And the trial again with its scene's foam taken from a :class:`~datagen.foam_store.FoamStore`
(as the next trial on the same scene does) against regenerating it. All run in this process, on
the same images.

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
from amodal.grasp.kinova import KinovaArm
from amodal.grasp.runner import ReplayConfig, replay_trial, select_trials
from datagen.assets import Library
from datagen.config import GenerateConfig
from datagen.foam_store import FoamStore
from datagen.pipeline import rebuild_world, run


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
        library, counter, store = Library(), StepCounter(), FoamStore(Path(tmp) / "foam")
        ours, local, local_cpu, bodies, naive, spheres, stored = [], [], [], [], [], [], []
        for i, k in select_trials(ds, "single", args.trials):
            sample = ds[i]
            cpu = time.process_time()
            record = replay_trial(sample, k, sample.amodal_masks[k], ReplayConfig(), library)
            local_cpu.append(time.process_time() - cpu)
            local.append(record["seconds"])
            bodies.append(record.get("foam", {}).get("bodies", 0))
            replay_trial(sample, k, sample.amodal_masks[k], ReplayConfig(), library, foam_store=store)  # keeps it
            stored.append(replay_trial(sample, k, sample.amodal_masks[k], ReplayConfig(), library,
                                       foam_store=store)["seconds"])
            start = time.perf_counter()
            replay_trial(sample, k, sample.amodal_masks[k], ReplayConfig(foam_physics="off"), library, counter)
            ours.append(time.perf_counter() - start)
            per_step, count = naive_step_seconds(sample, library, args.steps)
            naive.append(per_step * counter.steps)
            spheres.append(count)
    print(f"trials: {len(ours)}, foam spheres per scene: {int(np.mean(spheres))} (mean), "
          f"simulation steps per trial: {counter.steps} (last)")
    print(f"replay, foam physics local:     {np.mean(local):8.2f} s/trial (max {np.max(local):.2f}; "
          f"{np.mean(local_cpu):.2f} CPU s/trial; {np.mean(bodies):.0f} spheres made bodies, mean)")
    print(f"replay, local, foam from store: {np.mean(stored):8.2f} s/trial "
          f"({np.mean(local) / np.mean(stored):.2f}x faster than regenerating it)")
    print(f"replay, foam physics off:       {np.mean(ours):8.2f} s/trial")
    print(f"baseline (every sphere a body): {np.mean(naive):8.2f} s/trial (extrapolated from {args.steps} steps)")
    print(f"speed-up of local over the baseline: {np.mean(naive) / np.mean(local):.0f}x")


if __name__ == "__main__":
    main()
