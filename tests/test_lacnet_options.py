"""The model options beyond the paper: each changes what it says, is recorded in the checkpoint,
and the paper preset keeps the paper's layout."""
from __future__ import annotations

import json

import numpy as np
import pytest
import torch
from lacnet_fixtures import one_thread, synthetic_sample, write_synthetic  # noqa: F401
from torch import nn

from amodal.cli import main
from lacnet.checkpoint import load_model, options
from lacnet.model import LACNet
from lacnet.predict import CheckpointPredictor, load_predictor
from lacnet.presets import PAPER, PAPER_OPTIONS
from lacnet.train import TrainConfig, dice_loss, loss_terms
from manifests.errors import ConfigError


def inputs(size: int = 32, seed: int = 0):
    g = torch.Generator().manual_seed(seed)
    visible = torch.zeros(2, 1, size, size)
    visible[:, :, 8:24, 10:14] = 1
    return torch.randn(2, 3, size, size, generator=g), torch.randn(2, 1, size, size, generator=g), visible


def test_the_paper_preset_has_every_option_off():
    assert {k: getattr(PAPER, k) for k in PAPER_OPTIONS} == PAPER_OPTIONS
    assert options({"modality": "rgbd", "upsample": "bilinear"}) == PAPER_OPTIONS | {"upsample": "bilinear"}
    assert options({}) == PAPER_OPTIONS, "a checkpoint made before the options has the paper's layout"
    assert PAPER_OPTIONS == {"mask_scales": False, "upsample": "nearest", "depth_backbone": "same", "layer4_stride": 1,
                             "loss": "bce", "hidden_weight": 1.0, "union_visible": False, "flip_average": False}


def test_a_resnet10_depth_encoder_has_one_block_per_stage_and_the_rgb_channels():
    wide, narrow = LACNet(backbone="resnet18"), LACNet(backbone="resnet18", depth_backbone="resnet10")
    assert [len(getattr(narrow.depth_encoder, f"layer{k}")) for k in range(1, 5)] == [1, 1, 1, 1]
    assert [len(getattr(narrow.encoder, f"layer{k}")) for k in range(1, 5)] == [2, 2, 2, 2]
    assert narrow.depth_encoder.channels == narrow.encoder.channels == (64, 128, 256, 512)
    count = lambda m: sum(p.numel() for p in m.parameters())  # noqa: E731
    assert count(narrow.depth_encoder) < 0.5 * count(wide.depth_encoder)
    assert count(narrow.encoder) == count(wide.encoder)
    with pytest.raises(ValueError, match="channels"):
        LACNet(backbone="resnet50", depth_backbone="resnet10")
    with pytest.raises(ValueError, match="depth_backbone"):
        LACNet(backbone="resnet18", depth_backbone="resnet11")


def test_layer4_at_stride_2_halves_stage_4_and_the_head_still_returns_full_size_logits():
    rgb, depth, visible = inputs(size=64)
    for stride, side in ((1, 4), (2, 2)):
        torch.manual_seed(0)
        model = LACNet(backbone="resnet18", depth_backbone="resnet10", layer4_stride=stride).eval()
        with torch.no_grad():
            stages = model.encode(rgb, depth)
            out = model(rgb, depth, visible)
        assert [s.shape[-1] for s in stages] == [16, 8, 4, side]
        assert out["amodal"].shape == out["visible"].shape == (2, 1, 64, 64)
    with pytest.raises(ValueError, match="divisible by 32"):
        model(*inputs(size=48))
    with pytest.raises(ValueError, match="layer4_stride"):
        LACNet(backbone="resnet18", layer4_stride=3)


def test_mask_scales_feeds_the_mask_to_every_decoder_step():
    torch.manual_seed(0)
    plain = LACNet(backbone="resnet18")
    torch.manual_seed(0)
    scaled = LACNet(backbone="resnet18", mask_scales=True)
    extra = sum(p.numel() for p in scaled.parameters()) - sum(p.numel() for p in plain.parameters())
    assert extra == 2 * (9 * 32 + 9 * 16 + 9 * 1), "one more input channel per 3x3 conv of both branches"
    rgb, depth, visible = inputs()
    scaled.eval()
    with torch.no_grad():
        a = scaled(rgb, depth, visible)["amodal"]
        moved = visible.roll(6, dims=3)
        head = scaled.head.amodal
        assert head.mask_scales and a.shape == (2, 1, 32, 32)
        b = scaled(rgb, depth, moved)["amodal"]
    assert not torch.allclose(a, b)


