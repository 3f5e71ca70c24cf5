"""``amodal segment``: train the visible-instance segmenter (Mask R-CNN) and predict with it."""
from __future__ import annotations

import argparse
from dataclasses import fields

from amodal.commands.options import add_dataset, add_image_augment
from amodal.segment.presets import PRESETS, SCORE_THRESHOLD
from lacnet.image_augment import ImageAugment
from lacnet.presets import BACKBONE_NAMES


def size_pair(text: str) -> tuple[int, int]:
    """``SHORT`` or ``SHORT:LONG`` (pixels) as (min_size, max_size); a bare SHORT allows a long
    side of 4/3 SHORT (a 4:3 frame at SHORT rows)."""
    short, _, long = text.partition(":")
    try:
        pair = (int(short), int(long) if long else -(-int(short) * 4 // 3))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected SHORT or SHORT:LONG pixels, got {text!r}") from None
    if min(pair) < 1:
        raise argparse.ArgumentTypeError(f"sizes must be >= 1 pixel, got {text!r}")
    return pair


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``segment`` with ``train`` and ``predict``."""
    parser = sub.add_parser(
        "segment", help="train the visible-instance segmenter or predict visible masks with it",
        description="A torchvision Mask R-CNN (no downloaded weights) that finds the visible mask, class "
                    "and score of each object instance in an RGB-D (or RGB) image; its detections files "
                    "feed 'amodal eval --visible'.")
    commands = parser.add_subparsers(dest="segment_command", metavar="SUBCOMMAND", required=True)
    add_train(commands)
    add_predict(commands)


def add_train(commands: argparse._SubParsersAction) -> None:
    """Add ``segment train``."""
    parser = commands.add_parser(
        "train", help="train the segmenter on the visible masks of a manifest",
        description="Train Mask R-CNN on the visible instance masks of a manifest (targets: the visible "
                    "masks, their boxes and categories; classes: the manifest's categories). Writes "
                    "RUN/config.json, RUN/checkpoint.pt (atomically, every few steps and at the end) and "
                    "RUN/metrics.jsonl. Seeded and deterministic; --resume continues bit for bit.")
    add_dataset(parser, help="the training dataset: its manifest.json, or the folder that holds it")
    parser.add_argument("--split", default="train", help="training split (default: train)")
    parser.add_argument("--out", required=True, help="run folder (RUN)")
    parser.add_argument("--preset", default="cpu-small", choices=list(PRESETS),
                        help="model size and schedule: cpu-small (narrow ResNet-18-FPN sized to train in "
                             "minutes on two CPU cores at 192x256) or resnet50-fpn (torchvision's "
                             "ResNet-50-FPN layout at 800 px, for GPUs) (default: cpu-small)")
    parser.add_argument("--backbone", default=None, choices=BACKBONE_NAMES,
                        help="the backbone's torchvision ResNet (resnet10: one block per stage) "
                             "(default: the preset's, cpu-small resnet18)")
    parser.add_argument("--input", default="rgbd", choices=["rgbd", "rgb"],
                        help="rgbd: colour plus depth as a fourth channel, as UOAIS-Net; rgb: colour "
                             "only (default: rgbd)")
    parser.add_argument("--steps", type=int, default=None, help="optimiser steps (default: the preset's)")
    parser.add_argument("--batch-size", type=int, default=None, help="images per step (default: the preset's)")
    parser.add_argument("--size", type=size_pair, default=None, metavar="SHORT[:LONG]",
                        help="resize images so the short side is SHORT pixels unless the long side "
                             "would pass LONG (default: the preset's, cpu-small 192:256)")
    parser.add_argument("--lr", type=float, default=None, help="peak AdamW learning rate (default: the preset's)")
    parser.add_argument("--warmup-steps", type=int, default=None, help="linear warm-up steps (default: the preset's)")
    parser.add_argument("--checkpoint-every", type=int, default=None,
                        help="steps between checkpoints (default: the preset's)")
    parser.add_argument("--log-every", type=int, default=None,
                        help="steps between metrics.jsonl records (default: the preset's)")
    parser.add_argument("--val-manifest", default=None,
                        help="validation manifest: visible-mask overlap F, boundary F and F@.75 are logged "
                             "every --val-every steps and at the end (default: none)")
    parser.add_argument("--val-split", default=None, help="validation split (default: every image)")
    parser.add_argument("--val-every", type=int, default=None, help="steps between validations (default: the preset's)")
    parser.add_argument("--val-images", type=int, default=None,
                        help="validation images used each time (default: the preset's)")
    parser.add_argument("--workers", type=int, default=None, dest="num_workers",
                        help="data-loader worker processes (default: the preset's)")
    parser.add_argument("--seed", type=int, default=0, help="seed of init, order and augmentation (default: 0)")
    parser.add_argument("--backbone-weights", default=None, metavar="FILE",
                        help="your own torchvision ImageNet ResNet state-dict file for the backbone (its fc "
                             "layer ignored; for rgbd the depth filter starts as the mean of the RGB ones; "
                             "default: random init, nothing is downloaded)")
    parser.add_argument("--backbone-width", type=int, default=None,
                        help="channels of the ResNet's first stage, doubling per stage; 64 is torchvision's "
                             "and the only width --backbone-weights fit (default: the preset's)")
    parser.add_argument("--device", default="auto", help="auto, cpu or cuda (default: auto)")
    parser.add_argument("--resume", action="store_true",
                        help="continue RUN/checkpoint.pt exactly where it stopped (same options)")
    parser.add_argument("--stop-after", type=int, default=None,
                        help="leave after this many steps (with a checkpoint); --resume continues")
    augmentation = parser.add_argument_group("training augmentation (besides the horizontal flip)")
    add_image_augment(augmentation, small=ImageAugment.of(PRESETS["cpu-small"]), off="resnet50-fpn")
    augmentation.add_argument("--scale-jitter", type=float, default=None, metavar="S",
                              help="training only: scale each image and its masks by a factor drawn in 1 +- S "
                                   "(0..0.5), cropped or padded (RGB 0, depth invalid) back to its size; 0 = off "
                                   "(default: the preset's, cpu-small 0.25, resnet50-fpn 0)")
    parser.set_defaults(func=run_train)


def add_predict(commands: argparse._SubParsersAction) -> None:
    """Add ``segment predict``."""
    parser = commands.add_parser(
        "predict", help="write the visible masks a segmenter finds as a detections file",
        description="Run a segmenter checkpoint on every image of a manifest split, or on one RGB-D frame, "
                    "and write a detections .npz (per image key: masks, scores, categories), the file "
                    "'amodal eval --visible' reads. For a frame the key is the colour file's stem and "
                    "OUT's stem + '_overlay.png' shows the detections.")
    parser.add_argument("--checkpoint", required=True, help="RUN/checkpoint.pt of 'amodal segment train'")
    add_dataset(parser, required=False, help="the dataset whose images are segmented (its manifest.json or "
                                             "folder); or give one frame with --rgb and --depth")
    parser.add_argument("--rgb", help="colour image of one frame (8-bit PNG/JPEG), instead of DATASET; needs --depth")
    parser.add_argument("--split", default=None, help="with DATASET: the split (default: every image)")
    parser.add_argument("--depth", default=None,
                        help="with --rgb: depth image, single channel (16-bit PNG), 0 = invalid")
    parser.add_argument("--depth-scale", type=float, default=1e-3,
                        help="with --rgb: metres per depth count (default 0.001: millimetres)")
    parser.add_argument("--out", required=True, help="detections file to write (.npz)")
    parser.add_argument("--score-threshold", type=float, default=SCORE_THRESHOLD,
                        help=f"keep detections scoring above this, 0..1 (default: {SCORE_THRESHOLD})")
    parser.add_argument("--device", default="cpu", help="torch device: cpu, cuda, auto (default: cpu)")
    parser.set_defaults(func=run_predict)


def run_train(args: argparse.Namespace) -> int:
    from amodal.segment.train import TrainConfig, train
    min_size, max_size = args.size or (None, None)
    config = TrainConfig.from_preset(
        args.preset, manifest=args.manifest, out=args.out, split=args.split, input=args.input, backbone=args.backbone,
        steps=args.steps, batch_size=args.batch_size, min_size=min_size, max_size=max_size, lr=args.lr,
        warmup_steps=args.warmup_steps, checkpoint_every=args.checkpoint_every, log_every=args.log_every,
        val_manifest=args.val_manifest, val_split=args.val_split, val_every=args.val_every,
        val_images=args.val_images, num_workers=args.num_workers, seed=args.seed,
        backbone_weights=args.backbone_weights, backbone_width=args.backbone_width, device=args.device,
        scale_jitter=args.scale_jitter, **{f.name: getattr(args, f.name) for f in fields(ImageAugment)})
    path = train(config, resume=args.resume, stop_after=args.stop_after)
    print(f"wrote {path}")
    return 0


def run_predict(args: argparse.Namespace) -> int:
    from amodal.segment.predict import predict_frame, predict_manifest
    from manifests.errors import InputError
    if (args.manifest is None) == (args.rgb is None):
        raise InputError("amodal segment predict: give a DATASET or one frame's --rgb and --depth (one of the two)")
    if args.manifest is not None:
        if args.depth is not None:
            raise InputError("--depth goes with --rgb, not with a DATASET")
        path = predict_manifest(args.checkpoint, args.manifest, args.out, split=args.split,
                                score_threshold=args.score_threshold, device=args.device)
        print(f"wrote {path}")
        return 0
    if args.depth is None:
        raise InputError("--rgb needs --depth (the frame's depth image)")
    path, overlay = predict_frame(args.checkpoint, args.rgb, args.depth, args.out, depth_scale=args.depth_scale,
                                  score_threshold=args.score_threshold, device=args.device)
    print(f"wrote {path} and {overlay}")
    return 0
