"""LAC-Net training on the loop of ``lacnet.training`` (run folder, ``metrics.jsonl``, resuming
bit for bit, DDP under ``torchrun``, mixed precision), with LAC-Net's model, data and loss.

Its ``metrics.jsonl`` loss terms are ``loss_amodal`` and ``loss_visible``; a validation record's
``val`` is what the ``validate`` callable returns for a predictor of the model now (the command
line's: ``{"miou_full", "miou_occ", "instances", "occluded_instances"}``, the instance protocol
of ``amodal.evaluation``, percent: ``amodal.evaluation.validation``).

Loss (:func:`loss_terms`): BCE of the visible mask's logits plus the amodal term, BCE of the
amodal mask's logits with its hidden pixels weighted ``hidden_weight`` (1 = the paper's plain BCE),
and for ``loss="bce+dice"`` a soft Dice term added (the paper: ``bce``, weight 1; ``cpu-small``:
``bce+dice``, weight 2). Optimiser: AdamW with ``betas``, linear warm-up then linear decay to 0
at ``steps``. Mixed precision with ``amp`` (``lacnet.training.amp_settings``; what it gains:
docs/EXPERIMENTS.md). Channels-last everywhere.

Each step consumes ``batch_size`` crops (global). A rank's share is split into micro-batches of
``micro_batch`` (gradient accumulation); batch-norm statistics are per micro-batch, as they are
per device in DDP, so one process with ``micro_batch = batch_size / N`` reproduces N processes.
"""
from __future__ import annotations

import contextlib
import logging
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

import torch
import torch.nn.functional as F
from torch.nn.parallel import DistributedDataParallel
from torch.utils.data import DataLoader

import manifests
from lacnet import checkpoint, training
from lacnet.data import ImageGroupedSampler, InstanceCrops
from lacnet.image_augment import ImageAugment, check_jitter
from lacnet.model import UPSAMPLES, LACNet
from lacnet.predict import CheckpointPredictor
from lacnet.presets import Schedule, get_preset
from lacnet.schedule import preset_values
from lacnet.training import Ranks, amp_settings
from manifests.errors import ConfigError, InputError

log = logging.getLogger(__name__)

LOSSES = ("bce", "bce+dice")
TERMS = ("loss_amodal", "loss_visible")
# a validation: the scores of a predictor (CheckpointPredictor of the model now) as a metrics.jsonl "val"
Validate = Callable[[CheckpointPredictor], dict]


@dataclass
class TrainConfig(Schedule):
    """Everything a run depends on: a preset's :class:`~lacnet.presets.Schedule` and the run's own
    settings; saved in every checkpoint (``from_preset`` fills defaults)."""

    manifest: str
    out: str
    preset: str
    micro_batch: int | None = None
    modality: str = "rgbd"
    fusion: str = "linear"
    crop_box: str = "visible"
    split: str | None = "train"          # None: every image of the manifest
    val_manifest: str | None = None
    val_split: str | None = "val"
    backbone_weights: str | None = None
    amp: bool = True
    seed: int = 0
    device: str = "auto"

    @classmethod
    def from_preset(cls, name: str, *, manifest: str, out: str, **overrides) -> TrainConfig:
        """The preset's values with ``overrides`` (``None`` values keep the preset's)."""
        return cls(manifest=str(manifest), out=str(out), preset=name,
                   **preset_values(get_preset(name), overrides))


def check_config(config: TrainConfig, world: int) -> int:
    """Validate the schedule, the options and the batch arithmetic; returns the micro-batch size."""
    config.check_schedule()
    for name, value, allowed in (("upsample", config.upsample, UPSAMPLES), ("loss", config.loss, LOSSES)):
        if value not in allowed:
            raise ConfigError(name, value, f"expected one of {', '.join(allowed)}")
    if not config.hidden_weight > 0:
        raise ConfigError("hidden_weight", config.hidden_weight, "need > 0")
    check_jitter("crop_jitter", config.crop_jitter)
    if config.batch_size % world:
        raise InputError(f"batch size {config.batch_size} is not divisible by {world} processes")
    per_rank = config.batch_size // world
    micro = config.micro_batch or per_rank
    if per_rank % micro:
        raise InputError(f"micro-batch {micro} does not divide the per-process batch {per_rank}")
    if config.val_manifest is None:
        log.info("no validation manifest: validation is skipped")
    return micro


