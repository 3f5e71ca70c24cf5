"""LAC-Net: linear-fusion, visible-mask-guided completion of one object's amodal mask.

Inputs of ``LACNet.forward(rgb, depth, visible)`` for a batch of B instance crops of side S
(S divisible by 16; stage 4 runs at S/16):

- ``rgb``: (B, 3, S, S) float32, ImageNet mean/std normalised RGB (see ``lacnet.data``);
- ``depth``: (B, 1, S, S) float32, metres mapped to [-1, 1] by ``lacnet.data``'s depth window,
  repeated to 3 channels inside the model;
- ``visible``: (B, 1, S, S) float32 in {0, 1}, the visible mask that guides the completion.

Output: ``{"amodal": logits, "visible": logits}``, each (B, 1, S, S) float (pre-sigmoid).

Layout (paper, RGB-D, ResNet-50 at S=256): two torchvision ResNets (RGB, depth) with layer4 at
stride 1 give stages 256@64, 512@32, 1024@16, 2048@16; each stage is fused by a per-pixel
linear layer 2C -> C; a 1x1 adapter on stage 4 feeds the visible-mask-guided attention; the
completion head upsamples 16 -> 32 -> 64 -> 128 with skips from stages 3, 2, 1 and splits into
visible and amodal branches from the 32x32 step on. Channels follow the chosen backbone
(ResNet-18/34: 64, 128, 256, 512).

Options beyond the paper (off in the paper's layout, each recorded in the training config):
``mask_scales`` feeds the visible mask, resized, to the head at every decoder scale (S/8, S/4,
S/2) as well as at S/16; ``upsample="bilinear"`` resizes the S/2 logits to S bilinearly
instead of by nearest neighbour.
"""
from __future__ import annotations

import os
import pickle
from collections.abc import Callable
from pathlib import Path
from typing import Any

import torch
import torch.nn.functional as F
from torch import Tensor, nn
from torchvision.models import ResNet, resnet18, resnet34, resnet50
from torchvision.models.resnet import BasicBlock

from lacnet.presets import BACKBONE_NAMES, LAYER4_STRIDES
from manifests.errors import InputError
from manifests.shard import sha256_file

MODALITIES = ("rgbd", "rgb", "depth")
FUSIONS = ("linear", "conv1x1", "concat6")
UPSAMPLES = ("nearest", "bilinear")


def resnet10(*, weights: None = None, **kwargs: Any) -> ResNet:
    """A torchvision ResNet of one BasicBlock per stage (ResNet-18's channels, half its blocks):
    the narrow depth encoder of ``cpu-small``; there are no ImageNet weights for it."""
    if weights is not None:
        raise ValueError("resnet10: no pretrained weights exist")
    return ResNet(BasicBlock, [1, 1, 1, 1], **kwargs)


BACKBONES: dict[str, Callable[..., ResNet]] = dict(zip(BACKBONE_NAMES, (resnet10, resnet18, resnet34, resnet50)))


def conv_bn_relu(in_channels: int, out_channels: int) -> nn.Sequential:
    """3x3 convolution, batch norm, ReLU: the head's unit step."""
    return nn.Sequential(nn.Conv2d(in_channels, out_channels, 3, padding=1),
                         nn.BatchNorm2d(out_channels), nn.ReLU(inplace=True))


def load_backbone_state(path: str | os.PathLike) -> tuple[dict[str, Tensor], str]:
    """A torchvision ResNet state dict from a file the user has, and its sha256 (for the record)."""
    try:
        state = torch.load(path, map_location="cpu", weights_only=True)
    except (OSError, RuntimeError, ValueError, EOFError, pickle.UnpicklingError) as exc:
        raise InputError(f"{path}: cannot read backbone weights "
                         f"({(str(exc).splitlines() or [type(exc).__name__])[0]})") from None
    if not isinstance(state, dict) or "conv1.weight" not in state:
        raise InputError(f"{path}: not a torchvision ResNet state dict (no conv1.weight)")
    return state, sha256_file(Path(path))


