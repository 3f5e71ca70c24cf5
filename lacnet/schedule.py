"""What every trainer's schedule has (LAC-Net's ``lacnet.presets.Schedule``, the segmenter's
``amodal.segment.presets.Schedule``): the optimisation and run cadence fields, the image
augmentation, the learning-rate curve, and a preset's values with overrides. No torch.

Fields (keyword-only, so each model's schedule adds positional fields of its own):
``batch_size`` samples per optimiser step (all processes together); ``steps`` optimiser steps;
``lr`` the peak learning rate; ``weight_decay`` AdamW's; ``warmup_steps`` the linear warm-up
(:func:`warmup_linear`); ``checkpoint_every`` / ``log_every`` / ``val_every`` steps between
checkpoints, ``metrics.jsonl`` records and validations; ``val_images`` images per validation;
``num_workers`` data-loader worker processes; the photometric fields of
:class:`lacnet.image_augment.ImageAugment`.
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import asdict, dataclass

from lacnet.image_augment import ImageAugment
from manifests.errors import ConfigError

POSITIVE = ("steps", "batch_size", "log_every", "checkpoint_every", "val_every", "val_images")


@dataclass(kw_only=True)
class TrainingSchedule(ImageAugment):
    """The fields every trainer's schedule shares (module docstring); each model's ``Schedule``
    extends it with its model's size and options."""

    batch_size: int
    steps: int
    lr: float
    weight_decay: float
    warmup_steps: int
    checkpoint_every: int
    log_every: int
    val_every: int
    val_images: int
    num_workers: int

    def check_schedule(self) -> None:
        """ConfigError naming the first shared field no run can be made with."""
        for name in POSITIVE:
            if getattr(self, name) < 1:
                raise ConfigError(name, getattr(self, name), "need >= 1")
        if not self.lr > 0:
            raise ConfigError("lr", self.lr, "need > 0")
        for name in ("warmup_steps", "num_workers"):
            if getattr(self, name) < 0:
                raise ConfigError(name, getattr(self, name), "need >= 0")
        ImageAugment.of(self).check()


def warmup_linear(warmup: int, total: int) -> Callable[[int], float]:
    """LR factor of step (0-based): linear 0 -> 1 over ``warmup`` steps, then linear 1 -> 0 at ``total``."""
    def factor(step: int) -> float:
        if step < warmup:
            return (step + 1) / warmup
        return max(0.0, (total - step) / max(1, total - warmup))
    return factor


def preset_values(preset: object, overrides: dict) -> dict:
    """A preset dataclass's fields (its ``name`` left out) with the ``overrides`` that are not
    None applied: what a run's config starts from (LAC-Net's and the segmenter's)."""
    values = {k: v for k, v in asdict(preset).items() if k != "name"}
    values.update({k: v for k, v in overrides.items() if v is not None})
    return values
