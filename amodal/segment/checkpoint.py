"""Segmenter checkpoints: the shared training-run file (``lacnet.run_checkpoint``) of format
``"segmenter-checkpoint"`` version 1, and the model it rebuilds.

``config`` is ``amodal.segment.train.TrainConfig`` as a dict; the model is rebuilt from its
``amodal.segment.presets.Schedule`` fields and ``input``. Entry of its own: ``classes``, the class
names in model order (class i + 1; 0 is the background), after ``config_hash``. A ``backbone_init``
other than "random" means the backbone's batch norms were frozen (``amodal.segment.model``).
"""
from __future__ import annotations

import os
from typing import Any

from torchvision.models.detection import MaskRCNN

from amodal.segment.model import build_model, schedule_of
from lacnet.run_checkpoint import CheckpointFormat, first_line
from manifests.errors import InputError

FORMAT = CheckpointFormat("segmenter-checkpoint", 1, "a segmenter checkpoint")
RANDOM_INIT = "random"


def load(path: str | os.PathLike) -> dict[str, Any]:
    """Read and check a checkpoint; InputError naming ``path`` when missing, corrupt or foreign."""
    payload = FORMAT.read(path)
    missing = [k for k in ("config", "classes", "backbone_init", "step", "model") if k not in payload]
    if missing:
        raise InputError(f"{path}: segmenter checkpoint lacks {', '.join(missing)}")
    return payload


def load_model(path: str | os.PathLike) -> tuple[MaskRCNN, dict[str, Any]]:
    """The model a checkpoint describes, its weights loaded, and the checkpoint itself: the one
    place a bad checkpoint (unreadable, foreign, or not fitting its own config) becomes an
    InputError naming ``path``."""
    payload = load(path)
    config = payload["config"]
    try:
        model = build_model(schedule_of(config), num_classes=len(payload["classes"]) + 1, input=config["input"],
                            frozen_norm=payload["backbone_init"] != RANDOM_INIT)
        model.load_state_dict(payload["model"])
    except (ValueError, RuntimeError, KeyError, TypeError) as exc:
        raise InputError(f"{path}: checkpoint does not fit its model config ({first_line(exc)})") from None
    return model, payload
