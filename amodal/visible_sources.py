"""The one ``--visible`` spec -> visible source lookup of the command line (eval, grasp, predict).

Specs: ``gt`` (the ground-truth visible masks), ``segmenter:CKPT`` (a checkpoint of ``amodal
segment train``, run on each image), ``sam:CKPT`` (Segment Anything prompted by the boxes of the
ground-truth visible masks) or ``sam:CKPT,boxes-from=segmenter:SEG`` (prompted by the segmenter's
boxes), or a detections file (``amodal segment predict --out``, :mod:`evaluation.detections`).
"""
from __future__ import annotations

from pathlib import Path

from evaluation.detections import VISIBLE_GT, DetectionsFile, VisibleSource, ground_truth
from manifests.errors import InputError

SPEC_HELP = ("visible masks fed to the method: gt (ground truth, default), segmenter:CKPT (a checkpoint "
             "of 'amodal segment train', run on each image), sam:CKPT (Segment Anything prompted by the "
             "ground-truth boxes), sam:CKPT,boxes-from=segmenter:SEG (prompted by the segmenter's boxes), "
             "or a detections .npz file (amodal segment predict --out)")


def _existing(path: str, spec: str, option: str) -> str:
    if not Path(path).is_file():
        raise InputError(f"{option} {spec!r}: no such checkpoint file {path!r}")
    return path


def resolve_visible(spec: str, *, option: str = "--visible", device: str = "cpu") -> VisibleSource:
    """The visible source ``spec`` (given to ``option``) stands for, models run on ``device``."""
    if spec == VISIBLE_GT:
        return ground_truth
    kind, sep, rest = spec.partition(":")
    if sep and kind == "segmenter":
        from segment.predict import load_segmenter
        return load_segmenter(_existing(rest, spec, option), device=device)
    if sep and kind == "sam":
        path, _, boxes = rest.partition(",")
        boxes_from = None
        if boxes:
            name, eq, inner = boxes.partition("=")
            if name != "boxes-from" or not eq or not inner.startswith("segmenter:"):
                raise InputError(f"{option} {spec!r}: after the SAM checkpoint expected "
                                 f"',boxes-from=segmenter:CKPT', got {boxes!r}")
            boxes_from = resolve_visible(inner, option=option, device=device)
        from segment.sam import load_sam
        return load_sam(_existing(path, spec, option), boxes_from=boxes_from, device=device)
    if not Path(spec).is_file():
        raise InputError(f"{option} {spec!r}: neither gt, segmenter:CKPT, sam:CKPT[,boxes-from=segmenter:CKPT] "
                         f"nor an existing detections file")
    return DetectionsFile(spec)