def test_bilinear_logits_are_smooth_where_nearest_ones_are_blocky():
    rgb, depth, visible = inputs()
    out = {}
    for mode in ("nearest", "bilinear"):
        torch.manual_seed(0)
        model = LACNet(backbone="resnet18", upsample=mode).eval()
        with torch.no_grad():
            out[mode] = model(rgb, depth, visible)["amodal"][0, 0]
    nearest, bilinear = out["nearest"], out["bilinear"]
    assert torch.equal(nearest[0::2], nearest[1::2]), "nearest repeats every row"
    assert not torch.equal(bilinear[0::2], bilinear[1::2])
    assert torch.allclose(bilinear.mean(), nearest.mean(), atol=0.05)
    with pytest.raises(ValueError, match="upsample"):
        LACNet(backbone="resnet18", upsample="cubic")


class Fixed(nn.Module):
    """Logits given in advance, for the loss tests."""

    def __init__(self, logits: torch.Tensor) -> None:
        super().__init__()
        self.logits = logits

    def forward(self, rgb, depth, visible):
        return {"amodal": self.logits, "visible": self.logits}


def test_hidden_weight_and_dice_change_the_amodal_loss_only_as_said():
    amodal = torch.zeros(1, 1, 8, 8)
    amodal[..., 2:6, 2:6] = 1
    visible = amodal.clone()
    visible[..., 2:6, 4:6] = 0                             # the right half of the square is hidden
    batch = {"rgb": torch.zeros(1, 3, 8, 8), "depth": torch.zeros(1, 1, 8, 8), "visible": visible,
             "amodal_target": amodal, "visible_target": visible}
    logits = visible * 8 - 4                               # predicts the visible part only
    model, cpu = Fixed(logits), torch.device("cpu")
    plain, vis = loss_terms(model, batch, cpu, None)
    weighted, vis3 = loss_terms(model, batch, cpu, None, hidden_weight=3.0)
    per_pixel = torch.nn.functional.binary_cross_entropy_with_logits(logits, amodal, reduction="none")
    hidden = amodal * (1 - visible)
    assert weighted.item() == pytest.approx((per_pixel * (1 + 2 * hidden)).mean().item())
    assert weighted > plain and torch.equal(vis, vis3)
    dice, _ = loss_terms(model, batch, cpu, None, loss="bce+dice")
    assert dice.item() == pytest.approx(plain.item() + dice_loss(logits, amodal).item())
    assert dice_loss(torch.full((1, 1, 4, 4), 20.0), torch.ones(1, 1, 4, 4)).item() == pytest.approx(0, abs=1e-6)


class Shrink(nn.Module):
    """A stand-in whose amodal logits are the visible input eroded away: predicts nothing."""

    def forward(self, rgb, depth, visible):
        return {"amodal": torch.full_like(visible, -10.0), "visible": visible}


def test_union_visible_keeps_every_fed_pixel():
    sample = synthetic_sample(np.random.default_rng(4), height=60, width=90, key="a")
    plain = CheckpointPredictor(Shrink(), size=32)(sample, sample.visible_masks)
    union = CheckpointPredictor(Shrink(), size=32, union_visible=True)(sample, sample.visible_masks)
    assert not plain.any() and np.array_equal(union, sample.visible_masks)


