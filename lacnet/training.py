"""The training loop every model's trainer runs (LAC-Net's ``lacnet.train``, the segmenter's
``amodal.segment.train``): resumable bit for bit, logged as JSONL, one process or ``torchrun`` DDP.

A run folder ``out`` holds ``config.json`` (the full config, indented, keys sorted),
``checkpoint.pt`` (the latest, written atomically every ``checkpoint_every`` steps and at the
end; ``lacnet.run_checkpoint``) and ``metrics.jsonl``, one JSON object per line:
``{"step", "epoch", "loss", <each loss term>, "lr", "samples_per_s"}`` every ``log_every`` steps
(``loss`` the sum of the terms, each term its mean over the steps since the last record and over
the processes; ``samples_per_s`` over those steps' wall time, data loading included) and
``{"step", "val": {...}}`` after each validation (every ``val_every`` steps and at the last).

A model's trainer subclasses :class:`Trainer`: it builds its model, optimiser (``set_optimiser``:
the linear warm-up and decay of :func:`lacnet.schedule.warmup_linear`) and data, names its loss
terms and checkpoint format, and implements one step, one epoch's batches and its validation.

Mixed precision (:func:`amp_settings`): on CUDA, autocast in bf16 (fp16 with loss scaling where
bf16 is missing); on a CPU with native bf16 instructions (AVX512-BF16 or AMX), autocast in bf16
(docs/EXPERIMENTS.md: what it gains); float32 on other CPUs, where bf16 is emulated and slower.
"""
from __future__ import annotations

import abc
import json
import os
import time
from collections.abc import Iterator, Mapping
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, ClassVar

import torch
import torch.distributed as dist

from lacnet.run_checkpoint import CheckpointFormat, restore_training, rng_state
from lacnet.schedule import TrainingSchedule, warmup_linear
from manifests import atomic
from manifests.errors import InputError
from manifests.progress import progress

CHECKPOINT_NAME = "checkpoint.pt"
METRICS_NAME = "metrics.jsonl"


@dataclass
class Ranks:
    """This process's place in a (possibly single-process) job and its device."""

    rank: int
    world: int
    device: torch.device

    @classmethod
    def start(cls, device: str) -> Ranks:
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
        """Wait for every rank (nothing to wait for in one process)."""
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
        """Leave the torchrun job (nothing to leave in one process)."""
        if self.world > 1:
            dist.destroy_process_group()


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


@dataclass
class LogWindow:
    """The steps, seconds and per-term loss sums since the last ``metrics.jsonl`` record
    (checkpointed, so that a resumed run logs what an uninterrupted one does)."""

    steps: int = 0
    seconds: float = 0.0
    sums: dict[str, float] = field(default_factory=dict)

    @classmethod
    def from_state(cls, state: dict, old_terms: Mapping[str, str] | None = None) -> LogWindow:
        """The window a checkpoint's ``train_state["log_window"]`` holds. One saved before the
        ``sums`` dict (``{"steps", "seconds", FIELD: sum, ...}``, each term a field of its own)
        has its fields renamed to terms by ``old_terms`` (``{FIELD: term}``)."""
        if "sums" in state:
            return cls(**state)
        return cls(steps=state["steps"], seconds=state["seconds"],
                   sums={term: state[name] for name, term in (old_terms or {}).items()})

    def add(self, terms: Mapping[str, float], seconds: float) -> None:
        """Count one step of ``seconds`` with loss ``terms``."""
        self.steps, self.seconds = self.steps + 1, self.seconds + seconds
        self.sums = {name: self.sums.get(name, 0.0) + value for name, value in terms.items()}


def read_log(path: Path, up_to: int) -> list[dict]:
    """The records of ``metrics.jsonl`` up to step ``up_to`` (a resumed run rewrites the rest)."""
    if not path.exists():
        return []
    return [r for r in map(json.loads, path.read_text().splitlines()) if r["step"] <= up_to]


def logged_steps(path: Path, up_to: int) -> int:
    """The last step ``metrics.jsonl`` at ``path`` records, up to ``up_to`` (0 when none): how far
    a run folder's training got, for a stage that reuses a finished run."""
    return max((r["step"] for r in read_log(path, up_to)), default=0)


