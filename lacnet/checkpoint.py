"""LAC-Net checkpoints: the shared training-run file (``lacnet.run_checkpoint``) of format
``"lacnet-checkpoint"`` version 1, and the model it rebuilds.

``config`` is ``lacnet.train.TrainConfig`` as a dict; the model is rebuilt from its
``MODEL_FIELDS`` and its options beyond the paper (``mask_scales``, ``upsample``,
``depth_backbone``, ``layer4_stride``, ``union_visible``, ``flip_average``; absent in
checkpoints made before them = the paper's layout). No entries of its own beyond the shared
ones; its ``train_state`` adds the grad scaler's state (``scaler``).
"""
from __future__ import annotations

import os
from typing import Any

import torch

from lacnet.model import LACNet
from lacnet.presets import PAPER_OPTIONS
from lacnet.run_checkpoint import CheckpointFormat, first_line
from manifests.errors import InputError

FORMAT = CheckpointFormat("lacnet-checkpoint", 1, "a LAC-Net checkpoint")
MODEL_FIELDS = ("modality", "fusion", "backbone", "size", "crop_box")


def load(path: str | os.PathLike) -> dict[str, Any]:
    """Read and check a checkpoint; InputError naming ``path`` when missing, corrupt or foreign."""
    payload = FORMAT.read(path)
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
        raise InputError(f"{path}: checkpoint does not fit its model config ({first_line(exc)})") from None
    return model, payload
