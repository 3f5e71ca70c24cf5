"""Segmenter training: one process, seeded, resumable bit for bit, logged as JSONL.

A run folder ``out`` holds ``config.json`` (the full config), ``checkpoint.pt`` (the latest,
written atomically every ``checkpoint_every`` steps and at the end; see ``amodal.segment.checkpoint``)
and ``metrics.jsonl``, one JSON object per line: ``{"step", "epoch", "loss", "loss_classifier",
"loss_box_reg", "loss_mask", "loss_objectness", "loss_rpn_box_reg", "lr", "samples_per_s"}``
(means over the steps since the last record) every ``log_every`` steps, and ``{"step", "val":
{"images", "overlap_f", "boundary_f", "f75", "detections"}}`` (``amodal.segment.evaluate``, percent)
after each validation.

Loss: the sum of torchvision Mask R-CNN's five losses on the visible-instance targets of
``amodal.segment.data``. Optimiser: AdamW, linear warm-up then linear decay to 0 at ``steps``,
gradient norm clipped to ``grad_clip``. Each step takes ``batch_size`` images in float32.
"""
from __future__ import annotations

import json
import logging
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import torch
from torch.utils.data import DataLoader

import manifests
from lacnet.checkpoint import restore_training, rng_state
from lacnet.image_augment import ImageAugment, check_jitter
from lacnet.presets import preset_values
from lacnet.train import read_log, warmup_linear
from manifests import atomic
from manifests.errors import ConfigError, InputError
from manifests.progress import progress
from amodal.segment import checkpoint
from amodal.segment.data import EpochBatches, VisibleInstances, collate
from amodal.segment.evaluate import visible_scores
from amodal.segment.model import STANDARD_WIDTH, build_model, input_channels, read_backbone
from amodal.segment.predict import Segmenter, resolve_device
from amodal.segment.presets import Schedule, get_preset

log = logging.getLogger(__name__)

CHECKPOINT_NAME = "checkpoint.pt"
METRICS_NAME = "metrics.jsonl"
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
    def from_preset(cls, name: str, *, manifest: str, out: str, **overrides) -> "TrainConfig":
        """The preset's values with ``overrides`` (``None`` values keep the preset's)."""
        values = preset_values(get_preset(name), overrides)
        values["anchor_sizes"] = tuple(values["anchor_sizes"])
        return cls(manifest=str(manifest), out=str(out), preset=name, **values)


def check_config(config: TrainConfig) -> None:
    """ConfigError for a value no run can be made with."""
    for name in ("steps", "batch_size", "log_every", "checkpoint_every", "val_every", "val_images",
                 "min_size", "max_size", "backbone_width", "fpn_channels", "box_head_dim", "mask_head_channels",
                 "rpn_pre_nms_train", "rpn_post_nms_train", "rpn_pre_nms_test", "rpn_post_nms_test",
                 "rpn_batch_per_image", "box_batch_per_image", "detections_per_image"):
        if getattr(config, name) < 1:
            raise ConfigError(name, getattr(config, name), "need >= 1")
    if config.min_size > config.max_size:
        raise ConfigError("min_size", config.min_size, f"need <= max_size ({config.max_size})")
    if not config.lr > 0:
        raise ConfigError("lr", config.lr, "need > 0")
    if config.num_workers < 0 or config.warmup_steps < 0:
        raise ConfigError("num_workers" if config.num_workers < 0 else "warmup_steps",
                          min(config.num_workers, config.warmup_steps), "need >= 0")
    if config.backbone_weights and config.backbone_width != STANDARD_WIDTH:
        raise ConfigError("backbone_width", config.backbone_width,
                          f"ImageNet backbone weights need torchvision's width {STANDARD_WIDTH}")
    if len(config.anchor_sizes) != 5:
        raise ConfigError("anchor_sizes", config.anchor_sizes, "need 5 sizes (FPN levels P2..P6)")
    ImageAugment.of(config).check()
    check_jitter("scale_jitter", config.scale_jitter)
    input_channels(config.input)


@dataclass
class LogWindow:
    """Loss sums since the last ``metrics.jsonl`` record (checkpointed, so resumed logs match)."""

    steps: int = 0
    seconds: float = 0.0
    sums: dict = field(default_factory=dict)


def train(config: TrainConfig, *, resume: bool = False, stop_after: int | None = None) -> Path:
    """Run (or with ``resume`` continue) training; returns the checkpoint's path.

    ``stop_after``: leave after that many steps of this call, with a checkpoint; ``resume``
    continues as if never stopped.
    """
    return Trainer(config, resume=resume).run(stop_after)


