"""A training run's checkpoint file, whichever model wrote it: one ``torch.save`` dict, written
atomically, read back checked, and what resuming takes from it. Each model names its own format
(:class:`CheckpointFormat`) and rebuilds its own model (``lacnet.checkpoint``,
``amodal.segment.checkpoint``).

Contents (a dict, keys in this order)::

    format          the model's format name, e.g. "lacnet-checkpoint"
    format_version  its version (an int)
    config          the full training config as a dict (the model's ``TrainConfig``)
    config_hash     sha256 of the config fields that change results (:func:`config_hash`)
    ...             the model's own entries (the segmenter: ``classes``)
    backbone_init   "random" or "sha256:<hex>" of the ImageNet state-dict file used at step 0
    step            optimiser steps done
    model           the model's state dict (CPU tensors)
    train_state     what resuming needs to continue bit for bit: ``optimizer``, ``scheduler``
                    state dicts, the trainer's own (LAC-Net: ``scaler``), ``rng`` (:func:`rng_state`)
                    and ``log_window`` (``lacnet.training.LogWindow``)
"""
from __future__ import annotations

import hashlib
import json
import os
import pickle
import random
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch

from manifests import atomic
from manifests.errors import InputError, check_format

# Fields that may differ between a run and its resumption without changing any result.
NEUTRAL_FIELDS = ("out", "num_workers", "manifest", "val_manifest")
# Options added after checkpoints were first made, with the value that is their absence (off): left out
# of the hash at that value, so that a run begun before the option existed still resumes.
LATER_OFF = {"grey": 0.0}


def config_hash(config: dict) -> str:
    """sha256 (hex) of ``config`` without ``NEUTRAL_FIELDS`` and the ``LATER_OFF`` fields that are off,
    keys sorted."""
    kept = {k: v for k, v in config.items()
            if k not in NEUTRAL_FIELDS and not (k in LATER_OFF and v == LATER_OFF[k])}
    return hashlib.sha256(json.dumps(kept, sort_keys=True).encode()).hexdigest()


def first_line(exc: BaseException) -> str:
    """The message's first informative line (torch's state-dict errors put theirs second)."""
    lines = [line.strip() for line in str(exc).splitlines() if line.strip()] or [type(exc).__name__]
    return lines[1] if len(lines) > 1 and lines[0].startswith("Error(s) in loading") else lines[0]


@dataclass(frozen=True)
class CheckpointFormat:
    """One model's kind of checkpoint: its ``format`` name and ``format_version``, and how errors
    call it (``what``, e.g. "a LAC-Net checkpoint")."""

    name: str
    version: int
    what: str

    def save(self, path: str | os.PathLike, *, config: dict, step: int, model: dict, backbone_init: str,
             train_state: dict, **extra: Any) -> None:
        """Write a checkpoint (module docstring; ``extra``: the model's own entries) to ``path``
        atomically (temporary name, then rename)."""
        payload = {"format": self.name, "format_version": self.version, "config": config,
                   "config_hash": config_hash(config), **extra, "backbone_init": backbone_init,
                   "step": step, "model": model, "train_state": train_state}
        with atomic.atomic_path(path) as tmp:
            torch.save(payload, tmp)

    def read(self, path: str | os.PathLike) -> dict[str, Any]:
        """A checkpoint file's payload, checked to be of this format; InputError naming ``path``
        when missing, corrupt or foreign."""
        path = Path(path)
        if not path.is_file():
            raise InputError(f"{path}: no such checkpoint")
        try:
            payload = torch.load(path, map_location="cpu", weights_only=True)
        except (OSError, RuntimeError, EOFError, ValueError, TypeError, pickle.UnpicklingError) as exc:
            raise InputError(f"{path}: not a readable checkpoint ({first_line(exc)})") from None
        check_format(payload, path, name=self.name, version=self.version, what=self.what)
        return payload


def restore_training(payload: dict[str, Any], path: str | os.PathLike, cfg_dict: dict, model: torch.nn.Module,
                     optimizer: torch.optim.Optimizer, scheduler: Any) -> dict[str, Any]:
    """Resume a run from ``payload`` (read from ``path``): refuse one written with another config,
    then load the model, optimiser, schedule and RNG state; returns its ``train_state`` for the
    trainer's own parts."""
    if payload["config_hash"] != config_hash(cfg_dict):
        raise InputError(f"{path}: was written with another config; resume with "
                         "the same options (see config.json)")
    model.load_state_dict(payload["model"])
    state = payload["train_state"]
    optimizer.load_state_dict(state["optimizer"])
    scheduler.load_state_dict(state["scheduler"])
    set_rng_state(state["rng"])
    return state


def rng_state() -> dict:
    """Every global RNG state, in a form ``torch.load(weights_only=True)`` accepts."""
    np_state = np.random.get_state()
    keys = torch.from_numpy(np_state[1].astype(np.int64))
    return {"torch": torch.get_rng_state(), "numpy": [np_state[0], keys, *np_state[2:]],
            "python": random.getstate(),
            "cuda": torch.cuda.get_rng_state_all() if torch.cuda.is_available() else []}


def set_rng_state(state: dict) -> None:
    """Inverse of :func:`rng_state`."""
    torch.set_rng_state(state["torch"])
    name, keys, *rest = state["numpy"]
    np.random.set_state((name, keys.numpy().astype(np.uint32), *rest))
    random.setstate(state["python"])
    if state["cuda"]:
        torch.cuda.set_rng_state_all(state["cuda"])
