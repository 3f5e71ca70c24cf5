"""LAC-Net training: one process or ``torchrun`` DDP, resumable bit for bit, logged as JSONL.

A run folder ``out`` holds ``config.json`` (the full config), ``checkpoint.pt`` (the latest,
written atomically every ``checkpoint_every`` steps and at the end; see ``lacnet.checkpoint``)
and ``metrics.jsonl``, one JSON object per line: ``{"step", "epoch", "loss", "loss_amodal",
"loss_visible", "lr", "samples_per_s"}`` every ``log_every`` steps and ``{"step", "val":
{"miou_full", "miou_occ", "instances", "occluded_instances"}}`` after each validation (instance
protocol of ``amodal.evaluation.runner``, percent).

Loss: BCE(amodal) + BCE(visible) on logits, equal weights. Optimiser: AdamW, linear warm-up
then linear decay to 0 at ``steps``. Mixed precision (``amp``): on CUDA, autocast in bf16 (fp16
with loss scaling where bf16 is missing); on a CPU with native bf16 instructions (AVX512-BF16 or
AMX), autocast in bf16, which made a ``cpu-small`` step 1.7x faster on the project's 2-core machine
(``benchmarks/train.py`` prints both); float32 on other CPUs. Channels-last everywhere.

Each step consumes ``batch_size`` crops (global). A rank's share is split into micro-batches of
``micro_batch`` (gradient accumulation); batch-norm statistics are per micro-batch, as they are
per device in DDP, so one process with ``micro_batch = batch_size / N`` reproduces N processes.
"""
from __future__ import annotations

import contextlib
import json
import logging
import os
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import torch
import torch.distributed as dist
import torch.nn.functional as F
from torch.nn.parallel import DistributedDataParallel
from torch.utils.data import DataLoader

import manifests
from manifests import atomic
from manifests.errors import ConfigError, InputError
from manifests.progress import progress
from amodal.evaluation.metrics import instance_miou
from amodal.evaluation.runner import instance_summary, pooled
from lacnet import checkpoint
from lacnet.data import ImageGroupedSampler, InstanceCrops
from lacnet.image_augment import ImageAugment, check_jitter
from lacnet.model import UPSAMPLES, LACNet
from lacnet.predict import CheckpointPredictor
from lacnet.presets import Schedule, get_preset, preset_values

log = logging.getLogger(__name__)

LOSSES = ("bce", "bce+dice")
CHECKPOINT_NAME = "checkpoint.pt"
METRICS_NAME = "metrics.jsonl"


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
    def from_preset(cls, name: str, *, manifest: str, out: str, **overrides) -> "TrainConfig":
        """The preset's values with ``overrides`` (``None`` values keep the preset's)."""
        return cls(manifest=str(manifest), out=str(out), preset=name,
                   **preset_values(get_preset(name), overrides))


@dataclass
class Ranks:
    """This process's place in a (possibly single-process) job and its device."""

    rank: int
    world: int
    device: torch.device

    @classmethod
    def start(cls, device: str) -> "Ranks":
        """Join the torchrun job described by the environment (gloo on CPU, nccl on CUDA)."""
        world = int(os.environ.get("WORLD_SIZE", "1"))
        local = int(os.environ.get("LOCAL_RANK", "0"))
        if device == "auto":
            device = "cuda" if torch.cuda.is_available() else "cpu"
        dev = torch.device(f"cuda:{local}" if device == "cuda" else device)
        if world > 1:
            if dev.type == "cuda":
                torch.cuda.set_device(dev)
            else:
                torch.set_num_threads(max(1, (os.cpu_count() or 1) // int(
                    os.environ.get("LOCAL_WORLD_SIZE", world))))
            dist.init_process_group("nccl" if dev.type == "cuda" else "gloo")
        return cls(rank=int(os.environ.get("RANK", "0")), world=world, device=dev)

    def barrier(self) -> None:
        if self.world > 1:
            dist.barrier()

    def mean(self, values: list[float]) -> list[float]:
        """Element-wise mean over ranks."""
        if self.world == 1:
            return values
        t = torch.tensor(values, dtype=torch.float64, device=self.device)
        dist.all_reduce(t)
        return (t / self.world).tolist()

    def stop(self) -> None:
        if self.world > 1:
            dist.destroy_process_group()


def warmup_linear(warmup: int, total: int):
    """LR factor: linear 0 -> 1 over ``warmup`` steps, then linear 1 -> 0 at ``total``."""
    def factor(step: int) -> float:
        if step < warmup:
            return (step + 1) / warmup
        return max(0.0, (total - step) / max(1, total - warmup))
    return factor


