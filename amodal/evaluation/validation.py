"""LAC-Net's validation during training: the instance protocol of :mod:`amodal.evaluation.runner`
(per-instance IoU of the predicted amodal masks, fed the ground-truth visible masks) on the first
images of a validation split, as ``lacnet.train.train``'s ``validate`` callable.

Result: ``{"instances", "occluded_instances", "miou_full", "miou_occ"}`` (``runner.instance_summary``;
mIoU in percent, None without instances / occluded instances).
"""
from __future__ import annotations

import functools
import os
from collections.abc import Callable
from typing import Protocol

import manifests
from amodal.evaluation.metrics import instance_miou
from amodal.evaluation.predictor import Predictor, predict_masks
from amodal.evaluation.runner import instance_summary, pooled
from manifests.progress import progress


class ValidationConfig(Protocol):
    """What :func:`instance_validation` reads of a training config (``lacnet.train.TrainConfig``)."""

    val_manifest: str | None
    val_split: str | None
    val_images: int


def instance_scores(predictor: Predictor, manifest: str | os.PathLike | manifests.Dataset,
                    split: str | None = None, *, images: int | None = None) -> dict:
    """Instance mIoU full / occ (percent) and the instance counts of ``predictor`` on the first
    ``images`` images (None = all) of ``manifest``'s ``split``."""
    per_image = []
    with manifests.opened(manifest, split) as ds:
        count = len(ds) if images is None else min(images, len(ds))
        for i in progress(range(count), total=count, desc="validate", unit="img"):
            sample = ds[i]
            amodal = predict_masks(predictor, sample, sample.visible_masks)
            per_image.append({"instance": instance_miou(amodal, sample.amodal_masks, sample.visible_masks)})
    return instance_summary(pooled(per_image, "iou_full", float), pooled(per_image, "iou_occ", float),
                            pooled(per_image, "has_occ", bool))


def instance_validation(config: ValidationConfig) -> Callable[[Predictor], dict] | None:
    """The ``validate`` callable of a LAC-Net training ``config``: :func:`instance_scores` on its
    ``val_manifest``'s first ``val_images`` images of ``val_split``; None when it has no
    ``val_manifest`` (no validation). Picklable, for a trainer in a process of its own."""
    if config.val_manifest is None:
        return None
    return functools.partial(instance_scores, manifest=config.val_manifest, split=config.val_split,
                             images=config.val_images)
