"""LAC-Net checkpoints: one ``torch.save`` file, written atomically, that rebuilds its model.

Contents (a dict)::

    format          "lacnet-checkpoint"
    format_version  1
    config          the full training config (``lacnet.train.TrainConfig`` as a dict); the model
                    is rebuilt from its ``MODEL_FIELDS`` and its options beyond the paper
                    (``mask_scales``, ``upsample``, ``union_visible``, ``flip_average``; absent
                    in checkpoints made before them = the paper's layout)
    config_hash     sha256 of the config fields that change results (see ``config_hash``)
    backbone_init   "random" or "sha256:<hex>" of the ImageNet state-dict file used at step 0
    step            optimiser steps done
    model           the model's state dict (CPU tensors)
    train_state     optimiser, scheduler, grad scaler, RNG states (``rng_state``) and the open
                    log window: what ``--resume`` needs to continue bit for bit
"""
from __future__ import annotations

import hashlib
import json
import os
import pickle
import random
from pathlib import Path
from typing import Any

import numpy as np
import torch

from manifests import atomic
from lacnet.model import LACNet
from lacnet.presets import PAPER_OPTIONS
from manifests.errors import InputError, check_format

CHECKPOINT_FORMAT = "lacnet-checkpoint"
CHECKPOINT_VERSION = 1
MODEL_FIELDS = ("modality", "fusion", "backbone", "size", "crop_box")
# Fields that may differ between a run and its resumption without changing any result.
NEUTRAL_FIELDS = ("out", "num_workers", "manifest", "val_manifest")


def config_hash(config: dict) -> str:
    """sha256 (hex) of ``config`` without ``NEUTRAL_FIELDS``, keys sorted."""
    kept = {k: v for k, v in config.items() if k not in NEUTRAL_FIELDS}
    return hashlib.sha256(json.dumps(kept, sort_keys=True).encode()).hexdigest()


def save(path: str | os.PathLike, *, config: dict, step: int, model: dict, backbone_init: str,
         train_state: dict) -> None:
    """Write a checkpoint to ``path`` atomically (temporary name, then rename)."""
    payload = {"format": CHECKPOINT_FORMAT, "format_version": CHECKPOINT_VERSION,
               "config": config, "config_hash": config_hash(config), "backbone_init": backbone_init,
               "step": step, "model": model, "train_state": train_state}
    with atomic.atomic_path(path) as tmp:
        torch.save(payload, tmp)


def first_line(exc: BaseException) -> str:
    """The message's first informative line (torch's state-dict errors put theirs second)."""
    lines = [line.strip() for line in str(exc).splitlines() if line.strip()] or [type(exc).__name__]
    return lines[1] if len(lines) > 1 and lines[0].startswith("Error(s) in loading") else lines[0]


def restore_training(payload: dict[str, Any], path: str | os.PathLike, cfg_dict: dict, model: torch.nn.Module,
                     optimizer: torch.optim.Optimizer, scheduler: Any) -> dict[str, Any]:
    """Resume a run from ``payload`` (read from ``path``): refuse one written with another config,
    then load the model, optimiser, schedule and RNG state; returns its ``train_state`` for the
    trainer's own parts. Shared by every model's trainer."""
    if payload["config_hash"] != config_hash(cfg_dict):
        raise InputError(f"{path}: was written with another config; resume with "
                         "the same options (see config.json)")
    model.load_state_dict(payload["model"])
    state = payload["train_state"]
    optimizer.load_state_dict(state["optimizer"])
    scheduler.load_state_dict(state["scheduler"])
    set_rng_state(state["rng"])
    return state


def read_payload(path: str | os.PathLike, *, name: str, version: int, what: str) -> dict[str, Any]:
    """A torch checkpoint file's payload, checked to be ``what`` (format ``name``, ``version``);
    InputError naming ``path`` when missing, corrupt or foreign. Shared by every model's checkpoints."""
    path = Path(path)
    if not path.is_file():
        raise InputError(f"{path}: no such checkpoint")
    try:
        payload = torch.load(path, map_location="cpu", weights_only=True)
    except (OSError, RuntimeError, EOFError, ValueError, TypeError, pickle.UnpicklingError) as exc:
        raise InputError(f"{path}: not a readable checkpoint ({first_line(exc)})") from None
    check_format(payload, path, name=name, version=version, what=what)
    return payload


def load(path: str | os.PathLike) -> dict[str, Any]:
    """Read and check a checkpoint; InputError naming ``path`` when missing, corrupt or foreign."""
    payload = read_payload(path, name=CHECKPOINT_FORMAT, version=CHECKPOINT_VERSION, what="a LAC-Net checkpoint")
    missing = [k for k in MODEL_FIELDS if k not in payload["config"]]
    if missing:
        raise InputError(f"{path}: checkpoint config lacks {', '.join(missing)}")
    return payload


def options(config: dict) -> dict:
    """The options beyond the paper a checkpoint's ``config`` records; the paper's value for each
    one a checkpoint made before it lacks."""
    return PAPER_OPTIONS | {k: config[k] for k in PAPER_OPTIONS if k in config}


def load_model(path: str | os.PathLike) -> tuple[torch.nn.Module, dict[str, Any]]:
    """The model a checkpoint describes, its weights loaded, and the checkpoint itself: the one
    place a bad checkpoint (unreadable, foreign, or not fitting its own config) becomes an
    InputError naming ``path``."""
    payload = load(path)
    config = payload["config"]
    try:
        chosen = options(config)
        model = LACNet(modality=config["modality"], fusion=config["fusion"], backbone=config["backbone"],
                       mask_scales=chosen["mask_scales"], upsample=chosen["upsample"],
                       depth_backbone=chosen["depth_backbone"], layer4_stride=chosen["layer4_stride"])
        model.load_state_dict(payload["model"])
    except (ValueError, RuntimeError, KeyError, TypeError) as exc:
        reason = (str(exc).splitlines() or [type(exc).__name__])[0]
        raise InputError(f"{path}: checkpoint does not fit its model config ({reason})") from None
    return model, payload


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