def cpu_has_bf16() -> bool:
    """Whether this CPU computes bf16 natively (AVX512-BF16 or AMX) and oneDNN may use it (an
    ``ONEDNN_MAX_CPU_ISA`` below those, e.g. ``AVX2``, rules it out); emulated bf16 is slower
    than float32."""
    limit = os.environ.get("ONEDNN_MAX_CPU_ISA", "").upper()
    if limit and limit != "ALL" and not any(isa in limit for isa in ("BF16", "AMX")):
        return False
    probes = ("_is_avx512_bf16_supported", "_is_amx_tile_supported")
    return any(getattr(torch.cpu, name, lambda: False)() for name in probes)


def amp_settings(device: torch.device, enabled: bool) -> tuple[torch.dtype | None, bool]:
    """(autocast dtype or None, whether to scale the loss) for ``device`` (module docstring)."""
    if not enabled:
        return None, False
    if device.type == "cuda":
        return (torch.bfloat16, False) if torch.cuda.is_bf16_supported() else (torch.float16, True)
    return (torch.bfloat16, False) if device.type == "cpu" and cpu_has_bf16() else (None, False)


def validate(model: LACNet, config: TrainConfig, device: torch.device) -> dict:
    """Instance mIoU full/occ (percent) over the first ``val_images`` validation images."""
    images = manifests.load(config.val_manifest, config.val_split)
    predictor = CheckpointPredictor(model, size=config.size, crop_box=config.crop_box, device=device,
                                    union_visible=config.union_visible, flip_average=config.flip_average)
    count = min(len(images), config.val_images)
    per_image = []
    for i in progress(range(count), total=count, desc="validate", unit="img"):
        s = images[i]
        per_image.append({"instance": instance_miou(predictor(s, s.visible_masks),
                                                    s.amodal_masks, s.visible_masks)})
    return instance_summary(pooled(per_image, "iou_full", float),
                            pooled(per_image, "iou_occ", float), pooled(per_image, "has_occ", bool))


def read_log(path: Path, up_to: int) -> list[dict]:
    """The records of ``metrics.jsonl`` up to step ``up_to`` (a resumed run rewrites the rest)."""
    if not path.exists():
        return []
    return [r for r in map(json.loads, path.read_text().splitlines()) if r["step"] <= up_to]


def logged_steps(path: Path, up_to: int) -> int:
    """The last step ``metrics.jsonl`` at ``path`` records, up to ``up_to`` (0 when none): how far
    a run folder's training got, for a stage that reuses a finished run."""
    return max((r["step"] for r in read_log(path, up_to)), default=0)


def check_config(config: TrainConfig, world: int) -> int:
    """Validate step counts and batch arithmetic; returns the micro-batch size."""
    for name in ("steps", "batch_size", "log_every", "checkpoint_every", "val_every",
                 "val_images"):
        if getattr(config, name) < 1:
            raise ConfigError(name, getattr(config, name), "need >= 1")
    for name, value, allowed in (("upsample", config.upsample, UPSAMPLES), ("loss", config.loss, LOSSES)):
        if value not in allowed:
            raise ConfigError(name, value, f"expected one of {', '.join(allowed)}")
    if not config.hidden_weight > 0:
        raise ConfigError("hidden_weight", config.hidden_weight, "need > 0")
    ImageAugment.of(config).check()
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


def train(config: TrainConfig, *, resume: bool = False, stop_after: int | None = None) -> Path:
    """Run (or with ``resume`` continue) training; returns the checkpoint's path.

    ``stop_after``: leave after that many steps of this call, with a checkpoint (a time slot of
    a preemptible job); ``resume`` continues as if never stopped.
    """
    ranks = Ranks.start(config.device)
    try:
        return Trainer(config, ranks, resume=resume).run(stop_after)
    finally:
        ranks.stop()


@dataclass
class LogWindow:
    """Loss sums since the last ``metrics.jsonl`` record (checkpointed, so resumed logs match)."""

    steps: int = 0
    seconds: float = 0.0
    amodal: float = 0.0
    visible: float = 0.0


