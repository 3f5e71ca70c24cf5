"""``amodal train``: train LAC-Net on a manifest (one process, or under ``torchrun`` with DDP)."""
from __future__ import annotations

import argparse

from lacnet.crop_box import CROP_BOXES
from lacnet.presets import BACKBONE_NAMES, LAYER4_STRIDES, PRESETS


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``train``."""
    parser = sub.add_parser(
        "train", help="train LAC-Net on a manifest",
        description="Train LAC-Net on the instances of a manifest. Writes RUN/config.json, "
                    "RUN/checkpoint.pt (atomically, every few steps and at the end) and "
                    "RUN/metrics.jsonl. Run under `torchrun --nproc-per-node N amodal train ...` "
                    "for distributed data parallel training (gloo on CPU, nccl on GPU).")
    parser.add_argument("--manifest", required=True, help="training manifest.json (or its folder)")
    parser.add_argument("--split", default="train", help="training split (default: train)")
    parser.add_argument("--val-manifest", default=None,
                        help="validation manifest; mIoU full/occ is logged every val_every steps")
    parser.add_argument("--val-split", default="val", help="validation split (default: val)")
    parser.add_argument("--preset", default="paper", choices=list(PRESETS),
                        help="schedule and model size: paper (ResNet-50, 256 px, batch 32, 100K "
                             "steps) or cpu-small (ResNet-18 RGB and ResNet-10 depth encoders, 96 px, batch 16, 600 steps)")
    parser.add_argument("--modality", default="rgbd", choices=["rgbd", "rgb", "depth"],
                        help="input modality (default: rgbd)")
    parser.add_argument("--fusion", default="linear", choices=["linear", "conv1x1", "concat6"],
                        help="RGB-D fusion: per-stage linear (paper), one 1x1 conv after the "
                             "backbones, or a 6-channel input (default: linear)")
    parser.add_argument("--backbone", default=None, choices=[b for b in BACKBONE_NAMES if b != "resnet10"],
                        help="backbone (default: the preset's)")
    parser.add_argument("--backbone-weights", default=None,
                        help="torchvision ImageNet state-dict file for the backbones "
                             "(default: random init; nothing is downloaded)")
    parser.add_argument("--crop-box", default="visible", choices=CROP_BOXES,
                        help="box the x2 crop is taken about: the visible mask's (default) or the "
                             "ground-truth amodal box (leaks the answer; published protocols only)")
    parser.add_argument("--mask-scales", choices=("on", "off"), default=None,
                        help="beyond the paper: feed the visible mask to the head at every decoder scale, "
                             "not only at 1/16 (default: the preset's; off in paper)")
    parser.add_argument("--upsample", choices=("nearest", "bilinear"), default=None,
                        help="how the head's half-size logits are resized to the crop: nearest (the paper) "
                             "or bilinear (default: the preset's)")
    parser.add_argument("--depth-backbone", choices=("same", *BACKBONE_NAMES), default=None,
                        help="beyond the paper: the depth encoder's architecture (same: the RGB backbone's, "
                             "the paper; resnet10: one block per stage, about half ResNet-18's work) "
                             "(default: the preset's)")
    parser.add_argument("--layer4-stride", type=int, choices=LAYER4_STRIDES, default=None,
                        help="beyond the paper: stride of both encoders' last stage, 1 (the paper: stage 4 at "
                             "1/16) or 2 (torchvision's: 1/32, a quarter of its work) (default: the preset's)")
    parser.add_argument("--loss", choices=("bce", "bce+dice"), default=None,
                        help="amodal loss: BCE (the paper) or BCE plus a soft Dice term (default: the preset's)")
    parser.add_argument("--hidden-weight", type=float, default=None,
                        help="BCE weight of the amodal mask's hidden pixels, 1 = the paper's plain BCE "
                             "(default: the preset's)")
    parser.add_argument("--union-visible", choices=("on", "off"), default=None,
                        help="at prediction, add the given visible mask to the amodal mask (the public "
                             "code's post-processing; recorded in the checkpoint; default: the preset's)")
    parser.add_argument("--flip-average", choices=("on", "off"), default=None,
                        help="at prediction, average each crop's amodal probabilities with those of its "
                             "mirror image (twice the prediction cost; recorded in the checkpoint; "
                             "the grasp commands leave it off unless asked; default: the preset's, off "
                             "in paper)")
    parser.add_argument("--size", type=int, default=None, help="crop side in pixels (default: preset)")
    parser.add_argument("--steps", type=int, default=None, help="optimiser steps (default: preset)")
    parser.add_argument("--batch-size", type=int, default=None,
                        help="global batch over all processes (default: preset)")
    parser.add_argument("--micro-batch", type=int, default=None,
                        help="crops per forward pass, for gradient accumulation "
                             "(default: the whole per-process batch)")
    parser.add_argument("--lr", type=float, default=None, help="peak learning rate (default: preset)")
    parser.add_argument("--warmup-steps", type=int, default=None, help="warm-up steps (default: preset)")
    parser.add_argument("--checkpoint-every", type=int, default=None,
                        help="steps between checkpoints (default: preset)")
    parser.add_argument("--val-every", type=int, default=None,
                        help="steps between validations (default: preset)")
    parser.add_argument("--val-images", type=int, default=None,
                        help="validation images used each time (default: preset)")
    parser.add_argument("--log-every", type=int, default=None,
                        help="steps between metrics.jsonl records (default: preset)")
    parser.add_argument("--workers", type=int, default=None, dest="num_workers",
                        help="data-loader worker processes per training process (default: preset)")
    parser.add_argument("--device", default="auto", help="auto, cpu or cuda (default: auto)")
    parser.add_argument("--no-amp", action="store_true", help="train in float32 (default: mixed precision in bf16 on CUDA and on CPUs with native bf16, AVX512-BF16 or AMX; fp16 on older GPUs)")
    parser.add_argument("--seed", type=int, default=0, help="seed of init, order and augmentation")
    parser.add_argument("--out", default="runs/lacnet", help="run folder (default: runs/lacnet)")
    parser.add_argument("--resume", action="store_true",
                        help="continue RUN/checkpoint.pt exactly where it stopped (same options)")
    parser.add_argument("--stop-after", type=int, default=None,
                        help="leave after this many steps (with a checkpoint), e.g. to fit a job's "
                             "time slot; --resume continues as if never stopped")
    parser.set_defaults(func=run)


def on_off(value: str | None) -> bool | None:
    """An on/off option as a bool; None (not given) keeps the preset's."""
    return None if value is None else value == "on"


def run(args: argparse.Namespace) -> int:
    from lacnet.train import TrainConfig, train
    config = TrainConfig.from_preset(
        args.preset, manifest=args.manifest, out=args.out, split=args.split,
        val_manifest=args.val_manifest, val_split=args.val_split, modality=args.modality,
        fusion=args.fusion, backbone=args.backbone, backbone_weights=args.backbone_weights,
        crop_box=args.crop_box, size=args.size, steps=args.steps, batch_size=args.batch_size,
        micro_batch=args.micro_batch, lr=args.lr, warmup_steps=args.warmup_steps,
        checkpoint_every=args.checkpoint_every, val_every=args.val_every,
        val_images=args.val_images, log_every=args.log_every, num_workers=args.num_workers,
        device=args.device, amp=not args.no_amp, seed=args.seed,
        mask_scales=on_off(args.mask_scales), upsample=args.upsample, depth_backbone=args.depth_backbone,
        layer4_stride=args.layer4_stride, loss=args.loss,
        hidden_weight=args.hidden_weight, union_visible=on_off(args.union_visible),
        flip_average=on_off(args.flip_average))
    path = train(config, resume=args.resume, stop_after=args.stop_after)
    print(f"wrote {path}")
    return 0
