"""The segmenter: a torchvision Mask R-CNN on a ResNet-FPN backbone, built without any
downloaded weights, for RGB-D (4 channels, as UOAIS-Net) or RGB input.

``model(images)`` / ``model(images, targets)`` follow torchvision's detection API: ``images`` a
list of (C, H, W) float32 tensors, C = 4 for ``rgbd`` (R, G, B in 0..1, then depth mapped to
0..1 by ``amodal.segment.data``: holes inpainted, metres clipped to [0.25, 1.5] m) or 3 for ``rgb``. The
model's own transform normalises each channel with :func:`input_stats` (ImageNet mean / std
for RGB, 0.5 / 0.5 for depth, so depth reaches the network in [-1, 1]) and resizes to the
schedule's ``min_size`` / ``max_size``. Classes: index 0 is the background, 1..C the
manifest's categories in the order the checkpoint records. With the schedule's
``shared_heads`` the box, mask and score heads are shared by all categories (``amodal.segment.heads``).
The backbone is a torchvision ResNet, optionally narrowed (the schedule's ``backbone_width``
channels at layer1 instead of 64; ImageNet weights fit only 64), with an FPN on layers 1-4.

Normalisation layers: trainable ``BatchNorm2d`` when the backbone starts from random weights;
``FrozenBatchNorm2d`` (ImageNet statistics kept) when it starts from ``--backbone-weights``,
torchvision's choice for each case. Every backbone layer is trained in both.
"""
from __future__ import annotations

import os
from dataclasses import fields

import torch
from torch import Tensor, nn
from torchvision.models import ResNet
from torchvision.models.detection import MaskRCNN
from torchvision.models.detection.anchor_utils import AnchorGenerator
from torchvision.models.detection.backbone_utils import BackboneWithFPN
from torchvision.models.detection.faster_rcnn import FastRCNNPredictor, TwoMLPHead
from torchvision.models.detection.mask_rcnn import MaskRCNNHeads, MaskRCNNPredictor
from torchvision.models.detection.rpn import RPNHead
from torchvision.ops import MultiScaleRoIAlign
from torchvision.ops.misc import FrozenBatchNorm2d

from amodal.segment.heads import SharedBoxPredictor, SharedMaskPredictor, score_by_foreground
from amodal.segment.presets import Schedule
from lacnet.data import IMAGENET_MEAN, IMAGENET_STD
from lacnet.model import BACKBONES, load_backbone_state
from manifests.errors import ConfigError, InputError

INPUTS = ("rgbd", "rgb")
ASPECT_RATIOS = (0.5, 1.0, 2.0)
STANDARD_WIDTH = 64
FEATURE_MAPS = ["0", "1", "2", "3"]


def input_channels(input: str) -> int:
    """4 for ``rgbd``, 3 for ``rgb``; ConfigError otherwise."""
    if input not in INPUTS:
        raise ConfigError("input", input, f"expected one of {', '.join(INPUTS)}")
    return 4 if input == "rgbd" else 3


def input_stats(input: str) -> tuple[list[float], list[float]]:
    """(image_mean, image_std), one value per input channel (module docstring)."""
    mean, std = IMAGENET_MEAN.tolist(), IMAGENET_STD.tolist()
    if input_channels(input) == 4:
        return mean + [0.5], std + [0.5]
    return mean, std


def schedule_of(config: dict) -> Schedule:
    """The :class:`Schedule` fields of a config dict (a checkpoint's, say) as a Schedule; a field
    with a default that the dict lacks (made before the field) takes its default."""
    return Schedule(**{f.name: config[f.name] for f in fields(Schedule) if f.name in config})


def widen_stem(conv: nn.Conv2d, pretrained: bool) -> nn.Conv2d:
    """conv1 with a fourth (depth) input channel: pretrained RGB filters copied and the depth
    filter set to their mean over R, G, B; torchvision's initialisation for random weights."""
    wide = nn.Conv2d(4, conv.out_channels, kernel_size=conv.kernel_size, stride=conv.stride,
                     padding=conv.padding, bias=False)
    with torch.no_grad():
        if pretrained:
            wide.weight[:, :3] = conv.weight
            wide.weight[:, 3:] = conv.weight.mean(dim=1, keepdim=True)
        else:
            nn.init.kaiming_normal_(wide.weight, mode="fan_out", nonlinearity="relu")
    return wide


def narrow(net: ResNet, width: int) -> None:
    """Rebuild ``net``'s stem and four stages with ``width`` channels at layer1 (doubling per
    stage) instead of torchvision's 64, same blocks and initialisation (``fc`` is never used)."""
    block = type(net.layer1[0])
    norm = net._norm_layer
    net.inplanes = width
    net.conv1 = nn.Conv2d(3, width, kernel_size=7, stride=2, padding=3, bias=False)
    net.bn1 = norm(width)
    for k in range(4):
        stage = getattr(net, f"layer{k + 1}")
        setattr(net, f"layer{k + 1}", net._make_layer(block, width * 2 ** k, len(stage), stride=1 if k == 0 else 2))
    for module in net.modules():
        if isinstance(module, nn.Conv2d):
            nn.init.kaiming_normal_(module.weight, mode="fan_out", nonlinearity="relu")