class Halves(nn.Module):
    """A stand-in that gives the left half of every crop probability ``left`` and the right half
    ``right``, whatever it sees: not mirror-symmetric unless the two are equal."""

    def __init__(self, left: float, right: float) -> None:
        super().__init__()
        self.logits = [float(np.log(p / (1 - p))) for p in (left, right)]

    def forward(self, rgb, depth, visible):
        logits = torch.full_like(visible, self.logits[1])
        logits[..., : visible.shape[-1] // 2] = self.logits[0]
        return {"amodal": logits, "visible": visible}


def test_flip_average_averages_a_crop_with_its_mirror_image():
    sample = synthetic_sample(np.random.default_rng(4), height=60, width=90, key="a")
    visible = sample.visible_masks
    plain = CheckpointPredictor(Halves(0.6, 0.2), size=32)(sample, visible)
    averaged = CheckpointPredictor(Halves(0.6, 0.2), size=32, flip_average=True)(sample, visible)
    assert plain.any() and not averaged.any(), "0.6 on the left alone; (0.6 + 0.2) / 2 = 0.4 everywhere"
    both = CheckpointPredictor(Halves(0.9, 0.7), size=32, flip_average=True)(sample, visible)
    one = CheckpointPredictor(Halves(0.9, 0.7), size=32)(sample, visible)
    assert np.array_equal(both, one) and one.sum() > plain.sum(), "0.8 everywhere: what either half gives"
    assert CheckpointPredictor(Halves(0.6, 0.2), size=32, flip_average=True).record["flip_average"] is True


def test_reports_record_the_prediction_options_and_grasps_predict_without_the_average(tmp_path):
    from amodal.demo.replays import GraspJob
    from amodal.evaluation import BASELINES, evaluate
    from amodal.evaluation.reuse import cached, current, made_from
    manifest = write_synthetic(tmp_path / "data", images=2, val_images=0)
    assert main(["train", str(manifest), "--preset", "cpu-small", "--size", "32", "--batch-size", "2",
                 "--steps", "1", "--warmup-steps", "1", "--out", str(tmp_path / "run")]) == 0
    checkpoint = str(tmp_path / "run/checkpoint.pt")
    path = tmp_path / "eval.json"
    path.write_text(json.dumps(evaluate(manifest, load_predictor(checkpoint, flip_average=False))))
    averaged = load_predictor(checkpoint)
    inputs = made_from(manifest)
    assert current(path, averaged, inputs) is None, "the checkpoint predicts with the mirror-image average"
    fresh = cached(path, averaged, inputs, lambda p: evaluate(manifest, p))
    assert fresh["settings"]["flip_average"] is True and json.loads(path.read_text()) == json.loads(json.dumps(fresh))

    def fail(predictor) -> dict:
        raise AssertionError("a current report is not recomputed")
    assert cached(path, load_predictor(checkpoint), inputs, fail)["settings"]["checkpoint_sha256"] == \
        fresh["settings"]["checkpoint_sha256"]
    assert current(path, load_predictor(checkpoint, flip_average=False), inputs) is None
    assert current(path, BASELINES["visible"], inputs) is not None, "a baseline records nothing to differ in"
    for extra, flag in (([], False), (["--flip-average", "on"], True)):
        assert main(["grasp", "points", str(manifest), "--masks", checkpoint, "--out",
                     str(tmp_path / "points.json"), *extra]) == 0
        assert json.loads((tmp_path / "points.json").read_text())["settings"]["flip_average"] is flag, \
            "grasp points come from masks without the average unless asked, whatever the checkpoint says"
    assert GraspJob(checkpoint).predictor().record["flip_average"] is False, "so do the demo's replays"


def test_options_are_recorded_in_the_checkpoint_and_rebuild_the_model(tmp_path):
    manifest = write_synthetic(tmp_path / "data", images=4, val_images=0)
    assert main(["train", str(manifest), "--preset", "cpu-small", "--size", "32", "--batch-size", "4",
                 "--steps", "2", "--warmup-steps", "1", "--out", str(tmp_path / "run"), "--mask-scales", "on",
                 "--upsample", "bilinear", "--loss", "bce+dice", "--hidden-weight", "2", "--union-visible", "on",
                 "--flip-average", "on", "--depth-backbone", "resnet10", "--layer4-stride", "2"]) == 0
    config = json.loads((tmp_path / "run/config.json").read_text())
    assert {k: config[k] for k in PAPER_OPTIONS} == {"mask_scales": True, "upsample": "bilinear", "loss": "bce+dice",
                                                     "hidden_weight": 2.0, "union_visible": True, "flip_average": True,
                                                     "depth_backbone": "resnet10", "layer4_stride": 2}
    model, _ = load_model(tmp_path / "run/checkpoint.pt")
    assert model.head.amodal.mask_scales and model.upsample == "bilinear" and model.layer4_stride == 2
    assert len(model.depth_encoder.layer1) == 1
    predictor = load_predictor(tmp_path / "run/checkpoint.pt")
    assert predictor.union_visible and predictor.record["union_visible"] is True and predictor.flip_average
    plain = load_predictor(tmp_path / "run/checkpoint.pt", union_visible=False, flip_average=False)
    assert not plain.union_visible and plain.record["union_visible"] is False and not plain.flip_average


def test_bad_option_values_name_the_field(tmp_path):
    from lacnet.train import check_config
    for field, value in (("loss", "focal"), ("upsample", "cubic"), ("hidden_weight", 0.0)):
        config = TrainConfig.from_preset("cpu-small", manifest="m", out=str(tmp_path), **{field: value})
        with pytest.raises(ConfigError, match=field):
            check_config(config, 1)
