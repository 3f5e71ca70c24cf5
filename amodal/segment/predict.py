"""Visible instances of images with a trained segmenter, as ``amodal.evaluation.detections`` records.

``load_segmenter(path)`` returns a :class:`Segmenter`, a visible source
(:mod:`amodal.evaluation.detections`): ``segmenter(sample) -> Detections`` with ``masks`` (K, H, W)
bool (mask probability > 0.5 at the image's own size), ``categories`` K class names,
``scores`` (K,) float32 in 0..1, sorted high to low and above ``score_threshold``,
``instance_ids`` None, and ``class_probs`` (K, C) over the checkpoint's classes (:func:`detect`).
Detections whose mask has no pixel are dropped. Only the sample's ``rgb``
(H, W, 3) uint8 and ``depth`` (H, W) float32 metres are read.

:func:`predict_manifest` writes a detections file for a manifest split; :func:`predict_frame`
one for an RGB-D frame given as image files (``manifests.frame.read_frame``, under its key), with
an overlay.
"""
from __future__ import annotations

import logging
import os
from pathlib import Path

import numpy as np
import torch
from torchvision.models.detection import MaskRCNN

import manifests
from amodal.evaluation.detections import Detections, write_detections
from amodal.segment import checkpoint
from amodal.segment.data import image_tensor
from amodal.segment.presets import SCORE_THRESHOLD
from manifests import draw
from manifests.errors import ConfigError
from manifests.frame import read_frame
from manifests.progress import progress
from manifests.shard import sha256_file

log = logging.getLogger(__name__)
MASK_THRESHOLD = 0.5


def resolve_device(device: str) -> torch.device:
    """``auto`` is CUDA when available, else the CPU; any other name as torch spells it."""
    if device == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    try:
        return torch.device(device)
    except RuntimeError as exc:
        raise ConfigError("device", device, str(exc).splitlines()[0]) from None


class Segmenter:
    """A Mask R-CNN, its class names and input kind, run on one sample at a time (module
    docstring). ``record`` is what reports store of it. A call runs the model in eval mode with
    its box score threshold set to ``score_threshold`` and leaves both as it found them."""

    def __init__(self, model: MaskRCNN, *, classes: list[str], input: str, device: str | torch.device = "cpu",
                 score_threshold: float = 0.5, record: dict | None = None) -> None:
        if not 0 <= score_threshold <= 1:
            raise ConfigError("score_threshold", score_threshold, "need 0..1")
        self.model, self.classes, self.input = model, list(classes), input
        self.device, self.score_threshold = torch.device(device), float(score_threshold)
        self.record = {"segmenter_input": input, "score_threshold": self.score_threshold, **(record or {})}

    @torch.inference_mode()
    def __call__(self, sample: manifests.Sample) -> Detections:
        image = image_tensor(sample.rgb, sample.depth, self.input).to(self.device)
        heads = self.model.roi_heads
        was_training, was_threshold = self.model.training, heads.score_thresh
        self.model.eval()
        heads.score_thresh = self.score_threshold
        try:
            out, probs = detect(self.model, image)
        finally:
            self.model.train(was_training)
            heads.score_thresh = was_threshold
        scores = out["scores"].float().cpu().numpy()
        masks = (out["masks"][:, 0] > MASK_THRESHOLD).cpu().numpy()
        labels = out["labels"].cpu().numpy()
        keep = masks.any(axis=(1, 2))
        return Detections(masks=masks[keep], categories=[self.classes[i - 1] for i in labels[keep]],
                          scores=scores[keep].astype(np.float32), class_probs=probs.float().cpu().numpy()[keep],
                          classes=self.classes)


def detect(model: MaskRCNN, image: torch.Tensor) -> tuple[dict[str, torch.Tensor], torch.Tensor]:
    """``model([image])[0]`` of an eval-mode Mask R-CNN and (K, C) each detection's probability of
    each category given that it is an object: torchvision keeps only the top label, so the box
    head is run once more on the detected boxes (a few RoIs, beside the backbone's cost)."""
    images, _ = model.transform([image])
    features = model.backbone(images.tensors)
    proposals, _ = model.rpn(images, features)
    heads = model.roi_heads
    found, _ = heads(features, proposals, images.image_sizes)
    pooled = heads.box_roi_pool(features, [found[0]["boxes"]], images.image_sizes)
    logits, _ = heads.box_predictor(heads.box_head(pooled))
    objects = logits.softmax(-1)[:, 1:]
    probs = objects / objects.sum(-1, keepdim=True).clamp_min(torch.finfo(objects.dtype).tiny)
    return model.transform.postprocess(found, images.image_sizes, [tuple(image.shape[-2:])])[0], probs


def load_segmenter(path: str | os.PathLike, *, device: str = "cpu",
                   score_threshold: float = SCORE_THRESHOLD) -> Segmenter:
    """A :class:`Segmenter` for the checkpoint at ``path`` run on ``device``; InputError naming
    it when unusable (:func:`amodal.segment.checkpoint.load_model`)."""
    model, payload = checkpoint.load_model(path)
    dev = resolve_device(device)
    model.to(dev)
    config = payload["config"]
    log.debug("%s: %s %s Mask R-CNN, %d classes, step %d", path, config["input"], config["backbone"],
              len(payload["classes"]), payload["step"])
    record = {"segmenter": str(path), "segmenter_sha256": sha256_file(Path(path))}
    return Segmenter(model, classes=payload["classes"], input=config["input"], device=dev,
                     score_threshold=score_threshold, record=record)


def predict_manifest(checkpoint_path: str | os.PathLike, manifest: str | os.PathLike, out: str | os.PathLike, *,
                     split: str | None = None, score_threshold: float = SCORE_THRESHOLD, device: str = "cpu") -> Path:
    """Detect the visible instances of every image of ``manifest`` (``split``, None = all) and
    write them as a detections file (``amodal.evaluation.detections``) to ``out``; returns its path."""
    segmenter = load_segmenter(checkpoint_path, device=device, score_threshold=score_threshold)
    found = {}
    with manifests.opened(manifest, split) as ds:
        for i in progress(range(len(ds)), total=len(ds), desc="segment", unit="img"):
            sample = ds[i]
            found[sample.key] = segmenter(sample)
    write_detections(out, found)
    return Path(out)


def predict_frame(checkpoint_path: str | os.PathLike, rgb_path: str, depth_path: str, out: str | os.PathLike, *,
                  depth_scale: float = 1e-3, score_threshold: float = 0.5, device: str = "cpu") -> tuple[Path, Path]:
    """Detect the visible instances of one RGB-D frame (``manifests.frame.read_frame``); writes the
    detections file ``out`` (one image, the frame's key) and ``<out stem>_overlay.png`` (the colour
    image with each detection tinted and labelled). Returns both paths."""
    sample = read_frame(rgb_path, depth_path, depth_scale)
    detections = load_segmenter(checkpoint_path, device=device, score_threshold=score_threshold)(sample)
    out_path = Path(out)
    write_detections(out_path, {sample.key: detections})
    overlay_path = out_path.with_name(f"{out_path.stem}_overlay.png")
    labels = [f"{c} {s:.2f}" for c, s in zip(detections.categories, detections.scores)]
    draw.write_png(overlay_path, draw.overlay(sample.rgb, detections.masks, labels))
    return out_path, overlay_path