class ResNetStages(nn.Module):
    """The four stages of a torchvision ResNet, layer4 at stride ``layer4_stride``, classifier
    dropped.

    ``forward(x)`` returns the stage outputs [layer1, layer2, layer3, layer4] at strides
    4, 8, 16, 16 (paper, ``layer4_stride=1``) or 4, 8, 16, 32 (``layer4_stride=2``, torchvision's
    own, a quarter of layer4's work) with ``self.channels`` channels.

    .. note::
        torchvision's ``replace_stride_with_dilation`` only exists for Bottleneck; like the
        public LAC-Net code we set the stride of layer4's first block to 1 without dilation,
        which works for BasicBlock (ResNet-18/34) too.
    """

    def __init__(self, *, arch: str, in_channels: int = 3, layer4_stride: int = 1,
                 state: dict[str, Tensor] | None = None) -> None:
        super().__init__()
        net = BACKBONES[arch](weights=None)
        if state is not None:
            try:
                net.load_state_dict(state)
            except RuntimeError as exc:
                raise InputError(f"backbone weights do not fit {arch}: "
                                 f"{str(exc).splitlines()[0]}") from None
        if in_channels != 3:
            net.conv1 = self._widen_stem(net.conv1, in_channels, pretrained=state is not None)
        if layer4_stride == 1:
            for module in net.layer4[0].modules():
                if isinstance(module, nn.Conv2d):
                    module.stride = (1, 1)
        self.stem = nn.Sequential(net.conv1, net.bn1, net.relu, net.maxpool)
        self.layer1, self.layer2, self.layer3, self.layer4 = (
            net.layer1, net.layer2, net.layer3, net.layer4)
        expansion = type(net.layer1[0]).expansion
        self.channels = tuple(64 * 2 ** i * expansion for i in range(4))

    @staticmethod
    def _widen_stem(conv: nn.Conv2d, in_channels: int, *, pretrained: bool) -> nn.Conv2d:
        """conv1 for ``in_channels`` inputs: pretrained RGB filters copied to every 3-channel
        group (as the public code does), else torchvision's initialisation."""
        wide = nn.Conv2d(in_channels, conv.out_channels, kernel_size=conv.kernel_size,
                         stride=conv.stride, padding=conv.padding, bias=False)
        with torch.no_grad():
            if pretrained:
                wide.weight.copy_(conv.weight.repeat(1, in_channels // 3, 1, 1))
            else:
                nn.init.kaiming_normal_(wide.weight, mode="fan_out", nonlinearity="relu")
        return wide

    def forward(self, x: Tensor) -> list[Tensor]:
        x = self.stem(x)
        stages = []
        for layer in (self.layer1, self.layer2, self.layer3, self.layer4):
            x = layer(x)
            stages.append(x)
        return stages


class LinearFusion(nn.Module):
    """concat(rgb, depth) along channels, then a per-pixel linear layer 2C -> C.

    .. note::
        The public code uses ``nn.Linear`` on permuted features; a 1x1 convolution with bias
        is the same map (same parameters) and stays in channels-last memory.
    """

    def __init__(self, channels: int) -> None:
        super().__init__()
        self.linear = nn.Conv2d(2 * channels, channels, kernel_size=1)

    def forward(self, rgb: Tensor, depth: Tensor) -> Tensor:
        return self.linear(torch.cat([rgb, depth], dim=1))


class VisibleGuidedAttention(nn.Module):
    """1x1 adapter on stage-4 features, then attention from the visible mask's prototype.

    The mask (B,1,h,w) average-pools the adapted features into one C-d prototype per instance;
    the attention map is the softmax over the h*w positions of prototype . feature.
    Returns (adapted features (B,C,h,w), attention (B,1,h,w)).
    """

    def __init__(self, channels: int) -> None:
        super().__init__()
        self.adapter = nn.Conv2d(channels, channels, kernel_size=1)

    def forward(self, features: Tensor, mask: Tensor) -> tuple[Tensor, Tensor]:
        feat = self.adapter(features)
        b, c, h, w = feat.shape
        values = feat.flatten(2)                                        # (B, C, hw)
        weights = mask.flatten(2).to(values.dtype)                      # (B, 1, hw)
        area = weights.sum(-1, keepdim=True) + 1e-6
        prototype = (values * weights).sum(-1, keepdim=True) / area              # (B, C, 1)
        attention = torch.softmax(prototype.transpose(1, 2) @ values, dim=-1)  # (B, 1, hw)
        return feat, attention.reshape(b, 1, h, w)


class MaskBranch(nn.Module):
    """One output branch from S/8 on: + stage-2 skip, up to S/4, + stage-1 skip, up to S/2;
    with ``mask_scales`` the visible mask at each of those scales is one more input channel."""

    def __init__(self, *, stage2: int, stage1: int, mask_scales: bool = False) -> None:
        super().__init__()
        extra = int(mask_scales)
        self.mask_scales = mask_scales
        self.skip2 = nn.Conv2d(stage2, 64, kernel_size=1)
        self.block4 = conv_bn_relu(64 + extra, 32)
        self.skip1 = nn.Conv2d(stage1, 32, kernel_size=1)
        self.block2 = conv_bn_relu(32 + extra, 16)
        self.logit = nn.Conv2d(16 + extra, 1, kernel_size=3, padding=1)

    def _with_mask(self, x: Tensor, visible: Tensor) -> Tensor:
        """``x`` with the visible mask at its scale appended, when ``mask_scales``."""
        if not self.mask_scales:
            return x
        return torch.cat([x, F.interpolate(visible, size=x.shape[-2:], mode="area").to(x.dtype)], dim=1)

    def forward(self, x: Tensor, stage2: Tensor, stage1: Tensor, visible: Tensor) -> Tensor:
        x = self.block4(self._with_mask(upsample2(x + self.skip2(stage2)), visible))
        x = self.block2(self._with_mask(upsample2(x + self.skip1(stage1)), visible))
        return self.logit(self._with_mask(x, visible))


class CompletionHead(nn.Module):
    """Attention-guided decoder: fused stages + visible mask -> (visible, amodal) logits at S/2.

    conv3x3 C4 -> 256 on the adapted stage-4 features, concat attention map and mask (258 ch),
    258 -> 258 -> 128 at stage 4's scale (S/16, or S/32 then up to S/16 when layer4 has stride
    2), + stage-3 skip, up to S/8, 128 -> 64, then two ``MaskBranch`` (given the mask at every
    scale with ``mask_scales``).
    """

    def __init__(self, *, channels: tuple[int, int, int, int], mask_scales: bool = False) -> None:
        super().__init__()
        c1, c2, c3, c4 = channels
        self.attention = VisibleGuidedAttention(c4)
        self.reduce = nn.Conv2d(c4, 256, kernel_size=3, padding=1)
        self.block16 = nn.Sequential(conv_bn_relu(258, 258), conv_bn_relu(258, 128))
        self.skip3 = nn.Conv2d(c3, 128, kernel_size=1)
        self.block8 = conv_bn_relu(128, 64)
        self.visible = MaskBranch(stage2=c2, stage1=c1, mask_scales=mask_scales)
        self.amodal = MaskBranch(stage2=c2, stage1=c1, mask_scales=mask_scales)

    def forward(self, stages: list[Tensor], visible: Tensor) -> tuple[Tensor, Tensor]:
        s1, s2, s3, s4 = stages
        mask = F.interpolate(visible, size=s4.shape[-2:], mode="nearest")
        feat, attention = self.attention(s4, mask)
        x = torch.cat([self.reduce(feat), attention.to(feat.dtype), mask.to(feat.dtype)], dim=1)
        x = self.block16(x)
        if x.shape[-2:] != s3.shape[-2:]:
            x = upsample2(x)
        x = x + self.skip3(s3)
        x = self.block8(upsample2(x))
        return self.visible(x, s2, s1, visible), self.amodal(x, s2, s1, visible)


def upsample2(x: Tensor) -> Tensor:
    """Nearest-neighbour upsampling by 2, the head's only resampling (as in the public code)."""
    return F.interpolate(x, scale_factor=2.0, mode="nearest")


class LACNet(nn.Module):
    """LAC-Net for one modality/fusion/backbone variant; see the module docstring for tensors.

    - ``modality="rgbd"`` with ``fusion="linear"`` (paper): two backbones, every stage fused by
      ``LinearFusion``; ``fusion="conv1x1"``: two backbones, only stage 4 fused (once, after the
      backbones); ``fusion="concat6"``: one backbone on the 6-channel RGB+depth input.
    - ``modality="rgb"`` or ``"depth"``: one backbone on that input; ``fusion`` is unused.
    - ``backbone_weights``: a torchvision ImageNet state-dict file for the backbone(s), else
      random init; ``self.backbone_init`` records which (``"random"`` or the file's sha256).
    - ``mask_scales``, ``upsample``, ``depth_backbone`` (the depth encoder's own architecture,
      ``"same"``: the paper's, ``backbone``) and ``layer4_stride`` (2: torchvision's stride
      instead of the paper's 1): the options beyond the paper (module docstring).

    .. note::
        In ``conv1x1`` the head's stage 1-3 skips come from the RGB backbone, since only the
        last stage is fused in that ablation. ImageNet weights go to the depth encoder only when
        it has the RGB backbone's architecture (else it starts from random initialisation).
    """

    def __init__(self, *, modality: str = "rgbd", fusion: str = "linear",
                 backbone: str = "resnet50",
                 backbone_weights: str | os.PathLike | None = None,
                 mask_scales: bool = False, upsample: str = "nearest", depth_backbone: str = "same",
                 layer4_stride: int = 1) -> None:
        super().__init__()
        depth_arch = backbone if depth_backbone == "same" else depth_backbone
        for name, value, allowed in (("modality", modality, MODALITIES),
                                     ("fusion", fusion, FUSIONS),
                                     ("backbone", backbone, tuple(BACKBONES)),
                                     ("depth_backbone", depth_arch, tuple(BACKBONES)),
                                     ("upsample", upsample, UPSAMPLES),
                                     ("layer4_stride", layer4_stride, LAYER4_STRIDES)):
            if value not in allowed:
                raise ValueError(f"LACNet: unknown {name} {value!r}; expected one of {allowed}")
        self.modality, self.fusion, self.backbone = modality, fusion, backbone
        self.upsample, self.layer4_stride = upsample, layer4_stride
        state, self.backbone_init = None, "random"
        if backbone_weights is not None:
            state, digest = load_backbone_state(backbone_weights)
            self.backbone_init = f"sha256:{digest}"
        two_streams = modality == "rgbd" and fusion != "concat6"
        in_channels = 6 if modality == "rgbd" and fusion == "concat6" else 3
        self.encoder = ResNetStages(arch=backbone, in_channels=in_channels, layer4_stride=layer4_stride,
                                    state=state)
        self.depth_encoder = ResNetStages(arch=depth_arch, layer4_stride=layer4_stride,
                                          state=state if depth_arch == backbone else None) if two_streams else None
        channels = self.encoder.channels
        if self.depth_encoder is not None and self.depth_encoder.channels != channels:
            raise ValueError(f"LACNet: depth_backbone {depth_arch} has channels {self.depth_encoder.channels}, "
                             f"{backbone} {channels}; the fusion needs them equal")
        fused = channels if fusion == "linear" else channels[-1:]
        self.fusions = nn.ModuleList(LinearFusion(c) for c in fused) if two_streams else None
        self.head = CompletionHead(channels=channels, mask_scales=mask_scales)

    def encode(self, rgb: Tensor, depth: Tensor) -> list[Tensor]:
        """The four (fused) stage features the head consumes."""
        depth3 = depth.expand(-1, 3, -1, -1)
        if self.modality == "rgb":
            return self.encoder(rgb)
        if self.modality == "depth":
            return self.encoder(depth3)
        if self.depth_encoder is None:
            return self.encoder(torch.cat([rgb, depth3], dim=1))
        rgb_stages, depth_stages = self.encoder(rgb), self.depth_encoder(depth3)
        first_fused = len(rgb_stages) - len(self.fusions)
        return rgb_stages[:first_fused] + [
            fuse(r, d) for fuse, r, d in zip(self.fusions, rgb_stages[first_fused:],
                                              depth_stages[first_fused:])]

    def forward(self, rgb: Tensor, depth: Tensor, visible: Tensor) -> dict[str, Tensor]:
        size, multiple = rgb.shape[-2:], 16 * self.layer4_stride
        if size[0] % multiple or size[1] % multiple:
            raise ValueError(f"LACNet: crop size {tuple(size)} is not divisible by {multiple}")
        visible_logits, amodal_logits = self.head(self.encode(rgb, depth), visible)
        resize = ({"mode": "bilinear", "align_corners": False} if self.upsample == "bilinear"
                  else {"mode": "nearest"})
        return {"amodal": F.interpolate(amodal_logits, size=size, **resize),
                "visible": F.interpolate(visible_logits, size=size, **resize)}