def fit_backbone_state(net: ResNet, state: dict[str, Tensor], source: str, arch: str) -> None:
    """Load an ImageNet ResNet state dict (its ``fc`` layer ignored) into ``net``; InputError
    naming ``source`` (the file) when a backbone weight is missing, extra or of another shape."""
    kept = {k: v for k, v in state.items() if not k.startswith("fc.")}
    try:
        missing, unexpected = net.load_state_dict(kept, strict=False)
    except RuntimeError as exc:
        reason = next((line.strip() for line in str(exc).splitlines()[1:] if line.strip()), str(exc))
        raise InputError(f"{source}: backbone weights do not fit {arch} ({reason})") from None
    missing = [k for k in missing if not k.startswith("fc.")]
    if missing or unexpected:
        raise InputError(f"{source}: backbone weights do not fit {arch} (missing "
                         f"{', '.join(missing[:3]) or 'none'}; unexpected {', '.join(unexpected[:3]) or 'none'})")


def resnet_fpn(schedule: Schedule, input: str, *, state: dict[str, Tensor] | None, frozen_norm: bool,
               source: str) -> BackboneWithFPN:
    """The ResNet (``state`` loaded, conv1 widened for RGB-D) with an FPN of ``fpn_channels``
    on layers 1-4."""
    if schedule.backbone not in BACKBONES:
        raise ConfigError("backbone", schedule.backbone, f"expected one of {', '.join(BACKBONES)}")
    net = BACKBONES[schedule.backbone](weights=None, norm_layer=FrozenBatchNorm2d if frozen_norm else nn.BatchNorm2d)
    if schedule.backbone_width != STANDARD_WIDTH:
        narrow(net, schedule.backbone_width)
    if state is not None:
        fit_backbone_state(net, state, source, schedule.backbone)
    if input_channels(input) == 4:
        net.conv1 = widen_stem(net.conv1, state is not None)
    stage2 = net.inplanes // 8
    return BackboneWithFPN(net, {f"layer{k}": str(k - 1) for k in range(1, 5)},
                           [stage2 * 2 ** i for i in range(4)], schedule.fpn_channels)


def build_model(schedule: Schedule, *, num_classes: int, input: str = "rgbd",
                backbone_state: dict[str, Tensor] | None = None, frozen_norm: bool | None = None,
                source: str = "backbone weights") -> MaskRCNN:
    """Mask R-CNN for ``num_classes`` classes (background included) laid out by ``schedule``.

    ``backbone_state``: a torchvision ImageNet ResNet state dict to start the backbone from
    (random otherwise; ``source`` names it in errors; read it with :func:`read_backbone`).
    ``frozen_norm``: whether the backbone's batch norms are frozen (module docstring); default:
    whether ``backbone_state`` is given. A model rebuilt from a checkpoint passes it explicitly.
    """
    if num_classes < 2:
        raise ConfigError("num_classes", num_classes, "need >= 2 (background and one category)")
    frozen = backbone_state is not None if frozen_norm is None else frozen_norm
    backbone = resnet_fpn(schedule, input, state=backbone_state, frozen_norm=frozen, source=source)
    mean, std = input_stats(input)
    c = schedule.fpn_channels
    levels = len(schedule.anchor_sizes)
    anchors = AnchorGenerator(tuple((int(s),) for s in schedule.anchor_sizes), (ASPECT_RATIOS,) * levels)
    box_predictor = SharedBoxPredictor if schedule.shared_heads else FastRCNNPredictor
    mask_predictor = SharedMaskPredictor if schedule.shared_heads else MaskRCNNPredictor
    model = MaskRCNN(
        backbone, num_classes=None, min_size=schedule.min_size, max_size=schedule.max_size,
        image_mean=mean, image_std=std, rpn_anchor_generator=anchors,
        rpn_head=RPNHead(c, len(ASPECT_RATIOS)),
        rpn_pre_nms_top_n_train=schedule.rpn_pre_nms_train, rpn_post_nms_top_n_train=schedule.rpn_post_nms_train,
        rpn_pre_nms_top_n_test=schedule.rpn_pre_nms_test, rpn_post_nms_top_n_test=schedule.rpn_post_nms_test,
        rpn_batch_size_per_image=schedule.rpn_batch_per_image,
        box_roi_pool=MultiScaleRoIAlign(FEATURE_MAPS, output_size=7, sampling_ratio=2),
        box_head=TwoMLPHead(c * 7 * 7, schedule.box_head_dim),
        box_predictor=box_predictor(schedule.box_head_dim, num_classes),
        box_batch_size_per_image=schedule.box_batch_per_image,
        box_detections_per_img=schedule.detections_per_image,
        mask_roi_pool=MultiScaleRoIAlign(FEATURE_MAPS, output_size=14, sampling_ratio=2),
        mask_head=MaskRCNNHeads(c, (schedule.mask_head_channels,) * 4, 1),
        mask_predictor=mask_predictor(schedule.mask_head_channels, schedule.mask_head_channels, num_classes))
    if schedule.shared_heads:
        score_by_foreground(model.roi_heads)
    return model


def read_backbone(path: str | os.PathLike) -> tuple[dict[str, Tensor], str]:
    """A user's torchvision ImageNet ResNet state-dict file and its ``sha256:<hex>`` (the record);
    InputError naming ``path`` when unreadable or not a ResNet state dict."""
    state, digest = load_backbone_state(path)
    return state, f"sha256:{digest}"
