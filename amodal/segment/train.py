"""Segmenter training on the loop of ``lacnet.training`` (run folder, ``metrics.jsonl``, resuming
bit for bit), one process, with the segmenter's model, data, loss and validation.

Its ``metrics.jsonl`` loss terms are ``loss_classifier``, ``loss_box_reg``, ``loss_mask``,
``loss_objectness`` and ``loss_rpn_box_reg``; a validation record's ``val`` is ``{"images",
"overlap_f", "boundary_f", "f75", "detections"}`` (``amodal.segment.evaluate``, percent) on the
first ``val_images`` images of ``val_manifest``.

Loss: the sum of torchvision Mask R-CNN's five losses on the visible-instance targets of
``amodal.segment.data``. Optimiser: AdamW, linear warm-up then linear decay to 0 at ``steps``,
gradient norm clipped to ``grad_clip``. Each step takes ``batch_size`` images in float32.
"""
from __future__ import annotations

import logging
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import torch
from torch.utils.data import DataLoader

import manifests
from amodal.segment import checkpoint
from amodal.segment.data import EpochBatches, VisibleInstances, collate
from amodal.segment.evaluate import visible_scores
from amodal.segment.model import STANDARD_WIDTH, build_model, input_channels, read_backbone
from amodal.segment.predict import Segmenter, resolve_device
from amodal.segment.presets import Schedule, get_preset
from lacnet import training
from lacnet.image_augment import ImageAugment, check_jitter
from lacnet.schedule import preset_values
from manifests.errors import ConfigError, InputError

log = logging.getLogger(__name__)

LOSS_NAMES = ("loss_classifier", "loss_box_reg", "loss_mask", "loss_objectness", "loss_rpn_box_reg")


@dataclass
class TrainConfig(Schedule):
    """Everything a run depends on: a preset's :class:`~amodal.segment.presets.Schedule` and the run's
    own settings; saved in every checkpoint (``from_preset`` fills defaults)."""

    manifest: str
    out: str
    preset: str
    input: str = "rgbd"
    split: str | None = "train"          # None: every image of the manifest
    val_manifest: str | None = None
    val_split: str | None = None
    backbone_weights: str | None = None
    seed: int = 0
    device: str = "auto"

    @classmethod
    def from_preset(cls, name: str, *, manifest: str, out: str, **overrides) -> TrainConfig:
        """The preset's values with ``overrides`` (``None`` values keep the preset's)."""
        values = preset_values(get_preset(name), overrides)
        values["anchor_sizes"] = tuple(values["anchor_sizes"])
        return cls(manifest=str(manifest), out=str(out), preset=name, **values)


def check_config(config: TrainConfig) -> None:
    """ConfigError for a value no run can be made with."""
    config.check_schedule()
    for name in ("min_size", "max_size", "backbone_width", "fpn_channels", "box_head_dim", "mask_head_channels",
                 "rpn_pre_nms_train", "rpn_post_nms_train", "rpn_pre_nms_test", "rpn_post_nms_test",
                 "rpn_batch_per_image", "box_batch_per_image", "detections_per_image"):
        if getattr(config, name) < 1:
            raise ConfigError(name, getattr(config, name), "need >= 1")
    if config.min_size > config.max_size:
        raise ConfigError("min_size", config.min_size, f"need <= max_size ({config.max_size})")
    if config.backbone_weights and config.backbone_width != STANDARD_WIDTH:
        raise ConfigError("backbone_width", config.backbone_width,
                          f"ImageNet backbone weights need torchvision's width {STANDARD_WIDTH}")
    if len(config.anchor_sizes) != 5:
        raise ConfigError("anchor_sizes", config.anchor_sizes, "need 5 sizes (FPN levels P2..P6)")
    check_jitter("scale_jitter", config.scale_jitter)
    input_channels(config.input)


def train(config: TrainConfig, *, resume: bool = False, stop_after: int | None = None) -> Path:
    """Run (or with ``resume`` continue) training; returns the checkpoint's path.

    ``stop_after``: leave after that many steps of this call, with a checkpoint; ``resume``
    continues as if never stopped.
    """
    return Trainer(config, resume=resume).run(stop_after)


