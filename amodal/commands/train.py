"""``amodal train``: train LAC-Net on a manifest (one process, or under ``torchrun`` with DDP)."""
from __future__ import annotations

import argparse
import dataclasses

from amodal.commands.options import add_dataset, add_image_augment, on_off
from lacnet.crop_box import CROP_BOXES
from lacnet.image_augment import ImageAugment
from lacnet.presets import BACKBONE_NAMES, LAYER4_STRIDES, PRESETS

ON_OFF = {"type": on_off, "metavar": "{on,off}"}


def _data(group: argparse._ArgumentGroup) -> None:
    add_dataset(group, help="the training dataset: its manifest.json, or the folder that holds it")
    group.add_argument("--split", default="train", help="training split (default: train)")
    group.add_argument("--val-manifest", default=None,
                       help="validation manifest; mIoU full/occ is logged every val_every steps")
    group.add_argument("--val-split", default="val", help="validation split (default: val)")
    group.add_argument("--crop-box", default="visible", choices=CROP_BOXES,
                       help="box the x2 crop is taken about: the visible mask's (default) or the "
                            "ground-truth amodal box (leaks the answer; published protocols only)")


def _model(group: argparse._ArgumentGroup) -> None:
    group.add_argument("--preset", default="paper", choices=list(PRESETS),
                       help="schedule and model size: paper (ResNet-50, 256 px, batch 32, 100K steps) or "
                            "cpu-small (ResNet-18 RGB and ResNet-10 depth encoders, 96 px, batch 16, 600 steps)")
    group.add_argument("--modality", default="rgbd", choices=["rgbd", "rgb", "depth"],
                       help="input modality (default: rgbd)")
    group.add_argument("--fusion", default="linear", choices=["linear", "conv1x1", "concat6"],
                       help="RGB-D fusion: per-stage linear (paper), one 1x1 conv after the "
                            "backbones, or a 6-channel input (default: linear)")
    group.add_argument("--backbone", default=None, choices=[b for b in BACKBONE_NAMES if b != "resnet10"],
                       help="backbone (default: the preset's)")
    group.add_argument("--backbone-weights", default=None,
                       help="torchvision ImageNet state-dict file for the backbones "
                            "(default: random init; nothing is downloaded)")


def _beyond_the_paper(group: argparse._ArgumentGroup) -> None:
    group.add_argument("--mask-scales", default=None, **ON_OFF,
                       help="feed the visible mask to the head at every decoder scale, not only at 1/16 "
                            "(default: the preset's; off in paper)")
    group.add_argument("--upsample", choices=("nearest", "bilinear"), default=None,
                       help="how the head's half-size logits are resized to the crop: nearest (the paper) "
                            "or bilinear (default: the preset's)")
    group.add_argument("--depth-backbone", choices=("same", *BACKBONE_NAMES), default=None,
                       help="the depth encoder's architecture (same: the RGB backbone's, the paper; resnet10: "
                            "one block per stage, about half ResNet-18's work) (default: the preset's)")
    group.add_argument("--layer4-stride", type=int, choices=LAYER4_STRIDES, default=None,
                       help="stride of both encoders' last stage, 1 (the paper: stage 4 at 1/16) or 2 "
                            "(torchvision's: 1/32, a quarter of its work) (default: the preset's)")
    group.add_argument("--loss", choices=("bce", "bce+dice"), default=None,
                       help="amodal loss: BCE (the paper) or BCE plus a soft Dice term (default: the preset's)")
    group.add_argument("--hidden-weight", type=float, default=None,
                       help="BCE weight of the amodal mask's hidden pixels, 1 = the paper's plain BCE "
                            "(default: the preset's)")
    group.add_argument("--union-visible", default=None, **ON_OFF,
                       help="at prediction, add the given visible mask to the amodal mask (the public "
                            "code's post-processing; recorded in the checkpoint; default: the preset's)")
    group.add_argument("--flip-average", default=None, **ON_OFF,
                       help="at prediction, average each crop's amodal probabilities with those of its "
                            "mirror image (twice the prediction cost; recorded in the checkpoint; the grasp "
                            "commands leave it off unless asked; default: the preset's, off in paper)")


