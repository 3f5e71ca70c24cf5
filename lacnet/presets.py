"""Named training presets: the paper's schedule and a small one that trains on two CPU cores."""
from __future__ import annotations

from dataclasses import asdict, dataclass

from manifests.errors import InputError


@dataclass
class Schedule:
    """Model size, the options beyond the paper, and the optimisation schedule; ``batch_size``
    is the global batch (all ranks). A preset names one; ``lacnet.train.TrainConfig`` extends it
    with the run's own settings.

    Options beyond the paper (all off in ``paper``): ``mask_scales`` and ``upsample``
    (:class:`lacnet.model.LACNet`); ``loss`` ``"bce"`` (the paper) or ``"bce+dice"`` (plus a soft
    Dice term on the amodal mask); ``hidden_weight``, the BCE weight of the amodal mask's hidden
    pixels (1 = the paper); ``union_visible``, whether prediction adds the fed visible mask to
    the amodal one (the public code's post-processing); ``flip_average``, whether prediction
    averages the amodal probabilities of each crop and of its mirror image (flipped left-right,
    predicted, flipped back): test-time augmentation at twice the model's prediction cost (the
    grasp commands leave it off unless asked: ``amodal.predictors.GRASP_FLIP_AVERAGE``).
    """

    backbone: str
    size: int
    mask_scales: bool
    upsample: str
    loss: str
    hidden_weight: float
    union_visible: bool
    flip_average: bool
    batch_size: int
    steps: int
    lr: float
    betas: tuple[float, float]
    weight_decay: float
    warmup_steps: int
    checkpoint_every: int
    val_every: int
    val_images: int
    log_every: int
    num_workers: int


@dataclass
class Preset(Schedule):
    """A named :class:`Schedule`."""

    name: str


PAPER_OPTIONS = {"mask_scales": False, "upsample": "nearest", "loss": "bce", "hidden_weight": 1.0,
                 "union_visible": False, "flip_average": False}

PAPER = Preset(
    name="paper", backbone="resnet50", size=256, **PAPER_OPTIONS, batch_size=32, steps=100_000, lr=3e-4,
    betas=(0.9, 0.95), weight_decay=0.01, warmup_steps=5_000, checkpoint_every=2_000,
    val_every=5_000, val_images=500, log_every=50, num_workers=8)

# On this project's 2-core machine a step of 16 RGB-D crops at 128x128 takes about 1.1-1.2 s in
# float32 when the cores are free (13-15 samples/s), so the 600 steps (9,600 crops) take 11-13
# minutes; with bf16 autocast, which this CPU computes natively (``lacnet.train.amp_settings``),
# about 0.95 s (16-17 samples/s, 9.7 minutes in the demo). Other jobs on the machine slow it
# down several times (benchmarks/train.py prints the rates).
# Four of its options beyond the paper (mask at every decoder scale, bilinear logits, BCE + Dice,
# union with the visible mask) together took the demo's held-out mIoU full / occ from 71.1 / 23.5
# (the paper's options, same data, budget and seed) to 82.3 / 27.0. The fifth, the hidden-pixel
# weight, trades full masks for hidden parts and grasp points: over three seeds, weight 1 / 2 / 3
# gave mIoU full 82.9 / 82.1 / 81.5, occ 25.6 / 26.2 / 26.5 and 41 / 46 / 52 Good grasps of 120.
# Weight 2 is the one that keeps both mIoU leads over the simple baselines and doubles the
# visible centre's grasps on those seeds (on three seeds drawn after that choice: both leads, and
# 1.8x the visible centre's grasps); README, "What the demo shows".
# The sixth, averaging each crop's prediction with its mirror image's, costs nothing in training
# and raised held-out mIoU full / occ on all six demo seeds checked (0 to 50: +0.5 to +0.7 / +0.2
# to +1.3, means +0.6 / +0.7; the figures above are without it). Grasp replays leave it off
# (``amodal.predictors.GRASP_FLIP_AVERAGE``): it cost the raw-frame chain Good grasps.
CPU_SMALL = Preset(
    name="cpu-small", backbone="resnet18", size=128, mask_scales=True, upsample="bilinear", loss="bce+dice",
    hidden_weight=2.0, union_visible=True, flip_average=True, batch_size=16, steps=600, lr=1e-3,
    betas=(0.9, 0.95), weight_decay=0.01, warmup_steps=50, checkpoint_every=100,
    val_every=200, val_images=40, log_every=10, num_workers=1)

PRESETS = {p.name: p for p in (PAPER, CPU_SMALL)}


def get_preset(name: str) -> Preset:
    """The preset called ``name``; InputError listing the known ones otherwise."""
    if name not in PRESETS:
        raise InputError(f"preset {name!r}: expected one of {', '.join(PRESETS)}")
    return PRESETS[name]


def preset_values(preset: object, overrides: dict) -> dict:
    """A preset dataclass's fields (its ``name`` left out) with the ``overrides`` that are not
    None applied: what a run's config starts from (LAC-Net's and the segmenter's)."""
    values = {k: v for k, v in asdict(preset).items() if k != "name"}
    values.update({k: v for k, v in overrides.items() if v is not None})
    return values
