"""``amodal demo``'s every stage, in order, into one demo folder (``amodal.demo``)."""
from __future__ import annotations

import functools
from dataclasses import replace
from pathlib import Path

from amodal.demo import plan as plans
from amodal.demo.chain import run_chain, train_segmenter
from amodal.demo.job import StageClock, claim, job_record, lacnet_depth_cut, lacnet_predictor
from amodal.demo.plan import FULL, FULL_CHAIN, FULL_ESTIMATE, QUICK, QUICK_CHAIN, QUICK_ESTIMATE, with_segmenter_steps
from amodal.demo.real_frames import check_panel, demo_panel_report
from amodal.demo.replays import GraspJob, replay_jobs
from amodal.demo.report import write_report
from amodal.demo.stages import baseline_evals, evaluate_lacnet, generate, scene_data, train
from amodal.evaluation.reuse import cached, made_from
from amodal.runtime import in_background_process, package_version, shared_threads
from datagen.config import GenerateConfig


def run_demo(out: str | Path, *, quick: bool = False, seed: int = 0, real: str | Path | None = None,
             segmenter_steps: int | None = None, object_size: tuple[float, float] | None = None) -> Path:
    """Run every stage into ``out``, scoring the models on the real frames of the folder ``real``
    too when given (``amodal.demo.real_frames``), the segmenter trained ``segmenter_steps`` steps
    (None: its preset's), every generated object's dimensions multiplied by a factor drawn in
    ``object_size`` (None: the plan's, 1:1); returns the path of ``report.md``."""
    from amodal.browse import SiteConfig, build_site
    from amodal.evaluation import GROUND_TRUTH
    out = Path(out)
    if real is not None:
        check_panel(Path(real))  # before the long stages, not after them
    plan, chain_plan, estimate = (QUICK, QUICK_CHAIN, QUICK_ESTIMATE) if quick else (FULL, FULL_CHAIN, FULL_ESTIMATE)
    chain_plan, estimate = with_segmenter_steps(chain_plan, estimate, segmenter_steps)
    if object_size is not None:
        plan = replace(plan, object_size=tuple(object_size))
        GenerateConfig(object_size=plan.object_size).validate()  # before the long stages, not after them
    out.mkdir(parents=True, exist_ok=True)
    job = job_record(seed=seed, quick=quick, plan=plan, chain_plan=chain_plan, version=package_version())
    claim(out, job)
    cut = lacnet_depth_cut(job)
    clock = StageClock(out)
    clock.stage("[1/6] generating foam scenes (%d train, %d held-out, %d single-object)",
                plan.train_scenes, plan.heldout_scenes, plan.grasp_scenes)
    train_m, heldout_m = scene_data(out / "data", plan, seed=seed)
    grasp_m = generate(out / "data/grasp", plan, seed=seed + 2, scenes=plan.grasp_scenes, single=True,
                       instances="mixed")
    clock.stage("[2/6] training LAC-Net (cpu-small, %d steps at %dx%d) and beside it the segmenter (%d steps)",
                plan.steps, plan.size, plan.size, plans.segmenter_steps(chain_plan))
    # Two one-thread trainers side by side on two cores finish sooner than one after the other at
    # two threads each (docs/PERFORMANCE.md); the segmenter may go on through stages 3 and 4.
    threads = shared_threads(2)
    with in_background_process(functools.partial(train_segmenter, out / "segment", train_m, chain_plan,
                                                 seed=seed, threads=threads)) as segmenter_training:
        checkpoint = train(out / "run", train_m, heldout_m, plan, estimate, seed=seed, threads=threads)
        clock.stage("[3/6] evaluating on the held-out scenes")
        evals = baseline_evals(out, heldout_m)
        baselines = list(evals)
        evals["lacnet"] = cached(out / "eval/lacnet.json", lacnet_predictor(job, checkpoint), made_from(heldout_m),
                                 lambda p: evaluate_lacnet(heldout_m, p, checkpoint, out / "eval/lacnet-predictions"))
        clock.stage("[4/6] replaying grasps on single-object foam scenes")
        grasps = replay_jobs(out / "grasp", grasp_m, {**{name: GraspJob(name) for name in baselines},
                                                      "lacnet": GraspJob(str(checkpoint), depth_cut=cut),
                                                      GROUND_TRUTH: GraspJob(GROUND_TRUTH)})
        clock.stage("[5/6] raw frames: the segmenter's training, detected visible masks, text-target grasps")
        segmenter = segmenter_training.result()
    chain = run_chain(out, heldout=heldout_m, lacnet=checkpoint, segmenter=segmenter, plan=chain_plan,
                      depth_cut=cut)
    clock.stage("[6/6] writing the report and the browser of the held-out scenes")
    real_frames = None if real is None else demo_panel_report(out, Path(real))
    lacnet_report = out / "eval/lacnet.json" if "per_instance" in evals["lacnet"] else None
    site = build_site(SiteConfig(heldout_m, out / "browse", eval_report=lacnet_report,
                                 title="held-out scenes: LAC-Net (cpu-small)"))
    clock.done()
    return write_report(out, plan=plan, quick=quick, seed=seed, minutes=clock.minutes, heldout=heldout_m,
                        checkpoint=checkpoint, evals=evals, grasps=grasps, chain=chain, browser=site.index,
                        real=real_frames)
