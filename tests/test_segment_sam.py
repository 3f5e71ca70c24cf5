"""The SAM adapter (amodal.segment.sam) with a tiny randomly initialised SAM from the package's own
builder: checkpoint reading and architecture inference, box prompts, frame-size masks, labels
carried from the box source, and the errors for files that are not SAM state dicts."""
import sys

import numpy as np
import pytest
import torch

pytest.importorskip("segment_anything", reason="segment-anything is not installed (pip install -e '.[sam]')")
from eval_fixtures import make_sample, rect, stack  # noqa: E402
from segment_anything.build_sam import _build_sam  # noqa: E402

from amodal.evaluation.detections import Detections, ground_truth, match  # noqa: E402
from amodal.segment.sam import SamSource, load_sam, sam_config, xyxy_boxes  # noqa: E402
from amodal.visible_sources import resolve_visible  # noqa: E402
from manifests.errors import InputError  # noqa: E402

TINY = {"encoder_embed_dim": 32, "encoder_depth": 2, "encoder_num_heads": 2, "encoder_global_attn_indexes": [1]}
H, W = 40, 72  # non-square: SAM resizes to 569 x 1024


def tiny_sam(config: dict, seed: int = 0) -> torch.nn.Module:
    torch.manual_seed(seed)
    return _build_sam(**config)


@pytest.fixture(scope="module")
def checkpoint(tmp_path_factory):
    path = tmp_path_factory.mktemp("sam") / "tiny_sam.pth"
    torch.save(tiny_sam(TINY).state_dict(), path)
    return path


@pytest.fixture(scope="module")
def sam(checkpoint) -> SamSource:
    return load_sam(checkpoint)


@pytest.fixture(scope="module")
def sample():
    """Three visible rectangles and a fourth instance hidden entirely behind the first."""
    a = rect((H, W), (4, 20), (3, 30))
    b = rect((H, W), (10, 35), (40, 65))
    c = rect((H, W), (25, 38), (10, 25)) & ~a
    hidden = rect((H, W), (8, 12), (8, 12))
    return make_sample(stack(a, b, c, np.zeros((H, W), bool)), stack(a, b, c, hidden), key="frame",
                       categories=["mug", "box", "can", "cup"])


@pytest.fixture(scope="module")
def gt_output(sam, sample) -> Detections:
    return sam(sample)


@pytest.mark.parametrize("config", [TINY, {"encoder_embed_dim": 48, "encoder_depth": 3, "encoder_num_heads": 4,
                                           "encoder_global_attn_indexes": [0, 2]}])
def test_the_architecture_is_read_from_the_state_dict(config):
    assert sam_config(tiny_sam(config).state_dict()) == config


def test_load_sam_builds_the_inferred_model_and_records_the_file(sam, checkpoint):
    assert sam.record["sam_config"] == TINY
    assert sam.record["sam"] == str(checkpoint) and len(sam.record["sam_sha256"]) == 64
    assert sam.record["boxes_from"] == "gt"
    reference = tiny_sam(TINY).state_dict()
    assert all(torch.equal(v, reference[k]) for k, v in sam.predictor.model.state_dict().items())


def test_the_command_line_spec_loads_sam_prompted_by_the_ground_truth(checkpoint):
    source = resolve_visible(f"sam:{checkpoint}")
    assert isinstance(source, SamSource) and source.boxes_from is ground_truth


def test_boxes_are_the_masks_extremes_scaled_like_sams_resized_image(sam, sample):
    boxes = xyxy_boxes(sample.visible_masks)
    assert boxes.tolist() == [[3, 4, 30, 20], [40, 10, 65, 35], [10, 25, 25, 38], [0, 0, 0, 0]]
    new_h, new_w = sam.predictor.transform.get_preprocess_shape(H, W, 1024)
    assert (new_h, new_w) == (569, 1024)
    expected = boxes * np.array([new_w / W, new_h / H] * 2)
    np.testing.assert_allclose(sam.sam_boxes(boxes, (H, W)).numpy(), expected, rtol=1e-6)
    np.testing.assert_allclose(sam.predictor.transform.apply_boxes(boxes, (H, W)), expected, rtol=1e-6)


def test_one_frame_size_mask_per_box_with_the_ground_truth_labels(gt_output, sample):
    assert gt_output.masks.shape == (4, H, W) and gt_output.masks.dtype == bool
    assert gt_output.categories == ["mug", "box", "can", "cup"]
    assert gt_output.instance_ids.tolist() == [10, 20, 30, 40]
    np.testing.assert_array_equal(gt_output.scores, np.ones(4))
    assert match(gt_output, sample).tolist() == [0, 1, 2, 3]
    assert gt_output.masks[:3].any(axis=(1, 2)).all()
    assert not gt_output.masks[3].any()  # the hidden instance has no box to prompt with
    assert len({m.tobytes() for m in gt_output.masks[:3]}) == 3  # each box steers its own mask


def test_a_single_target_chosen_by_the_caller_keeps_its_box_and_labels(sam, gt_output, sample):
    def target(s):
        return Detections(s.visible_masks[[1]], ["the blue box"], np.array([0.42], np.float32), np.array([20]))

    out = SamSource(sam.predictor, boxes_from=target)(sample)
    assert out.masks.shape == (1, H, W)
    assert out.categories == ["the blue box"] and out.scores.tolist() == pytest.approx([0.42])
    assert match(out, sample).tolist() == [1]
    agreement = [np.mean(out.masks[0] == m) for m in gt_output.masks[:3]]
    assert agreement[1] > 0.999 and max(agreement[0], agreement[2]) < agreement[1]  # box 1's mask, batched or not


def test_an_image_without_boxes_gives_no_masks(sam):
    empty = make_sample(stack(shape=(H, W)), stack(shape=(H, W)), key="empty")
    out = sam(empty)
    assert out.masks.shape == (0, H, W) and out.categories == [] and out.instance_ids.tolist() == []


def test_files_that_are_not_sam_state_dicts_are_input_errors(tmp_path, checkpoint):
    tensor = tmp_path / "tensor.pth"
    torch.save(torch.randn(4, 4), tensor)
    text = tmp_path / "notes.pth"
    text.write_text("not a checkpoint\n")
    resnet = tmp_path / "resnet.pth"
    torch.save({"conv1.weight": torch.zeros(64, 3, 7, 7)}, resnet)
    partial = tmp_path / "partial.pth"
    state = torch.load(checkpoint, weights_only=True)
    del state["mask_decoder.iou_token.weight"]
    torch.save(state, partial)
    odd_window = tmp_path / "odd_window.pth"
    state["image_encoder.blocks.0.attn.rel_pos_h"] = torch.zeros(50, 16)
    torch.save(state, odd_window)
    cases = {tensor: "not a SAM state dict", text: "cannot read a SAM checkpoint", resnet: "not a SAM state dict",
             tmp_path / "missing.pth": "cannot read a SAM checkpoint", partial: "1 missing",
             odd_window: r"rel_pos_h lengths \{0: 50\}"}
    for path, problem in cases.items():
        with pytest.raises(InputError, match=problem) as err:
            load_sam(path)
        assert str(path) in str(err.value)


def test_without_the_package_the_error_says_to_install_the_extra(monkeypatch, checkpoint):
    monkeypatch.setitem(sys.modules, "segment_anything", None)
    with pytest.raises(InputError, match=r'pip install -e "\.\[sam\]"'):
        load_sam(checkpoint)