def _augmentation(group: argparse._ArgumentGroup) -> None:
    add_image_augment(group, small=ImageAugment.of(PRESETS["cpu-small"]), off="paper")
    group.add_argument("--crop-jitter", type=float, default=None, metavar="J",
                       help="training only: rescale and move the box each crop is taken about by up to J of its "
                            "extent (0..0.5), as about an imperfect predicted visible mask; 0 = off (default: the "
                            "preset's, cpu-small 0.1, paper 0)")


def _schedule(group: argparse._ArgumentGroup) -> None:
    group.add_argument("--size", type=int, default=None, help="crop side in pixels (default: preset)")
    group.add_argument("--steps", type=int, default=None, help="optimiser steps (default: preset)")
    group.add_argument("--batch-size", type=int, default=None,
                       help="global batch over all processes (default: preset)")
    group.add_argument("--micro-batch", type=int, default=None,
                       help="crops per forward pass, for gradient accumulation (default: the whole "
                            "per-process batch)")
    group.add_argument("--lr", type=float, default=None, help="peak learning rate (default: preset)")
    group.add_argument("--warmup-steps", type=int, default=None, help="warm-up steps (default: preset)")
    group.add_argument("--checkpoint-every", type=int, default=None,
                       help="steps between checkpoints (default: preset)")
    group.add_argument("--val-every", type=int, default=None, help="steps between validations (default: preset)")
    group.add_argument("--val-images", type=int, default=None,
                       help="validation images used each time (default: preset)")
    group.add_argument("--log-every", type=int, default=None,
                       help="steps between metrics.jsonl records (default: preset)")
    group.add_argument("--workers", type=int, default=None, dest="num_workers",
                       help="data-loader worker processes per training process (default: preset)")


def _run(group: argparse._ArgumentGroup) -> None:
    group.add_argument("--device", default="auto", help="auto, cpu or cuda (default: auto)")
    group.add_argument("--no-amp", action="store_false", dest="amp",
                       help="train in float32 (default: mixed precision in bf16 on CUDA and on CPUs with "
                            "native bf16, AVX512-BF16 or AMX; fp16 on older GPUs)")
    group.add_argument("--seed", type=int, default=0, help="seed of init, order and augmentation")
    group.add_argument("--out", default="runs/lacnet", help="run folder (default: runs/lacnet)")
    group.add_argument("--resume", action="store_true",
                       help="continue RUN/checkpoint.pt exactly where it stopped (same options)")
    group.add_argument("--stop-after", type=int, default=None,
                       help="leave after this many steps (with a checkpoint), e.g. to fit a job's "
                            "time slot; --resume continues as if never stopped")


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``train``; every option but ``--resume`` and ``--stop-after`` is a ``TrainConfig`` field
    of the same name (dashes for underscores; ``--workers`` fills ``num_workers``)."""
    parser = sub.add_parser(
        "train", help="train LAC-Net on a manifest",
        description="Train LAC-Net on the instances of a manifest. Writes RUN/config.json, "
                    "RUN/checkpoint.pt (atomically, every few steps and at the end) and "
                    "RUN/metrics.jsonl. Run under `torchrun --nproc-per-node N amodal train ...` "
                    "for distributed data parallel training (gloo on CPU, nccl on GPU).")
    for title, add in (("data", _data), ("model", _model), ("options beyond the paper", _beyond_the_paper),
                       ("training augmentation (besides the visible-mask perturbation)", _augmentation),
                       ("schedule", _schedule), ("run", _run)):
        add(parser.add_argument_group(title))
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from amodal.evaluation.validation import instance_validation
    from lacnet.train import TrainConfig, train
    fields = {f.name for f in dataclasses.fields(TrainConfig)}
    values = {k: v for k, v in vars(args).items() if k in fields}
    config = TrainConfig.from_preset(values.pop("preset"), **values)
    path = train(config, resume=args.resume, stop_after=args.stop_after, validate=instance_validation(config))
    print(f"wrote {path}")
    return 0