def dice_loss(logits: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    """Mean over the batch of 1 - soft Dice of sigmoid(``logits``) and ``target`` (B, 1, S, S)."""
    prob = torch.sigmoid(logits).flatten(1)
    target = target.flatten(1)
    return (1 - (2 * (prob * target).sum(1) + 1) / (prob.sum(1) + target.sum(1) + 1)).mean()


def loss_terms(model: torch.nn.Module, batch: dict, device: torch.device, amp_dtype: torch.dtype | None,
               *, loss: str = "bce", hidden_weight: float = 1.0) -> tuple[torch.Tensor, torch.Tensor]:
    """(amodal, visible) loss of one micro-batch: BCE each, the amodal mask's hidden pixels
    weighted ``hidden_weight``, plus a soft Dice term on the amodal mask for ``"bce+dice"``."""
    cl = torch.channels_last
    rgb, depth, visible = (batch[k].to(device, non_blocking=True).contiguous(memory_format=cl)
                           for k in ("rgb", "depth", "visible"))
    with torch.autocast(device.type, dtype=amp_dtype or torch.float32,
                        enabled=amp_dtype is not None):
        out = model(rgb, depth, visible)
    amodal_target, visible_target = batch["amodal_target"].to(device), batch["visible_target"].to(device)
    weight = None
    if hidden_weight != 1.0:
        weight = 1 + (hidden_weight - 1) * amodal_target * (1 - visible_target)
    logits = out["amodal"].float()
    amodal = F.binary_cross_entropy_with_logits(logits, amodal_target, weight=weight)
    if loss == "bce+dice":
        amodal = amodal + dice_loss(logits, amodal_target)
    vis = F.binary_cross_entropy_with_logits(out["visible"].float(), visible_target)
    return amodal, vis


def check_validation(config: TrainConfig, validate: Validate | None) -> None:
    """ConfigError unless a validation manifest and a ``validate`` callable come together: the
    config records what is validated on, the callable scores it (``lacnet`` imports no evaluation)."""
    if config.val_manifest is not None and validate is None:
        raise ConfigError("val_manifest", config.val_manifest, "validating needs a validate callable "
                          "(train(config, validate=...)); leave val_manifest unset to train without")
    if config.val_manifest is None and validate is not None:
        raise ConfigError("val_manifest", None, "a validate callable needs the validation manifest it "
                          "scores in the config")


def train(config: TrainConfig, *, resume: bool = False, stop_after: int | None = None,
          validate: Validate | None = None) -> Path:
    """Run (or with ``resume`` continue) training; returns the checkpoint's path.

    ``stop_after``: leave after that many steps of this call, with a checkpoint (a time slot of
    a preemptible job); ``resume`` continues as if never stopped. ``validate``: what scores the
    model every ``val_every`` steps, given with ``config.val_manifest`` and built from it
    (:func:`check_validation`; the command line's: ``amodal.evaluation.validation``).
    """
    ranks = Ranks.start(config.device)
    try:
        return Trainer(config, ranks, resume=resume, validate=validate).run(stop_after)
    finally:
        ranks.stop()


class Trainer(training.Trainer):
    """LAC-Net's model, optimiser, data, loss and validation on the shared loop (one rank)."""

    checkpoint_format = checkpoint.FORMAT
    terms = TERMS
    old_window_terms = {"amodal": "loss_amodal", "visible": "loss_visible"}
    sample_unit = "crops"

    def __init__(self, config: TrainConfig, ranks: Ranks, *, resume: bool, validate: Validate | None = None) -> None:
        super().__init__(config, ranks, resume=resume)
        self.micro = check_config(config, ranks.world)
        check_validation(config, validate)
        self.accum = config.batch_size // ranks.world // self.micro
        payload = checkpoint.load(self.ckpt_path) if resume else None
        torch.manual_seed(config.seed)
        self.model = LACNet(modality=config.modality, fusion=config.fusion,
                            backbone=config.backbone,
                            backbone_weights=None if resume else config.backbone_weights,
                            mask_scales=config.mask_scales, upsample=config.upsample,
                            depth_backbone=config.depth_backbone, layer4_stride=config.layer4_stride)
        self.backbone_init = self.model.backbone_init
        self.amp_dtype, scale_loss = amp_settings(ranks.device, config.amp)
        self.model.to(device=ranks.device, memory_format=torch.channels_last)
        self.set_optimiser(torch.optim.AdamW(self.model.parameters(), lr=config.lr,
                                             betas=tuple(config.betas), weight_decay=config.weight_decay))
        self.scaler = torch.amp.GradScaler(ranks.device.type, enabled=scale_loss)
        self.begin(payload)
        self.validator, self.validates = validate, validate is not None
        if config.val_manifest:
            manifests.load(config.val_manifest, config.val_split).close()
        self.net = DistributedDataParallel(self.model) if ranks.world > 1 else self.model
        self.crops = InstanceCrops(config.manifest, config.split, size=config.size,
                                   crop_box=config.crop_box, augment=True, seed=config.seed,
                                   image_augment=ImageAugment.of(config), crop_jitter=config.crop_jitter)
        self.sampler = ImageGroupedSampler(
            self.crops, batch_size=config.batch_size // ranks.world, num_replicas=ranks.world,
            rank=ranks.rank, seed=config.seed)
        log.info("training %s/%s/%s at %d px: %d usable instances, %d steps per epoch, "
                 "%d processes x %d micro-batches of %d, amp %s, device %s", config.modality,
                 config.fusion, config.backbone, config.size, len(self.crops),
                 self.sampler.steps_per_epoch, ranks.world, self.accum, self.micro,
                 self.amp_dtype, ranks.device)

    @property
    def steps_per_epoch(self) -> int:
        """Steps of one pass over the training crops (``ImageGroupedSampler``)."""
        return self.sampler.steps_per_epoch

    def stateful_parts(self) -> dict:
        """The grad scaler (fp16 loss scaling), checkpointed as ``scaler``."""
        return {"scaler": self.scaler}

    def epoch_batches(self, epoch: int, start: int) -> Iterator[dict]:
        """Micro-batches of crops of ``epoch`` from step ``start`` on (``accum`` per step)."""
        self.sampler.set_position(epoch, start)
        self.crops.set_epoch(epoch)
        return iter(DataLoader(self.crops, batch_size=self.micro, sampler=self.sampler,
                               num_workers=self.config.num_workers, pin_memory=self.ranks.device.type == "cuda"))

    def train_step(self, batches: Iterator[dict]) -> dict[str, float]:
        """One optimiser step over ``accum`` micro-batches; returns this rank's mean loss terms."""
        self.opt.zero_grad(set_to_none=True)
        amodal_sum = visible_sum = 0.0
        for j in range(self.accum):
            sync = j == self.accum - 1 or self.ranks.world == 1
            with contextlib.nullcontext() if sync else self.net.no_sync():
                amodal, vis = loss_terms(self.net, next(batches), self.ranks.device, self.amp_dtype,
                                         loss=self.config.loss, hidden_weight=self.config.hidden_weight)
                self.scaler.scale((amodal + vis) / self.accum).backward()
            amodal_sum, visible_sum = amodal_sum + amodal.item(), visible_sum + vis.item()
        self.scaler.step(self.opt)
        self.scaler.update()
        self.sched.step()
        return dict(zip(TERMS, (amodal_sum / self.accum, visible_sum / self.accum)))

    def validate(self) -> dict:
        """The ``validate`` callable's scores of a predictor of the model now (the config's
        prediction options)."""
        config = self.config
        return self.validator(CheckpointPredictor(self.model, size=config.size, crop_box=config.crop_box,
                                                  device=self.ranks.device, union_visible=config.union_visible,
                                                  flip_average=config.flip_average))
