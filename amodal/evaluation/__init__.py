"""Amodal evaluation without torch (numpy, scipy, OpenCV): the published metrics, mask stacks,
the baselines and the ground truth as predictors, visible sources and the matching of
detections, and the runner and its report.

    import amodal.evaluation
    report = amodal.evaluation.evaluate("data/heldout/manifest.json", my_predictor)
    report["instance"]["miou_full"], report["instance"]["miou_occ"]

A predictor is any ``(sample, visible_masks (N, H, W) bool) -> amodal_masks (N, H, W) bool``
(:mod:`amodal.evaluation.predictor`); the visible masks it is fed come from a visible source
(:mod:`amodal.evaluation.detections`): the ground truth, a detections file or a segmenter.
"""
from amodal.evaluation.baselines import BASELINES, GROUND_TRUTH
from amodal.evaluation.detections import VISIBLE_GT, Detections, DetectionsFile, write_detections
from amodal.evaluation.predictor import Predictor
from amodal.evaluation.report import render_markdown
from amodal.evaluation.runner import evaluate
from amodal.evaluation.validation import instance_validation

__all__ = ["BASELINES", "GROUND_TRUTH", "Detections", "DetectionsFile", "Predictor", "VISIBLE_GT", "evaluate",
           "instance_validation", "render_markdown", "write_detections"]
