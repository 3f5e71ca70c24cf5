"""The demo's raw-frame chain: a segmenter trained on the training scenes finds the visible
masks that LAC-Net completes, and a "[colour] [category]" text names the object to grasp.

Output tree under the demo's ``out``::

    segment/                      the segmenter's training run (checkpoint.pt, metrics.jsonl)
    segment/heldout-detections.npz  its detections on the held-out scenes (a detections file)
    eval/detected-<method>.json   evaluation reports fed the detected visible masks
    grasp/target-<source>.json    text-target replays (``--target each``) on the held-out scenes

Every report is reused while it records the same predictor and inputs, as the other stages' are.
"""
from __future__ import annotations

import functools
import json
from pathlib import Path
from typing import TYPE_CHECKING

from amodal.demo.plan import ChainPlan
from amodal.demo.replays import GraspJob, replay_jobs
from amodal.evaluation.baselines import VISIBLE, honest_baselines
from amodal.evaluation.reuse import cached, made_from
from amodal.runtime import with_threads
from manifests import atomic
from manifests.shard import sha256_file

if TYPE_CHECKING:
    from amodal.grasp import ReplayConfig

# text-target grasp sources: (masks, visible source) with the detections or the ground truth
CHAIN = "chain"            # segmenter -> LAC-Net -> amodal centre
DETECTED_VISIBLE = "detected-visible"  # segmenter -> visible centre
TRUTH = "truth"            # ground-truth visible masks -> ground-truth amodal centre


def train_segmenter(out: Path, manifest: Path, plan: ChainPlan, *, seed: int, threads: int) -> Path:
    """Train the ``cpu-small`` segmenter on ``manifest`` with ``threads`` torch threads (resumes a
    killed run; returns at once when an earlier run finished it); returns its checkpoint. The demo
    runs it in a background process beside LAC-Net's training (``amodal.runtime.in_background_process``)."""
    from amodal.segment.train import TrainConfig, train
    from lacnet.training import logged_steps
    checkpoint = out / "checkpoint.pt"
    config = TrainConfig.from_preset("cpu-small", manifest=str(manifest), out=str(out), steps=plan.segment_steps,
                                     batch_size=plan.segment_batch, seed=seed, split=None)
    done = logged_steps(out / "metrics.jsonl", config.steps)
    if done < config.steps or not checkpoint.exists():
        with_threads(threads, functools.partial(train, resume=checkpoint.exists()), config)
    return checkpoint


def detections_file(segmenter: Path, heldout: Path) -> Path:
    """The segmenter's detections on the held-out scenes, recomputed unless the record beside
    them (``heldout-detections.json``) names this segmenter checkpoint's and manifest's sha256."""
    from amodal.segment.predict import predict_manifest
    path, record_path = segmenter.parent / "heldout-detections.npz", segmenter.parent / "heldout-detections.json"
    inputs = made_from(heldout) | {"segmenter_sha256": sha256_file(segmenter)}
    if path.exists() and record_path.exists() and json.loads(record_path.read_text()) == inputs:
        return path
    predict_manifest(segmenter, heldout, path)
    atomic.write_json(record_path, inputs)
    return path


def detected_jobs(config: ReplayConfig, *, lacnet: Path, segmenter: Path, found: Path,
                  depth_cut: bool = False) -> dict[str, GraspJob]:
    """``{CHAIN: job, DETECTED_VISIBLE: job}``: the grasp replays (:class:`GraspJob`, replay
    settings ``config``) of LAC-Net (its masks cut by depth with ``depth_cut``) and of the visible
    centre fed the segmenter's detections file ``found``."""
    named = f"segmenter:{segmenter}"
    return {CHAIN: GraspJob(str(lacnet), config, str(found), named, depth_cut=depth_cut),
            DETECTED_VISIBLE: GraspJob(VISIBLE, config, str(found), named)}


def run_chain(out: Path, *, heldout: Path, lacnet: Path, segmenter: Path, plan: ChainPlan,
              depth_cut: bool = False) -> dict:
    """Evaluation with detected visible masks and text-target grasps (LAC-Net's masks cut by
    depth with ``depth_cut``); ``{"detected": {method: report}, "targets": {source: replay
    report}}``."""
    from amodal.evaluation import GROUND_TRUTH, DetectionsFile, evaluate
    from amodal.grasp import ReplayConfig
    from amodal.predictors import resolve
    found = detections_file(segmenter, heldout)
    named = f"segmenter:{segmenter}"
    methods = {**{name: name for name in honest_baselines()}, "lacnet": str(lacnet)}
    inputs = made_from(heldout, found)
    detected = {name: cached(out / f"eval/detected-{name}.json", resolve(method, depth_cut=depth_cut), inputs,
                             lambda p, m=method: evaluate(heldout, p, visible=DetectionsFile(found), name=m,
                                                          visible_name=named))
                for name, method in methods.items()}
    config = ReplayConfig(target="each", scene="multi", trials=plan.target_trials)
    jobs = {TRUTH: GraspJob(GROUND_TRUTH, config),  # the longest (every target found): started first
            **detected_jobs(config, lacnet=lacnet, segmenter=segmenter, found=found, depth_cut=depth_cut)}
    targets = replay_jobs(out / "grasp", heldout, {f"target-{name}": job for name, job in jobs.items()})
    return {"detected": detected, "targets": {n: targets[f"target-{n}"] for n in (CHAIN, DETECTED_VISIBLE, TRUTH)}}
