"""The amodal mask of one object in one raw RGB-D frame (``amodal predict``), from files.

Inputs: a colour and a depth image (``manifests.frame``: 8-bit colour, single-channel depth,
metres = value x ``depth_scale``, 0 = invalid), a LAC-Net checkpoint, and where the object's
visible mask comes from: a mask image of the frame's size (channel 0 > 0 is inside), or a visible
spec (:mod:`amodal.visible_sources`: ``segmenter:CKPT``, ``sam:...``, ``coco:...`` or a detections
``.npz`` written for this frame) whose detections ``target`` (``'[colour] category'``,
:mod:`amodal.grasp.targets`) chooses among. Outputs (``lacnet.predict.complete_frame``): the amodal
mask as a uint8 PNG (255 inside) and ``<stem>_overlay.png``, the RGB image with the visible part
and the predicted hidden part tinted.
"""
from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from amodal.evaluation.detections import VISIBLE_GT
from manifests import Sample
from manifests.errors import InputError
from manifests.frame import read_frame, read_visible_mask


@dataclass(frozen=True)
class FramePrediction:
    """What :func:`predict_frame` completed (``what``: the visible mask's origin, in words) and
    the two PNGs it wrote (``mask``, ``overlay``)."""

    what: str
    mask: Path
    overlay: Path


def _detected(frame: Sample, spec: str, target: str | None, device: str) -> tuple[np.ndarray, str]:
    """The (H, W) visible mask of the detection of ``spec``'s source that ``target`` names, and
    what it is in words."""
    from amodal.grasp.targets import choose
    from amodal.visible_sources import opened_visible
    if spec == VISIBLE_GT:
        raise InputError("--visible gt: a raw frame has no ground truth; give a mask file or segmenter:CKPT")
    with opened_visible(spec, device=device) as source:
        detections = source(frame)
        k, (colour, category) = choose(detections, frame, target, getattr(source, "classes", None))
    what = " ".join(part for part in ("the", colour, category) if part)
    return detections.masks[k], f"{what} found by {spec} (score {detections.scores[k]:.2f})"


def predict_frame(checkpoint: str | os.PathLike, rgb: str | os.PathLike, depth: str | os.PathLike,
                  visible: str | os.PathLike, out: str | os.PathLike, *, target: str | None = None,
                  depth_scale: float = 1e-3, device: str = "cpu") -> FramePrediction:
    """Complete one object of the frame ``rgb`` + ``depth`` with ``checkpoint`` and write ``out``
    and its overlay (module docstring); ``visible`` is a mask image or a visible spec, ``target``
    names the detection (needed when the spec's source finds several); models run on ``device``."""
    frame = read_frame(rgb, depth, depth_scale)
    if Path(visible).is_file() and Path(visible).suffix.lower() != ".npz":
        if target is not None:
            raise InputError(f"--target {target!r}: a mask file names the object already; give "
                             f"--visible segmenter:CKPT to choose among detections")
        mask, what = read_visible_mask(visible, frame, rgb), f"the mask {visible}"
    else:
        mask, what = _detected(frame, str(visible), target, device)
    from lacnet.predict import complete_frame
    mask_path, overlay_path = complete_frame(checkpoint, frame, mask, out, device=device)
    return FramePrediction(what, mask_path, overlay_path)
