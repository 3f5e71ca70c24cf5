"""The main job end to end: generate foam scenes, train LAC-Net, evaluate, replay grasps, report.

Output tree under ``out``::

    data/train/       generated training scenes (manifest.json + shards), seen object instances only
    data/heldout/     held-out scenes (another seed) for evaluation, each object a seen or an
                      unseen instance (meshes no training scene has) at random
    data/grasp/       held-out single-object scenes of the paper's classes, each object partly
                      buried by a foam mound (--foam-cover 0.3:0.7), for grasping
    run/              the LAC-Net training run (checkpoint.pt, metrics.jsonl)
    eval/<method>.json, grasp/<masks>.json    the reports of each stage
    segment/, eval/detected-*, grasp/target-*  the raw-frame chain (amodal.raw_frames)
    eval/lacnet-predictions/                  LAC-Net's held-out amodal masks (a dataset)
    browse/index.html                         the held-out scenes in the web browser, with them
    report.md, report.html, figures/*.png     the summary for people

Every stage keeps what an earlier, interrupted run of the same command finished (the generator
and trainer resume, finished reports are reused), so running the command again goes on. The
generator and the trainer each run in a process of their own, so the memory of one stage does
not stay with the next.
"""
from __future__ import annotations

import functools
import json
import logging
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Callable

from manifests import atomic

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class DemoPlan:
    """Sizes of every stage; ``FULL`` fits about 15 minutes on 2 cores, ``QUICK`` about 2."""

    train_scenes: int
    heldout_scenes: int
    views: int
    width: int
    height: int
    objects: tuple[int, int]
    foam_depth: tuple[float, float]
    steps: int
    size: int
    batch_size: int
    grasp_scenes: int
    val_images: int


FULL = DemoPlan(train_scenes=160, heldout_scenes=12, views=2, width=320, height=240, objects=(3, 8),
                foam_depth=(0.01, 0.05), steps=600, size=128, batch_size=16, grasp_scenes=40,
                val_images=24)
GRASP_COVER = (0.3, 0.7)  # buried share of each grasp scene's object, as in the README's grasp tables
GRASP_FOAM_DEPTH = (0.01, 0.03)
QUICK = DemoPlan(train_scenes=3, heldout_scenes=2, views=1, width=160, height=120, objects=(2, 3),
                 foam_depth=(0.01, 0.04), steps=4, size=64, batch_size=4, grasp_scenes=2, val_images=2)


def generate(out: Path, plan: DemoPlan, *, seed: int, scenes: int, single: bool = False,
             instances: str = "all") -> Path:
    """One generated dataset of the plan (resumes a killed run); returns its manifest. ``single``:
    one object per scene, partly buried by a foam mound (the paper's grasp set-up); ``instances``:
    the object-instance pool (``datagen.assets.POOLS``)."""
    from datagen.pipeline import GenerateConfig, run
    if (out / "manifest.json").exists():
        return out / "manifest.json"
    config = GenerateConfig(scenes=scenes, views=1 if single else plan.views, seed=seed,
                            width=plan.width, height=plan.height,
                            objects_per_scene=(1, 1) if single else plan.objects,
                            foam_depth=GRASP_FOAM_DEPTH if single else plan.foam_depth,
                            foam_cover=GRASP_COVER if single else None, classes=["paper"], val_fraction=0.0,
                            instances=instances)
    return in_stage_process(functools.partial(run, version=_version()), config, out)


