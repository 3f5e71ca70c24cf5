"""LAC-Net model: parameter counts against the paper's layout, shapes, weights loading."""
from __future__ import annotations

import pytest
import torch
import torchvision
from lacnet_fixtures import one_thread  # noqa: F401

from lacnet.model import LACNet, ResNetStages
from manifests.errors import InputError

# torchvision's published totals (ImageNet classifier included) and its fc layer size.
TORCHVISION_TOTAL = {"resnet18": 11_689_512, "resnet34": 21_797_672, "resnet50": 25_557_032}
STAGES = {"resnet18": (64, 128, 256, 512), "resnet34": (64, 128, 256, 512),
          "resnet50": (256, 512, 1024, 2048)}
VARIANTS = [("rgbd", "linear"), ("rgbd", "conv1x1"), ("rgbd", "concat6"), ("rgb", "linear"),
            ("depth", "linear")]


def conv(cin: int, cout: int, k: int) -> int:
    return cin * cout * k * k + cout


def expected_params(backbone: str, modality: str, fusion: str) -> int:
    """The count the spec's layer list implies (LACNET.md, 'Architecture facts')."""
    c1, c2, c3, c4 = STAGES[backbone]
    stages = TORCHVISION_TOTAL[backbone] - (c4 * 1000 + 1000)
    two_streams = modality == "rgbd" and fusion != "concat6"
    backbones = 2 * stages if two_streams else stages
    if modality == "rgbd" and fusion == "concat6":
        backbones += 64 * 3 * 7 * 7                                   # 3 more input channels
    fused = {"linear": (c1, c2, c3, c4), "conv1x1": (c4,)}.get(fusion, ()) if two_streams else ()
    fusion_params = sum(conv(2 * c, c, 1) for c in fused)
    bn = lambda c: 2 * c                                                # noqa: E731
    branch = conv(c2, 64, 1) + conv(64, 32, 3) + bn(32) + conv(c1, 32, 1) + conv(32, 16, 3) \
        + bn(16) + conv(16, 1, 3)
    head = conv(c4, c4, 1) + conv(c4, 256, 3) + conv(258, 258, 3) + bn(258) + conv(258, 128, 3) \
        + bn(128) + conv(c3, 128, 1) + conv(128, 64, 3) + bn(64) + 2 * branch
    return backbones + fusion_params + head


def count(module: torch.nn.Module) -> int:
    """Number of parameters of ``module``."""
    return sum(p.numel() for p in module.parameters())


def inputs(b: int, s: int) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    g = torch.Generator().manual_seed(0)
    visible = torch.zeros(b, 1, s, s)
    visible[:, :, s // 4: s // 2, s // 4: 3 * s // 4] = 1
    return torch.randn(b, 3, s, s, generator=g), torch.randn(b, 1, s, s, generator=g), visible


@pytest.mark.parametrize("backbone", ["resnet18", "resnet34", "resnet50"])
def test_every_variant_has_the_paper_layout_parameter_count_and_output_shapes(backbone):
    rgb, depth, visible = inputs(2, 64)
    for modality, fusion in VARIANTS:
        model = LACNet(modality=modality, fusion=fusion, backbone=backbone).eval()
        assert count(model) == expected_params(backbone, modality, fusion), (modality, fusion)
        with torch.no_grad():
            out = model(rgb, depth, visible)
        assert set(out) == {"amodal", "visible"}
        assert all(v.shape == (2, 1, 64, 64) and torch.isfinite(v).all() for v in out.values())


def test_paper_model_has_68_million_parameters():
    """The default model (RGB-D, linear fusion, ResNet-50) has the paper's 68.3 M parameters, of
    which each backbone stream is torchvision's ResNet-50 without its ImageNet classifier."""
    with torch.device("meta"):
        model, resnet = LACNet(), torchvision.models.resnet50()
    assert count(model) == 68_307_564
    assert count(model.encoder) == count(model.depth_encoder) == count(resnet) - count(resnet.fc)


@pytest.mark.parametrize("backbone", sorted(TORCHVISION_TOTAL))
def test_published_torchvision_totals_are_torchvisions(backbone):
    with torch.device("meta"):
        assert count(getattr(torchvision.models, backbone)()) == TORCHVISION_TOTAL[backbone]


@pytest.mark.parametrize("backbone", ["resnet18", "resnet50"])
def test_layer4_keeps_stride_16(backbone):
    stages = ResNetStages(arch=backbone)(torch.randn(1, 3, 64, 64))
    c = STAGES[backbone]
    assert [tuple(t.shape[1:]) for t in stages] == [(c[0], 16, 16), (c[1], 8, 8), (c[2], 4, 4),
                                                   (c[3], 4, 4)]


def test_depth_only_model_ignores_rgb_and_rgb_only_ignores_depth():
    rgb, depth, visible = inputs(1, 32)
    for modality, changed in (("depth", "rgb"), ("rgb", "depth")):
        torch.manual_seed(0)
        model = LACNet(modality=modality, backbone="resnet18").eval()
        with torch.no_grad():
            a = model(rgb, depth, visible)["amodal"]
            b = model(rgb + 1 if changed == "rgb" else rgb,
                      depth + 1 if changed == "depth" else depth, visible)["amodal"]
        assert torch.equal(a, b)


def test_attention_is_a_distribution_over_positions_and_follows_the_mask():
    model = LACNet(backbone="resnet18").eval()
    feat = torch.randn(2, 512, 4, 4)
    mask = torch.zeros(2, 1, 4, 4)
    mask[:, :, :2] = 1
    _, attention = model.head.attention(feat, mask)
    assert attention.shape == (2, 1, 4, 4)
    torch.testing.assert_close(attention.sum(dim=(2, 3)), torch.ones(2, 1))
    _, other = model.head.attention(feat, 1 - mask)
    assert not torch.allclose(attention, other)


def test_backbone_weights_are_loaded_from_a_state_dict_file_and_recorded(tmp_path):
    torch.manual_seed(1)
    state = torchvision.models.resnet18().state_dict()
    path = tmp_path / "resnet18.pth"
    torch.save(state, path)
    model = LACNet(backbone="resnet18", fusion="concat6", backbone_weights=path)
    assert model.backbone_init.startswith("sha256:")
    assert LACNet(backbone="resnet18").backbone_init == "random"
    torch.testing.assert_close(model.encoder.layer3[1].conv2.weight, state["layer3.1.conv2.weight"])
    wide = model.encoder.stem[0].weight
    torch.testing.assert_close(wide[:, :3], state["conv1.weight"])
    torch.testing.assert_close(wide[:, 3:], state["conv1.weight"])


def test_bad_backbone_weights_and_arguments_are_refused(tmp_path):
    junk = tmp_path / "junk.pth"
    junk.write_bytes(b"not a state dict")
    with pytest.raises(InputError, match="junk.pth"):
        LACNet(backbone="resnet18", backbone_weights=junk)
    wrong = tmp_path / "r50.pth"
    torch.save(torchvision.models.resnet50().state_dict(), wrong)
    with pytest.raises(InputError, match="resnet18"):
        LACNet(backbone="resnet18", backbone_weights=wrong)
    with pytest.raises(ValueError, match="fusion"):
        LACNet(fusion="sum")
    with pytest.raises(ValueError, match="divisible by 16"):
        LACNet(backbone="resnet18")(*inputs(1, 40))
