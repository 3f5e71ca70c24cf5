"""The demo's stages that make data and models: the generated datasets, LAC-Net's training and
its held-out evaluation. The generator and the trainer each run in a process of their own
(``amodal.runtime.in_stage_process``), so the memory of one stage does not stay with the next;
the generator's shards run :func:`stage_workers` at a time (its output does not depend on how many)."""
from __future__ import annotations

import functools
import os
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING

from amodal.demo.job import watch_training
from amodal.demo.plan import GRASP_COVER, GRASP_FOAM_DEPTH, DemoPlan, TimeEstimate
from amodal.runtime import in_stage_process, package_version, with_threads

if TYPE_CHECKING:
    from amodal.evaluation import Predictor


def generate(out: Path, plan: DemoPlan, *, seed: int, scenes: int, single: bool = False,
             instances: str = "all", classes: tuple[str, ...] = ("paper",)) -> Path:
    """One generated dataset of the plan (resumes a killed run); returns its manifest. ``single``:
    one object per scene, partly buried by a foam mound (the paper's grasp set-up); ``instances``:
    the object-instance pool (``datagen.assets.POOLS``); ``classes`` as ``amodal generate
    --classes`` takes them (the 14 paper classes by default). A folder that holds another
    generation job is an InputError (``manifests.jobs``), as for ``amodal generate``."""
    from datagen.config import GenerateConfig
    from datagen.pipeline import run
    config = GenerateConfig(scenes=scenes, views=1 if single else plan.views, seed=seed,
                            width=plan.width, height=plan.height,
                            objects_per_scene=(1, 1) if single else plan.objects,
                            foam_depth=GRASP_FOAM_DEPTH if single else plan.foam_depth,
                            foam_cover=GRASP_COVER if single else None, classes=list(classes), val_fraction=0.0,
                            instances=instances, depth_noise="d435", object_size=plan.object_size)
    return in_stage_process(functools.partial(run, workers=stage_workers(), version=package_version()), config, out)


def stage_workers() -> int:
    """Processes for the stages that split into independent jobs: two, or one on a one-core
    machine (the demo is sized for two cores)."""
    return min(2, os.cpu_count() or 1)


def scene_data(out: Path, plan: DemoPlan, *, seed: int) -> tuple[Path, Path]:
    """The plan's training scenes (seed ``seed``, seen object instances only) and held-out
    scenes (seed + 1, seen and unseen instances) under ``out``; their manifests, made once."""
    return (generate(out / "train", plan, seed=seed, scenes=plan.train_scenes, instances="seen"),
            generate(out / "heldout", plan, seed=seed + 1, scenes=plan.heldout_scenes, instances="mixed"))


def train(out: Path, manifest: Path, heldout: Path, plan: DemoPlan, estimate: TimeEstimate, *,
          seed: int = 0, threads: int) -> Path:
    """Train LAC-Net with the ``cpu-small`` preset (resized by the plan) from initialisation and
    data order ``seed`` with ``threads`` torch threads, logging the whole demo's time left from
    ``estimate``; returns the checkpoint."""
    from amodal.evaluation.validation import instance_validation
    from lacnet.train import TrainConfig
    from lacnet.train import train as run_training
    from lacnet.training import logged_steps
    checkpoint = out / "checkpoint.pt"
    config = TrainConfig.from_preset("cpu-small", manifest=str(manifest), out=str(out), steps=plan.steps,
                                     size=plan.size, batch_size=plan.batch_size,
                                     val_images=plan.val_images, seed=seed)
    config = replace(config, val_manifest=str(heldout), val_split=None,
                     val_every=max(1, plan.steps // 3), checkpoint_every=max(1, plan.steps // 6))
    steps_done = logged_steps(out / "metrics.jsonl", plan.steps)
    if steps_done < plan.steps:
        watch = watch_training(out / "metrics.jsonl", steps=plan.steps, batch_size=plan.batch_size,
                               rest=estimate.later)
        try:
            in_stage_process(functools.partial(with_threads, threads, functools.partial(
                run_training, resume=checkpoint.exists(), validate=instance_validation(config))), config)
        finally:
            watch.set()
    return checkpoint


def evaluate_lacnet(heldout: Path, predictor: Predictor, checkpoint: Path, predictions: Path) -> dict:
    """The evaluation report of ``predictor`` (``checkpoint``'s) on the held-out scenes, its
    predicted masks saved into ``predictions`` for the browser (redone from the start when a killed
    run left some)."""
    import shutil

    from amodal.evaluation.saved import evaluate_saving
    shutil.rmtree(predictions, ignore_errors=True)
    return evaluate_saving(heldout, predictor, predictions, name=str(checkpoint))


def baseline_evals(out: Path, heldout: Path) -> dict[str, dict]:
    """``{baseline: report}``: every honest baseline's evaluation on the held-out scenes, each kept
    as ``out/eval/<baseline>.json`` and reused while it records the same inputs."""
    from amodal.evaluation import evaluate
    from amodal.evaluation.baselines import honest_baselines
    from amodal.evaluation.reuse import cached, made_from
    from amodal.predictors import resolve
    inputs = made_from(heldout)
    return {name: cached(out / f"eval/{name}.json", resolve(name), inputs,
                         lambda p, m=name: evaluate(heldout, p, name=m))
            for name in honest_baselines()}