class Trainer(training.Trainer):
    """The segmenter's model, optimiser, data, loss and validation on the shared loop."""

    checkpoint_format = checkpoint.FORMAT
    terms = LOSS_NAMES
    progress_name = "segment-train"
    sample_unit = "img"

    def __init__(self, config: TrainConfig, *, resume: bool) -> None:
        check_config(config)
        super().__init__(config, training.Ranks(rank=0, world=1, device=resolve_device(config.device)),
                         resume=resume)
        self.device = self.ranks.device
        payload = checkpoint.load(self.ckpt_path) if resume else None
        self.data = VisibleInstances(config.manifest, config.split, input=config.input, augment=True,
                                     seed=config.seed, classes=payload["classes"] if payload else None,
                                     image_augment=ImageAugment.of(config), scale_jitter=config.scale_jitter)
        self.batches = EpochBatches(len(self.data), batch_size=config.batch_size, seed=config.seed)
        if config.val_manifest:
            manifests.load(config.val_manifest, config.val_split).close()
        self.validates = config.val_manifest is not None
        state, self.backbone_init = None, checkpoint.RANDOM_INIT
        if config.backbone_weights and not resume:
            state, self.backbone_init = read_backbone(config.backbone_weights)
        torch.manual_seed(config.seed)
        self.model = build_model(config, num_classes=len(self.data.classes) + 1, input=config.input,
                                 backbone_state=state, frozen_norm=config.backbone_weights is not None,
                                 source=str(config.backbone_weights))
        self.model.to(self.device)
        self.params = [p for p in self.model.parameters() if p.requires_grad]
        self.set_optimiser(torch.optim.AdamW(self.params, lr=config.lr, weight_decay=config.weight_decay))
        self.begin(payload)
        log.info("training a %s %s Mask R-CNN on %d images (%d classes) at %d..%d px: %d steps per epoch "
                 "of %d images, device %s", config.input, config.backbone, len(self.data), len(self.data.classes),
                 config.min_size, config.max_size, self.batches.steps_per_epoch, config.batch_size, self.device)

    @property
    def steps_per_epoch(self) -> int:
        """Steps of one pass over the training images (``EpochBatches``)."""
        return self.batches.steps_per_epoch

    def payload_extra(self) -> dict:
        """The class names, in model order."""
        return {"classes": self.data.classes}

    def epoch_batches(self, epoch: int, start: int) -> Iterator[tuple[list, list]]:
        """(images, targets) batches of ``epoch`` from step ``start`` on."""
        self.batches.set_position(epoch, start)
        self.data.set_epoch(epoch)
        return iter(DataLoader(self.data, batch_sampler=self.batches, collate_fn=collate,
                               num_workers=self.config.num_workers))

    def train_step(self, batches: Iterator[tuple[list, list]]) -> dict[str, float]:
        """One optimiser step on the next batch; returns each loss term."""
        images, targets = next(batches)
        self.model.train()
        images = [im.to(self.device) for im in images]
        targets = [{k: v.to(self.device) for k, v in t.items()} for t in targets]
        losses = self.model(images, targets)
        total = sum(losses.values())
        if not torch.isfinite(total):
            raise InputError(f"step {self.step + 1}: the loss is {total.item()}; lower --lr")
        self.opt.zero_grad(set_to_none=True)
        total.backward()
        torch.nn.utils.clip_grad_norm_(self.params, self.config.grad_clip)
        self.opt.step()
        self.sched.step()
        return {name: float(losses[name].item()) for name in LOSS_NAMES}

    def validate(self) -> dict:
        """Visible-mask scores of the model on the validation images (``amodal.segment.evaluate``)."""
        segmenter = Segmenter(self.model, classes=self.data.classes, input=self.config.input, device=self.device)
        return visible_scores(segmenter, self.config.val_manifest, self.config.val_split,
                              images=self.config.val_images)
