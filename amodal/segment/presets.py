"""Named segmenter presets: torchvision's ResNet-50-FPN Mask R-CNN for GPUs and a narrow
ResNet-18-FPN one that trains on two CPU cores."""
from __future__ import annotations

from dataclasses import asdict, dataclass, field

from lacnet.image_augment import KINECT_LIKE
from lacnet.schedule import TrainingSchedule
from manifests.errors import InputError


@dataclass
class Schedule(TrainingSchedule):
    """Model size, the training augmentation and the optimisation schedule (the fields every trainer
    shares: :class:`lacnet.schedule.TrainingSchedule`; ``grad_clip`` the segmenter's own); a preset
    names one and ``amodal.segment.train.TrainConfig`` extends it with the run's own settings.

    Model (``amodal.segment.model.build_model``): ``backbone`` a torchvision ResNet with
``backbone_width`` channels at layer1, doubling per stage (torchvision: 64; only 64 takes
ImageNet weights); ``fpn_channels``
    the FPN's width (torchvision: 256), also the RPN head's; ``anchor_sizes`` one anchor side
    in pixels per FPN level P2..P6 (three aspect ratios each); ``box_head_dim`` the width of
    the box head's two fully connected layers (1024); ``mask_head_channels`` the width of the
    mask head's four 3x3 convolutions (256); ``shared_heads``: one box regression, one mask and a
foreground score for all categories instead of one per category (``amodal.segment.heads``; torchvision:
per category). ``min_size`` / ``max_size``: images are resized
    so that the short side is ``min_size`` unless the long side would pass ``max_size``.
    RPN / RoI budgets: proposals kept before and after NMS per image, in training and at
    prediction; anchors and RoIs sampled per image for the losses; detections kept per image.

    Optimisation: AdamW with ``lr``, ``weight_decay``; linear warm-up over ``warmup_steps``
    then linear decay to 0 at ``steps``; gradients clipped to norm ``grad_clip``;
    ``batch_size`` images per step.

    Training augmentation beyond the horizontal flip (off in ``resnet50-fpn``; on in ``cpu-small``,
    to meet real frames): the photometric fields of :class:`lacnet.image_augment.ImageAugment` and
    ``scale_jitter`` s, each image and its masks scaled by a factor in 1 +- s and cropped or padded
    back to its size (``lacnet.image_augment.scale_crop``); absent in configs made before them = off.
    """

    backbone: str
    backbone_width: int
    fpn_channels: int
    anchor_sizes: tuple[int, ...]
    box_head_dim: int
    mask_head_channels: int
    shared_heads: bool
    min_size: int
    max_size: int
    rpn_pre_nms_train: int
    rpn_post_nms_train: int
    rpn_pre_nms_test: int
    rpn_post_nms_test: int
    rpn_batch_per_image: int
    box_batch_per_image: int
    detections_per_image: int
    grad_clip: float
    scale_jitter: float = field(default=0.0, kw_only=True)


@dataclass
class Preset(Schedule):
    """A named :class:`Schedule`."""

    name: str


# torchvision's maskrcnn_resnet50_fpn layout and defaults (800 px short side, 2000 / 1000
# proposals, 512 RoIs per image); the schedule is a short GPU run of 8 images a step.
RESNET50_FPN = Preset(
    name="resnet50-fpn", backbone="resnet50", backbone_width=64, fpn_channels=256, anchor_sizes=(32, 64, 128, 256, 512),
    box_head_dim=1024, mask_head_channels=256, shared_heads=False, min_size=800, max_size=1333,
    rpn_pre_nms_train=2000, rpn_post_nms_train=2000, rpn_pre_nms_test=1000, rpn_post_nms_test=1000,
    rpn_batch_per_image=256, box_batch_per_image=512, detections_per_image=100,
    batch_size=8, steps=20_000, lr=2e-4, weight_decay=1e-4, warmup_steps=500, grad_clip=10.0,
    checkpoint_every=1_000, log_every=20, val_every=2_000, val_images=100, num_workers=4)

# Sized for the demo's 320x240 foam scenes (14 classes) on two CPU cores: a ResNet-18 at half
# torchvision's width with a 32-channel FPN, images at 192x256, shared heads,
# 128 RoIs per image from 300 proposals, batch 2, the demo's number of steps. Beside other jobs
# run it with OMP_NUM_THREADS=1. benchmarks/segment.py prints the cost per image; docs/RESULTS.md
# what it finds, docs/EXPERIMENTS.md how it was chosen and what the sizing rests on.
# It trains with the Kinect-like augmentation (lacnet.image_augment.KINECT_LIKE), scales of 0.75-1.25
# and the colour dropped from half of its images (grey 0.5: without it, it learnt that objects are
# saturated and missed the white, grey and black ones of real frames): the demo runs it on real frames.
CPU_SMALL = Preset(
    name="cpu-small", backbone="resnet18", backbone_width=32, fpn_channels=32, anchor_sizes=(16, 32, 64, 128, 256),
    box_head_dim=256, mask_head_channels=32, shared_heads=True, min_size=192, max_size=256,
    rpn_pre_nms_train=300, rpn_post_nms_train=300, rpn_pre_nms_test=300, rpn_post_nms_test=100,
    rpn_batch_per_image=128, box_batch_per_image=128, detections_per_image=30,
    batch_size=2, steps=1_030, lr=2e-3, weight_decay=1e-4, warmup_steps=30, grad_clip=10.0,
    checkpoint_every=100, log_every=10, val_every=1_000, val_images=24, num_workers=0, scale_jitter=0.25,
    **(asdict(KINECT_LIKE) | {"grey": 0.5}))

PRESETS = {p.name: p for p in (CPU_SMALL, RESNET50_FPN)}

SCORE_THRESHOLD = 0.5  # by default prediction keeps the detections scoring above this


def get_preset(name: str) -> Preset:
    """The preset called ``name``; InputError listing the known ones otherwise."""
    if name not in PRESETS:
        raise InputError(f"segmenter preset {name!r}: expected one of {', '.join(PRESETS)}")
    return PRESETS[name]
