"""The main job end to end: generate foam scenes, train LAC-Net, evaluate, replay grasps, report.

Output tree under ``out``::

    data/train/       generated training scenes (manifest.json + shards), seen object instances only
    data/heldout/     held-out scenes (another seed) for evaluation, each object a seen or an
                      unseen instance (meshes no training scene has) at random
    data/grasp/       held-out single-object scenes of the paper's classes, each object partly
                      buried by a foam mound (--foam-cover 0.3:0.7), for grasping
    demo.json, stages.json  the job this folder holds, and the minutes of each stage
    run/              the LAC-Net training run (checkpoint.pt, metrics.jsonl)
    eval/<method>.json, grasp/<masks>.json    the reports of each stage
    segment/, eval/detected-*, grasp/target-*  the raw-frame chain (amodal.demo.chain)
    grasp/foam/                               each replayed scene's regenerated foam, shared by the
                                              replays (datagen.foam_store)
    eval/lacnet-predictions/                  LAC-Net's held-out amodal masks (a dataset)
    real/, eval/real-frames.json              with --real PANEL: the panel's frames and occluded
                                              versions, the models' scores on them (amodal.demo.real_frames)
    browse/index.html                         the held-out scenes in the web browser, with them
    report.md, report.html, figures/*.png     the summary for people

``demo.json`` records the folder's one job and ``stages.json`` each stage's minutes
(``amodal.demo.job``). Wherever the demo uses LAC-Net's masks (evaluation, grasps, the raw-frame
chain, the real panel, and the benchmarks that read the folder) the model predicts as the job's
prediction options say: its masks cut by depth (``amodal.demo.job.LACNET_DEPTH_CUT``).

Every stage keeps what an earlier, interrupted run of the same job finished (the generator and
trainer resume, finished reports are reused while they record the same predictor and inputs), so
running the command again goes on. The generator and the trainer
each run in a process of their own, so the memory of one stage does not stay with the next; the
generator's shards and the grasp replays of the masks sources run two at a time on two cores
(their output does not depend on how many).

Modules: ``plan`` (the sizes), ``job`` (the folder's job record, stage minutes, the time
estimate), ``stages`` (data, training, evaluation), ``replays`` (grasp replays), ``chain`` (the
raw-frame stage), ``report``, ``report_chain`` and ``report_html`` (the summary), ``run`` (every
stage in order). ``run_demo`` is imported when first asked for, so that the command line can read
``plan`` without torch.
"""
from __future__ import annotations

from typing import Any

__all__ = ["run_demo"]


def __getattr__(name: str) -> Any:
    """``run_demo`` from ``amodal.demo.run``, imported on first use."""
    if name == "run_demo":
        from amodal.demo.run import run_demo
        return run_demo
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