class Trainer:
    """Model, optimiser, schedule, data and run folder of one training run (one rank)."""

    def __init__(self, config: TrainConfig, ranks: Ranks, *, resume: bool) -> None:
        self.config, self.ranks = config, ranks
        out = Path(config.out)
        self.ckpt_path, self.log_path = out / CHECKPOINT_NAME, out / METRICS_NAME
        if self.ckpt_path.exists() and not resume:
            raise InputError(f"{self.ckpt_path}: run folder already has a checkpoint; "
                             "pass --resume or choose another --out")
        self.micro = check_config(config, ranks.world)
        self.accum = config.batch_size // ranks.world // self.micro
        self.cfg_dict = asdict(config)
        torch.manual_seed(config.seed)
        self.model = LACNet(modality=config.modality, fusion=config.fusion,
                            backbone=config.backbone,
                            backbone_weights=None if resume else config.backbone_weights,
                            mask_scales=config.mask_scales, upsample=config.upsample,
                            depth_backbone=config.depth_backbone, layer4_stride=config.layer4_stride)
        self.backbone_init = self.model.backbone_init
        self.amp_dtype, scale_loss = amp_settings(ranks.device, config.amp)
        self.model.to(device=ranks.device, memory_format=torch.channels_last)
        self.opt = torch.optim.AdamW(self.model.parameters(), lr=config.lr,
                                     betas=tuple(config.betas), weight_decay=config.weight_decay)
        self.sched = torch.optim.lr_scheduler.LambdaLR(
            self.opt, warmup_linear(config.warmup_steps, config.steps))
        self.scaler = torch.amp.GradScaler(ranks.device.type, enabled=scale_loss)
        self.step, self.records, self.window = 0, [], LogWindow()
        if resume:
            self.restore()
        elif ranks.rank == 0:
            atomic.write_json(out / "config.json", self.cfg_dict)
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

    def restore(self) -> None:
        """Load model, optimiser, schedule, RNG, log window and position from the checkpoint."""
        payload = checkpoint.load(self.ckpt_path)
        state = checkpoint.restore_training(payload, self.ckpt_path, self.cfg_dict, self.model, self.opt, self.sched)
        self.scaler.load_state_dict(state["scaler"])
        self.window = LogWindow(**state["log_window"])
        self.step, self.backbone_init = payload["step"], payload["backbone_init"]
        self.records = read_log(self.log_path, self.step)

    def save(self) -> None:
        """Write the checkpoint (rank 0) and wait for every rank."""
        if self.ranks.rank == 0:
            checkpoint.save(self.ckpt_path, config=self.cfg_dict, step=self.step,
                            model=self.model.state_dict(), backbone_init=self.backbone_init,
                            train_state={"optimizer": self.opt.state_dict(),
                                         "scheduler": self.sched.state_dict(),
                                         "scaler": self.scaler.state_dict(),
                                         "rng": checkpoint.rng_state(),
                                         "log_window": asdict(self.window)})
        self.ranks.barrier()

    def record(self, entry: dict) -> None:
        """Append ``entry`` to the metrics log (the whole file is rewritten atomically)."""
        self.records.append(entry)
        if self.ranks.rank == 0:
            atomic.write_bytes(self.log_path,
                               "".join(json.dumps(r) + "\n" for r in self.records).encode())

    def train_step(self, batches) -> tuple[float, float]:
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
        return amodal_sum / self.accum, visible_sum / self.accum

    def log_step(self, epoch: int, amodal: float, visible: float, seconds: float) -> str | None:
        """Add a step to the log window; every ``log_every`` steps write a record, return loss."""
        w = self.window
        w.steps, w.seconds = w.steps + 1, w.seconds + seconds
        w.amodal, w.visible = w.amodal + amodal, w.visible + visible
        if self.step % self.config.log_every and self.step != self.config.steps:
            return None
        loss_a, loss_v = self.ranks.mean([w.amodal / w.steps, w.visible / w.steps])
        rate = w.steps * self.config.batch_size / w.seconds
        self.record({"step": self.step, "epoch": epoch, "loss": loss_a + loss_v,
                     "loss_amodal": loss_a, "loss_visible": loss_v,
                     "lr": self.sched.get_last_lr()[0], "samples_per_s": rate})
        self.window = LogWindow()
        return f"loss={loss_a + loss_v:.4f} samples/s={rate:.1f}"

    def run(self, stop_after: int | None) -> Path:
        """Train to ``steps`` (or ``stop_after`` more); checkpoint, validate, log on the way."""
        config = self.config
        last = config.steps if stop_after is None else min(config.steps, self.step + stop_after)
        bar = progress(range(self.step, last), total=last - self.step, desc="train", unit="step",
                       enabled=None if self.ranks.rank == 0 else False)
        while self.step < last:
            epoch, in_epoch = divmod(self.step, self.sampler.steps_per_epoch)
            self.sampler.set_position(epoch, in_epoch)
            self.crops.set_epoch(epoch)
            batches = iter(DataLoader(self.crops, batch_size=self.micro, sampler=self.sampler,
                                      num_workers=config.num_workers,
                                      pin_memory=self.ranks.device.type == "cuda"))
            end = min(self.sampler.steps_per_epoch, in_epoch + last - self.step)
            for _ in range(in_epoch, end):
                started = time.perf_counter()
                amodal, visible = self.train_step(batches)
                self.step += 1
                bar.update()
                status = self.log_step(epoch, amodal, visible, time.perf_counter() - started)
                if status:
                    bar.set_postfix_str(status)
                if config.val_manifest and (self.step % config.val_every == 0
                                            or self.step == config.steps):
                    if self.ranks.rank == 0:
                        self.record({"step": self.step,
                                     "val": validate(self.model, config, self.ranks.device)})
                    self.ranks.barrier()
                if self.step % config.checkpoint_every == 0 or self.step == last:
                    self.save()
        bar.close()
        return self.ckpt_path
