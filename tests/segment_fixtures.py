"""Tiny manifests and a seconds-long training config for the segmenter tests.

Scenes: eval_fixtures' random ellipses and rectangles (48x64 px, categories ``mug`` / ``box``,
instance k hiding those after it), split ``train``.
"""
from __future__ import annotations

from dataclasses import asdict
from pathlib import Path

from eval_fixtures import random_sample, write_manifest

from lacnet.image_augment import ImageAugment

TINY = dict(min_size=48, max_size=64, batch_size=2, steps=4, warmup_steps=1, log_every=1,
            checkpoint_every=100, backbone_width=16, fpn_channels=16, box_head_dim=32, mask_head_channels=8,
            rpn_pre_nms_train=100, rpn_post_nms_train=50, rpn_pre_nms_test=100, rpn_post_nms_test=50,
            box_batch_per_image=32, rpn_batch_per_image=32, detections_per_image=10, num_workers=0)
# The scenes' objects have no colour or depth of their own (random pixels): a model can only learn the
# images by heart, which the cpu-small image augmentation is there to prevent; tests that need that turn it off.
NO_AUGMENT = {**asdict(ImageAugment()), "scale_jitter": 0.0}


def write_scenes(out_dir: str | Path, *, images: int = 6, seed: int = 0) -> Path:
    """Write ``images`` random scenes (module docstring) as split train; returns manifest.json."""
    return write_manifest(Path(out_dir), {"train": [random_sample(seed + i) for i in range(images)]})


def tiny_config(manifest: str | Path, out: str | Path, **overrides):
    """A cpu-small TrainConfig shrunk to seconds: 48x64 px, 16-channel backbone and FPN, batch 2, 4 steps."""
    from amodal.segment.train import TrainConfig
    return TrainConfig.from_preset("cpu-small", manifest=str(manifest), out=str(out), **{**TINY, **overrides})