def train(out: Path, manifest: Path, heldout: Path, plan: DemoPlan, *, seed: int = 0) -> Path:
    """Train LAC-Net with the ``cpu-small`` preset (resized by the plan) from initialisation and
    data order ``seed``; returns the checkpoint."""
    from lacnet.train import TrainConfig, read_log
    from lacnet.train import train as run_training
    checkpoint = out / "checkpoint.pt"
    config = TrainConfig.from_preset("cpu-small", manifest=str(manifest), out=str(out), steps=plan.steps,
                                     size=plan.size, batch_size=plan.batch_size,
                                     val_images=plan.val_images, seed=seed)
    config = replace(config, val_manifest=str(heldout), val_split=None,
                     val_every=max(1, plan.steps // 3), checkpoint_every=max(1, plan.steps // 6))
    steps_done = max((r["step"] for r in read_log(out / "metrics.jsonl", plan.steps)), default=0)
    if steps_done < plan.steps:
        in_stage_process(functools.partial(run_training, resume=checkpoint.exists()), config)
    return checkpoint


def in_stage_process(fn: Callable[..., Any], *args: Any) -> Any:
    """``fn(*args)`` in a fresh process set up as this one: what a stage holds (the generator's
    PyBullet worlds, the trainer's model and batches) is given back when it ends, so the next
    stage starts from a small process."""
    from amodal.cli import set_up_process
    from manifests.worker_pool import call_in_child
    setup = functools.partial(set_up_process, logging.getLogger().getEffectiveLevel())
    return call_in_child(fn, *args, initializer=setup)


def cached(path: Path, compute) -> dict:
    """The JSON report at ``path``, computed (and written atomically) when absent."""
    if path.exists():
        return json.loads(path.read_text())
    report = compute()
    atomic.write_json(path, report)
    return report


def evaluate_lacnet(heldout: Path, checkpoint: Path, predictions: Path) -> dict:
    """The evaluation report of the checkpoint on the held-out scenes, its predicted masks saved
    into ``predictions`` for the browser (redone from the start when a killed run left some)."""
    import shutil

    from amodal.predictors import resolve
    from evaluation.saved import evaluate_saving
    shutil.rmtree(predictions, ignore_errors=True)
    return evaluate_saving(heldout, resolve(str(checkpoint)), predictions, name=str(checkpoint))


def _version() -> str:
    from amodal.cli import package_version
    return package_version()


def run_demo(out: str | Path, *, quick: bool = False, seed: int = 0) -> Path:
    """Run every stage into ``out``; returns the path of ``report.md``."""
    from amodal.predictors import resolve
    from amodal.raw_frames import FULL_CHAIN, QUICK_CHAIN, run_chain, train_segmenter
    from amodal.report import write_report
    from browse import SiteConfig, build_site
    from evaluation import GROUND_TRUTH, evaluate
    from grasp import replay
    out = Path(out)
    plan = QUICK if quick else FULL
    chain_plan = QUICK_CHAIN if quick else FULL_CHAIN
    log.info("[1/6] generating foam scenes (%d train, %d held-out, %d single-object)",
             plan.train_scenes, plan.heldout_scenes, plan.grasp_scenes)
    train_m = generate(out / "data/train", plan, seed=seed, scenes=plan.train_scenes, instances="seen")
    heldout_m = generate(out / "data/heldout", plan, seed=seed + 1, scenes=plan.heldout_scenes, instances="mixed")
    grasp_m = generate(out / "data/grasp", plan, seed=seed + 2, scenes=plan.grasp_scenes, single=True,
                       instances="mixed")
    log.info("[2/6] training LAC-Net (cpu-small, %d steps at %dx%d)", plan.steps, plan.size, plan.size)
    checkpoint = train(out / "run", train_m, heldout_m, plan, seed=seed)
    log.info("[3/6] evaluating on the held-out scenes")
    methods = {"visible": "visible", "convex-hull": "convex-hull"}
    evals = {name: cached(out / f"eval/{name}.json",
                          lambda m=method: evaluate(heldout_m, resolve(m), name=m))
             for name, method in methods.items()}
    evals["lacnet"] = cached(out / "eval/lacnet.json",
                             lambda: evaluate_lacnet(heldout_m, checkpoint, out / "eval/lacnet-predictions"))
    log.info("[4/6] replaying grasps on single-object foam scenes")
    grasps = {name: cached(out / f"grasp/{name}.json",
                           lambda m=masks: replay(grasp_m, resolve(m), name=m))
              for name, masks in {"visible": "visible", "convex-hull": "convex-hull", "lacnet": str(checkpoint),
                                  GROUND_TRUTH: GROUND_TRUTH}.items()}
    log.info("[5/6] raw frames: training the segmenter, detected visible masks, text-target grasps")
    segmenter = train_segmenter(out / "segment", train_m, chain_plan, seed=seed)
    chain = run_chain(out, heldout=heldout_m, lacnet=checkpoint, segmenter=segmenter, plan=chain_plan)
    log.info("[6/6] writing the report and the browser of the held-out scenes")
    lacnet_report = out / "eval/lacnet.json" if "per_instance" in evals["lacnet"] else None
    site = build_site(SiteConfig(heldout_m, out / "browse", eval_report=lacnet_report,
                                 title="held-out scenes: LAC-Net (cpu-small)"))
    return write_report(out, plan=plan, quick=quick, heldout=heldout_m, checkpoint=checkpoint,
                        evals=evals, grasps=grasps, chain=chain, browser=site.index)
