"""Named training presets: the paper's schedule and a small one that trains on two CPU cores."""
from __future__ import annotations

from dataclasses import asdict, dataclass, field

from lacnet.image_augment import KINECT_LIKE
from lacnet.schedule import TrainingSchedule
from manifests.errors import InputError

# the architectures the model offers (``lacnet.model.BACKBONES``), named here without torch for the CLI
BACKBONE_NAMES = ("resnet10", "resnet18", "resnet34", "resnet50")
LAYER4_STRIDES = (1, 2)


@dataclass
class Schedule(TrainingSchedule):
    """Model size, the options beyond the paper, the training augmentation and the optimisation
    schedule (the fields every trainer shares: :class:`lacnet.schedule.TrainingSchedule`; AdamW's
    ``betas`` LAC-Net's own); ``batch_size`` is the global batch (all ranks). A preset names one;
    ``lacnet.train.TrainConfig`` extends it with the run's own settings.

    Training augmentation beyond the visible-mask perturbation (all off in ``paper``; on in
    ``cpu-small``, to meet real frames): the photometric fields of
    :class:`lacnet.image_augment.ImageAugment`, applied to each crop's window of the image, and
    ``crop_jitter``, how far the box a crop is taken about is rescaled and moved (a fraction of its
    extent, ``lacnet.image_augment.jitter_box``); absent in configs made before them = off.

    Options beyond the paper (all off in ``paper``): ``mask_scales``, ``upsample``,
    ``depth_backbone`` (the depth encoder's own architecture; ``"same"``: the paper's, the RGB
    ``backbone``) and ``layer4_stride`` (the paper's 1, or 2) (:class:`lacnet.model.LACNet`);
    ``loss`` ``"bce"`` (the paper) or ``"bce+dice"`` (plus a soft Dice term on the amodal mask);
    ``hidden_weight``, the BCE weight of the amodal mask's hidden pixels (1 = the paper);
    ``union_visible``, whether prediction adds the fed visible mask to the amodal one (the public
    code's post-processing); ``flip_average``, whether prediction averages the amodal probabilities
    of each crop and of its mirror image (flipped left-right, predicted, flipped back): test-time
    augmentation at twice the model's prediction cost (the grasp commands leave it off unless
    asked: ``amodal.predictors.GRASP_FLIP_AVERAGE``).
    """

    backbone: str
    size: int
    mask_scales: bool
    upsample: str
    depth_backbone: str
    layer4_stride: int
    loss: str
    hidden_weight: float
    union_visible: bool
    flip_average: bool
    betas: tuple[float, float]
    crop_jitter: float = field(default=0.0, kw_only=True)


@dataclass
class Preset(Schedule):
    """A named :class:`Schedule`."""

    name: str


PAPER_OPTIONS = {"mask_scales": False, "upsample": "nearest", "depth_backbone": "same", "layer4_stride": 1,
                 "loss": "bce", "hidden_weight": 1.0, "union_visible": False, "flip_average": False}

PAPER = Preset(
    name="paper", backbone="resnet50", size=256, **PAPER_OPTIONS, batch_size=32, steps=100_000, lr=3e-4,
    betas=(0.9, 0.95), weight_decay=0.01, warmup_steps=5_000, checkpoint_every=2_000,
    val_every=5_000, val_images=500, log_every=50, num_workers=8)

# Sized to train in minutes on two CPU cores of either kind (AVX2 only, or AMX with bf16): the RGB
# encoder a ResNet-18, the depth encoder a ResNet-10 (same channels, one block per stage), both
# with layer4 at torchvision's stride 2, 96 px crops. Every option beyond the paper is on; the grasp
# commands predict without the mirror-image average (``amodal.predictors.GRASP_FLIP_AVERAGE``).
# docs/EXPERIMENTS.md has what each choice measured and what a step costs against the paper's
# layout; benchmarks/train.py prints the cost per crop. It trains with the Kinect-like augmentation
# (lacnet.image_augment.KINECT_LIKE) and crops about boxes jittered by up to 10 %, for real frames.
CPU_SMALL = Preset(
    name="cpu-small", backbone="resnet18", size=96, mask_scales=True, upsample="bilinear", depth_backbone="resnet10",
    layer4_stride=2, loss="bce+dice", hidden_weight=2.0, union_visible=True, flip_average=True, batch_size=16,
    steps=600, lr=1e-3, betas=(0.9, 0.95), weight_decay=0.01, warmup_steps=50, checkpoint_every=100,
    val_every=200, val_images=40, log_every=10, num_workers=1, crop_jitter=0.1, **asdict(KINECT_LIKE))

PRESETS = {p.name: p for p in (PAPER, CPU_SMALL)}


def get_preset(name: str) -> Preset:
    """The preset called ``name``; InputError listing the known ones otherwise."""
    if name not in PRESETS:
        raise InputError(f"preset {name!r}: expected one of {', '.join(PRESETS)}")
    return PRESETS[name]