class Trainer:
    """Model, optimiser, schedule, data and run folder of one training run."""

    def __init__(self, config: TrainConfig, *, resume: bool) -> None:
        check_config(config)
        self.config, self.device = config, resolve_device(config.device)
        out = Path(config.out)
        self.ckpt_path, self.log_path = out / CHECKPOINT_NAME, out / METRICS_NAME
        if self.ckpt_path.exists() and not resume:
            raise InputError(f"{self.ckpt_path}: run folder already has a checkpoint; "
                             "pass --resume or choose another --out")
        self.cfg_dict = asdict(config)
        payload = checkpoint.load(self.ckpt_path) if resume else None
        self.data = VisibleInstances(config.manifest, config.split, input=config.input, augment=True,
                                     seed=config.seed, classes=payload["classes"] if payload else None,
                                     image_augment=ImageAugment.of(config), scale_jitter=config.scale_jitter)
        self.batches = EpochBatches(len(self.data), batch_size=config.batch_size, seed=config.seed)
        if config.val_manifest:
            manifests.load(config.val_manifest, config.val_split).close()
        state, self.backbone_init = None, checkpoint.RANDOM_INIT
        if config.backbone_weights and not resume:
            state, self.backbone_init = read_backbone(config.backbone_weights)
        torch.manual_seed(config.seed)
        self.model = build_model(config, num_classes=len(self.data.classes) + 1, input=config.input,
                                 backbone_state=state, frozen_norm=config.backbone_weights is not None,
                                 source=str(config.backbone_weights))
        self.model.to(self.device)
        self.params = [p for p in self.model.parameters() if p.requires_grad]
        self.opt = torch.optim.AdamW(self.params, lr=config.lr, weight_decay=config.weight_decay)
        self.sched = torch.optim.lr_scheduler.LambdaLR(self.opt, warmup_linear(config.warmup_steps, config.steps))
        self.step, self.records, self.window = 0, [], LogWindow()
        if payload:
            self.restore(payload)
        else:
            atomic.write_json(out / "config.json", self.cfg_dict)
        log.info("training a %s %s Mask R-CNN on %d images (%d classes) at %d..%d px: %d steps per epoch "
                 "of %d images, device %s", config.input, config.backbone, len(self.data), len(self.data.classes),
                 config.min_size, config.max_size, self.batches.steps_per_epoch, config.batch_size, self.device)

    def restore(self, payload: dict) -> None:
        """Load model, optimiser, schedule, RNG, log window and position from the checkpoint."""
        state = restore_training(payload, self.ckpt_path, self.cfg_dict, self.model, self.opt, self.sched)
        self.window = LogWindow(**state["log_window"])
        self.step, self.backbone_init = payload["step"], payload["backbone_init"]
        self.records = read_log(self.log_path, self.step)

    def save(self) -> None:
        """Write the checkpoint (model weights on the CPU)."""
        model = {k: v.detach().cpu() for k, v in self.model.state_dict().items()}
        checkpoint.save(self.ckpt_path, config=self.cfg_dict, classes=self.data.classes, step=self.step,
                        model=model, backbone_init=self.backbone_init,
                        train_state={"optimizer": self.opt.state_dict(), "scheduler": self.sched.state_dict(),
                                     "rng": rng_state(), "log_window": asdict(self.window)})

    def record(self, entry: dict) -> None:
        """Append ``entry`` to the metrics log (the whole file is rewritten atomically)."""
        self.records.append(entry)
        atomic.write_bytes(self.log_path, "".join(json.dumps(r) + "\n" for r in self.records).encode())

    def train_step(self, images: list[torch.Tensor], targets: list[dict]) -> dict[str, float]:
        """One optimiser step on a batch; returns each loss term."""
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

    def log_step(self, epoch: int, losses: dict[str, float], seconds: float) -> str | None:
        """Add a step to the log window; every ``log_every`` steps write a record, return a status."""
        w = self.window
        w.steps, w.seconds = w.steps + 1, w.seconds + seconds
        w.sums = {name: w.sums.get(name, 0.0) + losses[name] for name in LOSS_NAMES}
        if self.step % self.config.log_every and self.step != self.config.steps:
            return None
        means = {name: w.sums[name] / w.steps for name in LOSS_NAMES}
        rate = w.steps * self.config.batch_size / w.seconds
        total = sum(means.values())
        self.record({"step": self.step, "epoch": epoch, "loss": total, **means,
                     "lr": self.sched.get_last_lr()[0], "samples_per_s": rate})
        self.window = LogWindow()
        return f"loss={total:.3f} img/s={rate:.2f}"

    def validate(self) -> dict:
        """Visible-mask scores of the model on the validation images (``amodal.segment.evaluate``)."""
        segmenter = Segmenter(self.model, classes=self.data.classes, input=self.config.input, device=self.device)
        return visible_scores(segmenter, self.config.val_manifest, self.config.val_split,
                              images=self.config.val_images)

    def run(self, stop_after: int | None) -> Path:
        """Train to ``steps`` (or ``stop_after`` more); checkpoint, validate, log on the way."""
        config = self.config
        last = config.steps if stop_after is None else min(config.steps, self.step + stop_after)
        bar = progress(range(self.step, last), total=last - self.step, desc="segment-train", unit="step")
        while self.step < last:
            epoch, in_epoch = divmod(self.step, self.batches.steps_per_epoch)
            self.batches.set_position(epoch, in_epoch)
            self.data.set_epoch(epoch)
            loader = DataLoader(self.data, batch_sampler=self.batches, collate_fn=collate,
                                num_workers=config.num_workers)
            for images, targets in loader:
                started = time.perf_counter()
                losses = self.train_step(images, targets)
                self.step += 1
                bar.update()
                status = self.log_step(epoch, losses, time.perf_counter() - started)
                if status:
                    bar.set_postfix_str(status)
                if config.val_manifest and (self.step % config.val_every == 0 or self.step == config.steps):
                    self.record({"step": self.step, "val": self.validate()})
                if self.step % config.checkpoint_every == 0 or self.step == last:
                    self.save()
                if self.step == last:
                    break
        bar.close()
        return self.ckpt_path
