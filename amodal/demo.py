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
and trainer resume, finished reports are reused while they record the same predictor), so
running the command again goes on. The generator and the trainer each run in a process of their
own, so the memory of one stage does not stay with the next; the generator's shards and the grasp
replays of the masks sources run :func:`stage_workers` at a time (their output does not depend on
how many).
"""
from __future__ import annotations

import functools
import json
import logging
import os
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable

from amodal.demo_job import StageClock, claim, job_record, watch_training
from manifests import atomic

if TYPE_CHECKING:
    from evaluation import Predictor
    from grasp import ReplayConfig

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class DemoPlan:
    """Sizes of every stage, and what the demo's time estimate starts from: the stages after
    training took ``later_minutes`` on a host that trained LAC-Net at ``reference_rate`` crops/s
    (README, "The demo's time", has the measured minutes of every stage)."""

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
    later_minutes: float
    reference_rate: float


# 48 held-out scenes (about 480 instances, 370 of them occluded): with the 12 used before, the
# bootstrap standard error of LAC-Net's mIoU-occ lead over the convex hull was about 2.4 points
# per seed, as large as the lead's spread over seeds, so the seeds' sd measured the held-out
# set's size more than the model. Validation during training still uses the first 24 images.
FULL = DemoPlan(train_scenes=160, heldout_scenes=48, views=2, width=320, height=240, objects=(3, 8),
                foam_depth=(0.01, 0.05), steps=600, size=96, batch_size=16, grasp_scenes=40,
                val_images=24, later_minutes=8.0, reference_rate=16.0)
GRASP_COVER = (0.3, 0.7)  # buried share of each grasp scene's object, as in the README's grasp tables
GRASP_FOAM_DEPTH = (0.01, 0.03)
QUICK = DemoPlan(train_scenes=3, heldout_scenes=2, views=1, width=160, height=120, objects=(2, 3),
                 foam_depth=(0.01, 0.04), steps=4, size=64, batch_size=4, grasp_scenes=2, val_images=2,
                 later_minutes=1.0, reference_rate=20.0)


def generate(out: Path, plan: DemoPlan, *, seed: int, scenes: int, single: bool = False,
             instances: str = "all") -> Path:
    """One generated dataset of the plan (resumes a killed run); returns its manifest. ``single``:
    one object per scene, partly buried by a foam mound (the paper's grasp set-up); ``instances``:
    the object-instance pool (``datagen.assets.POOLS``). A folder that holds another generation
    job is an InputError (``manifests.jobs``), as for ``amodal generate``."""
    from datagen.pipeline import GenerateConfig, run
    config = GenerateConfig(scenes=scenes, views=1 if single else plan.views, seed=seed,
                            width=plan.width, height=plan.height,
                            objects_per_scene=(1, 1) if single else plan.objects,
                            foam_depth=GRASP_FOAM_DEPTH if single else plan.foam_depth,
                            foam_cover=GRASP_COVER if single else None, classes=["paper"], val_fraction=0.0,
                            instances=instances)
    return in_stage_process(functools.partial(run, workers=stage_workers(), version=_version()), config, out)


def stage_workers() -> int:
    """Processes for the stages that split into independent jobs: two, or one on a one-core
    machine (the demo is sized for two cores)."""
    return min(2, os.cpu_count() or 1)


def scene_data(out: Path, plan: DemoPlan, *, seed: int) -> tuple[Path, Path]:
    """The plan's training scenes (seed ``seed``, seen object instances only) and held-out
    scenes (seed + 1, seen and unseen instances) under ``out``; their manifests, made once."""
    return (generate(out / "train", plan, seed=seed, scenes=plan.train_scenes, instances="seen"),
            generate(out / "heldout", plan, seed=seed + 1, scenes=plan.heldout_scenes, instances="mixed"))


def train(out: Path, manifest: Path, heldout: Path, plan: DemoPlan, *, seed: int = 0) -> Path:
    """Train LAC-Net with the ``cpu-small`` preset (resized by the plan) from initialisation and
    data order ``seed``; returns the checkpoint."""
    from lacnet.train import TrainConfig, logged_steps
    from lacnet.train import train as run_training
    checkpoint = out / "checkpoint.pt"
    config = TrainConfig.from_preset("cpu-small", manifest=str(manifest), out=str(out), steps=plan.steps,
                                     size=plan.size, batch_size=plan.batch_size,
                                     val_images=plan.val_images, seed=seed)
    config = replace(config, val_manifest=str(heldout), val_split=None,
                     val_every=max(1, plan.steps // 3), checkpoint_every=max(1, plan.steps // 6))
    steps_done = logged_steps(out / "metrics.jsonl", plan.steps)
    if steps_done < plan.steps:
        watch = watch_training(out / "metrics.jsonl", steps=plan.steps, batch_size=plan.batch_size,
                               rest=functools.partial(later_minutes, plan))
        try:
            in_stage_process(functools.partial(run_training, resume=checkpoint.exists()), config)
        finally:
            watch.set()
    return checkpoint


def later_minutes(plan: DemoPlan, crops_per_s: float) -> float:
    """The minutes the stages after training are expected to take on a host that trains LAC-Net
    at ``crops_per_s``: the plan's reference minutes scaled by the reference host's rate."""
    return plan.later_minutes * plan.reference_rate / crops_per_s


def in_stage_process(fn: Callable[..., Any], *args: Any) -> Any:
    """``fn(*args)`` in a fresh process set up as this one: what a stage holds (the generator's
    PyBullet worlds, the trainer's model and batches) is given back when it ends, so the next
    stage starts from a small process."""
    from amodal.cli import set_up_process
    from manifests.worker_pool import call_in_child
    setup = functools.partial(set_up_process, logging.getLogger().getEffectiveLevel())
    return call_in_child(fn, *args, initializer=setup)


@dataclass(frozen=True)
class GraspJob:
    """One grasp replay of a stage: the masks source ``masks`` (a name or checkpoint that
    ``amodal.predictors.resolve`` knows, with the grasp commands' ``GRASP_FLIP_AVERAGE``) fed the
    visible source ``visible`` (a ``--visible`` spec; reported as ``visible_name``), with the
    replay settings ``config`` (None: defaults)."""

    masks: str
    config: ReplayConfig | None = None
    visible: str = "gt"
    visible_name: str | None = None

    def predictor(self) -> Predictor:
        """The predictor of ``masks`` as the grasp commands resolve it."""
        from amodal.predictors import GRASP_FLIP_AVERAGE, resolve
        return resolve(self.masks, flip_average=GRASP_FLIP_AVERAGE)

    def inputs(self, manifest: Path) -> dict:
        """What the job's report records of its inputs on ``manifest`` (:func:`made_from`)."""
        from evaluation import VISIBLE_GT
        return made_from(manifest, None if self.visible == VISIBLE_GT else self.visible)


def run_grasp_job(manifest: str, job: GraspJob) -> dict:
    """The grasp replay report of ``job`` on ``manifest``'s scenes."""
    from amodal.visible_sources import resolve_visible
    from grasp import replay
    return replay(manifest, job.predictor(), job.config, name=job.masks, visible=resolve_visible(job.visible),
                  visible_name=job.visible_name)


def replay_jobs(out: Path, manifest: Path, jobs: dict[str, GraspJob]) -> dict[str, dict]:
    """``{name: replay report}`` of each job on ``manifest``, the missing ones run
    :func:`stage_workers` at a time in processes of their own, each written to ``out/<name>.json``
    as it finishes."""
    from amodal.cli import set_up_process
    from manifests.worker_pool import run_unordered
    paths = {name: out / f"{name}.json" for name in jobs}
    reports = {name: current(paths[name], job.predictor(), job.inputs(manifest)) for name, job in jobs.items()}
    missing = [name for name, report in reports.items() if report is None]
    setup = functools.partial(set_up_process, logging.getLogger().getEffectiveLevel())
    calls = [(str(manifest), jobs[name]) for name in missing]
    for i, report in run_unordered(run_grasp_job, calls, workers=stage_workers(), calls_per_worker=1,
                                   initializer=setup):
        atomic.write_json(paths[missing[i]], report)
        reports[missing[i]] = report
    return reports


def made_from(manifest: Path, visible: str | Path | None = None) -> dict:
    """The settings a report made on ``manifest`` (fed the detections file ``visible``, if any)
    records of its inputs: their sha256."""
    from manifests.manifest import manifest_path
    from manifests.shard import sha256_file
    inputs = {"manifest_sha256": sha256_file(manifest_path(manifest))}
    if visible is not None:
        inputs["visible_sha256"] = sha256_file(Path(visible))
    return inputs


def current(path: Path, predictor: Predictor, inputs: dict) -> dict | None:
    """The report at ``path`` when it exists, records ``predictor`` (the same checkpoint and
    prediction options) and was made from ``inputs`` (:func:`made_from`), so a retrained or
    relabelled checkpoint, a regenerated manifest or new detections make it stale; None otherwise."""
    from evaluation.predictor import made_by
    if not path.exists():
        return None
    report = json.loads(path.read_text())
    settings = report.get("settings", {})
    fresh = made_by(report, predictor) and all(settings.get(k) == v for k, v in inputs.items())
    return report if fresh else None


def cached(path: Path, predictor: Predictor, inputs: dict, compute: Callable[[Predictor], dict]) -> dict:
    """The JSON report of ``predictor`` at ``path``: ``compute(predictor)``, written atomically,
    when absent or stale (:func:`current`)."""
    report = current(path, predictor, inputs)
    if report is None:
        report = compute(predictor)
        atomic.write_json(path, report)
    return report


def evaluate_lacnet(heldout: Path, predictor: Predictor, checkpoint: Path, predictions: Path) -> dict:
    """The evaluation report of ``predictor`` (``checkpoint``'s) on the held-out scenes, its
    predicted masks saved into ``predictions`` for the browser (redone from the start when a killed
    run left some)."""
    import shutil

    from evaluation.saved import evaluate_saving
    shutil.rmtree(predictions, ignore_errors=True)
    return evaluate_saving(heldout, predictor, predictions, name=str(checkpoint))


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
    out = Path(out)
    plan = QUICK if quick else FULL
    chain_plan = QUICK_CHAIN if quick else FULL_CHAIN
    out.mkdir(parents=True, exist_ok=True)
    claim(out, job_record(seed=seed, quick=quick, plan=plan, chain_plan=chain_plan, version=_version()))
    clock = StageClock(out)
    clock.stage("[1/6] generating foam scenes (%d train, %d held-out, %d single-object)",
                plan.train_scenes, plan.heldout_scenes, plan.grasp_scenes)
    train_m, heldout_m = scene_data(out / "data", plan, seed=seed)
    grasp_m = generate(out / "data/grasp", plan, seed=seed + 2, scenes=plan.grasp_scenes, single=True,
                       instances="mixed")
    clock.stage("[2/6] training LAC-Net (cpu-small, %d steps at %dx%d)", plan.steps, plan.size, plan.size)
    checkpoint = train(out / "run", train_m, heldout_m, plan, seed=seed)
    clock.stage("[3/6] evaluating on the held-out scenes")
    methods = {"visible": "visible", "convex-hull": "convex-hull"}
    inputs = made_from(heldout_m)
    evals = {name: cached(out / f"eval/{name}.json", resolve(method), inputs,
                          lambda p, m=method: evaluate(heldout_m, p, name=m))
             for name, method in methods.items()}
    evals["lacnet"] = cached(out / "eval/lacnet.json", resolve(str(checkpoint)), inputs,
                             lambda p: evaluate_lacnet(heldout_m, p, checkpoint, out / "eval/lacnet-predictions"))
    clock.stage("[4/6] replaying grasps on single-object foam scenes")
    sources = {"visible": "visible", "convex-hull": "convex-hull", "lacnet": str(checkpoint),
               GROUND_TRUTH: GROUND_TRUTH}
    grasps = replay_jobs(out / "grasp", grasp_m, {name: GraspJob(masks) for name, masks in sources.items()})
    clock.stage("[5/6] raw frames: training the segmenter, detected visible masks, text-target grasps")
    segmenter = train_segmenter(out / "segment", train_m, chain_plan, seed=seed)
    chain = run_chain(out, heldout=heldout_m, lacnet=checkpoint, segmenter=segmenter, plan=chain_plan)
    clock.stage("[6/6] writing the report and the browser of the held-out scenes")
    lacnet_report = out / "eval/lacnet.json" if "per_instance" in evals["lacnet"] else None
    site = build_site(SiteConfig(heldout_m, out / "browse", eval_report=lacnet_report,
                                 title="held-out scenes: LAC-Net (cpu-small)"))
    clock.done()
    return write_report(out, plan=plan, quick=quick, seed=seed, minutes=clock.minutes, heldout=heldout_m,
                        checkpoint=checkpoint, evals=evals, grasps=grasps, chain=chain, browser=site.index)