class Trainer(abc.ABC):
    """One training run (one rank): the run folder, the loop, logging, checkpoints and resuming.

    A subclass sets the class attributes, and in its ``__init__``, after this one's, builds
    ``model``, calls :meth:`set_optimiser`, sets ``backbone_init`` and ``validates``, and calls
    :meth:`begin` with the checkpoint payload to resume from (None for a new run); it implements
    ``steps_per_epoch``, :meth:`epoch_batches`, :meth:`train_step` and :meth:`validate`.
    """

    checkpoint_format: ClassVar[CheckpointFormat]
    terms: ClassVar[tuple[str, ...]]               # the loss terms, in metrics.jsonl order
    old_window_terms: ClassVar[Mapping[str, str]] = {}   # LogWindow.from_state's old_terms
    progress_name: ClassVar[str] = "train"
    sample_unit: ClassVar[str] = "samples"          # what batch_size counts, in the progress line

    model: torch.nn.Module
    opt: torch.optim.Optimizer
    sched: torch.optim.lr_scheduler.LambdaLR

    def __init__(self, config: TrainingSchedule, ranks: Ranks, *, resume: bool) -> None:
        """``config``: the model's TrainConfig (a TrainingSchedule with the run folder ``out``)."""
        self.config, self.ranks = config, ranks
        out = Path(config.out)
        self.ckpt_path, self.log_path = out / CHECKPOINT_NAME, out / METRICS_NAME
        if self.ckpt_path.exists() and not resume:
            raise InputError(f"{self.ckpt_path}: run folder already has a checkpoint; "
                             "pass --resume or choose another --out")
        self.cfg_dict = asdict(config)
        self.step, self.records, self.window = 0, [], LogWindow()
        self.backbone_init, self.validates = "random", False

    def set_optimiser(self, optimiser: torch.optim.Optimizer) -> None:
        """Train with ``optimiser`` under the config's warm-up and linear decay."""
        self.opt = optimiser
        self.sched = torch.optim.lr_scheduler.LambdaLR(
            optimiser, warmup_linear(self.config.warmup_steps, self.config.steps))

    def begin(self, payload: dict | None) -> None:
        """Resume from the checkpoint ``payload``, or (None) start the run folder's ``config.json``."""
        if payload is not None:
            self.restore(payload)
        elif self.ranks.rank == 0:
            atomic.write_json(Path(self.config.out) / "config.json", self.cfg_dict)

    @property
    @abc.abstractmethod
    def steps_per_epoch(self) -> int:
        """Optimiser steps in one pass over the training data."""

    @abc.abstractmethod
    def epoch_batches(self, epoch: int, start: int) -> Iterator:
        """The batches of ``epoch`` from its step ``start`` on, for :meth:`train_step` to draw from."""

    @abc.abstractmethod
    def train_step(self, batches: Iterator) -> dict[str, float]:
        """One optimiser step on what it draws from ``batches``; returns each of ``terms``."""

    @abc.abstractmethod
    def validate(self) -> dict:
        """The validation scores of the model now (the ``val`` of a ``metrics.jsonl`` record)."""

    def stateful_parts(self) -> dict[str, Any]:
        """The trainer's own objects (``state_dict`` / ``load_state_dict``) whose states are entries
        of ``train_state`` under these names, between the scheduler's and ``rng``."""
        return {}

    def payload_extra(self) -> dict[str, Any]:
        """The model's own checkpoint entries (``lacnet.run_checkpoint``)."""
        return {}

    def restore(self, payload: dict) -> None:
        """Load model, optimiser, schedule, RNG, log window and position from the checkpoint."""
        state = restore_training(payload, self.ckpt_path, self.cfg_dict, self.model, self.opt, self.sched)
        for name, part in self.stateful_parts().items():
            part.load_state_dict(state[name])
        self.window = LogWindow.from_state(state["log_window"], self.old_window_terms)
        self.step, self.backbone_init = payload["step"], payload["backbone_init"]
        self.records = read_log(self.log_path, self.step)

    def save(self) -> None:
        """Write the checkpoint (rank 0; model weights on the CPU) and wait for every rank."""
        if self.ranks.rank == 0:
            model = {k: v.detach().cpu() for k, v in self.model.state_dict().items()}
            train_state = {"optimizer": self.opt.state_dict(), "scheduler": self.sched.state_dict(),
                           **{name: part.state_dict() for name, part in self.stateful_parts().items()},
                           "rng": rng_state(), "log_window": asdict(self.window)}
            self.checkpoint_format.save(self.ckpt_path, config=self.cfg_dict, step=self.step, model=model,
                                        backbone_init=self.backbone_init, train_state=train_state,
                                        **self.payload_extra())
        self.ranks.barrier()

    def record(self, entry: dict) -> None:
        """Append ``entry`` to the metrics log (rank 0 rewrites the whole file atomically)."""
        self.records.append(entry)
        if self.ranks.rank == 0:
            atomic.write_bytes(self.log_path, "".join(json.dumps(r) + "\n" for r in self.records).encode())

    def log_step(self, epoch: int, terms: dict[str, float], seconds: float) -> str | None:
        """Add a step to the log window; every ``log_every`` steps write a record and return a status."""
        w = self.window
        w.add({name: terms[name] for name in self.terms}, seconds)
        if self.step % self.config.log_every and self.step != self.config.steps:
            return None
        means = dict(zip(self.terms, self.ranks.mean([w.sums[name] / w.steps for name in self.terms])))
        rate = w.steps * self.config.batch_size / w.seconds
        total = sum(means.values())
        self.record({"step": self.step, "epoch": epoch, "loss": total, **means,
                     "lr": self.sched.get_last_lr()[0], "samples_per_s": rate})
        self.window = LogWindow()
        return f"loss={total:.4f} {self.sample_unit}/s={rate:.2f}"

    def run(self, stop_after: int | None) -> Path:
        """Train to ``steps`` (or ``stop_after`` more); checkpoint, validate, log on the way;
        returns the checkpoint's path."""
        config = self.config
        last = config.steps if stop_after is None else min(config.steps, self.step + stop_after)
        bar = progress(range(self.step, last), total=last - self.step, desc=self.progress_name, unit="step",
                       enabled=None if self.ranks.rank == 0 else False)
        while self.step < last:
            epoch, start = divmod(self.step, self.steps_per_epoch)
            batches = self.epoch_batches(epoch, start)
            for _ in range(start, min(self.steps_per_epoch, start + last - self.step)):
                started = time.perf_counter()
                terms = self.train_step(batches)
                self.step += 1
                bar.update()
                status = self.log_step(epoch, terms, time.perf_counter() - started)
                if status:
                    bar.set_postfix_str(status)
                if self.validates and (self.step % config.val_every == 0 or self.step == config.steps):
                    if self.ranks.rank == 0:
                        self.record({"step": self.step, "val": self.validate()})
                    self.ranks.barrier()
                if self.step % config.checkpoint_every == 0 or self.step == last:
                    self.save()
        bar.close()
        return self.ckpt_path
